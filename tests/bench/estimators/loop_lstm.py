#!/usr/bin/python3
"""Paper-protocol LSTM in the closed loop against the linear fit (issue 20, item 6).

Trains a linear fit (Eq. 2) and an LSTM (--preset fast, pressure and fiber inputs) on a
simulated calibration set, then tracks references of plateaus and multi-sines at loads the
training never saw with the PID and the MPC on the built-in simulator, and prints:

* the tracking RMSE per (controller, estimator, load, reference seed) and the ratio of each
  non-linear model to each linear one per controller (the issue's target: <= 0.8);
* the in-loop estimate error (length_est_mm - length_mm) per path: plateau vs multi-sine
  segments of the reference, rising / falling / still true length, pressure band, pressure
  rate band, fill / exhaust / hold, and the span between the last two pressure reversals
  (minor loops), so the paths a model misses show;
* the coverage of the training data in the pressure, rate and span bands.

Usage (from the worktree root, after a build):

    nice -n 10 /usr/bin/python3 tests/bench/estimators/loop_lstm.py \
        --work /tmp/loop_lstm [--tag paper] [--protocol train|train-rich] \
        [--train-seed 1[,2,3]] [--train-extra "--epochs 40"] [--estimator NAME=FILE ...] \
        [--loads 1.6,2.3] [--seeds 1,2] [--duration-s 150] [--json out.json]

--estimator tracks further model files in the same runs (e.g. another tag's models, for
ratios measured in one run). docs/estimators.md has the figures and the commands.

Each model is trained once per --work directory and --tag (delete the files to retrain).
"""
import argparse
import csv
import json
import math
import os
import random
import subprocess
import sys

LO_MM, HI_MM = 86.0, 98.0  # inside pamctl track's 85-99 mm reference band


def make_reference(path, seed, duration_s, rate_hz=10.0):
    """Plateaus (jumps to a random level, held 4-12 s) alternating with multi-sine segments
    (2-3 sines of 0.03-0.25 Hz around a random centre, 10-25 s). Returns the per-row segment
    labels ("plateau" / "sine")."""
    rng = random.Random(seed)
    n = int(round(duration_s * rate_hz))
    rows, labels = [], []
    kind = "plateau"
    while len(rows) < n:
        if kind == "plateau":
            dur = rng.uniform(4.0, 12.0)
            level = rng.uniform(LO_MM, HI_MM)
            seg = [level] * int(round(dur * rate_hz))
        else:
            dur = rng.uniform(10.0, 25.0)
            k = rng.choice([2, 3])
            amps = [rng.uniform(0.5, 1.0) for _ in range(k)]
            scale = rng.uniform(2.0, 5.5) / sum(amps)
            centre = rng.uniform(LO_MM + 1.5, HI_MM - 1.5)
            freqs = [rng.uniform(0.03, 0.25) for _ in range(k)]
            phases = [rng.uniform(0.0, 2 * math.pi) for _ in range(k)]
            m = int(round(dur * rate_hz))
            seg = []
            for i in range(m):
                tt = i / rate_hz
                v = centre + scale * sum(a * math.sin(2 * math.pi * f * tt + ph)
                                         for a, f, ph in zip(amps, freqs, phases))
                seg.append(min(HI_MM, max(LO_MM, v)))
        rows.extend(seg)
        labels.extend([kind] * len(seg))
        kind = "sine" if kind == "plateau" else "plateau"
    rows, labels = rows[:n], labels[:n]
    with open(path, "w") as f:
        f.write("time_s,reference_mm\n")
        for i, v in enumerate(rows):
            f.write("%.3f,%.4f\n" % (i / rate_hz, v))
    return labels


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if r.returncode != 0:
        sys.exit("failed (%d): %s\n%s" % (r.returncode, " ".join(cmd), r.stderr[-2000:]))
    return r.stdout


def read_log(path):
    with open(path) as f:
        lines = [ln for ln in f if not ln.startswith("#")]
    return list(csv.DictReader(lines))


P_BANDS = [(0, 50), (50, 100), (100, 150), (150, 200), (200, 250), (250, 310)]
R_BANDS = [(0, 2), (2, 10), (10, 30), (30, 80), (80, 1e9)]  # |dp/dt| kPa/s


def band(v, bands):
    for i, (a, b) in enumerate(bands):
        if a <= v < b:
            return i
    return len(bands) - 1


def rms(xs):
    return math.sqrt(sum(x * x for x in xs) / len(xs)) if xs else float("nan")


LOOP_BANDS = [(0, 20), (20, 60), (60, 1e9)]  # kPa between the last two pressure reversals


