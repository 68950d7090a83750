"""pamctl.RigNode serves a Python Plant on Fast DDS: a `pamctl node control` process (a real
participant, over 127.0.0.1) closes the loop on it, and an exception in the plant stops the
node and is re-raised."""
import csv
import os
import subprocess
import time

import pytest

import pamctl
from lag_plant import LagPlant

pytestmark = pytest.mark.skipif(not hasattr(pamctl, "RigNode"),
                                reason="pamctl built without Fast DDS")

DOMAIN = 117
RATE_HZ = 20.0


def control_node(log, duration_s):
    tool = os.environ.get("PAMCTL_TOOL")
    if not tool:
        pytest.skip("PAMCTL_TOOL not set (run through ctest)")
    return subprocess.Popen(
        [tool, "node", "control", "--domain", str(DOMAIN), "--transport", "loopback",
         "--rig", "pyrig", "--rate-hz", str(RATE_HZ), "--estimator", "truth", "--controller",
         "constant", "--command-kpa", "120", "--reference-mm", "90", "--duration-s",
         str(duration_s), "--log", log],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def test_a_python_plant_is_a_rig_node_that_a_control_node_drives(tmp_path):
    plant = LagPlant(tau_s=0.2, load_n=1.7, length_mm=lambda p, load: 100.0 - 0.05 * p,
                     fiber=lambda p: 1.2345)
    node = pamctl.RigNode(plant, rig="pyrig", rate_hz=RATE_HZ, domain=DOMAIN,
                          transport="loopback")
    assert node.rig == "pyrig" and node.rate_hz == RATE_HZ
    log = str(tmp_path / "control.csv")
    control = control_node(log, 6.0)
    try:
        stats = node.run(duration_s=5.0, verbose=False)
    finally:
        out, _ = control.communicate(timeout=60)
    assert control.returncode == 0, out
    assert stats["state"] == "rig_stopped"
    assert stats["commands"] > 20, stats
    # the loop's sensor -> command latency, from the moment the Python step() returned
    assert stats["latency_count"] > 0, stats
    assert 0.0 < stats["latency_p50_us"] <= stats["latency_p99_us"] <= stats["latency_max_us"]
    # the plant was stepped once per period and got the control node's 120 kPa
    dts = [dt for _, dt, _ in plant.steps if dt > 0.0]
    assert dts and all(abs(dt - 1.0 / RATE_HZ) < 1e-12 for dt in dts)
    # (the first command is rate-limited by the control node's safety policy on its way up)
    commanded = [c for c, _, _ in plant.steps if c > 0.0]
    assert len(commanded) > 20 and all(c <= 120.0 + 1e-9 for c in commanded)
    assert commanded[-10:] == pytest.approx([120.0] * 10)
    assert plant.p == pytest.approx(120.0, abs=1.0)
    # and the control node saw the Python plant's samples
    with open(log) as f:
        rows = [r for r in csv.DictReader(line for line in f if not line.startswith("#"))]
    assert len(rows) > 20
    assert all(float(r["fiber"]) == pytest.approx(1.2345) for r in rows)
    assert float(rows[-1]["pressure_kpa"]) == pytest.approx(120.0, abs=1.0)


class LateReadPlant(LagPlant):
    """A driver whose sensors were read 30 ms before step() returned (a slow bus, say)."""

    def step(self, command_kpa, dt_s):
        self.read_ns = time.monotonic_ns() - 30_000_000
        return super().step(command_kpa, dt_s)

    def sample_time_ns(self):
        return self.read_ns


def test_the_latency_starts_when_the_python_plant_says_it_read_its_sensors(tmp_path):
    plant = LateReadPlant(tau_s=0.2, load_n=1.7, length_mm=lambda p, load: 100.0 - 0.05 * p,
                          fiber=lambda p: 1.0)
    node = pamctl.RigNode(plant, rig="pyrig", rate_hz=RATE_HZ, domain=DOMAIN,
                          transport="loopback")
    control = control_node(str(tmp_path / "control.csv"), 4.0)
    try:
        stats = node.run(duration_s=3.0, verbose=False)
    finally:
        out, _ = control.communicate(timeout=60)
    assert control.returncode == 0, out
    assert stats["latency_count"] > 0, stats
    # every answer came at least the 30 ms after the read that the plant reported
    assert stats["latency_p50_us"] >= 30_000, stats


class FailingPlant(LagPlant):
    def step(self, command_kpa, dt_s):
        if len(self.steps) == 5:
            raise RuntimeError("the driver lost its board")
        return super().step(command_kpa, dt_s)


def test_an_exception_in_the_plant_stops_the_node_and_is_re_raised():
    plant = FailingPlant(tau_s=0.2, load_n=1.2, length_mm=lambda p, load: 100.0,
                         fiber=lambda p: 1.0)
    node = pamctl.RigNode(plant, rig="failing", rate_hz=RATE_HZ, domain=DOMAIN,
                          transport="loopback")
    with pytest.raises(RuntimeError, match="lost its board"):
        node.run(duration_s=30.0, verbose=False)
    assert len(plant.steps) < 40, "stopped soon after the failure, not at the end of the run"


def test_bad_options_are_refused_before_joining_the_domain():
    plant = LagPlant(tau_s=0.2, load_n=1.2, length_mm=lambda p, load: 100.0, fiber=lambda p: 1.0)
    with pytest.raises(pamctl.ConfigError, match="rig"):
        pamctl.RigNode(plant, rig="bad name")
    with pytest.raises(pamctl.ConfigError, match="rate_hz"):
        pamctl.RigNode(plant, rate_hz=0.0)
    with pytest.raises(pamctl.ConfigError, match="transport"):
        pamctl.RigNode(plant, transport="carrier-pigeon")
