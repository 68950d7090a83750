"""Figures of pamctl's CSV outputs (numpy + matplotlib only; works without the compiled core).

Every function takes tables as file paths (the CSV files the ``pamctl`` tool writes),
``pamctl.Dataset`` objects or dicts of numpy arrays, returns a matplotlib ``Figure`` and, when
``output`` is given, writes it as a PNG (atomically: temporary file, then rename).

=============  ==================================================  ===========================
function       input                                               paper
=============  ==================================================  ===========================
estimation     ``pamctl predict`` outputs (``length_est_mm``),     Figs. 10-16
               one per model
hysteresis     a rig log (``pamctl simulate``)                     Fig. 4
fiber          a rig log                                           Fig. 5
tracking       ``pamctl track`` logs, one per controller           (closed loop, future work)
training       training logs (epoch, train_loss, val_rmse_mm)      (training curves)
=============  ==================================================  ===========================

Command line (writes one PNG; ``NAME=path`` names a curve, a bare path is named by its stem)::

    python3 -m pamctl.plot estimation -o fig10.png --pattern step lstm=pred_lstm.csv mlp=...
    python3 -m pamctl.plot hysteresis -o fig4.png sim_train.csv
    python3 -m pamctl.plot fiber -o fig5.png sim_train.csv
    python3 -m pamctl.plot tracking -o track.png pid=track_pid.csv mpc=track_mpc.csv
    python3 -m pamctl.plot training -o train.png lstm=train_lstm.csv mlp=train_mlp.csv
"""

import argparse
import csv
import io
import os
import sys

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from .output import check_outputs, write_output

__all__ = [
    "Table", "read_table", "runs", "estimation", "hysteresis", "fiber", "tracking", "training",
    "rmse", "save",
]

# Background of the load sections in the paper's order (Figs. 10-15: blue, red, yellow, green
# for increasing loads), light enough for the curves on top to stay readable.
LOAD_COLORS = ["#cfe0f5", "#f7d0cc", "#fcefb4", "#d3ecd0", "#e4d5f0", "#f3dcc4"]
# Curves: truth in black, one distinct saturated colour per model or signal.
MODEL_COLORS = {"lstm": "#7b2a9b", "mlp": "#e07000", "linear": "#1b7f79", "truth": "#555555"}
OTHER_COLORS = ["#c0392b", "#2e59a8", "#2a9d3a", "#8e6c00", "#b03a7a", "#333333"]


# ----------------------------------------------------------------------------- tables

class Table:
    """Columns of a CSV file as numpy arrays (float64, or str for text columns), with the
    ``# key=value`` metadata lines of a rig log."""

    def __init__(self, columns, meta=None, path=None):
        self.columns = {k: np.asarray(v) for k, v in columns.items()}
        self.meta = dict(meta or {})
        self.path = path
        sizes = {len(v) for v in self.columns.values()}
        if len(sizes) > 1:
            raise ValueError("%s: columns of different lengths %s" % (self.name, sorted(sizes)))

    @property
    def name(self):
        return self.path or "<table>"

    def __getitem__(self, key):
        try:
            return self.columns[key]
        except KeyError:
            raise KeyError("%s has no column '%s' (columns: %s)"
                           % (self.name, key, ", ".join(self.columns))) from None

    def __contains__(self, key):
        return key in self.columns

    def __len__(self):
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def get(self, key, default=None):
        return self.columns.get(key, default)

    def require(self, *names):
        missing = [n for n in names if n not in self.columns]
        if missing:
            raise ValueError("%s: missing column(s) %s (has: %s)"
                             % (self.name, ", ".join(missing), ", ".join(self.columns)))

    def rows(self, mask):
        """A new table with the rows where `mask` (bool array) is true."""
        return Table({k: v[mask] for k, v in self.columns.items()}, self.meta, self.path)


