#!/usr/bin/python3
"""Runs bench_nn and its PyTorch baseline in one session and prints the ratios (issue 3, §6).

    cmake --preset bench && cmake --build --preset bench --target bench_nn
    nice -n 10 /usr/bin/python3 tests/bench/nn/run_bench.py [--bench build/bench/tests/bench/nn/bench_nn]

The baseline is the same model in Debian's python3-torch (tests/bench/nn/torch_baseline.py),
measured right after bench_nn on the same machine; without torch only pamctl's figures are
printed. Both wall and CPU time are given: on a shared machine (load average above the core
count) wall time includes waiting for a core, so the CPU-time ratio is the fairer one. The
epoch's CPU time is process CPU time over all threads (2), i.e. twice the wall time of an idle
machine.
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..", "..")


def run_pamctl(bench, repetitions):
    out = subprocess.run([bench, "--benchmark_format=json",
                          "--benchmark_filter=BM_PaperLstmWindow|BM_PaperMlpRow|"
                          "BM_PaperLstmTrainEpoch/2",
                          f"--benchmark_repetitions={repetitions}",
                          "--benchmark_report_aggregates_only=false"],
                         check=True, capture_output=True, text=True).stdout
    res = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("run_type") == "aggregate":
            continue
        # "BM_PaperLstmTrainEpoch/2/iterations:1/real_time" -> "BM_PaperLstmTrainEpoch/2"
        name = "/".join(p for p in b["run_name"].split("/")
                        if p != "real_time" and not p.startswith("iterations:"))
        scale = {"us": 1e-6, "ms": 1e-3, "s": 1.0, "ns": 1e-9}[b["time_unit"]]
        row = {"wall_s": b["real_time"] * scale, "cpu_s": b["cpu_time"] * scale}
        if "process_cpu_s" in b:
            row["cpu_s"] = b["process_cpu_s"]
        # bench_nn's GFLOP/s counter is a rate over real time for the UseRealTime benchmarks
        # (the epoch) and over the main thread's CPU time otherwise; restate it per CPU second
        # (all threads), what the cores achieve however loaded the machine is.
        basis = b["real_time"] * scale if "real_time" in b["run_name"] else b["cpu_time"] * scale
        row["gflops"] = b.get("GFLOP/s", float("nan")) * basis / row["cpu_s"]
        # The fastest repetition: the least disturbed by the other processes.
        if name not in res or row["cpu_s"] < res[name]["cpu_s"]:
            res[name] = row
    return res


def run_torch(batches):
    try:
        out = subprocess.run(["/usr/bin/python3", os.path.join(HERE, "torch_baseline.py"),
                              "--json", f"--batches={batches}"],
                             check=True, capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        print(f"no PyTorch baseline ({e}); apt-get install -y python3-torch", file=sys.stderr)
        return None
    return json.loads(out.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bench", default=os.path.join(ROOT, "build", "bench", "tests", "bench",
                                                    "nn", "bench_nn"))
    ap.add_argument("--repetitions", type=int, default=3)
    ap.add_argument("--torch-batches", type=int, default=3)
    args = ap.parse_args()
    load0 = os.getloadavg()[0]
    ours = run_pamctl(args.bench, args.repetitions)
    torch = run_torch(args.torch_batches)
    print(f"load average {load0:.1f} before, {os.getloadavg()[0]:.1f} after; "
          f"baseline: {'torch ' + torch['torch_version'] if torch else 'none'}")
    rows = [("paper LSTM window, batch 1, 1 thread", "BM_PaperLstmWindow", "lstm_window", 1e6,
             "us"),
            ("paper MLP row, batch 1, 1 thread", "BM_PaperMlpRow", "mlp_row", 1e6, "us"),
            ("paper LSTM epoch, 7200 windows, batch 256, 2 threads", "BM_PaperLstmTrainEpoch/2",
             "lstm_train_epoch", 1.0, "s")]
    print(f"{'measurement':54s} {'pamctl wall':>12s} {'pamctl cpu':>12s} {'GFLOP/cpu-s':>11s} "
          f"{'torch wall':>12s} {'torch cpu':>12s} {'x wall':>7s} {'x cpu':>7s}")
    for label, ours_key, torch_key, scale, unit in rows:
        o = ours.get(ours_key)
        if o is None:
            continue
        line = (f"{label:54s} {o['wall_s'] * scale:9.3g} {unit:2s} {o['cpu_s'] * scale:9.3g} {unit:2s}"
                f" {o['gflops']:11.1f}")
        if torch and torch_key in torch:
            t = torch[torch_key]
            line += (f" {t['wall_s'] * scale:9.3g} {unit:2s} {t['cpu_s'] * scale:9.3g} {unit:2s}"
                     f" {t['wall_s'] / o['wall_s']:7.1f} {t['cpu_s'] / o['cpu_s']:7.1f}")
        print(line)


if __name__ == "__main__":
    main()
