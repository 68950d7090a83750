#!/usr/bin/python3
"""Learnability check of the simulator with a small LSTM (PyTorch, CPU, one thread).

Usage: tests/sim/lstm_check.py TRAIN.csv TEST.csv [MANUAL.csv] [--epochs N] [--hidden H] [--mlp]

Trains on train only (lookback 30 samples of pressure and fiber, as the paper; predicts the
length at the window's last sample) and prints the RMSE per set and pattern. Not part of
ctest: a tool to check that the calibrated simulator stays learnable (docs/simulator.md).
"""
import argparse
import sys

import numpy as np
import torch

sys.path.insert(0, __file__.rsplit('/', 1)[0])
import learnability_check as L  # noqa: E402


def windows(d, mu, sd):
    W = L.window_raw(d)  # newest first, (p, s) pairs
    p = (W[:, 0::2] - mu[0]) / sd[0]
    s = (W[:, 1::2] - mu[1]) / sd[1]
    x = np.stack([p[:, ::-1], s[:, ::-1]], axis=2)  # oldest first
    return torch.tensor(x.copy(), dtype=torch.float32)


class WindowMlp(torch.nn.Module):
    """A feed-forward net on the flattened window: much cheaper than the LSTM, same inputs."""

    def __init__(self, hidden):
        super().__init__()
        self.body = torch.nn.Sequential(
            torch.nn.Flatten(), torch.nn.Linear(2 * L.LOOKBACK, hidden), torch.nn.Tanh(),
            torch.nn.Linear(hidden, hidden), torch.nn.Tanh(), torch.nn.Linear(hidden, 1))

    def forward(self, x):
        return self.body(x)[:, 0]


class Net(torch.nn.Module):
    def __init__(self, hidden):
        super().__init__()
        self.lstm = torch.nn.LSTM(2, hidden, num_layers=2, batch_first=True)
        self.head = torch.nn.Sequential(torch.nn.Linear(hidden, hidden), torch.nn.Tanh(),
                                        torch.nn.Linear(hidden, 1))

    def forward(self, x):
        y, _ = self.lstm(x)
        return self.head(y[:, -1, :])[:, 0]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('files', nargs='+')
    ap.add_argument('--epochs', type=int, default=120)
    ap.add_argument('--hidden', type=int, default=32)
    ap.add_argument('--mlp', action='store_true', help='window MLP instead of the LSTM')
    ap.add_argument('--batch', type=int, default=128)
    a = ap.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    tr = L.read(a.files[0])
    sets = [('train', tr), ('test', L.read(a.files[1]))]
    if len(a.files) > 2:
        sets.append(('manual', L.read(a.files[2])))
    mu = np.array([tr['pressure_kpa'].mean(), tr['fiber'].mean()])
    sd = np.array([tr['pressure_kpa'].std(), tr['fiber'].std()])
    lm, ls = tr['length_mm'].mean(), tr['length_mm'].std()
    X = windows(tr, mu, sd)
    y = torch.tensor((tr['length_mm'] - lm) / ls, dtype=torch.float32)
    net = WindowMlp(a.hidden) if a.mlp else Net(a.hidden)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, a.epochs)
    for epoch in range(a.epochs):
        perm = torch.randperm(len(y))
        total = 0.0
        for i in range(0, len(y), a.batch):
            b = perm[i:i + a.batch]
            opt.zero_grad()
            loss = torch.mean((net(X[b]) - y[b]) ** 2)
            loss.backward()
            opt.step()
            total += float(loss) * len(b)
        sched.step()
        if epoch % 20 == 0 or epoch == a.epochs - 1:
            print('epoch %d train rmse %.3f mm' % (epoch, np.sqrt(total / len(y)) * ls),
                  file=sys.stderr)
    net.eval()
    print('%-7s %-9s %8s' % ('set', 'pattern', 'wmlp' if a.mlp else 'lstm'))
    with torch.no_grad():
        for name, d in sets:
            pred = net(windows(d, mu, sd)).numpy() * ls + lm
            for pat in sorted(set(d['pattern'])):
                m = d['pattern'] == pat
                print('%-7s %-9s %8.3f' % (name, pat, L.rmse(pred[m], d['length_mm'][m])))


if __name__ == '__main__':
    main()
