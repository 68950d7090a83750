"""Small synthetic pamctl CSV files for the plot and report tests, written as plain text so
that these tests need neither the compiled module nor the simulator."""
import numpy as np

LOADS = (1.2, 1.7)
PATTERNS = ("step", "triangle", "random")


def pressure(pattern, n):
    k = np.arange(n)
    if pattern == "step":
        return np.minimum(50.0 * (k // 20), 300.0)
    if pattern == "triangle":
        return 300.0 * (1.0 - np.abs(k / (n / 2.0) - 1.0))
    return np.random.default_rng(n).uniform(10.0, 300.0, n // 10 + 1).repeat(10)[:n]


def rig_log(n=60, loads=LOADS, patterns=PATTERNS):
    """Columns of a rig log: one run per (pattern, load), run clocks restart at 0."""
    cols = {k: [] for k in ("time_s", "pressure_kpa", "fiber", "load_n", "length_mm",
                            "command_kpa", "pattern", "run")}
    run = 0
    for pat in patterns:
        for load in loads:
            p = pressure(pat, n)
            length = 100.0 - 17.0 * (1.0 - np.exp(-p / 150.0)) + 0.3 * load
            cols["time_s"].append(np.arange(n) * 0.1)
            cols["pressure_kpa"].append(p)
            cols["fiber"].append(2.0 * (1.0 - 0.02 * (100.0 - length)) - 0.01 * load)
            cols["load_n"].append(np.full(n, load) + 0.004 * np.sin(np.arange(n)))
            cols["length_mm"].append(length)
            cols["command_kpa"].append(p)
            cols["pattern"].append(np.full(n, pat))
            cols["run"].append(np.full(n, float(run)))
            run += 1
    return {k: np.concatenate(v) for k, v in cols.items()}


def with_estimate(cols, error_mm, seed):
    out = dict(cols)
    rng = np.random.default_rng(seed)
    out["length_est_mm"] = cols["length_mm"] + error_mm * rng.standard_normal(len(cols["time_s"]))
    return out


def loop_log(n=300, offset_mm=0.2):
    t = np.arange(n) * 0.1
    ref = np.where(t < 15.0, 95.0, 90.0)
    length = ref + offset_mm * np.sin(t)
    return {"time_s": t, "reference_mm": ref, "length_mm": length,
            "length_est_mm": length + 0.1, "command_kpa": 100.0 + 0.0 * t,
            "pressure_kpa": 98.0 + 0.0 * t, "fiber": np.ones(n),
            "load_n": np.where(t < 20.0, 1.2, 2.1), "solve_ms": np.full(n, 1.5),
            "status": np.where(np.arange(n) < 3, "warming_up", "ok")}


def training_log(epochs=30, floor=0.5):
    e = np.arange(1, epochs + 1, dtype=float)
    val = floor + 4.0 / e
    val[-5:] += 0.2  # the best epoch is not the last one
    return {"epoch": e, "train_loss": 1.0 / e, "val_rmse_mm": val}


def write_csv(path, cols, meta=None):
    names = list(cols)
    n = len(cols[names[0]])
    lines = ["# %s=%s" % kv for kv in (meta or {}).items()]
    lines.append(",".join(names))
    cells = [[("%s" % v) if isinstance(v, str) else ("" if not np.isfinite(v) else repr(float(v)))
              for v in np.asarray(cols[c]).tolist()] for c in names]
    for i in range(n):
        lines.append(",".join(col[i] for col in cells))
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return str(path)
