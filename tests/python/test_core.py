"""Core bindings: Dataset <-> numpy, rig-log I/O, errors, Status."""
import math
import os

import numpy as np
import pytest

import pamctl


def make_dataset(n=50, runs=2):
    t = np.tile(np.arange(n) * 0.1, runs)
    run = np.repeat(np.arange(runs), n).astype(float)
    pattern = np.repeat(np.array(["step", "triangle"][:runs]), n)
    pressure = np.linspace(0.0, 300.0, n * runs)
    return pamctl.Dataset({
        "time_s": t,
        "pressure_kpa": pressure,
        "fiber": 2.0 - pressure / 1000.0,
        "length_mm": 100.0 - pressure / 20.0,
        "pattern": pattern,
        "run": run,
    }, metadata={"set": "unit", "rate_hz": "10"})


def test_dict_round_trip_keeps_values_kinds_and_order():
    d = make_dataset()
    assert len(d) == 100 and d.rows == 100
    assert d.columns == ["time_s", "pressure_kpa", "fiber", "length_mm", "pattern", "run"]
    out = d.to_dict()
    assert list(out) == d.columns
    assert out["pressure_kpa"].dtype == np.float64
    np.testing.assert_array_equal(out["pressure_kpa"], np.linspace(0.0, 300.0, 100))
    assert out["pattern"].dtype.kind == "U"
    assert list(out["pattern"][[0, 99]]) == ["step", "triangle"]
    assert d.has_text("pattern") and d.has_numeric("run") and "fiber" in d
    assert "nope" not in d


def test_columns_are_copies():
    d = make_dataset()
    p = d["pressure_kpa"]
    p[:] = -1.0
    assert d["pressure_kpa"][0] == 0.0


def test_setitem_adds_and_checks_length():
    d = make_dataset()
    d["length_est_mm"] = np.arange(100)  # int array is converted to float64
    assert d["length_est_mm"].dtype == np.float64
    assert d["length_est_mm"][99] == 99.0
    with pytest.raises(pamctl.DataError, match="length_est_mm"):
        d["length_est_mm"] = np.zeros(3)
    with pytest.raises(ValueError):
        d["x"] = np.zeros((100, 2))


def test_runs_view_matrix_slice():
    d = make_dataset()
    runs = d.runs()
    assert [(r.begin, r.end, r.run, r.pattern) for r in runs] == [(0, 50, 0, "step"),
                                                                  (50, 100, 1, "triangle")]
    np.testing.assert_array_equal(d.view("pressure_kpa", runs[1]), d["pressure_kpa"][50:])
    m = d.matrix(["pressure_kpa", "fiber"])
    assert m.shape == (100, 2)
    np.testing.assert_array_equal(m[:, 1], d["fiber"])
    assert d.matrix(["fiber"], runs[0]).shape == (50, 1)
    s = d.slice(10, 20)
    assert len(s) == 10 and s["time_s"][0] == pytest.approx(1.0)


def test_sample_append_and_extend():
    d = pamctl.Dataset()
    for i in range(5):
        d.append(pamctl.Sample(time_s=0.1 * i, pressure_kpa=10.0 * i, fiber=1.0), run=3,
                 pattern="manual")
    assert len(d) == 5
    s = d.sample(4)
    assert s.pressure_kpa == 40.0 and math.isnan(s.length_mm)
    assert d.runs()[0].run == 3 and d.runs()[0].pattern == "manual"
    d.extend(d.slice(0, 2))
    assert len(d) == 7


def test_rig_log_round_trip(tmp_path):
    d = make_dataset()
    path = str(tmp_path / "log.csv")
    pamctl.write_rig_log(path, d)
    back = pamctl.read_rig_log(path, required=["pressure_kpa", "fiber", "length_mm"])
    assert back.columns == d.columns
    assert back.meta("set") == "unit" and back.metadata["rate_hz"] == "10"
    np.testing.assert_allclose(back["length_mm"], d["length_mm"], rtol=0, atol=1e-9)
    assert list(back["pattern"]) == list(d["pattern"])
    again = pamctl.Dataset.read(path)
    assert len(again) == len(d)


def test_data_error_carries_file_line_column(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("time_s,pressure_kpa,fiber\n0,1,2\n0.1,abc,2\n")
    with pytest.raises(pamctl.DataError) as info:
        pamctl.read_rig_log(str(path))
    e = info.value
    assert isinstance(e, pamctl.Error) and isinstance(e, Exception)
    assert "abc" in str(e) and "pressure_kpa" in str(e)
    assert e.file == str(path) and e.line == 3 and e.column == "pressure_kpa"


def test_missing_required_column_names_it():
    with pytest.raises(pamctl.DataError, match="length_mm"):
        pamctl.parse_rig_log("time_s,pressure_kpa,fiber\n0,1,2\n", "mem.csv",
                             required=["length_mm"])


def test_io_error_when_folder_missing(tmp_path):
    with pytest.raises(pamctl.IoError):
        pamctl.write_rig_log(str(tmp_path / "no" / "such" / "dir.csv"), make_dataset())
    assert not os.path.exists(tmp_path / "no")


def test_config_error_from_load_profile():
    with pytest.raises(pamctl.ConfigError) as info:
        pamctl.LoadProfile([(0.0, 1.0), (0.0, 2.0)])
    assert info.value.field == "LoadProfile.points[1]"
    assert issubclass(pamctl.ModelError, pamctl.Error)


def test_load_profile_vectorised():
    p = pamctl.LoadProfile([(0.0, 1.0), (10.0, 2.0)])
    np.testing.assert_allclose(p(np.array([-1.0, 0.0, 5.0, 10.0, 20.0])),
                               [1.0, 1.0, 1.5, 2.0, 2.0])
    assert pamctl.LoadProfile(2.5).at(100.0) == 2.5


def test_status_names():
    assert str(pamctl.Status.WARMING_UP) == "warming_up"
    assert pamctl.Status.SATURATED.usable and not pamctl.Status.VENTED.usable
    assert pamctl.status_from_string("solver_failed") == pamctl.Status.SOLVER_FAILED
    assert pamctl.Status(2) == pamctl.Status.INVALID_INPUT
