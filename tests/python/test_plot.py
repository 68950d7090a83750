"""pamctl.plot: CSV reading and the figures (pure Python: numpy + matplotlib)."""
import os
import subprocess
import sys

import numpy as np
import pytest
from matplotlib.colors import to_hex

import synthetic
from pamctl import plot

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
SOURCE_PACKAGE_DIR = os.path.join(os.path.dirname(__file__), "..", "..", "bindings", "python")


def is_png(path):
    with open(path, "rb") as f:
        return f.read(8) == PNG_MAGIC


def test_read_table_metadata_kinds_and_missing_values(tmp_path):
    p = tmp_path / "t.csv"
    p.write_bytes(b"\xef\xbb\xbf# set=train\r\n# rate_hz=10\r\ntime_s,length_mm,pattern,status\r\n"
                  b"0,100.5,step,ok\r\n0.1,,step,warming_up\r\n")
    t = plot.read_table(p)
    assert t.meta == {"set": "train", "rate_hz": "10"}
    assert list(t.columns) == ["time_s", "length_mm", "pattern", "status"]
    assert t["length_mm"].dtype == np.float64 and np.isnan(t["length_mm"][1])
    assert list(t["status"]) == ["ok", "warming_up"]
    assert len(t) == 2


def test_read_table_quoted_text_fields(tmp_path):
    p = tmp_path / "q.csv"
    p.write_text('time_s,pattern,"odd, name"\n0,"random, slow",1\n0.1,step,2\n')
    t = plot.read_table(p)
    assert list(t["pattern"]) == ["random, slow", "step"]
    np.testing.assert_array_equal(t["odd, name"], [1.0, 2.0])


def test_read_table_errors_name_the_file(tmp_path):
    p = tmp_path / "ragged.csv"
    p.write_text("a,b\n1,2\n3\n")
    with pytest.raises(ValueError, match="ragged.csv"):
        plot.read_table(p)
    e = tmp_path / "empty.csv"
    e.write_text("# only=metadata\n")
    with pytest.raises(ValueError, match="no header"):
        plot.read_table(e)
    with pytest.raises(KeyError, match="length_est_mm"):
        plot.Table({"a": [1.0]}, path="x.csv")["length_est_mm"]


def test_runs_from_run_column_and_from_time_resets():
    t = plot.Table(synthetic.rig_log(n=10))
    assert plot.runs(t)[:2] == [(0, 10), (10, 20)] and len(plot.runs(t)) == 6
    no_run = plot.Table({"time_s": np.array([0.0, 0.1, 0.2, 0.0, 0.1])})
    assert plot.runs(no_run) == [(0, 3), (3, 5)]
    assert plot.run_load_n(t, 10, 20) == 1.7


def test_rmse_is_eq3_over_finite_rows():
    assert plot.rmse([1.0, 2.0, np.nan], [0.0, 0.0, 5.0]) == pytest.approx(np.sqrt(2.5))


def test_estimation_figure_panels_backgrounds_and_rmse(tmp_path):
    cols = synthetic.rig_log(n=40)
    models = {"lstm": synthetic.with_estimate(cols, 0.4, 1),
              "linear": synthetic.with_estimate(cols, 1.3, 2)}
    out = tmp_path / "fig10.png"
    fig = plot.estimation(models, pattern="step", output=out)
    assert is_png(out)
    axes = fig.axes
    assert len(axes) == 2
    step = cols["pattern"] == "step"
    for ax, (name, m) in zip(axes, models.items()):
        want = np.sqrt(np.mean((m["length_est_mm"][step] - m["length_mm"][step]) ** 2))
        assert ax.get_title(loc="left") == "%s   RMSE %.2f mm" % (name, want)
        assert ax.get_ylabel() == "length [mm]"
        # one background span per run, coloured by load in the paper's order (blue, red)
        spans = [p for p in ax.patches]
        assert [to_hex(p.get_facecolor()) for p in spans] == [plot.LOAD_COLORS[0],
                                                             plot.LOAD_COLORS[1]]
        truth = ax.lines[0].get_ydata()
        np.testing.assert_array_equal(truth, m["length_mm"][step])
    assert axes[-1].get_xlabel().startswith("time [s]")
    # the second run continues where the first ended: time laid end to end
    t = axes[0].lines[0].get_xdata()
    assert np.all(np.diff(t) > 0) and t[-1] == pytest.approx(7.9)


def test_estimation_rejects_a_missing_pattern_or_column():
    cols = synthetic.rig_log(n=10, patterns=("step",))
    with pytest.raises(ValueError, match="manual"):
        plot.estimation({"lstm": synthetic.with_estimate(cols, 0.1, 1)}, pattern="manual")
    with pytest.raises(ValueError, match="length_est_mm"):
        plot.estimation({"lstm": cols})


