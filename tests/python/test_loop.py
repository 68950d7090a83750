"""The C++ closed loop with Python parts: a Python plant driven by the C++ ClosedLoop with a
C++ estimator and a C++ PID, a Python controller and reference on the C++ simulator, plant
identification."""
import math

import numpy as np
import pytest

import pamctl
from lag_plant import LagPlant


class LagMuscle(LagPlant):
    """Pressure through a 0.3 s lag; the length a saturating static map of pressure and load.
    Records every call so the test can compare with the loop's log."""

    def __init__(self, tau_s=0.3):
        super().__init__(tau_s, 1.2, self.length_mm, lambda p: 1.0)

    @staticmethod
    def length_mm(p, load_n):
        return 100.0 + 0.3 * load_n - 17.0 * (1.0 - math.exp(-p / 150.0))


def pid_without_model():
    gains = pamctl.PidGains.simulated_rig()
    gains.feedforward = False
    gains.gain_schedule = False
    return pamctl.PidController(gains)


def test_python_plant_in_the_cpp_loop_with_cpp_estimator_and_pid():
    plant = LagMuscle()
    ref = pamctl.CsvReference([(0.0, 95.0), (15.0, 95.0), (15.01, 90.0), (30.0, 90.0)], "steps")
    settings = pamctl.ClosedLoopSettings(rate_hz=10.0, duration_s=30.0, preroll_s=2.0)
    loop = pamctl.ClosedLoop(plant, pamctl.TruthEstimator(), pid_without_model(), ref, settings)
    summary = loop.run(seed=4, load=1.2)
    assert plant.seed == 4
    log = loop.log().to_dict()
    assert summary.ticks == 300 == len(log["time_s"])
    # Every tick stepped the Python plant by one period (plus the pre-roll's 20 ticks); reset
    # may read the sensors with a zero-length step.
    assert sum(1 for _, dt, _ in plant.steps if dt > 0) in (320, 321)
    assert all(dt == pytest.approx(0.1) for _, dt, _ in plant.steps if dt > 0)
    # The loop's log is what the Python plant returned, bit for bit.
    assert np.all(np.isin(log["pressure_kpa"], [p for _, _, p in plant.steps]))
    np.testing.assert_allclose(log["length_mm"], log["length_est_mm"])  # truth estimator
    # It tracks: settled on both levels by the end of each half.
    err = log["length_mm"] - log["reference_mm"]
    t = log["time_s"]
    assert np.max(np.abs(err[(t > 10) & (t < 15)])) < 0.3
    assert np.max(np.abs(err[t > 25])) < 0.3
    assert summary.tracking_rmse_mm == pytest.approx(
        np.sqrt(np.mean(err[np.isfinite(err)] ** 2)), rel=1e-9)
    assert summary.to_dict()["ticks"] == 300
    assert set(log["status"]) <= {"ok", "saturated"}


class NoLoadMethod(pamctl.Plant):
    """A plant whose length is load-dependent and that implements neither load method; the
    subclasses below implement one each and record the loads they were given."""

    def __init__(self):
        super().__init__()
        self.t, self.load_n, self.given, self.profile = 0.0, 0.5, [], None

    def reset(self, seed):
        self.t = 0.0

    def step(self, command_kpa, dt_s):
        self.t += dt_s
        if self.profile is not None:
            self.load_n = self.profile.at(self.t)
        return pamctl.Sample(time_s=self.t, pressure_kpa=command_kpa, fiber=1.0,
                             load_n=self.load_n, length_mm=95.0 - 0.01 * command_kpa + self.load_n,
                             command_kpa=command_kpa)

    def time_s(self):
        return self.t


class OnlySetLoad(NoLoadMethod):
    def set_load(self, load_n):
        self.given.append(("set_load", load_n))
        self.load_n = load_n


class OnlySetLoadProfile(NoLoadMethod):
    def set_load_profile(self, profile):
        self.given.append(("set_load_profile", profile.points))
        self.profile = profile


