"""Python subclasses of Plant, Estimator and Controller called from C++ loops."""
import math
import threading

import numpy as np
import pytest

import pamctl
from lag_plant import LagPlant


class FirstOrderPlant(LagPlant):
    """A muscle whose pressure follows the command with a first-order lag and whose length
    falls linearly with pressure: simple enough to check every sample analytically."""

    def __init__(self, tau_s=0.5):
        super().__init__(tau_s, 1.0, lambda p, load_n: 100.0 - p / 20.0,
                         lambda p: 2.0 - p / 1000.0)


def test_python_plant_driven_by_cpp_loop_matches_analytic_response():
    plant = FirstOrderPlant(tau_s=0.5)
    commands = np.full(40, 200.0)
    data = pamctl.run_open_loop(plant, commands, 0.1, reset_seed=3, run=7, pattern="step")
    assert plant.seed == 3
    assert len(data) == 40
    t = np.arange(1, 41) * 0.1
    np.testing.assert_allclose(data["time_s"], t, rtol=1e-12)
    np.testing.assert_allclose(data["pressure_kpa"], 200.0 * (1.0 - np.exp(-t / 0.5)), rtol=1e-9)
    np.testing.assert_allclose(data["length_mm"], 100.0 - data["pressure_kpa"] / 20.0)
    assert set(data["command_kpa"]) == {200.0}
    assert data.runs()[0].run == 7 and data.runs()[0].pattern == "step"
    assert plant.time_s() == pytest.approx(4.0)


def test_cpp_loop_releases_the_gil_while_python_plant_takes_it_per_step():
    # Another Python thread must run while the C++ loop is busy: if the loop held the GIL the
    # counter thread would be starved until the loop ended.
    class SlowPlant(FirstOrderPlant):
        def step(self, command_kpa, dt_s):
            import time
            time.sleep(0.002)
            return super().step(command_kpa, dt_s)

    ticks = []
    done = threading.Event()

    def counter():
        while not done.is_set():
            ticks.append(1)
            done.wait(0.001)

    th = threading.Thread(target=counter)
    th.start()
    try:
        pamctl.run_open_loop(SlowPlant(), np.zeros(100), 0.1)
    finally:
        done.set()
        th.join()
    assert len(ticks) > 10


def test_exception_in_python_step_surfaces_after_the_loop():
    class Broken(FirstOrderPlant):
        def step(self, command_kpa, dt_s):
            if self.t >= 0.45:
                raise RuntimeError("sensor cable unplugged")
            return super().step(command_kpa, dt_s)

    plant = Broken()
    with pytest.raises(RuntimeError, match="sensor cable unplugged"):
        pamctl.run_open_loop(plant, np.full(100, 50.0), 0.1)
    # The loop stopped at the first failure rather than running to the end.
    assert plant.t == pytest.approx(0.5)
    # The error does not leak into the next loop.
    data = pamctl.run_open_loop(FirstOrderPlant(), np.full(3, 50.0), 0.1)
    assert len(data) == 3


def test_wrong_return_type_from_step_is_a_type_error():
    class Wrong(FirstOrderPlant):
        def step(self, command_kpa, dt_s):
            return 42.0

    with pytest.raises(TypeError):
        pamctl.run_open_loop(Wrong(), np.zeros(5), 0.1)


def test_missing_step_is_reported():
    class Incomplete(pamctl.Plant):
        def __init__(self):
            super().__init__()

        def reset(self, seed):
            pass

    with pytest.raises(TypeError, match="Plant.step"):
        pamctl.run_open_loop(Incomplete(), np.zeros(2), 0.1)


def test_pamctl_error_raised_in_python_keeps_its_type():
    class Picky(FirstOrderPlant):
        def reset(self, seed):
            if seed == 2:
                raise pamctl.ConfigError("seed must be odd")
            super().reset(seed)

    with pytest.raises(pamctl.ConfigError, match="odd"):
        pamctl.run_open_loop(Picky(), [1.0], 0.1, reset_seed=2)