def read_table(path):
    """Reads a pamctl CSV file (rig log, prediction, loop or training log): ``# key=value``
    metadata lines, a header, comma-separated rows. Numeric columns become float64 (empty =
    NaN), others str arrays. Raises ValueError naming the file for a missing header or a row
    of the wrong width."""
    path = os.fspath(path)
    with open(path, encoding="utf-8-sig") as f:
        lines = f.read().splitlines()
    meta, header, start = {}, None, len(lines)
    for i, line in enumerate(lines):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            key, eq, value = s[1:].partition("=")
            if eq:
                meta[key.strip()] = value.strip()
            continue
        header, start = i, i + 1
        break
    if header is None:
        raise ValueError("%s: no header line (empty file?)" % path)
    body = [ln for ln in lines[start:] if ln.strip()]
    quoted = '"' in lines[header] or any('"' in ln for ln in body)
    if quoted:
        # RFC-4180 quoted fields (a text value holding a comma): the csv module splits them.
        rows = list(csv.reader([lines[header]] + body, skipinitialspace=True))
        header, rows = [h.strip() for h in rows[0]], rows[1:]
        bad = [k for k, r in enumerate(rows) if len(r) != len(header)]
        if bad:
            raise ValueError("%s: %d columns in the header, %d in data row %d"
                             % (path, len(header), len(rows[bad[0]]), bad[0] + 1))
        raw = np.array(rows, dtype=str).reshape(len(rows), len(header))
    else:
        header = [h.strip() for h in lines[header].split(",")]
        if not body:
            return Table({h: np.zeros(0) for h in header}, meta, path)
        try:
            raw = np.loadtxt(body, delimiter=",", dtype=str, ndmin=2, comments=None)
        except ValueError as e:
            raise ValueError("%s: %s" % (path, e)) from None
        if raw.shape[1] != len(header):
            raise ValueError("%s: %d columns in the header, %d in the rows"
                             % (path, len(header), raw.shape[1]))
    raw = np.char.strip(raw)
    columns = {}
    for j, name in enumerate(header):
        col = raw[:, j]
        try:
            columns[name] = np.where(col == "", "nan", col).astype(np.float64)
        except ValueError:
            columns[name] = col
    return Table(columns, meta, path)


def as_table(obj):
    """A Table from a path, a Table, a pamctl.Dataset or a dict of arrays."""
    if isinstance(obj, Table):
        return obj
    if isinstance(obj, (str, os.PathLike)):
        return read_table(obj)
    if hasattr(obj, "to_dict"):
        return Table(obj.to_dict(), getattr(obj, "metadata", None))
    if isinstance(obj, dict):
        return Table(obj)
    raise TypeError("expected a path, Table, pamctl.Dataset or dict, got %r" % type(obj))


def runs(table):
    """The runs of a table as (begin, end) row ranges: maximal blocks of equal ``run`` id, or
    blocks in which time keeps increasing when there is no ``run`` column."""
    n = len(table)
    if n == 0:
        return []
    if "run" in table and table["run"].dtype.kind == "f":
        r = table["run"]
        cut = np.flatnonzero(r[1:] != r[:-1]) + 1
    elif "time_s" in table:
        cut = np.flatnonzero(np.diff(table["time_s"]) <= 0) + 1
    else:
        cut = np.zeros(0, dtype=int)
    edges = np.concatenate([[0], cut, [n]])
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]


def run_load_n(table, begin, end):
    """The nominal load of a run [N]: the median of its force-gauge column, to 0.1 N."""
    load = table.get("load_n")
    if load is None or load.dtype.kind != "f":
        return float("nan")
    vals = load[begin:end]
    vals = vals[np.isfinite(vals)]
    return float(np.round(np.median(vals), 1)) if vals.size else float("nan")


def rmse(estimate, actual):
    """Root mean square error (paper Eq. 3) over the rows where both are finite."""
    e, a = np.asarray(estimate, float), np.asarray(actual, float)
    ok = np.isfinite(e) & np.isfinite(a)
    return float(np.sqrt(np.mean((e[ok] - a[ok]) ** 2))) if ok.any() else float("nan")


def save(fig, output, dpi=130):
    """Writes `fig` as a PNG by pamctl's data-safety rules (pamctl.output.write_output: a file
    is replaced atomically, a symlink followed, a device or FIFO written in place)."""
    output = os.fspath(output)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    write_output(output, buf.getvalue())
    return output


