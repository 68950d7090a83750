"""pamctl.report: report.md from a demo folder (pure Python)."""
import os
import re

import numpy as np
import pytest

import synthetic
from pamctl import plot, report

ERRORS_MM = {"lstm": 0.4, "mlp": 0.8, "linear": 1.3}


def demo_folder(tmp_path, with_tracks=True, sets=("train", "test", "manual")):
    cols = synthetic.rig_log(n=40)
    synthetic.write_csv(tmp_path / "sim_train.csv", cols, meta={"set": "train", "sim_seed": "1"})
    truth = {}
    for k, (model, err) in enumerate(ERRORS_MM.items()):
        for s, set_name in enumerate(sets):
            c = synthetic.with_estimate(cols, err * (1 + s), 10 * k + s)
            if set_name == "manual":
                c = {n: v[:40] for n, v in c.items()}
                c["pattern"] = np.full(40, "manual")
            synthetic.write_csv(tmp_path / ("pred_%s_%s.csv" % (model, set_name)), c)
            truth[(model, set_name)] = c
    synthetic.write_csv(tmp_path / "train_log_lstm.csv", synthetic.training_log())
    if with_tracks:
        synthetic.write_csv(tmp_path / "track_mpc.csv", synthetic.loop_log(offset_mm=0.1))
        synthetic.write_csv(tmp_path / "track_pid.csv", synthetic.loop_log(offset_mm=0.3))
    return truth


def test_report_groups_tracking_figures_by_controller_and_feedback(tmp_path):
    demo_folder(tmp_path, with_tracks=False)
    for k, name in enumerate(["lstm_mpc", "linear_pid", "truth_pid", "lstm_pid"]):
        synthetic.write_csv(tmp_path / ("track_%s.csv" % name),
                            synthetic.loop_log(offset_mm=0.1 * (k + 1)))
    path, figures, _ = report.write_report(str(tmp_path), dpi=60)
    md = open(path).read()
    # PID on each feedback (truth, then LSTM, then linear), then PID vs MPC on the LSTM estimate
    tracking = [f for f in figures if f.startswith("fig_tracking_")]
    assert tracking == ["fig_tracking_truth_pid_lstm_pid_linear_pid.png",
                        "fig_tracking_lstm_pid_lstm_mpc.png"]
    rows = [ln.split("|")[1].strip() for ln in md.splitlines()
            if re.match(r"\| (truth|lstm|linear)_(pid|mpc) \|", ln)]
    assert rows == ["truth_pid", "lstm_pid", "linear_pid", "lstm_mpc"]


def rmse(c, pattern=None):
    sel = np.ones(len(c["time_s"]), bool) if pattern is None else c["pattern"] == pattern
    return np.sqrt(np.mean((c["length_est_mm"][sel] - c["length_mm"][sel]) ** 2))


def test_report_tables_match_independent_rmse_and_embed_existing_figures(tmp_path):
    truth = demo_folder(tmp_path)
    path, figures, missing = report.write_report(str(tmp_path), dpi=60)
    md = open(path).read()
    assert missing == []
    # Table 2: one row per model, Step/Triangle/Random, paper value in parentheses
    lstm = truth[("lstm", "train")]
    row = "| LSTM | %.2f (0.43) | %.2f (0.41) | %.2f (0.83) |" % (
        rmse(lstm, "step"), rmse(lstm, "triangle"), rmse(lstm, "random"))
    assert row in md
    linear_test = truth[("linear", "test")]
    assert ("| Multiple linear regression, Figs. 13-15 (new loads) | %.2f |"
            % rmse(linear_test, "step")) in md
    assert "| MLP | %.2f | 1.13 |" % rmse(truth[("mlp", "manual")]) in md
    # closed loop: pid listed before mpc, status column counts the 3 warming_up ticks of 300
    pid_row = [ln for ln in md.splitlines() if ln.startswith("| pid |")][0]
    assert md.index("| pid |") < md.index("| mpc |")
    assert pid_row.endswith("| 1.0 |")
    # every embedded figure exists and every written figure is embedded
    embedded = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert sorted(embedded) == sorted(figures)
    for f in embedded:
        assert os.path.getsize(tmp_path / f) > 1000
    assert {"fig04_hysteresis.png", "fig10_step_train.png", "fig15_random_test.png",
            "fig16_manual.png", "fig_training.png", "fig_tracking_pid_mpc.png"} <= set(figures)


def test_report_lists_what_is_missing(tmp_path):
    demo_folder(tmp_path, with_tracks=False, sets=("manual",))
    os.remove(tmp_path / "train_log_lstm.csv")
    path, figures, missing = report.write_report(str(tmp_path), dpi=50)
    md = open(path).read()
    assert missing == ["pred_<model>_train.csv", "pred_<model>_test.csv",
                       "train_log_<model>.csv", "track_<controller>.csv"]
    assert figures == ["fig04_hysteresis.png", "fig05_fiber.png", "fig16_manual.png"]
    assert "## Not in this folder" in md and "`track_<controller>.csv`" in md
    assert "## Closed loop" not in md


def test_report_command_line(tmp_path, capsys):
    assert report.main([str(tmp_path / "nope")]) == 2
    demo_folder(tmp_path, with_tracks=False, sets=())
    assert report.main([str(tmp_path), "--dpi", "50"]) == 0
    assert "report: wrote" in capsys.readouterr().err
    assert not [f for f in os.listdir(tmp_path) if f.startswith(".tmp")]


def test_report_skips_the_lookback_rows_like_pamctl_evaluate(tmp_path):
    cols = synthetic.rig_log(n=40, patterns=("step",))
    c = synthetic.with_estimate(cols, 0.1, 1)
    c["length_est_mm"][:4] += 50.0  # a wild warm-up in run 0 ...
    c["length_est_mm"][40:44] += 50.0  # ... and in run 1
    synthetic.write_csv(tmp_path / "pred_lstm_train.csv", c)
    (tmp_path / "model_lstm.json").write_text('{"kind": "lstm", "lookback": 5}')
    t = plot.read_table(tmp_path / "pred_lstm_train.csv")
    assert report.model_lookback(str(tmp_path), "lstm") == 5
    assert report.model_lookback(str(tmp_path), "mlp") == 1
    keep = np.ones(80, bool)
    keep[:4] = keep[40:44] = False
    want = np.sqrt(np.mean((c["length_est_mm"][keep] - c["length_mm"][keep]) ** 2))
    assert report.pattern_rmse(t, "step", 5) == pytest.approx(want, rel=1e-12)
    assert report.pattern_rmse(t, "step", 1) > 10.0
