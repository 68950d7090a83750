"""pamctl.plot and pamctl.report work without the compiled core (docs/python.md), e.g. on a
machine that only receives the CSV files: `from pamctl import plot` imports them."""
import os
import subprocess
import sys

SOURCE_PACKAGE_DIR = os.path.join(os.path.dirname(__file__), "..", "..", "bindings", "python")


def run_without_core(code, tmp_path):
    env = dict(os.environ, PYTHONPATH=os.path.abspath(SOURCE_PACKAGE_DIR), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-c", code], cwd=str(tmp_path), env=env,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def test_from_pamctl_import_plot_and_report_without_the_compiled_core(tmp_path):
    (tmp_path / "log.csv").write_text("time_s,length_mm\n0,100\n0.1,99.5\n")
    r = run_without_core("from pamctl import plot, report\n"
                         "import pamctl.convert\n"
                         "print(len(plot.read_table('log.csv')))\n", tmp_path)
    assert r.returncode == 0, r.stdout
    assert r.stdout.strip() == "2"


def test_a_compiled_name_says_what_is_missing(tmp_path):
    r = run_without_core("import pamctl\npamctl.Dataset\n", tmp_path)
    assert r.returncode != 0
    assert "needs the compiled module pamctl._pamctl" in r.stdout