def _finish(fig, output, dpi):
    if output is not None:
        save(fig, output, dpi)
    return fig


def _model_color(name, i):
    return MODEL_COLORS.get(name.lower(), OTHER_COLORS[i % len(OTHER_COLORS)])


def _select_pattern(table, pattern):
    if pattern is None or "pattern" not in table:
        return table
    sel = table.rows(table["pattern"] == pattern)
    if len(sel) == 0:
        have = sorted(set(table["pattern"].tolist()))
        raise ValueError("%s: no rows with pattern '%s' (patterns: %s)"
                         % (table.name, pattern, ", ".join(have)))
    return sel


def _concatenated_time(table):
    """Time [s] along the runs laid end to end (each run restarts its clock in a rig log), and
    the sections (t_start, t_end, load_n) for the backgrounds."""
    t = table["time_s"]
    out = np.empty_like(t)
    sections = []
    offset = 0.0
    for begin, end in runs(table):
        tr = t[begin:end] - t[begin]
        out[begin:end] = tr + offset
        dt = float(np.median(np.diff(tr))) if end - begin > 1 else 0.1
        sections.append((offset, offset + tr[-1] + dt, run_load_n(table, begin, end)))
        offset += tr[-1] + dt
    return out, sections


def _shade_loads(ax, sections, colors):
    for t0, t1, load in sections:
        ax.axvspan(t0, t1, color=colors.get(load, "#eeeeee"), lw=0, zorder=0)


def _load_colors(loads):
    uniq = sorted({x for x in loads if np.isfinite(x)})
    return {x: LOAD_COLORS[i % len(LOAD_COLORS)] for i, x in enumerate(uniq)}


def _load_legend(fig, colors, y=0.995):
    if not colors:
        return
    handles = [Patch(facecolor=c, edgecolor="#999999", label="%.1f N" % load)
               for load, c in colors.items()]
    fig.legend(handles=handles, loc="upper right", ncol=len(handles), title="load (background)",
               bbox_to_anchor=(0.99, y), fontsize=9, title_fontsize=9, frameon=False)


# ----------------------------------------------------------------------------- figures

def estimation(models, pattern=None, title=None, output=None, dpi=130):
    """Estimated vs actual length over time, one panel per model, background coloured per
    load section (the paper's Figs. 10-16).

    models: {name: prediction table} with columns time_s, length_mm, length_est_mm (and
        load_n, pattern, run as written by ``pamctl predict`` on a simulated rig log).
    pattern: keep only the runs of this pattern ("step", "triangle", "random", "manual").
    """
    tables = {name: _select_pattern(as_table(t), pattern) for name, t in models.items()}
    if not tables:
        raise ValueError("estimation: no model given")
    for t in tables.values():
        t.require("time_s", "length_mm", "length_est_mm")
    first = next(iter(tables.values()))
    t_all, sections = _concatenated_time(first)
    colors = _load_colors([s[2] for s in sections])

    n = len(tables)
    fig = Figure(figsize=(11, 2.3 + 2.2 * n), constrained_layout=True)
    axes = fig.subplots(n, 1, sharex=True, sharey=True, squeeze=False)[:, 0]
    for i, (ax, (name, t)) in enumerate(zip(axes, tables.items())):
        if len(t) != len(first):
            raise ValueError("%s and %s have different rows for pattern %s"
                             % (first.name, t.name, pattern))
        _shade_loads(ax, sections, colors)
        ax.plot(t_all, t["length_mm"], color="black", lw=1.6, label="actual (laser)")
        ax.plot(t_all, t["length_est_mm"], color=_model_color(name, i), lw=1.1,
                label="estimated: %s" % name)
        err = rmse(t["length_est_mm"], t["length_mm"])
        ax.set_title("%s   RMSE %.2f mm" % (name, err), loc="left", fontsize=10)
        ax.set_ylabel("length [mm]")
        ax.legend(loc="lower left", fontsize=8, framealpha=0.85)
        ax.grid(True, lw=0.4, alpha=0.6)
        ax.set_xlim(t_all[0], sections[-1][1])
    axes[-1].set_xlabel("time [s] (runs laid end to end)")
    fig.suptitle(title or "Length estimation, %s pattern" % (pattern or "all"), x=0.01,
                 ha="left", fontsize=12)
    _load_legend(fig, colors)
    return _finish(fig, output, dpi)


