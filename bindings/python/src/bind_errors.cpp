// pamctl::Error and its subclasses as Python exceptions: pamctl.Error (an Exception) with
// DataError, ModelError, ConfigError and IoError (also an OSError) under it, carrying the C++
// message and the structured fields (file, line, column, field) as attributes.
#include <pamctl/error.hpp>

#include "common.hpp"

namespace pamctl::python {
namespace {

// The exception types live as long as the interpreter; leaked on purpose (a static py::object
// would be destroyed after the interpreter is gone).
PyObject* error_type = nullptr;
PyObject* data_error_type = nullptr;
PyObject* model_error_type = nullptr;
PyObject* config_error_type = nullptr;
PyObject* io_error_type = nullptr;

PyObject* make_type(py::module_& m, const char* name, PyObject* base, const char* doc) {
  const std::string qualified = std::string("pamctl.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, base, nullptr);
  if (!type) throw py::error_already_set();
  m.add_object(name, py::handle(type));
  return type;
}

void raise(PyObject* type, const char* message, const py::dict& attrs) {
  py::object exc = py::reinterpret_borrow<py::object>(type)(message);
  for (auto item : attrs) py::setattr(exc, item.first, item.second);
  PyErr_SetObject(type, exc.ptr());
}

}  // namespace

void bind_errors(py::module_& m) {
  error_type = make_type(m, "Error", PyExc_Exception,
                         "Base of every error pamctl raises; str() names file, line, field and "
                         "value where known.");
  data_error_type = make_type(m, "DataError", error_type,
                              "Bad data (a rig log or table). Attributes: file, line, column.");
  model_error_type = make_type(m, "ModelError", error_type,
                               "A model or plant file that cannot be used. Attributes: file, "
                               "field.");
  config_error_type =
      make_type(m, "ConfigError", error_type, "An invalid setting. Attribute: field.");
  // Also an OSError, so that `except OSError` around file writing catches it as it catches
  // Python's own write errors.
  PyObject* io_bases = PyTuple_Pack(2, error_type, PyExc_OSError);
  if (!io_bases) throw py::error_already_set();
  io_error_type = make_type(m, "IoError", io_bases,
                            "An output file could not be written; nothing in place changed. "
                            "A pamctl.Error and an OSError.");
  Py_DECREF(io_bases);

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const DataError& e) {
      raise(data_error_type, e.what(),
            py::dict(py::arg("file") = e.file(), py::arg("line") = e.line(),
                     py::arg("column") = e.column()));
    } catch (const ModelError& e) {
      raise(model_error_type, e.what(),
            py::dict(py::arg("file") = e.file(), py::arg("field") = e.field()));
    } catch (const ConfigError& e) {
      raise(config_error_type, e.what(), py::dict(py::arg("field") = e.field()));
    } catch (const IoError& e) {
      raise(io_error_type, e.what(), py::dict());
    } catch (const Error& e) {
      raise(error_type, e.what(), py::dict());
    }
  });
}

}  // namespace pamctl::python
