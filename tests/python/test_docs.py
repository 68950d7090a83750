"""The usage example of docs/python.md runs as written."""
import os
import re

DOC = os.path.join(os.path.dirname(__file__), "..", "..", "docs", "python.md")


def test_first_python_example_of_the_docs_runs(tmp_path, monkeypatch, capsys):
    text = open(DOC, encoding="utf-8").read()
    example = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    monkeypatch.chdir(tmp_path)
    exec(compile(example, "docs/python.md", "exec"), {})
    assert (tmp_path / "sim_train.csv").exists()
    out = capsys.readouterr().out
    assert "angle_deg" in out  # the DataError names the missing column
