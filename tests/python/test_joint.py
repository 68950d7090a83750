"""The antagonistic joint simulator from Python: the same joint as in C++ and the tool."""
import os
import subprocess

import numpy as np
import pytest

import pamctl


def test_the_joint_steps_settles_and_reports_each_muscle():
    joint = pamctl.JointSimulator(pamctl.JointSimulatorParams.paper(), seed=3)
    joint.set_load(1.0)
    joint.reset(3)
    for _ in range(300):
        s = joint.step(240.0, 100.0, 0.1)
    assert isinstance(s, pamctl.JointSample)
    assert s.flexor.command_kpa == 240.0 and s.extensor.command_kpa == 100.0
    assert abs(s.angle_deg - joint.true_angle_deg()) < 0.1  # the encoder's quantum
    assert s.flexor.load_n == pytest.approx(joint.true_tension_n("flexor"), abs=0.05)
    assert joint.true_tension_n(pamctl.JointMuscle.EXTENSOR) == pytest.approx(
        s.extensor.load_n, abs=0.05)
    assert joint.true_angle_deg() > 0.0  # the flexor wins
    with pytest.raises(pamctl.ConfigError, match="flexor"):
        joint.true_tension_n("biceps")


def test_params_are_checked_with_the_muscles_path():
    p = pamctl.JointSimulatorParams.paper()
    p.extensor.regulator.dead_time_s = 5.0
    with pytest.raises(pamctl.ConfigError, match=r"JointSimulatorParams\.extensor\.regulator\.dead_time_s"):
        pamctl.JointSimulator(p)
    assert "pulley_radius_mm" in pamctl.JointParams.field_names()
    assert p.to_dict()["joint"]["payload_arm_m"] == 0.05


def test_simulate_joint_set_matches_the_command_line_tool(tmp_path):
    tool = os.environ.get("PAMCTL_TOOL")
    if not tool or not os.path.exists(tool):
        pytest.skip("the pamctl tool is not built")
    out = tmp_path / "joint.csv"
    subprocess.run([tool, "simulate", "--rig", "joint", "--protocol", "manual", "--seed", "4",
                    "--out", str(out)], check=True, capture_output=True, timeout=120)
    from_tool = pamctl.read_rig_log(str(out), required=["angle_deg"])
    seen = []
    here = pamctl.simulate_joint_set("manual", pamctl.JointSimulateOptions(seed=4),
                                     progress=lambda done, total: seen.append((done, total)))
    assert seen == [(1, 1)]
    assert here.columns == from_tool.columns
    for c in ("angle_deg", "pressure_kpa_flexor", "fiber_extensor", "load_n_flexor"):
        np.testing.assert_allclose(here[c], from_tool[c], rtol=1e-12, atol=1e-12, err_msg=c)
