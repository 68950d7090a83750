#!/usr/bin/python3
"""Replay the commands of a `pamctl track` log open-loop on a fresh simulator and score models.

Tells a path effect from a loop effect: if a model's estimate error on the replay equals its
error in the loop, the loop's feedback is not what hurts it, the path the commands drive is.

    PYTHONPATH=build/default/bindings/python /usr/bin/python3 \\
        tests/bench/estimators/replay_loop.py LOG.csv MODEL.json [MODEL.json ...] \\
        [--load-n 1.7] [--precondition] [--seed 1]

--load-n replays at another load (default: the log's), --precondition runs a 0-300-0 kPa
triangle and a 10 s vented rest first (the fiber then has a loading history, as after the
paper's runs). Prints the estimate RMSE and bias [mm] per model, the first 30 rows (the
paper LSTM's lookback) excluded for every model.
"""
import argparse
import csv
import math

import pamctl


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("log")
    ap.add_argument("models", nargs="+")
    ap.add_argument("--load-n", type=float)
    ap.add_argument("--precondition", action="store_true")
    ap.add_argument("--seed", type=int, default=1, help="simulator seed")
    a = ap.parse_args()
    with open(a.log) as f:
        rows = list(csv.DictReader([ln for ln in f if not ln.startswith("#")]))
    cmd = [float(r["command_kpa"]) for r in rows]
    times = [float(r["time_s"]) for r in rows]
    load = a.load_n if a.load_n is not None else float(rows[0]["load_n"])
    for path in a.models:
        sim = pamctl.RigSimulator(pamctl.SimulatorParams.paper(), a.seed)
        sim.set_load(load)
        if a.precondition:
            for k in range(600):
                sim.step(300.0 * (1.0 - abs(k / 300.0 - 1.0)), 0.1)
            sim.step(0.0, 10.0)
        est = pamctl.load_estimator(path)
        errors = []
        for k, c in enumerate(cmd):
            # A row's command_kpa is the command its sample was reached under.
            s = sim.step(c, times[k] - times[k - 1] if k else 0.0)
            s.time_s = times[k]
            e = est.update(s)
            if k >= 30:  # the paper LSTM's lookback, for every model alike
                errors.append(e.length_mm - s.length_mm)
        rmse = math.sqrt(sum(x * x for x in errors) / len(errors))
        print("%s at %.2f N%s: estimate RMSE %.3f mm, bias %+.3f mm" %
              (path, load, ", preconditioned" if a.precondition else "", rmse,
               sum(errors) / len(errors)))


if __name__ == "__main__":
    main()
