# Python bindings (pybind11): see bindings/python.