def closed_loop_on(plant):
    settings = pamctl.ClosedLoopSettings(rate_hz=10.0, duration_s=2.0, preroll_s=0.0)
    ref = pamctl.CsvReference([(0.0, 94.0), (2.0, 94.0)], "flat")
    return pamctl.ClosedLoop(plant, pamctl.TruthEstimator(), pid_without_model(), ref, settings)


def test_the_loops_load_reaches_a_plant_that_implements_either_load_method():
    # Only set_load: the run's constant load reaches it (it used to keep its own 0.5 N).
    plant = OnlySetLoad()
    loop = closed_loop_on(plant)
    loop.run(seed=1, load=1.7)
    assert plant.given == [("set_load", 1.7)]
    assert set(loop.log().to_dict()["load_n"]) == {1.7}
    # ... and a load that changes over time is refused rather than flattened to one value.
    with pytest.raises(pamctl.ConfigError, match="set_load_profile"):
        loop.run(seed=1, load=pamctl.LoadProfile([(0.0, 1.0), (1.0, 2.0)]))
    # Only set_load_profile: the loop's profile reaches it, and set_load(x) arrives as one.
    plant = OnlySetLoadProfile()
    loop = closed_loop_on(plant)
    loop.run(seed=1, load=pamctl.LoadProfile([(0.0, 1.0), (1.0, 2.0)]))
    assert plant.given == [("set_load_profile", [(0.0, 1.0), (1.0, 2.0)])]
    loads = loop.log().to_dict()["load_n"]
    assert loads[0] < 1.2 and loads[-1] == pytest.approx(2.0)
    plant.set_load(0.8)
    assert plant.given[-1] == ("set_load_profile", [(0.0, 0.8)])
    # Neither: the loop says which methods the plant lacks.
    with pytest.raises(TypeError, match="neither set_load_profile"):
        closed_loop_on(NoLoadMethod()).run(seed=1, load=1.7)


def test_exception_in_the_python_plant_surfaces_from_run():
    class Flaky(LagMuscle):
        def step(self, command_kpa, dt_s):
            if len(self.steps) == 25:
                raise ValueError("rig disconnected")
            return super().step(command_kpa, dt_s)

    loop = pamctl.ClosedLoop(Flaky(), pamctl.TruthEstimator(), pid_without_model(),
                             pamctl.StepReference(),
                             pamctl.ClosedLoopSettings(duration_s=5.0, preroll_s=0.0))
    with pytest.raises(ValueError, match="rig disconnected"):
        loop.run(seed=1, load=1.2)


def test_python_controller_and_reference_on_the_cpp_simulator():
    class Bang(pamctl.Controller):
        """Proportional on the estimate around a feedforward guess."""

        def __init__(self):
            super().__init__()
            self.calls = 0
            self.previews = []

        def update(self, inp):
            self.calls += 1
            self.previews.append(len(inp.preview_mm))
            u = 120.0 + 25.0 * (inp.length_est_mm - inp.reference_mm)
            return pamctl.ControlOutput(command_kpa=min(max(u, 0.0), 300.0))

        def reset(self, initial_command_kpa=0.0):
            pass

        def kind(self):
            return "bang"

    class Ramp(pamctl.ReferenceSource):
        def __init__(self):
            super().__init__()

        def at(self, time_s):
            return 96.0 - 0.1 * time_s

    ctl, ref = Bang(), Ramp()
    previews = ctl.previews
    settings = pamctl.ClosedLoopSettings(duration_s=20.0, preroll_s=1.0)
    loop = pamctl.ClosedLoop(pamctl.RigSimulator(seed=2), pamctl.TruthEstimator(), ctl, ref,
                             settings)
    del ctl, ref  # the loop keeps its Python parts alive
    s = loop.run(seed=2, load=1.7)
    log = loop.log()
    np.testing.assert_allclose(log["reference_mm"], 96.0 - 0.1 * log["time_s"], atol=1e-12)
    # a P controller keeps an offset, but it follows the ramp
    assert s.ticks == 200 and s.tracking_rmse_mm < 3.0
    assert len(previews) >= 200 and previews[-1] == 20  # the loop's 20-tick preview
    assert loop.log().to_dict()["command_kpa"].max() <= 300.0
    np.testing.assert_allclose(Ramp()(np.array([0.0, 10.0])), [96.0, 95.0])
    assert Ramp().kind() == "python"


