"""The simulator and the paper's protocols from Python."""
import os
import subprocess

import numpy as np
import pytest

import pamctl


def test_simulate_set_matches_the_command_line_tool(tmp_path):
    tool = os.environ.get("PAMCTL_TOOL")
    if not tool or not os.path.exists(tool):
        pytest.skip("the pamctl tool is not built")
    out = tmp_path / "manual.csv"
    subprocess.run([tool, "simulate", "--protocol", "manual", "--seed", "4", "--out", str(out)],
                   check=True, capture_output=True, timeout=120)
    from_tool = pamctl.read_rig_log(str(out), required=["pressure_kpa", "fiber", "length_mm"])
    here = pamctl.simulate_set("manual", pamctl.SimulateOptions(seed=4))
    assert here.columns == from_tool.columns
    for c in ("time_s", "pressure_kpa", "fiber", "load_n", "length_mm", "command_kpa"):
        np.testing.assert_allclose(here[c], from_tool[c], rtol=1e-12, atol=1e-12, err_msg=c)
    assert here.meta("set") == "manual"


def test_protocols():
    runs = pamctl.protocol_runs(pamctl.ProtocolSet.TRAIN)
    assert [(str(r.pattern), r.load_n) for r in runs[:4]] == [
        ("step", 1.2), ("step", 1.7), ("step", 2.1), ("step", 2.6)]
    assert len(runs) == 12 and len(pamctl.protocol_runs("test")) == 9
    step = pamctl.command_profile("step", 65.0, 10.0)
    assert len(step) == 650 and step.max() == 300.0
    # 50 kPa steps of 5 s
    np.testing.assert_array_equal(np.unique(step), np.arange(0.0, 301.0, 50.0))
    tri = pamctl.command_profile(pamctl.Pattern.TRIANGLE, 60.0, 10.0)
    assert tri[300] == pytest.approx(300.0) and tri[0] == 0.0
    assert pamctl.run_duration_s("manual") == 120.0
    # The set beyond the paper's, by the name the tool and the rig logs give it.
    rich = pamctl.protocol_runs("train-rich")
    assert str(pamctl.ProtocolSet.TRAIN_RICH) == "train-rich" and len(rich) == 20
    assert [str(r.pattern) for r in rich[12:]] == ["dwell"] * 4 + ["glide"] * 4
    assert str(pamctl.Pattern.GLIDE) == "glide" and pamctl.run_duration_s("dwell") == 120.0
    with pytest.raises(pamctl.ConfigError, match="sawtooth"):
        pamctl.command_profile("sawtooth", 10.0, 10.0)


def test_rig_simulator_is_a_plant_and_is_deterministic():
    cmd = pamctl.command_profile("random", 20.0, 10.0, seed=2)
    a = pamctl.run_open_loop(pamctl.RigSimulator(seed=5), cmd, 0.1)
    b = pamctl.run_open_loop(pamctl.RigSimulator(seed=5), cmd, 0.1)
    c = pamctl.run_open_loop(pamctl.RigSimulator(seed=6), cmd, 0.1)
    np.testing.assert_array_equal(a["fiber"], b["fiber"])
    assert not np.array_equal(a["fiber"], c["fiber"])
    assert isinstance(pamctl.RigSimulator(), pamctl.Plant)
    # the muscle shortens under pressure (Fig. 4: ~83 mm at 300 kPa)
    sim = pamctl.RigSimulator()
    sim.set_load(1.2)
    d = pamctl.run_open_loop(sim, np.full(100, 300.0), 0.1)
    assert 80.0 < d["length_mm"][-1] < 88.0 and d["pressure_kpa"][-1] > 280.0
    assert sim.time_s() == pytest.approx(10.0)


def test_nested_parameters_change_in_place_and_validate():
    p = pamctl.SimulatorParams.paper()
    p.muscle.max_contraction_mm = 5.0
    assert p.muscle.max_contraction_mm == 5.0
    sim = pamctl.RigSimulator(p, seed=1)
    sim.set_load(1.2)
    d = pamctl.run_open_loop(sim, np.full(100, 300.0), 0.1)
    assert d["length_mm"][-1] > 93.0
    assert p.to_dict()["muscle"]["max_contraction_mm"] == 5.0
    p.regulator.dead_time_s = -1.0
    with pytest.raises(pamctl.ConfigError, match="dead_time_s"):
        p.validate()
    with pytest.raises(pamctl.ConfigError):
        pamctl.RigSimulator(p)
    with pytest.raises(pamctl.ConfigError):
        pamctl.RigSimulator().set_load(-1.0)


def test_bend_radius_is_eq1():
    sim = pamctl.RigSimulator()
    f = sim.params.fiber
    l = np.linspace(83.0, 100.0, 5)
    th = np.radians(f.theta0_deg)
    want = f.r0_mm / (np.sin(th) * np.sqrt(1.0 - (l / f.l0_mm) ** 2 * np.cos(th) ** 2))
    np.testing.assert_allclose(sim.bend_radius_mm(l), want, rtol=1e-12)
    assert sim.bend_radius_mm(100.0) == pytest.approx(want[-1])


def test_hold_length_keeps_the_length():
    sim = pamctl.RigSimulator(seed=2)
    sim.hold_length(100.0)
    d = pamctl.run_open_loop(sim, np.full(50, 200.0), 0.1)
    assert abs(sim.true_length_mm() - 100.0) < 1e-6
    assert d["pressure_kpa"][-1] > 150.0
    sim.hold_length(None)


def test_progress_callback_and_its_errors():
    calls = []
    pamctl.simulate_set("manual", progress=lambda done, total: calls.append((done, total)))
    assert calls == [(1, 1)]

    def boom(done, total):
        raise KeyError("stop")

    with pytest.raises(KeyError, match="stop"):
        pamctl.simulate_set("manual", progress=boom)
