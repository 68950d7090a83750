"""Settings structs read well in Python: a repr with every field, readable defaults in help()."""
import re

import pytest

import pamctl

# Every bound class with read-write fields (def_readwrite).
SETTINGS = ["PidGains", "PlantModel", "IdentifySettings", "ReferenceSettings", "SafetySettings",
            "ClosedLoopSettings", "MpcSettings", "TrainSettings", "SensorCheckSettings",
            "SimulateOptions", "SimulatorParams", "RegulatorParams", "MuscleParams",
            "FiberParams", "SensorParams"]


def fields(cls):
    return [name for name, v in vars(cls).items() if isinstance(v, property) and v.fset]


@pytest.mark.parametrize("name", SETTINGS)
def test_repr_lists_every_field_with_its_value(name):
    cls = getattr(pamctl, name)
    obj = cls()
    text = repr(obj)
    assert text.startswith(name + "(") and text.endswith(")")
    assert "object at 0x" not in text
    names = fields(cls)
    assert names, name
    for f in names:
        assert (f + "=" + repr(getattr(obj, f))) in text, (name, f)


def test_repr_shows_changed_values_and_nested_structs():
    g = pamctl.PidGains.simulated_rig()
    g.kp_kpa_per_mm = 12.5
    assert "kp_kpa_per_mm=12.5" in repr(g)
    s = pamctl.ClosedLoopSettings(duration_s=30.0)
    assert "duration_s=30.0" in repr(s) and "safety=SafetySettings(" in repr(s)
    t = pamctl.TrainSettings.fast()
    assert "inputs=['pressure_kpa', 'fiber']" in repr(t)


def test_every_class_with_fields_has_a_readable_repr():
    for name in dir(pamctl):
        cls = getattr(pamctl, name)
        if isinstance(cls, type) and fields(cls) and "__init__" in vars(cls):
            try:
                obj = cls()
            except (TypeError, pamctl.Error):  # no default constructor, or one that needs more
                continue
            assert "object at 0x" not in repr(obj), name


def test_help_shows_the_defaults_by_name():
    text = "\n".join((pamctl.PidController.__init__.__doc__ or "",
                      pamctl.MpcController.__init__.__doc__ or "",
                      pamctl.ClosedLoop.__init__.__doc__ or "",
                      pamctl.RigSimulator.__init__.__doc__ or "",
                      pamctl.SimulateOptions.__init__.__doc__ or "",
                      pamctl.StepReference.__init__.__doc__ or "",
                      pamctl.make_reference.__doc__ or "",
                      pamctl.identify_plant.__doc__ or ""))
    assert not re.search(r"object at 0x", text), text
    for shown in ("gains: pamctl._pamctl.PidGains = PidGains.simulated_rig()",
                  "settings: pamctl._pamctl.MpcSettings = MpcSettings.simulated_rig()",
                  "settings: pamctl._pamctl.ClosedLoopSettings = ClosedLoopSettings()",
                  "params: pamctl._pamctl.SimulatorParams = SimulatorParams.paper()",
                  "settings: pamctl._pamctl.ReferenceSettings = ReferenceSettings()",
                  "settings: pamctl._pamctl.IdentifySettings = IdentifySettings()"):
        assert shown in text, shown


def test_the_pid_preset_without_a_plant_model_says_what_to_pass():
    with pytest.raises(pamctl.ConfigError) as e:
        pamctl.PidController(pamctl.PidGains.simulated_rig())
    assert e.value.field == "PidGains.feedforward"
    assert "PlantModel.simulated_rig()" in str(e.value)
    assert "gains.feedforward = gains.gain_schedule = False" in str(e.value)
    pamctl.PidController(pamctl.PidGains.simulated_rig(), pamctl.PlantModel.simulated_rig())
    g = pamctl.PidGains.simulated_rig()
    g.feedforward = False
    with pytest.raises(pamctl.ConfigError) as e:
        pamctl.PidController(g)
    assert e.value.field == "PidGains.gain_schedule"
    g.gain_schedule = False
    pamctl.PidController(g)  # a plain PID needs no model


def test_no_signature_in_the_module_shows_an_object_address():
    import pamctl._pamctl as core

    for name in dir(core):
        obj = getattr(core, name)
        docs = [getattr(obj, "__doc__", None) or ""]
        if isinstance(obj, type):
            docs += [getattr(v, "__doc__", None) or "" for v in vars(obj).values()]
        for doc in docs:
            assert "object at 0x" not in doc, (name, doc)
