"""Every field of a settings struct's C++ field list is a Python attribute (bound from the list,
so none can be missing), documented with its allowed range, and no field is bound beside it."""
import pytest

import pamctl

# The structs whose bindings come from their field list (bindings/python/src/common.hpp).
LISTED = ["PidGains", "IdentifySettings", "ReferenceSettings", "SafetySettings",
          "ClosedLoopSettings", "MpcSettings", "TrainSettings", "SensorCheckSettings",
          "SimulateOptions", "PidTuningSettings", "PlantModel", "RegulatorParams", "MuscleParams", "FiberParams",
          "SensorParams", "SimulatorParams", "Provenance", "ProvenanceInput",
          "Sample", "Estimate", "ControlInput", "ControlOutput",
          "JointMuscleParams", "JointParams", "JointSimulatorParams", "JointSimulateOptions",
          "JointPidGains", "JointLoopSettings"]

# The classes with read-write attributes that have no field list: objects with one settable
# property (Dataset.metadata, PidController.gains). A class bound with read-write attributes
# must be in LISTED or here.
BY_HAND = {"Dataset", "PidController"}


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


def test_no_struct_is_bound_field_by_field_beside_the_lists():
    bound = {name for name, cls in vars(pamctl._pamctl).items()
             if isinstance(cls, type) and read_write_properties(cls)}
    assert bound - set(LISTED) - BY_HAND == set()
    assert set(LISTED) <= bound


def test_simulator_and_plant_fields_that_were_bound_by_hand_keep_their_names():
    # The names scripts use (tests/bench/controllers/other_rigs.py, docs/python.md).
    assert {"dead_time_s", "fill_time_constant_s", "exhaust_time_constant_s",
            "rate_limit_kpa_per_s", "max_pressure_kpa"} <= set(pamctl.RegulatorParams.field_names())
    assert pamctl.SimulatorParams.field_names() == ["regulator", "muscle", "fiber", "sensors",
                                                    "internal_rate_hz"]
    p = pamctl.SimulatorParams.paper()
    assert list(p.to_dict()) == pamctl.SimulatorParams.field_names()
    assert list(p.to_dict()["fiber"]) == pamctl.FiberParams.field_names()
    assert repr(p).startswith("SimulatorParams(regulator=RegulatorParams(dead_time_s=0.08")
    p.regulator.dead_time_s = 2.0
    with pytest.raises(pamctl.ConfigError) as e:
        p.validate()
    assert e.value.field == "SimulatorParams.regulator.dead_time_s"
    assert "[0, 1] s" in pamctl.RegulatorParams.dead_time_s.__doc__
    # Fields the plant model's hand-written binding had dropped.
    m = pamctl.PlantModel.simulated_rig()
    m.fit_pressure_min_kpa, m.fit_pressure_max_kpa = 10.0, 250.0
    m.fit_load_min_n, m.fit_load_max_n = 1.0, 2.5
    assert pamctl.parse_plant_model(m.to_json()).fit_pressure_max_kpa == 250.0
    assert m.fit_first_missing_row == -1 and m.fit_command_delay_rows == -1000
    assert isinstance(m.provenance, pamctl.Provenance) and m.provenance.empty()
    m.provenance.command = "pamctl identify"  # nested: changed in place
    assert not m.provenance.empty()
    assert "0 < pressure_lag_s <= 100 s" in pamctl.PlantModel.pressure_lag_s.__doc__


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


def test_the_train_summary_reports_every_field_of_its_list_and_the_record_matches():
    # Bound from TrainSummary::fields() (read-only): the record's figures are attributes too.
    names = ["kind", "rows", "windows", "runs", "epochs_run", "best_epoch", "best_val_loss",
             "best_val_rmse", "stopped_early", "interrupted", "elapsed_s", "start",
             "init_val_rmse", "method", "fit_rmse"]
    props = [n for n, v in vars(pamctl.TrainSummary).items() if isinstance(v, property)]
    assert [p for p in props if p != "history"] == names
    data = pamctl.simulate_set("manual", pamctl.SimulateOptions(seed=2))
    model, summary = pamctl.train_estimator("linear", data, filter=1)
    assert summary.kind == pamctl.EstimatorKind.LINEAR
    assert summary.rows == len(data) and summary.runs == len(data.runs())
    assert summary.method.startswith("least squares")
    record = model.info["training"]
    assert record == {"rows": str(summary.rows), "runs": str(summary.runs),
                      "method": summary.method, "fit_rmse_mm": "%.6g" % summary.fit_rmse}
