#!/usr/bin/python3
"""Calibration and learnability check of the rig simulator (numpy only).

Usage: tests/sim/learnability_check.py TRAIN.csv TEST.csv [MANUAL.csv]
(files from `pamctl simulate --protocol train|test|manual --out ...`).

Prints, per pattern, on train and test (fitted on train only):
  linear   Eq. 2, l = a s + b p + c (least squares)
  static   ridge on polynomial features of the current (p, s): a stand-in for the paper's MLP
  window   ridge on nonlinear features of the last 30 samples (3 s) of p and s: a lower bound
           on what a lookback-30 model (the paper's LSTM) can reach
"""
import sys
import numpy as np

LOOKBACK = 30


def read(path):
    with open(path) as f:
        lines = [l for l in f if not l.startswith('#')]
    header = lines[0].strip().split(',')
    rows = [l.strip().split(',') for l in lines[1:]]
    cols = {h: [r[i] for r in rows] for i, h in enumerate(header)}
    out = {h: np.array(v, dtype=float) for h, v in cols.items() if h != 'pattern'}
    out['pattern'] = np.array(cols['pattern'])
    return out


def rmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


def static_features(p, s, mu, sd):
    x = (p - mu[0]) / sd[0]
    y = (s - mu[1]) / sd[1]
    feats = [np.ones_like(x)]
    for d in range(1, 6):
        for i in range(d + 1):
            feats.append(x ** i * y ** (d - i))
    return np.stack(feats, axis=1)


def window_features(d, idx, mu, sd, proj):
    """Features of the windows ending at rows idx (same run only, padded with the first row)."""
    p = (d['pressure_kpa'] - mu[0]) / sd[0]
    s = (d['fiber'] - mu[1]) / sd[1]
    run = d['run']
    W = []
    for k in range(LOOKBACK):
        j = idx - k
        j = np.where((j >= 0) & (run[np.maximum(j, 0)] == run[idx]), j, -1)
        # pad with the run's first row
        first = np.searchsorted(run, run[idx], side='left')
        j = np.where(j < 0, first, j)
        W.append(p[j])
        W.append(s[j])
    W = np.stack(W, axis=1)  # n x 60, newest first
    base = static_features(d['pressure_kpa'][idx], d['fiber'][idx], mu, sd)
    # random-feature expansion of the window (tanh of random projections): a cheap MLP proxy
    H = np.tanh(W @ proj[0] + proj[1])
    return np.concatenate([base, W, H], axis=1)


def ridge(X, y, lam):
    A = X.T @ X + lam * np.eye(X.shape[1])
    return np.linalg.solve(A, X.T @ y)


def main():
    tr = read(sys.argv[1])
    te = read(sys.argv[2])
    sets = [('train', tr), ('test', te)]
    if len(sys.argv) > 3:
        sets.append(('manual', read(sys.argv[3])))
    X = np.stack([tr['fiber'], tr['pressure_kpa'], np.ones(len(tr['fiber']))], axis=1)
    coef = np.linalg.lstsq(X, tr['length_mm'], rcond=None)[0]
    mu = np.array([tr['pressure_kpa'].mean(), tr['fiber'].mean()])
    sd = np.array([tr['pressure_kpa'].std(), tr['fiber'].std()])
    Fs = static_features(tr['pressure_kpa'], tr['fiber'], mu, sd)
    ws = ridge(Fs, tr['length_mm'], 1e-6)
    rng = np.random.default_rng(0)
    proj = (rng.normal(0, 1.0 / np.sqrt(2 * LOOKBACK), (2 * LOOKBACK, 400)) * 2.0,
            rng.normal(0, 1.0, 400))
    idx_tr = np.arange(len(tr['fiber']))
    Fw = window_features(tr, idx_tr, mu, sd, proj)
    ww = ridge(Fw, tr['length_mm'], 1e-3)
    print('linear Eq.2 coefficients a=%.4f mm/V b=%.5f mm/kPa c=%.3f mm' % tuple(coef))
    print('%-7s %-9s %8s %8s %8s' % ('set', 'pattern', 'linear', 'static', 'window'))
    for name, d in sets:
        Xd = np.stack([d['fiber'], d['pressure_kpa'], np.ones(len(d['fiber']))], axis=1)
        lin = Xd @ coef
        st = static_features(d['pressure_kpa'], d['fiber'], mu, sd) @ ws
        wi = window_features(d, np.arange(len(d['fiber'])), mu, sd, proj) @ ww
        for pat in sorted(set(d['pattern'])):
            m = d['pattern'] == pat
            l = d['length_mm'][m]
            print('%-7s %-9s %8.3f %8.3f %8.3f' % (name, pat, rmse(lin[m], l), rmse(st[m], l),
                                                  rmse(wi[m], l)))


if __name__ == '__main__':
    main()