def hysteresis(rig_log, pattern="triangle", title=None, output=None, dpi=130):
    """Muscle length vs pressure, one curve per load (the paper's Fig. 4)."""
    t = _select_pattern(as_table(rig_log), pattern)
    t.require("pressure_kpa", "length_mm")
    fig = Figure(figsize=(7.5, 5.5), constrained_layout=True)
    ax = fig.subplots()
    for i, (begin, end) in enumerate(runs(t)):
        load = run_load_n(t, begin, end)
        p, l = t["pressure_kpa"][begin:end], t["length_mm"][begin:end]
        color = OTHER_COLORS[i % len(OTHER_COLORS)]
        ax.plot(p, l, color=color, lw=1.2,
                label=("%.1f N" % load) if np.isfinite(load) else "run %d" % i)
        _direction_arrows(ax, p, l, color)
    ax.set_xlabel("pressure [kPa]")
    ax.set_ylabel("length [mm]")
    ax.grid(True, lw=0.4, alpha=0.6)
    ax.legend(title="load (arrows: direction)", fontsize=9, title_fontsize=9)
    ax.set_title(title or "Pressure-length hysteresis (%s pattern)" % (pattern or "all"),
                 fontsize=12)
    return _finish(fig, output, dpi)


def _direction_arrows(ax, x, y, color):
    # One arrow on the way up and one on the way down, at a third and two thirds of the run.
    n = len(x)
    for k in (n // 4, (3 * n) // 4):
        if 0 < k < n - 3:
            ax.annotate("", xy=(x[k + 2], y[k + 2]), xytext=(x[k], y[k]),
                        arrowprops=dict(arrowstyle="->", color=color, lw=1.2))


def fiber(rig_log, pattern="triangle", title=None, output=None, dpi=130, rest_samples=5):
    """Change rate of the fiber output vs length, one curve per load (the paper's Fig. 5).

    The change rate of a run is 100 * (V / V0 - 1) [%], with V0 the mean fiber output of its
    first `rest_samples` samples (vented, at rest)."""
    t = _select_pattern(as_table(rig_log), pattern)
    t.require("fiber", "length_mm")
    fig = Figure(figsize=(7.5, 5.5), constrained_layout=True)
    ax = fig.subplots()
    for i, (begin, end) in enumerate(runs(t)):
        load = run_load_n(t, begin, end)
        v = t["fiber"][begin:end]
        v0 = np.nanmean(v[:rest_samples])
        rate = 100.0 * (v / v0 - 1.0)
        l = t["length_mm"][begin:end]
        color = OTHER_COLORS[i % len(OTHER_COLORS)]
        ax.plot(l, rate, color=color, lw=1.1,
                label=("%.1f N" % load) if np.isfinite(load) else "run %d" % i)
        _direction_arrows(ax, l, rate, color)
    ax.set_xlabel("length [mm]")
    ax.set_ylabel("change rate of fiber output [%]")
    ax.grid(True, lw=0.4, alpha=0.6)
    ax.legend(title="load (arrows: direction)", fontsize=9, title_fontsize=9)
    ax.set_title(title or "Fiber output vs length per load (%s pattern)" % (pattern or "all"),
                 fontsize=12)
    return _finish(fig, output, dpi)


def _load_segments(t_s, load_n, min_s=1.0):
    """Constant-load segments (t0, t1, load) of a loop log, loads rounded to 0.1 N; segments
    shorter than `min_s` (force-gauge noise at a boundary) merge into the previous one."""
    if load_n is None or load_n.dtype.kind != "f" or not np.isfinite(load_n).any():
        return []
    r = np.round(load_n, 1)
    cut = np.flatnonzero(r[1:] != r[:-1]) + 1
    edges = np.concatenate([[0], cut, [len(r)]])
    segs = []
    for a, b in zip(edges[:-1], edges[1:]):
        t0, t1 = t_s[a], t_s[min(b, len(r) - 1)]  # up to the next segment's start: no gaps
        if segs and (t1 - t0 < min_s or r[a] == segs[-1][2]):
            segs[-1] = (segs[-1][0], t1, segs[-1][2])
        else:
            segs.append((t0, t1, float(r[a])))
    return segs


def tracking(logs, title=None, output=None, dpi=130):
    """Closed-loop tracking, one column per controller: reference, true and estimated length
    (top), command and measured pressure (bottom), background coloured per load.

    logs: {name: loop log} with columns time_s, reference_mm, length_mm, length_est_mm,
        command_kpa, pressure_kpa (load_n optional), as written by ``pamctl track``.
    """
    tables = {name: as_table(t) for name, t in logs.items()}
    if not tables:
        raise ValueError("tracking: no loop log given")
    n = len(tables)
    # Columns share 15 in (a screen's or a page's width); the legends take 2 in at the right.
    fig = Figure(figsize=(min(6.2 * n, 15.0) + 2.0, 6.6), constrained_layout=True)
    axes = fig.subplots(2, n, sharex="col", sharey="row", squeeze=False,
                        gridspec_kw={"height_ratios": [3, 2]})
    all_loads = []
    segs_of = {}
    for name, t in tables.items():
        t.require("time_s", "reference_mm", "length_mm", "length_est_mm", "command_kpa")
        segs_of[name] = _load_segments(t["time_s"], t.get("load_n"))
        all_loads += [s[2] for s in segs_of[name]]
    colors = _load_colors(all_loads)
    for j, (name, t) in enumerate(tables.items()):
        top, bottom = axes[0, j], axes[1, j]
        ts = t["time_s"]
        for ax in (top, bottom):
            _shade_loads(ax, segs_of[name], colors)
            ax.grid(True, lw=0.4, alpha=0.6)
        top.plot(ts, t["reference_mm"], color="black", lw=1.4, ls="--", label="reference")
        top.plot(ts, t["length_mm"], color="#2e59a8", lw=1.3, label="true (laser)")
        top.plot(ts, t["length_est_mm"], color="#e07000", lw=1.0, label="estimated")
        err = rmse(t["length_mm"], t["reference_mm"])
        est_err = rmse(t["length_est_mm"], t["length_mm"])
        top.set_title("%s   tracking RMSE %.2f mm, estimate RMSE %.2f mm"
                      % (name, err, est_err), loc="left", fontsize=10)
        bottom.plot(ts, t["command_kpa"], color="#c0392b", lw=1.1, label="command")
        if "pressure_kpa" in t:
            bottom.plot(ts, t["pressure_kpa"], color="#555555", lw=1.0, label="measured pressure")
        bottom.set_xlabel("time [s]")
        if j == 0:
            top.set_ylabel("length [mm]")
            bottom.set_ylabel("pressure [kPa]")
        bottom.set_xlim(ts[0], ts[-1])
    # One legend per row, outside the axes at the right of the last column, so that it never
    # covers a curve (inside, every corner is crossed by some reference or load); the load
    # colours join the length legend.
    top, bottom = axes[0, -1], axes[1, -1]
    handles, _ = top.get_legend_handles_labels()
    handles += [Patch(facecolor=c, edgecolor="#999999", label="load %.1f N" % load)
                for load, c in colors.items()]
    top.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
               fontsize=8)
    bottom.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, fontsize=8)
    fig.suptitle(title or "Closed-loop length tracking on the estimate", x=0.01, ha="left",
                 fontsize=12)
    return _finish(fig, output, dpi)