def test_identified_plant_model_feeds_the_pid():
    sim_data = pamctl.simulate_set("train", pamctl.SimulateOptions(seed=5))
    model = pamctl.identify_plant(sim_data, "sim_train")
    # a static map cannot undo the ~3 mm hysteresis; it describes the fully crept length, so
    # it misses the transients by more than a map of the instantaneous length would
    assert model.fit_static_rmse_mm < 2.5
    p = np.linspace(0.0, 300.0, 7)
    l = model.static_length_mm(p, 1.7)
    assert np.all(np.diff(l) < 0)  # more pressure, shorter muscle
    inv = model.inverse_static_kpa(l[3], 1.7)
    assert inv == pytest.approx(p[3], abs=1.0)
    back = pamctl.parse_plant_model(model.to_json(), "mem.json")
    assert back.dead_time_s == model.dead_time_s
    # the rubber's creep is part of the fit and survives the file round trip
    assert 0.0 <= model.creep_fraction <= 0.9
    assert back.creep_fraction == model.creep_fraction
    assert back.creep_time_s == model.creep_time_s
    # the simulated regulator exhausts faster than it fills: the fit finds it, and a step of
    # the model's regulator moves faster down than up
    assert model.exhaust_lag_s < model.pressure_lag_s
    assert back.exhaust_lag_s == model.exhaust_lag_s
    up = model.regulator_step_kpa(100.0, 200.0, 0.1) - 100.0
    down = 100.0 - model.regulator_step_kpa(100.0, 0.0, 0.1)
    assert 0.0 < up < down
    symmetric = pamctl.IdentifySettings()
    symmetric.fit_asymmetric_lag = False
    sym = pamctl.identify_plant(sim_data, "sim_train", symmetric)
    assert sym.exhaust_lag_s == sym.pressure_lag_s
    back.creep_fraction = 2.0
    with pytest.raises(pamctl.ModelError, match="creep_fraction"):
        back.validate()
    # a log without commands (a hand-turned regulator): the regulator comes from a given model,
    # the rest is fitted as before
    columns = sim_data.to_dict()
    del columns["command_kpa"]
    bare = pamctl.Dataset(columns)
    with pytest.raises(pamctl.DataError, match="command_kpa"):
        pamctl.identify_plant(bare, "bare.csv")
    given = pamctl.IdentifySettings()
    given.regulator_from = model
    assert given.regulator_from.dead_time_s == model.dead_time_s
    no_cmd = pamctl.identify_plant(bare, "bare.csv", given)
    assert no_cmd.dead_time_s == model.dead_time_s
    assert no_cmd.creep_fraction == model.creep_fraction
    assert no_cmd.static_length_mm(150.0, 1.7) == model.static_length_mm(150.0, 1.7)
    assert math.isnan(no_cmd.fit_pressure_rmse_kpa)
    pid = pamctl.PidController(pamctl.PidGains.simulated_rig(), model)
    loop = pamctl.ClosedLoop(pamctl.RigSimulator(seed=3), pamctl.TruthEstimator(), pid,
                             pamctl.StepReference(),
                             pamctl.ClosedLoopSettings(duration_s=30.0))
    s = loop.run(seed=3, load=1.7)
    assert s.tracking_rmse_mm < 2.0 and len(s.steps) >= 1
    assert pid.kind() == "pid"


