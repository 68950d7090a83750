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


def test_the_joint_loop_tracks_on_the_encoder_and_on_a_trained_estimator():
    settings = pamctl.JointLoopSettings()
    settings.duration_s = 20.0
    joint = pamctl.JointSimulator()
    pid = pamctl.JointPidController(pamctl.JointPidGains.simulated_joint())
    loop = pamctl.JointLoop(joint, None, pid, settings)
    r = loop.run(seed=1, payload_n=1.6)
    assert r.ticks == 2000 and not r.stopped
    assert r.angle_rmse_deg < 3.5 and r.co_contraction_max_error < 0.06
    log = loop.log()
    np.testing.assert_array_equal(log["angle_est_deg"], log["angle_deg"])
    train = pamctl.simulate_joint_set("train", pamctl.JointSimulateOptions(rate_hz=100.0, rest_s=1.0))
    model, _ = pamctl.train_estimator(
        "linear", train, inputs=["pressure_kpa_flexor", "fiber_flexor", "pressure_kpa_extensor",
                                 "fiber_extensor"], targets=["angle_deg"])
    on_model = pamctl.JointLoop(joint, model, pid, settings).run(seed=1, payload_n=1.6)
    assert 0.0 < on_model.estimate_rmse_deg < 8.0
    with pytest.raises(pamctl.ConfigError, match="reference"):
        bad = pamctl.JointLoopSettings()
        bad.reference = "sinus"
        pamctl.JointLoop(joint, None, pid, bad)


def test_the_joint_pid_splits_its_difference_around_the_co_contraction():
    g = pamctl.JointPidGains()
    g.kp_kpa_per_deg, g.ki_kpa_per_deg_s, g.kd_kpa_s_per_deg = 4.0, 0.0, 0.0
    pid = pamctl.JointPidController(g)
    flexor, extensor, status = pid.update(10.0, 2.5, 150.0)
    assert (flexor, extensor) == (165.0, 135.0) and str(status) == "ok"