def training(logs, title=None, output=None, dpi=130):
    """Training curves, one line per model: training loss (log scale) and validation RMSE
    [mm] per epoch, the kept (best) epoch marked.

    logs: {name: training log} with columns epoch, train_loss and val_rmse_mm (or val_rmse).
    """
    tables = {name: as_table(t) for name, t in logs.items()}
    if not tables:
        raise ValueError("training: no training log given")
    fig = Figure(figsize=(11, 4.6), constrained_layout=True)
    ax_loss, ax_rmse = fig.subplots(1, 2)
    for i, (name, t) in enumerate(tables.items()):
        t.require("epoch", "train_loss")
        color = _model_color(name, i)
        ep = t["epoch"]
        ax_loss.plot(ep, t["train_loss"], color=color, lw=1.3, label="%s train" % name)
        if "val_loss" in t:
            ax_loss.plot(ep, t["val_loss"], color=color, lw=1.0, ls="--",
                         label="%s validation" % name)
        val = t.get("val_rmse_mm", t.get("val_rmse"))
        if val is not None:
            ax_rmse.plot(ep, val, color=color, lw=1.3, label=name)
            if np.isfinite(val).any():
                k = int(np.nanargmin(val))
                ax_rmse.plot([ep[k]], [val[k]], "o", color=color, ms=6)
                ax_rmse.annotate("%.2f mm" % val[k], (ep[k], val[k]), textcoords="offset points",
                                 xytext=(4, 6), fontsize=8, color=color)
    ax_loss.set_yscale("log")
    ax_loss.set_xlabel("epoch")
    ax_loss.set_ylabel("loss (MSE, normalised units)")
    ax_loss.set_title("training loss", fontsize=10)
    ax_rmse.set_xlabel("epoch")
    ax_rmse.set_ylabel("validation RMSE [mm]")
    ax_rmse.set_title("validation RMSE (dot: best epoch)", fontsize=10)
    for ax in (ax_loss, ax_rmse):
        ax.grid(True, lw=0.4, alpha=0.6)
        ax.legend(fontsize=8)
    fig.suptitle(title or "Training curves", x=0.01, ha="left", fontsize=12)
    return _finish(fig, output, dpi)