def test_settings_are_validated():
    s = pamctl.ClosedLoopSettings(rate_hz=0.0)
    with pytest.raises(pamctl.ConfigError, match="rate_hz"):
        pamctl.ClosedLoop(LagMuscle(), pamctl.TruthEstimator(), pid_without_model(),
                          pamctl.StepReference(), s)
    g = pamctl.PidGains.simulated_rig()
    assert g.reference_model and g.feedforward_lead_s > 0.0  # the preset is two-degree-of-freedom
    g.feedforward_lead_s = -1.0
    with pytest.raises(pamctl.ConfigError, match="feedforward_lead_s"):
        g.validate()
    g = pamctl.PidGains.simulated_rig()
    assert 0.0 < g.creep_compensation < 1.0  # the preset inverts part of the model's creep
    assert pamctl.PidGains().creep_compensation == 1.0
    g.creep_compensation = 1.5
    with pytest.raises(pamctl.ConfigError, match="creep_compensation"):
        g.validate()
    g = pamctl.PidGains()
    g.max_kpa = -5.0
    with pytest.raises(pamctl.ConfigError):
        g.validate()
    m = pamctl.MpcSettings.simulated_rig()
    assert m.reference_rate_mm_per_s == float("inf")  # off unless asked for
    m.reference_rate_mm_per_s = -2.0
    with pytest.raises(pamctl.ConfigError, match="reference_rate_mm_per_s"):
        m.validate()
    ref = pamctl.make_reference("sine", pamctl.ReferenceSettings(min_mm=88.0, max_mm=96.0))
    v = ref(np.linspace(0.0, 40.0, 81))
    assert 87.9 < v.min() and v.max() < 96.1


def test_plant_model_hysteresis_term_is_exposed_and_validated():
    pm = pamctl.PlantModel.simulated_rig()
    assert len(pm.hysteresis_play_mm) == len(pm.hysteresis_weights) > 0
    assert pm.hysteresis_pressure_kpa > 0.0
    pm.hysteresis_weights = pm.hysteresis_weights[:-1]
    with pytest.raises(pamctl.ModelError, match="hysteresis.weights"):
        pm.validate()
    s = pamctl.IdentifySettings()
    assert s.fit_hysteresis and 0.0 <= s.hysteresis_min_gain < 1.0
    s.hysteresis_min_gain = 1.0
    with pytest.raises(pamctl.ConfigError, match="hysteresis_min_gain"):
        s.validate()


def test_mpc_in_the_cpp_loop_on_a_python_plant():
    mpc = pamctl.MpcController(pamctl.PlantModel.simulated_rig(),
                               pamctl.MpcSettings.simulated_rig())
    assert mpc.kind() == "mpc" and mpc.settings.horizon > 0
    ref = pamctl.CsvReference([(0.0, 94.0), (20.0, 94.0)], "flat")
    loop = pamctl.ClosedLoop(LagMuscle(), pamctl.TruthEstimator(), mpc, ref,
                             pamctl.ClosedLoopSettings(duration_s=10.0, preroll_s=2.0))
    s = loop.run(seed=1, load=1.7)
    log = loop.log().to_dict()
    assert s.ticks == 100
    assert np.all(log["solve_ms"] > 0.0)  # Ipopt ran every tick
    assert len(mpc.plan_kpa()) == mpc.settings.horizon
    assert mpc.last_solve().iterations > 0
    # the model is not this plant's, but the disturbance observer still brings it close
    assert abs(log["length_mm"][-1] - 94.0) < 1.0


def test_tune_pid_tunes_the_four_and_keeps_the_rest():
    settings = pamctl.PidTuningSettings()
    settings.iterations = 3
    start = pamctl.PidGains.simulated_rig()
    t = pamctl.tune_pid(pamctl.PlantModel.simulated_rig(), start, settings)
    assert 0.0 < t.score_mm <= t.start_score_mm
    assert t.runs >= 8 * 4  # the start and at least its simplex, eight loops each
    assert t.gains.creep_compensation == start.creep_compensation
    assert t.gains.reference_model and t.gains.feedforward
    settings.rate_hz = 0.0
    with pytest.raises(pamctl.ConfigError, match="PidTuningSettings.rate_hz"):
        pamctl.tune_pid(pamctl.PlantModel.simulated_rig(), start, settings)
