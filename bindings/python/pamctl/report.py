"""Writes ``<out>/report.md``: the demo's figures and tables (numpy + matplotlib only).

    python3 -m pamctl.report out/

It reads the CSV files the demo leaves in the folder, by name (missing ones are skipped and
listed at the end of the report):

=========================  ===========================================================
file                       written by
=========================  ===========================================================
sim_train.csv              ``pamctl simulate --protocol train`` (Figs. 4, 5)
model_<model>.json         ``pamctl train`` (only its lookback is read)
pred_<model>_<set>.csv     ``pamctl predict`` of model ``<model>`` on ``sim_<set>.csv``
                           (sets: train = the training loads, test = new loads, manual)
train_log_<model>.csv      training log (epoch, train_loss, val_rmse_mm)
track_<name>.csv           ``pamctl track`` closed-loop log of controller ``<name>``
=========================  ===========================================================

and writes the figures beside them (``fig04_hysteresis.png``, ``fig10_step_train.png``, ...)
and ``report.md`` embedding them with the analogs of the paper's Tables 2 and 3, the manual
run and the closed-loop comparison. Every estimation RMSE is the paper's Eq. 3 over the rows of
the runs concerned where both the estimate and the truth are finite, without the first
lookback-1 rows of each run (the lookback read from ``model_<model>.json`` when present), as
``pamctl evaluate`` scores; it is computed here from the CSVs.
"""

import argparse
import glob
import json
import os
import re
import sys

import numpy as np

from . import plot
from .output import write_output

# The paper's numbers [mm], for side-by-side reading (Tables 2 and 3, Section 3.2).
PAPER_TABLE2 = {"lstm": (0.43, 0.41, 0.83), "mlp": (0.82, 1.04, 0.93),
                "linear": (1.29, 1.43, 1.04)}
PAPER_TABLE3_NEW_LOADS = {"lstm": (0.41, 0.38, 0.75)}
PAPER_MANUAL = {"lstm": 0.80, "mlp": 1.13, "linear": 1.41}
PATTERNS = ("step", "triangle", "random")
MODEL_ORDER = ("lstm", "mlp", "linear")
MODEL_LABEL = {"lstm": "LSTM", "mlp": "MLP", "linear": "Multiple linear regression"}


_FEEDBACK_ORDER = {"truth": 0, "lstm": 1, "lstm_loop": 2, "lstm_load": 3, "mlp": 4, "linear": 5}
_CONTROLLER_ORDER = {"pid": 0, "mpc": 1}


def _split_track(name):
    """'lstm_pid' -> ('lstm', 'pid'); a name without '_' is all feedback."""
    feedback, _, controller = name.rpartition("_")
    if not feedback and controller in _CONTROLLER_ORDER:
        return "", controller
    return (feedback, controller) if feedback else (name, "")


def _track_order(name):
    feedback, controller = _split_track(name)
    return (_CONTROLLER_ORDER.get(controller, 9), _FEEDBACK_ORDER.get(feedback, 9), name)


def _track_groups(names):
    """Figures of the closed-loop section: one per controller comparing the feedback sources
    (at most three side by side), then one comparing the controllers on the LSTM estimate."""
    groups = []
    by_controller = {}
    for n in names:
        by_controller.setdefault(_split_track(n)[1], []).append(n)
    for controller, members in by_controller.items():
        for k in range(0, len(members), 3):
            label = ("%s on each feedback" % controller.upper()) if controller else "feedback"
            groups.append((label, members[k:k + 3]))
    # controllers compared on the best LSTM at hand: the one also trained on closed-loop runs
    lstm = []
    for feedback in ("lstm_loop", "lstm"):
        lstm = [n for n in names if _split_track(n)[0] == feedback]
        if len(lstm) > 1:
            break
    if len(lstm) > 1:
        # a one-run controller figure would repeat a column of the comparison
        groups = [g for g in groups if len(g[1]) > 1 or g[1][0] not in lstm[:3]]
        groups.append(("controllers on the %s estimate" % lstm[0].rpartition("_")[0], lstm[:3]))
    elif len(groups) > 1 and all(len(g[1]) == 1 for g in groups):
        # one run per controller: compare them side by side in one figure
        groups = [("controllers", [g[1][0] for g in groups][:3])]
    return groups


def _models_sorted(names):
    return sorted(names, key=lambda m: (MODEL_ORDER.index(m) if m in MODEL_ORDER else 99, m))


def _label(model):
    return MODEL_LABEL.get(model, model)


def _fmt(x, digits=2):
    return "–" if x is None or not np.isfinite(x) else "%.*f" % (digits, x)


