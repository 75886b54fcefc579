"""The example task in docs/tasks.md runs as written."""

import re
from pathlib import Path

import lfd_env  # noqa: F401


def test_the_example_task_runs(capsys):
    text = (Path(__file__).parents[1] / "docs" / "tasks.md").read_text()
    code = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(code) == 1
    exec(compile(code[0], "docs/tasks.md", "exec"), {"__name__": "docs_tasks"})
    out = capsys.readouterr().out.split()
    assert out[:3] == ["['points',", "'robot',", "'rope']"]  # the rope prop's privileged state
    assert out[3:5] == ["(64,", "3)"]
    assert 0.05 < float(out[5]) < 1.0  # the right end lies some way from the crate