def reversal_span(pressures, dead_kpa=3.0):
    """Per row: the pressure span [kPa] between the last two reversals of the pressure (a
    reversal counts once the pressure has moved dead_kpa back from its extreme): small spans
    are minor hysteresis loops."""
    out = []
    turns = [pressures[0]]
    ext, direction = pressures[0], 0
    for p in pressures:
        if direction == 0:
            if abs(p - turns[-1]) > dead_kpa:
                ext, direction = p, 1 if p > turns[-1] else -1
        elif direction * (p - ext) > 0:
            ext = p
        elif direction * (ext - p) > dead_kpa:
            turns.append(ext)
            ext, direction = p, -direction
        out.append(abs(turns[-1] - turns[-2]) if len(turns) > 1 else 1e9)
    return out


def path_errors(rows, labels, skip):
    """Estimate error per path of one track log; rows from `skip` on."""
    out = {}
    spans = reversal_span([float(r["pressure_kpa"]) for r in rows])

    def add(key, e):
        out.setdefault(key, []).append(e)

    for i in range(max(skip, 1), len(rows)):
        r = rows[i]
        e = float(r["length_est_mm"]) - float(r["length_mm"])
        add("all", e)
        add("seg:" + labels[i], e)
        dl = (float(r["length_mm"]) - float(rows[i - 1]["length_mm"])) * 10.0
        add("len:" + ("rising" if dl > 0.5 else "falling" if dl < -0.5 else "still"), e)
        p = float(r["pressure_kpa"])
        dp = (p - float(rows[i - 1]["pressure_kpa"])) * 10.0
        add("p:%d-%d" % P_BANDS[band(p, P_BANDS)], e)
        add("rate:%g-%g" % R_BANDS[band(abs(dp), R_BANDS)], e)
        add("dir:" + ("fill" if dp > 2 else "exhaust" if dp < -2 else "hold"), e)
        add("loop:%g-%g" % LOOP_BANDS[band(spans[i], LOOP_BANDS)], e)
    return out