def test_fiber_figure_plots_change_rate_against_length(tmp_path):
    cols = synthetic.rig_log(n=50)
    fig = plot.fiber(cols, output=tmp_path / "fig5.png")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "length [mm]" and "[%]" in ax.get_ylabel()
    tri = np.flatnonzero(cols["pattern"] == "triangle")
    first = tri[:50]
    v = cols["fiber"][first]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), 100.0 * (v / v[:5].mean() - 1.0))
    np.testing.assert_array_equal(ax.lines[0].get_xdata(), cols["length_mm"][first])
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["1.2 N", "1.7 N"]


def test_hysteresis_figure(tmp_path):
    fig = plot.hysteresis(synthetic.rig_log(n=50), output=tmp_path / "fig4.png")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "pressure [kPa]" and ax.get_ylabel() == "length [mm]"
    assert len(ax.lines) == 2 and is_png(tmp_path / "fig4.png")


def test_tracking_figure(tmp_path):
    logs = {"pid": synthetic.loop_log(offset_mm=0.2), "mpc": synthetic.loop_log(offset_mm=0.1)}
    fig = plot.tracking(logs, output=tmp_path / "track.png")
    assert len(fig.axes) == 4
    top_pid = fig.axes[0]
    want = np.sqrt(np.mean((0.2 * np.sin(np.arange(300) * 0.1)) ** 2))
    assert ("tracking RMSE %.2f mm" % want) in top_pid.get_title(loc="left")
    assert fig.axes[2].get_ylabel() == "pressure [kPa]"
    labels = [t.get_text() for ax in fig.axes if ax.get_legend()
              for t in ax.get_legend().get_texts()]
    assert "load 1.2 N" in labels and "load 2.1 N" in labels
    assert "reference" in labels and "command" in labels


@pytest.mark.parametrize("n", [1, 2, 4])
def test_tracking_legends_cover_no_curve_and_the_size_is_sane(n):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    logs = {"c%d" % i: synthetic.loop_log(offset_mm=0.1 * (i + 1)) for i in range(n)}
    # A reference at the top of the panel and one at the bottom: no inside corner is free.
    logs["c0"]["reference_mm"] = np.where(logs["c0"]["time_s"] < 15.0, 99.0, 85.0)
    fig = plot.tracking(logs)
    width, height = fig.get_size_inches()
    assert 6.0 <= width <= 18.0 and 4.0 <= height <= 8.0
    FigureCanvasAgg(fig).draw()
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    assert len(legends) == 2
    for legend in legends:
        box = legend.get_window_extent()
        for ax in fig.axes:  # the whole plotting area of every panel, hence every curve
            assert not box.overlaps(ax.get_window_extent()), (legend, ax)
            for line in ax.lines:
                assert not box.overlaps(line.get_window_extent()), (legend, line)
        # and it is on the figure, not cut off
        assert fig.bbox.contains(box.x0, box.y0) and fig.bbox.contains(box.x1, box.y1)


def test_training_figure_marks_the_best_epoch(tmp_path):
    log = synthetic.training_log()
    fig = plot.training({"lstm": log}, output=tmp_path / "train.png")
    ax_loss, ax_rmse = fig.axes
    assert ax_loss.get_yscale() == "log" and ax_rmse.get_ylabel() == "validation RMSE [mm]"
    best = int(np.argmin(log["val_rmse_mm"]))
    marker = ax_rmse.lines[1]
    assert marker.get_xdata()[0] == log["epoch"][best]


def test_command_line_writes_png_and_reports_bad_input(tmp_path, capsys):
    pred = synthetic.write_csv(tmp_path / "pred.csv",
                               synthetic.with_estimate(synthetic.rig_log(n=20), 0.3, 1))
    out = tmp_path / "cli.png"
    assert plot.main(["estimation", "--pattern", "random", "-o", str(out), "lstm=" + pred]) == 0
    assert is_png(out)
    raw = synthetic.write_csv(tmp_path / "raw.csv", synthetic.rig_log(n=20))
    assert plot.main(["estimation", "-o", str(tmp_path / "x.png"), raw]) == 2
    assert "length_est_mm" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()
    # no temporary files are left behind
    assert sorted(os.listdir(tmp_path)) == ["cli.png", "pred.csv", "raw.csv"]


def test_plot_works_without_the_compiled_module(tmp_path):
    # The source tree's package has only the .py files: pamctl.plot must import and run there,
    # and a name of the compiled core must fail with a clear message.
    log = synthetic.write_csv(tmp_path / "sim.csv", synthetic.rig_log(n=30))
    code = ("import pamctl, pamctl.plot as p\n"
            "p.hysteresis(%r, output=%r)\n"
            "try:\n    pamctl.Dataset\nexcept ImportError as e:\n    print('ImportError:', e)\n"
            % (log, str(tmp_path / "h.png")))
    env = dict(os.environ, PYTHONPATH=os.path.abspath(SOURCE_PACKAGE_DIR), MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert "ImportError: pamctl.Dataset needs the compiled module" in r.stdout
    assert is_png(tmp_path / "h.png")
