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


def window_features(d, mu, sd):
    """Hand-made features of the last LOOKBACK samples (3 s) of p and s, never crossing runs:
    the current (p, s), their changes over 1, 3, 10 and 29 samples, and the distance to the
    window's extremes, expanded to all products of degree 2 (plus degree-5 terms of (p, s))."""
    W = window_raw(d)
    p = (W[:, 0::2] - mu[0]) / sd[0]
    s = (W[:, 1::2] - mu[1]) / sd[1]
    H = []
    for k in (1, 3, 10, LOOKBACK - 1):
        H.append(p[:, 0] - p[:, k])
        H.append(s[:, 0] - s[:, k])
    H += [p.max(1) - p[:, 0], p[:, 0] - p.min(1), s.max(1) - s[:, 0], s[:, 0] - s.min(1)]
    H = np.stack(H, axis=1) * 3.0
    x, y = p[:, 0], s[:, 0]
    Z = np.concatenate([np.stack([x, y, x * x, x * y, y * y], 1), H], axis=1)
    quad = [Z[:, i] * Z[:, j] for i in range(Z.shape[1]) for j in range(i, Z.shape[1])]
    base = static_features(W[:, 0], W[:, 1], mu, sd)
    return np.concatenate([base, Z, np.stack(quad, 1)], axis=1)


def mlp_fit(X, y, hidden=16, iters=1500, lr=1e-2, seed=0):
    """A 2-hidden-layer tanh MLP trained full-batch with Adam on standardised inputs."""
    rng = np.random.default_rng(seed)
    xm, xs = X.mean(0), X.std(0) + 1e-9
    ym, ys = y.mean(), y.std()
    Xn, yn = (X - xm) / xs, (y - ym) / ys
    sizes = [X.shape[1], hidden, hidden, 1]
    P = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        P += [rng.normal(0, 1 / np.sqrt(a), (a, b)), np.zeros(b)]
    M = [np.zeros_like(q) for q in P]
    V = [np.zeros_like(q) for q in P]
    for t in range(1, iters + 1):
        h1 = np.tanh(Xn @ P[0] + P[1])
        h2 = np.tanh(h1 @ P[2] + P[3])
        out = (h2 @ P[4] + P[5])[:, 0]
        g = (2.0 / len(yn)) * (out - yn)[:, None]
        G = [None] * 6
        G[4] = h2.T @ g
        G[5] = g.sum(0)
        d2 = (g @ P[4].T) * (1 - h2 ** 2)
        G[2] = h1.T @ d2
        G[3] = d2.sum(0)
        d1 = (d2 @ P[2].T) * (1 - h1 ** 2)
        G[0] = Xn.T @ d1
        G[1] = d1.sum(0)
        for i in range(6):
            M[i] = 0.9 * M[i] + 0.1 * G[i]
            V[i] = 0.999 * V[i] + 0.001 * G[i] ** 2
            P[i] -= lr * (M[i] / (1 - 0.9 ** t)) / (np.sqrt(V[i] / (1 - 0.999 ** t)) + 1e-8)

    def predict(Z):
        Zn = (Z - xm) / xs
        h = np.tanh(np.tanh(Zn @ P[0] + P[1]) @ P[2] + P[3])
        return (h @ P[4] + P[5])[:, 0] * ys + ym
    return predict


def window_raw(d):
    """The last LOOKBACK samples of (p, s) per row, padded with the run's first row."""
    run = d['run']
    n = len(run)
    idx = np.arange(n)
    first = np.searchsorted(run, run, side='left')
    cols = []
    for k in range(LOOKBACK):
        j = np.maximum(idx - k, first)
        cols.append(d['pressure_kpa'][j])
        cols.append(d['fiber'][j])
    return np.stack(cols, axis=1)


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
    Fw = window_features(tr, mu, sd)
    ww = ridge(Fw, tr['length_mm'], 1e-2)
    static_mlp = mlp_fit(np.stack([tr['pressure_kpa'], tr['fiber']], 1), tr['length_mm'])
    print('linear Eq.2 coefficients a=%.4f mm/V b=%.5f mm/kPa c=%.3f mm' % tuple(coef))
    print('%-7s %-9s %8s %8s %8s %8s' % ('set', 'pattern', 'linear', 'static', 'sMLP',
                                         'window'))
    for name, d in sets:
        Xd = np.stack([d['fiber'], d['pressure_kpa'], np.ones(len(d['fiber']))], axis=1)
        lin = Xd @ coef
        st = static_features(d['pressure_kpa'], d['fiber'], mu, sd) @ ws
        wi = window_features(d, mu, sd) @ ww
        sm = static_mlp(np.stack([d['pressure_kpa'], d['fiber']], 1))
        for pat in sorted(set(d['pattern'])):
            m = d['pattern'] == pat
            l = d['length_mm'][m]
            print('%-7s %-9s %8.3f %8.3f %8.3f %8.3f' % (
                name, pat, rmse(lin[m], l), rmse(st[m], l), rmse(sm[m], l), rmse(wi[m], l)))


if __name__ == '__main__':
    main()
