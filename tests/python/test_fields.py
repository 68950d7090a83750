"""Every field of a settings struct's C++ field list is a Python attribute (bound from the list,
so none can be missing), documented with its allowed range, and no field is bound beside it."""
import pytest

import pamctl

# The structs whose bindings come from their field list (bindings/python/src/common.hpp).
LISTED = ["PidGains", "IdentifySettings", "ReferenceSettings", "SafetySettings",
          "ClosedLoopSettings", "MpcSettings", "TrainSettings", "SensorCheckSettings",
          "SimulateOptions"]


def read_write_properties(cls):
    return [name for name, v in vars(cls).items() if isinstance(v, property) and v.fset]


@pytest.mark.parametrize("name", LISTED)
def test_every_listed_field_is_an_attribute_and_nothing_else_is_bound(name):
    cls = getattr(pamctl, name)
    names = cls.field_names()
    assert names, name
    obj = cls()
    for f in names:
        assert hasattr(obj, f), (name, f)
        setattr(obj, f, getattr(obj, f))  # writable, and takes its own value back
    assert read_write_properties(cls) == names


def test_docstrings_carry_the_help_and_the_allowed_range():
    doc = pamctl.ClosedLoopSettings.rate_hz.__doc__
    assert "loop rate" in doc and "0.1 <= rate_hz <= 1000 Hz" in doc
    assert "(inf: no limit)" in pamctl.SafetySettings.rate_kpa_per_s.__doc__


def test_fields_that_were_missing_from_python_are_bound():
    s = pamctl.ClosedLoopSettings()
    assert s.step_guard_s == 0.5
    s.step_guard_s = 61.0
    with pytest.raises(pamctl.ConfigError) as e:
        s.validate()
    assert e.value.field == "ClosedLoopSettings.step_guard_s"
