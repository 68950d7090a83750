#!/usr/bin/python3
"""Baseline for tests/bench/nn/bench_nn: the same paper models in Debian's PyTorch (float32).

    apt-get install -y python3-torch      # once; never a CI requirement
    /usr/bin/python3 tests/bench/nn/torch_baseline.py [--batches N]

Prints, per measurement, wall time and process CPU time (the machine may be shared: CPU time
is the fairer figure when the load average exceeds the core count; bench_nn reports both too).
  - paper LSTM (3 x 150, lookback 30) one window, batch 1, 1 thread, eval, no_grad
  - paper MLP one row, batch 1, 1 thread
  - one training epoch: 7,200 windows, batch 256, Adam, MSE, 2 threads; timed over --batches
    batches and scaled to the epoch's 28.1 batches.
"""
import argparse
import json
import os
import time

import torch


class PaperLstm(torch.nn.Module):
    def __init__(self, inputs=2, hidden=150, layers=3, outputs=1):
        super().__init__()
        self.lstm = torch.nn.LSTM(inputs, hidden, num_layers=layers, batch_first=True)
        self.bn = torch.nn.BatchNorm1d(hidden)
        self.prelu = torch.nn.PReLU(hidden)
        self.out = torch.nn.Linear(hidden, outputs)

    def forward(self, x):
        y, _ = self.lstm(x)
        return self.out(self.prelu(self.bn(y[:, -1, :])))


class PaperMlp(torch.nn.Module):
    def __init__(self, inputs=2, hidden=150, outputs=1):
        super().__init__()
        self.body = torch.nn.Sequential(torch.nn.Linear(inputs, hidden), torch.nn.Tanh(),
                                        torch.nn.Linear(hidden, hidden), torch.nn.Tanh(),
                                        torch.nn.Linear(hidden, hidden), torch.nn.Tanh())
        self.bn = torch.nn.BatchNorm1d(hidden)
        self.prelu = torch.nn.PReLU(hidden)
        self.out = torch.nn.Linear(hidden, outputs)

    def forward(self, x):
        return self.out(self.prelu(self.bn(self.body(x))))


def timed(fn, min_s=2.0):
    fn()  # warm up
    n, w0, c0 = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - w0 < min_s:
        fn()
        n += 1
    return (time.perf_counter() - w0) / n, (time.process_time() - c0) / n


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--batches", type=int, default=3)
    ap.add_argument("--json", action="store_true",
                    help="print one JSON object (seconds) instead of text; run_bench.py reads it")
    args = ap.parse_args()
    res = {"torch_version": torch.__version__, "load_average": os.getloadavg()[0]}
    say = (lambda *a: None) if args.json else print
    say(f"torch {torch.__version__}, load average {os.getloadavg()[0]:.1f}")
    torch.manual_seed(0)

    torch.set_num_threads(1)
    lstm = PaperLstm().eval()
    x = torch.randn(1, 30, 2)
    with torch.no_grad():
        w, c = timed(lambda: lstm(x))
    res["lstm_window"] = {"wall_s": w, "cpu_s": c}
    say(f"lstm_window_batch1_1thread: wall {w * 1e3:.3f} ms, cpu {c * 1e3:.3f} ms")
    mlp = PaperMlp().eval()
    r = torch.randn(1, 2)
    with torch.no_grad():
        w, c = timed(lambda: mlp(r))
    res["mlp_row"] = {"wall_s": w, "cpu_s": c}
    say(f"mlp_row_batch1_1thread: wall {w * 1e6:.1f} us, cpu {c * 1e6:.1f} us")

    torch.set_num_threads(2)
    model = PaperLstm().train()
    opt = torch.optim.Adam(model.parameters(), lr=1e-4)
    xs, ys = torch.randn(7200, 30, 2), torch.randn(7200, 1)
    perm = torch.randperm(7200)

    def batch(i):
        idx = perm[(i * 256) % 7168:(i * 256) % 7168 + 256]
        opt.zero_grad()
        torch.nn.functional.mse_loss(model(xs[idx]), ys[idx]).backward()
        opt.step()

    batch(0)  # warm up
    w0, c0 = time.perf_counter(), time.process_time()
    for i in range(args.batches):
        batch(i + 1)
    w = (time.perf_counter() - w0) / args.batches * 7200 / 256
    c = (time.process_time() - c0) / args.batches * 7200 / 256
    res["lstm_train_epoch"] = {"wall_s": w, "cpu_s": c, "batches_timed": args.batches}
    say(f"lstm_train_epoch_7200_batch256_2threads: wall {w:.1f} s, cpu {c:.1f} s "
        f"(from {args.batches} batches)")
    if args.json:
        print(json.dumps(res))


if __name__ == "__main__":
    main()