def _md_table(header, rows):
    lines = ["| " + " | ".join(header) + " |",
             "|" + "|".join("---" if i == 0 else "---:" for i in range(len(header))) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def scored_rows(table, lookback=1):
    """Rows that count in an RMSE: all but the first lookback-1 rows of each run, whose
    window still holds padding (as `pamctl evaluate` scores)."""
    mask = np.ones(len(table), dtype=bool)
    for begin, end in plot.runs(table):
        mask[begin:min(end, begin + max(int(lookback), 1) - 1)] = False
    return mask


def pattern_rmse(table, pattern, lookback=1):
    """RMSE [mm] of length_est_mm against length_mm over the scored rows of `pattern`
    (Eq. 3); NaN when the table has no such rows."""
    sel = scored_rows(table, lookback)
    if pattern is not None:
        if "pattern" not in table:
            return float("nan")
        sel &= table["pattern"] == pattern
    if not sel.any():
        return float("nan")
    return plot.rmse(table["length_est_mm"][sel], table["length_mm"][sel])


def model_lookback(out_dir, model):
    """The lookback of model_<model>.json in `out_dir` (1 when there is no such file)."""
    path = os.path.join(out_dir, "model_%s.json" % model)
    try:
        with open(path, encoding="utf-8") as f:
            return max(int(json.load(f).get("lookback", 1)), 1)
    except (OSError, ValueError, TypeError, AttributeError):
        return 1


def loop_summary(table):
    """Closed-loop figures of merit of one ``pamctl track`` log."""
    t = table
    err = t["length_mm"] - t["reference_mm"]
    ok = np.isfinite(err)
    out = {
        "duration_s": float(t["time_s"][-1] - t["time_s"][0]) if len(t) else float("nan"),
        "tracking_rmse_mm": plot.rmse(t["length_mm"], t["reference_mm"]),
        "max_abs_error_mm": float(np.max(np.abs(err[ok]))) if ok.any() else float("nan"),
        "estimate_rmse_mm": plot.rmse(t["length_est_mm"], t["length_mm"]),
        "mean_solve_ms": float("nan"),
        "max_solve_ms": float("nan"),
        "not_ok_percent": float("nan"),
    }
    if "solve_ms" in t and t["solve_ms"].dtype.kind == "f":
        s = t["solve_ms"][np.isfinite(t["solve_ms"])]
        if s.size:
            out["mean_solve_ms"], out["max_solve_ms"] = float(s.mean()), float(s.max())
    if "status" in t and len(t):
        st = t["status"]
        out["not_ok_percent"] = 100.0 * float(np.mean(st != "ok")) if st.dtype.kind == "U" \
            else 100.0 * float(np.mean(st != 0))
    return out


class _Report:
    def __init__(self, out_dir, dpi):
        self.out = out_dir
        self.dpi = dpi
        self.md = []
        self.missing = []
        self.figures = []

    def path(self, name):
        return os.path.join(self.out, name)

    def have(self, name):
        if os.path.exists(self.path(name)):
            return True
        self.missing.append(name)
        return False

    def figure(self, fn, name, caption, *args, **kwargs):
        fn(*args, output=self.path(name), dpi=self.dpi, **kwargs)
        self.figures.append(name)
        self.md.append("![%s](%s)\n\n*%s*\n" % (caption, name, caption))

    def text(self, s=""):
        self.md.append(s)


def _predictions(out_dir):
    """{set: {model: path}} from pred_<model>_<set>.csv."""
    found = {}
    for p in sorted(glob.glob(os.path.join(out_dir, "pred_*_*.csv"))):
        m = re.match(r"pred_(.+)_([^_]+)\.csv$", os.path.basename(p))
        if m:
            found.setdefault(m.group(2), {})[m.group(1)] = p
    return found


def write_report(out_dir, dpi=110, seen_set="train", new_set="test", manual_set="manual"):
    """Writes the figures and ``report.md`` into `out_dir`; returns the report's path."""
    r = _Report(out_dir, dpi)
    r.text("# pamctl demo report\n")
    r.text("Length estimation of a smart McKibben muscle with a braided optical fiber "
           "(Sensors 2025, 25(7):2221) reproduced on pamctl's rig simulator, then feedback "
           "control on the estimate. Every estimation RMSE below is Eq. 3 of the paper, "
           "computed from the CSV files in this folder over the rows of the runs concerned, "
           "without the first lookback-1 rows of each run (read from model_<model>.json), as "
           "`pamctl evaluate` scores.\n")

    # --- the rig -----------------------------------------------------------------------
    sim = "sim_%s.csv" % seen_set
    if r.have(sim):
        t = plot.read_table(r.path(sim))
        meta = ", ".join("%s=%s" % kv for kv in t.meta.items() if kv[0] != "runs")
        r.text("## The simulated rig (Figs. 4 and 5)\n")
        if meta:
            r.text("Simulation: %s; %d rows in %d runs.\n" % (meta, len(t), len(plot.runs(t))))
        r.figure(plot.hysteresis, "fig04_hysteresis.png",
                 "Fig. 4 analog: length vs pressure (triangle runs, one curve per load).", t)
        r.figure(plot.fiber, "fig05_fiber.png",
                 "Fig. 5 analog: change rate of the fiber output vs length, per load.", t)

    preds = _predictions(out_dir)

    # --- Table 2 --------------------------------------------------------------------------
    def rmse_rows(set_name):
        rows = {}
        for model, path in preds.get(set_name, {}).items():
            t = plot.read_table(path)
            rows[model] = [pattern_rmse(t, p, model_lookback(out_dir, model))
                           for p in PATTERNS]
        return rows

    seen = rmse_rows(seen_set)
    new = rmse_rows(new_set)
    if seen:
        r.text("## Estimation on the training loads (Table 2, Figs. 10-12)\n")
        r.text("RMSE [mm] on the loads 1.2, 1.7, 2.1 and 2.6 N; the paper's value in "
               "parentheses.\n")
        rows = []
        for model in _models_sorted(seen):
            paper = PAPER_TABLE2.get(model)
            rows.append([_label(model)] + [
                _fmt(v) + (" (%.2f)" % paper[i] if paper else "")
                for i, v in enumerate(seen[model])])
        r.text(_md_table(["Model", "Step", "Triangle wave", "Random"], rows) + "\n")
        for i, p in enumerate(PATTERNS):
            models = {m: preds[seen_set][m] for m in _models_sorted(seen)}
            r.figure(plot.estimation, "fig%d_%s_%s.png" % (10 + i, p, seen_set),
                     "Fig. %d analog: length estimation, %s pattern, training loads." % (10 + i, p),
                     models, pattern=p,
                     title="Length estimation, %s pattern, training loads" % p)
    else:
        r.missing.append("pred_<model>_%s.csv" % seen_set)

    # --- Table 3 --------------------------------------------------------------------------
    if new:
        r.text("## Generality: new loads (Table 3, Figs. 13-15)\n")
        r.text("RMSE [mm] on the training loads (Figs. 10-12) and on loads not seen in "
               "training, 1.4, 1.9 and 2.4 N (Figs. 13-15); the paper's LSTM values in "
               "parentheses.\n")
        rows = []
        for model in _models_sorted(set(seen) | set(new)):
            for label, vals, paper in (
                    ("Figs. 10-12 (training loads)", seen.get(model), PAPER_TABLE2.get(model)),
                    ("Figs. 13-15 (new loads)", new.get(model),
                     PAPER_TABLE3_NEW_LOADS.get(model))):
                if vals is None:
                    continue
                show_paper = paper is not None and model == "lstm"
                rows.append(["%s, %s" % (_label(model), label)] + [
                    _fmt(v) + (" (%.2f)" % paper[i] if show_paper else "")
                    for i, v in enumerate(vals)])
        r.text(_md_table(["Model and data", "Step", "Triangle wave", "Random"], rows) + "\n")
        for i, p in enumerate(PATTERNS):
            models = {m: preds[new_set][m] for m in _models_sorted(new)}
            r.figure(plot.estimation, "fig%d_%s_%s.png" % (13 + i, p, new_set),
                     "Fig. %d analog: length estimation, %s pattern, new loads." % (13 + i, p),
                     models, pattern=p, title="Length estimation, %s pattern, new loads" % p)
    else:
        r.missing.append("pred_<model>_%s.csv" % new_set)

    # --- manual run --------------------------------------------------------------------------
    manual = preds.get(manual_set, {})
    if manual:
        r.text("## Arbitrary motion: the manual regulator (Fig. 16)\n")
        rows = []
        for model in _models_sorted(manual):
            t = plot.read_table(manual[model])
            v = pattern_rmse(t, None, model_lookback(out_dir, model))
            paper = PAPER_MANUAL.get(model)
            rows.append([_label(model), _fmt(v), _fmt(paper) if paper else "–"])
        r.text(_md_table(["Model", "RMSE [mm]", "paper [mm]"], rows) + "\n")
        r.figure(plot.estimation, "fig16_manual.png",
                 "Fig. 16 analog: length estimation under a hand-turned regulator (1.5 N).",
                 {m: manual[m] for m in _models_sorted(manual)},
                 title="Length estimation, manual regulator")
    else:
        r.missing.append("pred_<model>_%s.csv" % manual_set)

    # --- training curves ------------------------------------------------------------------------
    logs = {}
    for p in sorted(glob.glob(os.path.join(out_dir, "train_log_*.csv"))):
        name = os.path.basename(p)[len("train_log_"):-len(".csv")]
        t = plot.read_table(p)
        if "epoch" in t and len(t) > 0:
            logs[name] = t
    if logs:
        r.text("## Training\n")
        r.figure(plot.training, "fig_training.png",
                 "Training loss and validation RMSE per epoch (dot: the epoch kept).",
                 {m: logs[m] for m in _models_sorted(logs)})
    else:
        r.missing.append("train_log_<model>.csv")

    # --- closed loop ---------------------------------------------------------------------------
    tracks = {}
    paths = glob.glob(os.path.join(out_dir, "track_*.csv"))
    for p in sorted(paths, key=lambda p: _track_order(os.path.basename(p)[len("track_"):-4])):
        tracks[os.path.basename(p)[len("track_"):-len(".csv")]] = plot.read_table(p)
    if tracks:
        r.text("## Closed loop on the estimate\n")
        rows = []
        for name, t in tracks.items():
            s = loop_summary(t)
            rows.append([name, _fmt(s["duration_s"], 1), _fmt(s["tracking_rmse_mm"]),
                         _fmt(s["max_abs_error_mm"]), _fmt(s["estimate_rmse_mm"]),
                         _fmt(s["mean_solve_ms"], 3), _fmt(s["max_solve_ms"], 3),
                         _fmt(s["not_ok_percent"], 1)])
        r.text(_md_table(["Controller", "duration [s]", "tracking RMSE [mm]",
                          "max abs error [mm]", "estimate RMSE [mm]", "mean solve [ms]",
                          "max solve [ms]", "ticks not ok [%]"], rows) + "\n")
        r.text("Tracking RMSE: true (laser) length against the reference; estimate RMSE: the "
               "estimate the controller used against the true length.\n")
        if any(_split_track(n)[0] == "lstm_loop" for n in tracks):
            r.text("`lstm` is trained on the paper's protocols only; `lstm_loop` on the same runs "
                   "plus closed-loop calibration runs recorded with the laser in the loop "
                   "(`cal_*.csv`). The loop drives the muscle along paths the open-loop protocols "
                   "never visit, which is where the paper-trained estimate degrades.\n")
        if any(_split_track(n)[0] == "lstm_load" for n in tracks):
            r.text("`lstm_load` is trained on `lstm_loop`'s runs with the load as a third input "
                   "(`pamctl train --inputs pressure_kpa fiber load_n`): the rig knows its load, "
                   "and with it the estimator tells the load's microbending from contraction.\n")
        for title, group in _track_groups(list(tracks)):
            part = {n: tracks[n] for n in group}
            r.figure(plot.tracking, "fig_tracking_%s.png" % "_".join(part),
                     "Closed-loop tracking, %s: %s." % (title, ", ".join(part)), part)
    else:
        r.missing.append("track_<controller>.csv")

    if r.missing:
        r.text("## Not in this folder\n")
        r.text("These inputs were not found, so their sections are absent: " +
               ", ".join("`%s`" % m for m in r.missing) + ".\n")

    report = os.path.join(out_dir, "report.md")
    write_output(report, "\n".join(r.md).rstrip() + "\n")
    return report, r.figures, r.missing


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python3 -m pamctl.report",
                                     description="Write <out>/report.md with figures and tables.")
    parser.add_argument("out", help="the demo's output folder")
    parser.add_argument("--dpi", type=int, default=110)
    parser.add_argument("--seen-set", default="train",
                        help="set name of the predictions on the training loads (Table 2)")
    parser.add_argument("--new-set", default="test", help="set name on new loads (Table 3)")
    parser.add_argument("--manual-set", default="manual", help="set name of the manual run")
    a = parser.parse_args(argv)
    if not os.path.isdir(a.out):
        print("report: %s is not a folder" % a.out, file=sys.stderr)
        return 2
    try:
        path, figures, missing = write_report(a.out, a.dpi, a.seen_set, a.new_set, a.manual_set)
    except (OSError, ValueError, KeyError) as e:
        print("report: %s" % e, file=sys.stderr)
        return 2
    print("report: wrote %s (%d figures%s)" % (path, len(figures),
                                               ", missing: " + ", ".join(missing)
                                               if missing else ""), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
