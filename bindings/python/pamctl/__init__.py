"""pamctl: length estimation and closed-loop control of smart pneumatic artificial muscles.

The compiled core (``pamctl._pamctl``) provides the data types, the rig-log reader and writer,
the simulator, the estimators and the controllers; everything in it is re-exported here::

    import pamctl
    data = pamctl.read_rig_log("train.csv", required=["pressure_kpa", "fiber", "length_mm"])
    cols = data.to_dict()            # {name: numpy array}

The pure-Python modules ``pamctl.plot`` and ``pamctl.report`` need only numpy and matplotlib
and work without the compiled core (e.g. on a machine that only looks at CSV files).
"""

try:
    from ._pamctl import *  # noqa: F401,F403
    from ._pamctl import __doc__ as _core_doc  # noqa: F401
    _import_error = None
except ImportError as _e:  # the compiled core is not built or not on this machine
    _import_error = _e


_PURE_PYTHON = ("plot", "report", "convert")  # submodules that need no compiled core


def __getattr__(name):
    # Only reached for names the compiled core would have provided, and for a submodule not
    # imported yet: `from pamctl import plot` asks for the attribute first and imports the
    # submodule only on AttributeError.
    if name in _PURE_PYTHON:
        raise AttributeError("module 'pamctl' has no attribute %r" % name)
    if _import_error is not None and not name.startswith("__"):
        raise ImportError(
            "pamctl.%s needs the compiled module pamctl._pamctl, which could not be imported "
            "(%s); build pamctl with PAMCTL_BUILD_PYTHON=ON and put <build>/bindings/python on "
            "PYTHONPATH. pamctl.plot and pamctl.report work without it." % (name, _import_error))
    raise AttributeError("module 'pamctl' has no attribute %r" % name)