def test_bad_dt_is_a_config_error():
    with pytest.raises(pamctl.ConfigError, match="dt_s"):
        pamctl.run_open_loop(FirstOrderPlant(), [1.0], 0.0)


class MovingAverage(pamctl.Estimator):
    """Length from pressure through a 3-sample moving average: has state, so the C++ default
    predict() must reset it at each run start."""

    def __init__(self):
        super().__init__()
        self.window = []

    def update(self, sample):
        if not math.isfinite(sample.pressure_kpa):
            return pamctl.Estimate(float("nan"), pamctl.Status.INVALID_INPUT)
        self.window = (self.window + [sample.pressure_kpa])[-3:]
        status = pamctl.Status.OK if len(self.window) == 3 else pamctl.Status.WARMING_UP
        return pamctl.Estimate(100.0 - np.mean(self.window) / 20.0, status)

    def reset(self):
        self.window = []

    def lookback(self):
        return 3


def test_python_estimator_default_predict_streams_each_run_from_a_reset():
    n = 6
    p = np.array([0, 30, 60, 90, 120, 150] * 2, dtype=float)
    data = pamctl.Dataset({"time_s": np.tile(np.arange(n) * 0.1, 2), "pressure_kpa": p,
                           "fiber": np.ones(2 * n), "run": np.repeat([0.0, 1.0], n)})
    est = MovingAverage()
    got = est.predict(data)
    first = np.array([0, 15, 30, 60, 90, 120], dtype=float)  # causal 3-mean, window restarts
    np.testing.assert_allclose(got, 100.0 - np.tile(first, 2) / 20.0)
    assert est.kind() == "python" and est.lookback() == 3


def test_update_many_streams_in_cpp_with_statuses():
    est = MovingAverage()
    length, status = est.update_many(np.array([0.0, 60.0, np.nan, 120.0]), np.ones(4))
    np.testing.assert_allclose(length[[0, 1, 3]], [100.0, 98.5, 97.0])
    assert [pamctl.Status(int(s)) for s in status] == [
        pamctl.Status.WARMING_UP, pamctl.Status.WARMING_UP, pamctl.Status.INVALID_INPUT,
        pamctl.Status.OK]


def test_truth_estimator():
    est = pamctl.TruthEstimator()
    assert est.kind() == "truth" and est.lookback() == 1
    e = est.update(pamctl.Sample(length_mm=91.5))
    assert e.length_mm == 91.5 and e.status == pamctl.Status.OK
    assert est.update(pamctl.Sample()).status == pamctl.Status.INVALID_INPUT
    d = pamctl.Dataset({"time_s": [0.0, 0.1], "length_mm": [99.0, 98.0]})
    np.testing.assert_array_equal(est.predict(d), [99.0, 98.0])
    length, status = est.update_many([0.0, 0.0], [1.0, 1.0], length_mm=[97.0, np.nan])
    assert length[0] == 97.0 and pamctl.Status(int(status[1])) == pamctl.Status.INVALID_INPUT


class Proportional(pamctl.Controller):
    def __init__(self, kp):
        super().__init__()
        self.kp = kp
        self.start = 0.0

    def update(self, inp):
        # more pressure = shorter muscle: command grows when the muscle is too long
        u = self.start + self.kp * (inp.length_est_mm - inp.reference_mm)
        return pamctl.ControlOutput(command_kpa=min(max(u, 0.0), 300.0),
                                    status=pamctl.Status.OK)

    def reset(self, initial_command_kpa=0.0):
        self.start = initial_command_kpa

    def kind(self):
        return "p"


def test_python_controller_through_the_interface():
    c = Proportional(kp=10.0)
    c.reset(5.0)
    out = c.update(pamctl.ControlInput(reference_mm=95.0, length_est_mm=98.0))
    assert out.command_kpa == pytest.approx(35.0) and out.status == pamctl.Status.OK
    assert c.kind() == "p"
