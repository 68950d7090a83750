"""`pamctl track` reports progress on stderr for long runs only (a line every 5 s when stderr is
not a terminal), as `train` and `simulate` do."""
import os
import signal
import subprocess
import time

import pytest

TOOL = os.environ.get("PAMCTL_TOOL")
pytestmark = pytest.mark.skipif(not TOOL, reason="PAMCTL_TOOL not set (run through ctest)")


def track(tmp_path, duration_s):
    return [TOOL, "track", "--controller", "pid", "--estimator", "truth", "--reference",
            "triangle", "--load-n", "1.7", "--duration-s", str(duration_s), "--out",
            str(tmp_path / "log.csv")]


def test_a_short_run_prints_no_progress(tmp_path):
    r = subprocess.run(track(tmp_path, 20), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""
    assert "tracking" in r.stdout


def test_a_long_run_prints_a_progress_line_every_five_seconds(tmp_path):
    # Ten hours of rig time: far more than 6 s of work; stopped by SIGINT after 6 s.
    p = subprocess.Popen(track(tmp_path, 36000), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    time.sleep(6.5)
    if p.poll() is not None:
        pytest.skip("the run ended within 6.5 s: too fast a machine to see a line")
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    lines = [s for s in err.splitlines() if s.startswith("track: ") and "elapsed" in s]
    assert 1 <= len(lines) <= 2, err  # at 5 s (and at most one more before the signal)
    assert "/360000" in lines[0] and "eta" in lines[0], err