def coverage(path):
    """Share of training rows per pressure band and |dp/dt| band."""
    rows = read_log(path)
    pb = [0] * len(P_BANDS)
    rb = [0] * len(R_BANDS)
    lb = [0] * len(LOOP_BANDS)
    spans = reversal_span([float(r["pressure_kpa"]) for r in rows])
    n = 0
    for i in range(1, len(rows)):
        if rows[i]["run"] != rows[i - 1]["run"]:
            continue
        lb[band(spans[i], LOOP_BANDS)] += 1
        p = float(rows[i]["pressure_kpa"])
        dp = (p - float(rows[i - 1]["pressure_kpa"])) * 10.0
        pb[band(p, P_BANDS)] += 1
        rb[band(abs(dp), R_BANDS)] += 1
        n += 1
    return {"p": [c / n for c in pb], "rate": [c / n for c in rb], "loop": [c / n for c in lb]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pamctl", default="build/default/bin/pamctl")
    ap.add_argument("--work", default="/tmp/loop_lstm")
    ap.add_argument("--tag", default="paper", help="name of the model pair in --work")
    ap.add_argument("--protocol", default="train", help="pamctl simulate --protocol")
    ap.add_argument("--train-seed", default="1",
                    help="pamctl simulate --seed of the train set; a list (1,2,3) trains on "
                         "all those sets")
    ap.add_argument("--train-extra", default="", help="more pamctl train options (LSTM only)")
    ap.add_argument("--loads", default="1.6,2.3")
    ap.add_argument("--seeds", default="1,2", help="reference and simulator seeds")
    ap.add_argument("--controllers", default="pid,mpc")
    ap.add_argument("--duration-s", type=float, default=150.0)
    ap.add_argument("--estimator", action="append", default=[], metavar="NAME=FILE",
                    help="also track with this model file (e.g. another training's), same runs")
    ap.add_argument("--json", help="write all figures here")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    P = a.pamctl
    trains = [os.path.join(a.work, "%s_train_%s.csv" % (a.tag, sd))
              for sd in a.train_seed.split(",")]
    lstm = os.path.join(a.work, "%s_lstm.json" % a.tag)
    linear = os.path.join(a.work, "%s_linear.json" % a.tag)
    data = []
    for sd, train in zip(a.train_seed.split(","), trains):
        if not os.path.exists(train):
            run([P, "simulate", "--protocol", a.protocol, "--seed", sd, "--out", train])
        data += ["--data", train]
    if not os.path.exists(linear):
        run([P, "train", "--model", "linear", "--out", linear] + data)
    if not os.path.exists(lstm):
        run([P, "train", "--model", "lstm", "--preset", "fast", "--out", lstm] + data
            + a.train_extra.split())
    ests = [("lstm", lstm), ("linear", linear)] + [tuple(e.split("=", 1)) for e in a.estimator]
    names = [n for n, _ in ests]
    cov = coverage(trains[0])
    results = {"coverage": cov, "runs": []}
    paths = {}
    for seed in a.seeds.split(","):
        ref = os.path.join(a.work, "ref_%s.csv" % seed)
        labels = make_reference(ref, int(seed), a.duration_s)
        for load in a.loads.split(","):
            for c in a.controllers.split(","):
                for name, model in ests:
                    log = os.path.join(a.work, "%s_%s_%s_%s_%s.csv" % (a.tag, name, c, load, seed))
                    cmd = [P, "track", "--controller", c, "--estimator", model, "--reference", ref,
                           "--load-n", load, "--seed", seed, "--duration-s", str(a.duration_s),
                           "--format", "json", "--out", log]
                    if c == "mpc":
                        cmd += ["--deadline-ms", "1000"]
                    j = json.loads(run(cmd))
                    rows = read_log(log)
                    pe = path_errors(rows, labels, 30)
                    for k, v in pe.items():
                        paths.setdefault((name, c, k), []).extend(v)
                    res = {"estimator": name, "controller": c, "load_n": float(load),
                           "seed": int(seed), "tracking_rmse_mm": j["tracking_rmse_mm"],
                           "estimation_rmse_mm": j["estimation_rmse_mm"]}
                    results["runs"].append(res)
                    print("%-6s %-3s load %s seed %s: tracking %.3f mm, estimate %.3f mm" %
                          (name, c, load, seed, j["tracking_rmse_mm"], j["estimation_rmse_mm"]),
                          flush=True)
    print("\nratio of tracking RMSE, each non-linear model / each linear one (per run; of the "
          "mean RMSE):")
    pairs = [(n, m) for n in names if "linear" not in n for m in names if "linear" in m]
    for c in a.controllers.split(","):
        for num, den in pairs:
            ratios = []
            for r in results["runs"]:
                if r["estimator"] == num and r["controller"] == c:
                    lin = [x for x in results["runs"] if x["estimator"] == den
                           and x["controller"] == c and x["load_n"] == r["load_n"]
                           and x["seed"] == r["seed"]][0]
                    ratios.append((r["load_n"], r["seed"], r["tracking_rmse_mm"],
                                   lin["tracking_rmse_mm"]))
            print("  %s %s / %s: " % (c, num, den) + ", ".join(
                "%.1f N s%d %.3f/%.3f=%.2f" % (ld, sd, l1, l2, l1 / l2)
                for ld, sd, l1, l2 in ratios))
            m1 = sum(x[2] for x in ratios) / len(ratios)
            m2 = sum(x[3] for x in ratios) / len(ratios)
            print("    mean %.3f / %.3f = %.2f (worst run %.2f)" %
                  (m1, m2, m1 / m2, max(x[2] / x[3] for x in ratios)))
            results["ratio_%s_%s_%s" % (c, num, den)] = m1 / m2
    print("\nin-loop estimate error per path, bias / RMSE [mm] (share of ticks):")
    keys = sorted({k for (_, _, k) in paths}, key=lambda s: (s.split(":")[0], s))
    for c in a.controllers.split(","):
        print(" %s" % c)
        for k in keys:
            line = "   %-16s" % k
            for name in names:
                v = paths.get((name, c, k), [])
                tot = len(paths.get((name, c, "all"), [1]))
                if v:
                    line += "  %s %+.2f / %.2f (%2.0f%%)" % (name, sum(v) / len(v), rms(v),
                                                           100.0 * len(v) / tot)
            print(line)
            results.setdefault("paths", {})["%s %s" % (c, k)] = {
                name: {"bias": sum(v) / len(v), "rmse": rms(v), "n": len(v)}
                for name in names for v in [paths.get((name, c, k), [])] if v}
    print("\ntraining coverage (share of rows): pressure bands",
          " ".join("%d-%d:%.2f" % (b[0], b[1], s) for b, s in zip(P_BANDS, cov["p"])))
    print("  |dp/dt| bands [kPa/s]",
          " ".join("%g-%g:%.2f" % (b[0], b[1], s) for b, s in zip(R_BANDS, cov["rate"])))
    print("  span between the last two pressure reversals [kPa]",
          " ".join("%g-%g:%.2f" % (b[0], b[1], s) for b, s in zip(LOOP_BANDS, cov["loop"])))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