# ----------------------------------------------------------------------------- command line

def _named(specs):
    out = {}
    for spec in specs:
        name, eq, path = spec.partition("=")
        if not eq or not name or os.path.exists(spec):
            path = spec
            name = os.path.splitext(os.path.basename(spec))[0]
        if name in out:
            raise SystemExit("plot: the name '%s' is given twice" % name)
        out[name] = path
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python3 -m pamctl.plot",
                                     description="Write a PNG figure from pamctl CSV files.")
    sub = parser.add_subparsers(dest="kind", required=True)

    def add(kind, helptext, files_help):
        p = sub.add_parser(kind, help=helptext)
        p.add_argument("files", nargs="+", help=files_help)
        p.add_argument("-o", "--output", required=True, help="PNG file to write")
        p.add_argument("--title", help="figure title")
        p.add_argument("--dpi", type=int, default=130)
        return p

    p = add("estimation", "estimated vs actual length (Figs. 10-16)",
            "[NAME=]prediction CSV, one per model")
    p.add_argument("--pattern", help="step, triangle, random or manual (default: all rows)")
    p = add("hysteresis", "pressure-length hysteresis (Fig. 4)", "rig log")
    p.add_argument("--pattern", default="triangle")
    p = add("fiber", "fiber change rate vs length per load (Fig. 5)", "rig log")
    p.add_argument("--pattern", default="triangle")
    add("tracking", "closed-loop tracking", "[NAME=]loop log, one per controller")
    add("training", "training curves", "[NAME=]training log, one per model")
    a = parser.parse_args(argv)

    try:
        # Before any work, as every pamctl command: the figure never replaces an input.
        check_outputs([("--output", a.output)],
                      [("file", f.split("=", 1)[-1]) for f in a.files] +
                      [("file", f) for f in a.files])
        if a.kind in ("hysteresis", "fiber"):
            if len(a.files) != 1:
                parser.error("%s takes one rig log" % a.kind)
            fn = hysteresis if a.kind == "hysteresis" else fiber
            fn(a.files[0], pattern=a.pattern, title=a.title, output=a.output, dpi=a.dpi)
        elif a.kind == "estimation":
            estimation(_named(a.files), pattern=a.pattern, title=a.title, output=a.output,
                       dpi=a.dpi)
        else:
            fn = tracking if a.kind == "tracking" else training
            fn(_named(a.files), title=a.title, output=a.output, dpi=a.dpi)
    except (OSError, ValueError, KeyError) as e:
        print("plot: %s" % e, file=sys.stderr)
        return 2
    print("plot: wrote %s" % a.output, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
