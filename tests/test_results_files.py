"""Benchmark results are never lost: a used --out is refused, trials are synced line by line,
tables are replaced atomically, and a half-written last trial line is dropped on resume."""

import json
import os

import pytest

from benchmarks import perturbation, results_io
from benchmarks.agent_input import agent_input
from benchmarks.cli import main

TASK = "OverhandKnot-v0"


def _fake_trial(job):
    """A trial without the agent: tied when its index is even."""
    return {"task": job["task"], "seed": job["seed"], "perturb": job["distance"], "trial": job["trial"],
            "success": job["trial"] % 2 == 0, "failure": None if job["trial"] % 2 == 0 else "wrong_or_no_knot",
            "input": job["input"]}


@pytest.fixture
def fake_trials(monkeypatch):
    calls = []

    def run_trial(job):
        calls.append((job["task"], job["distance"], job["trial"]))
        return _fake_trial(job)

    monkeypatch.setattr(perturbation, "_run_trial", run_trial)
    return calls


def _run(out, trials=2, **kw):
    return perturbation.run([TASK], [0.03], trials, 0, 1, out, **kw)


def test_a_used_out_is_refused_without_resume_or_overwrite(tmp_path, fake_trials, capsys):
    _run(tmp_path, resume=False)
    before = (tmp_path / "trials.jsonl").read_bytes()
    table = (tmp_path / "perturbation.md").read_text()
    with pytest.raises(ValueError, match="already holds a run.*--resume.*--overwrite"):
        _run(tmp_path, trials=3, resume=False)
    # before: trials.jsonl was emptied at once and the old tables stayed
    assert (tmp_path / "trials.jsonl").read_bytes() == before
    assert (tmp_path / "perturbation.md").read_text() == table
    # the CLI: one line, status 2
    capsys.readouterr()
    rc = main(["perturbation", "--tasks", TASK, "--distances", "0.03", "--trials", "1", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error: ") and "already holds a run" in err and err.count("\n") == 1
    assert (tmp_path / "trials.jsonl").read_bytes() == before


def test_a_table_alone_also_marks_a_used_out(tmp_path, fake_trials):
    _run(tmp_path, resume=False)
    (tmp_path / "trials.jsonl").unlink()
    with pytest.raises(ValueError, match="perturbation.json"):
        _run(tmp_path, resume=False)


def test_overwrite_replaces_the_whole_run(tmp_path, fake_trials):
    _run(tmp_path, trials=3, resume=False)
    rows = _run(tmp_path, trials=1, resume=False, overwrite=True)
    assert len(rows) == 1
    assert len((tmp_path / "trials.jsonl").read_text().splitlines()) == 1
    assert json.loads((tmp_path / "perturbation.json").read_text())["trials_per_cell"] == 1


def test_resume_drops_a_half_written_last_line_with_a_warning(tmp_path, fake_trials):
    _run(tmp_path, trials=3, resume=False)
    path = tmp_path / "trials.jsonl"
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:2]) + lines[2][: len(lines[2]) // 2])  # killed mid-write
    fake_trials.clear()
    with pytest.warns(RuntimeWarning, match=r"trials\.jsonl, line 3: an incomplete last line"):
        rows = _run(tmp_path, trials=3, resume=True)
    assert fake_trials == [(TASK, 0.03, 2)]  # only the lost trial is run again
    assert sorted(r["trial"] for r in rows) == [0, 1, 2]
    again = [json.loads(x) for x in path.read_text().splitlines()]  # the file is whole again
    assert sorted(r["trial"] for r in again) == [0, 1, 2]


def test_resume_names_file_and_line_of_a_damaged_middle_line(tmp_path, fake_trials):
    _run(tmp_path, trials=3, resume=False)
    path = tmp_path / "trials.jsonl"
    lines = path.read_text().splitlines(keepends=True)
    path.write_text(lines[0] + '{"task": "Overh\n' + lines[2])
    with pytest.raises(ValueError, match=r"trials\.jsonl, line 2: not a JSON trial record"):
        _run(tmp_path, trials=3, resume=True)


def test_resume_through_the_cli_reports_a_damaged_line_in_one_line(tmp_path, fake_trials, capsys):
    _run(tmp_path, trials=3, resume=False)
    path = tmp_path / "trials.jsonl"
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("garbage\n" + "".join(lines))
    capsys.readouterr()
    rc = main(["perturbation", "--tasks", TASK, "--distances", "0.03", "--trials", "3", "--resume",
               "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and "trials.jsonl, line 1" in err and err.startswith("error: ")


def test_each_trial_line_is_synced(tmp_path, fake_trials, monkeypatch):
    synced = []
    real = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (synced.append(fd), real(fd)))
    _run(tmp_path, trials=3, resume=False)
    # three trial lines, then the tables' temporary files (json, md, png)
    assert len(synced) >= 3 + 3


def test_tables_are_replaced_atomically(tmp_path, fake_trials, monkeypatch):
    _run(tmp_path, trials=2, resume=False)
    old = {n: (tmp_path / n).read_bytes() for n in ("perturbation.json", "perturbation.md")}

    def crash(*a, **k):
        raise KeyboardInterrupt  # killed while writing the new tables

    monkeypatch.setattr(os, "replace", crash)
    with pytest.raises(KeyboardInterrupt):
        _run(tmp_path, trials=3, resume=True)
    for n, data in old.items():  # the old tables are whole, no temporary file is left behind
        assert (tmp_path / n).read_bytes() == data
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_read_records_helpers(tmp_path):
    p = tmp_path / "x.jsonl"
    assert results_io.read_records(p) == []
    p.write_text('{"a": 1}\n{"a": 2}')  # a whole last line without its newline: kept, newline added
    assert results_io.read_records(p) == [{"a": 1}, {"a": 2}]
    assert p.read_text().endswith("}\n")
    p.write_text('{"a": 1}\n[1, 2]\n{"a": 3}\n')
    with pytest.raises(ValueError, match="line 2: not a JSON trial record"):
        results_io.read_records(p)
    results_io.write_json(tmp_path / "t.json", {"k": 1})
    assert json.loads((tmp_path / "t.json").read_text()) == {"k": 1}


def test_combine_refuses_to_overwrite_a_runs_table(tmp_path, fake_trials):
    run_dir = tmp_path / "run"
    _run(run_dir, resume=False)
    other = tmp_path / "other"
    _run(other, resume=False, inp=agent_input(2048))
    table = (other / "perturbation.json").read_text()
    with pytest.raises(ValueError, match="already holds a run"):
        perturbation.combine([run_dir], other)
    assert (other / "perturbation.json").read_text() == table
    (other / "trials.jsonl").unlink()
    with pytest.raises(ValueError, match="a run's table"):
        perturbation.combine([run_dir], other)
    combined = tmp_path / "all"
    perturbation.combine([run_dir], combined)
    perturbation.combine([run_dir], combined)  # a combined table is simply made again
    perturbation.combine([run_dir], other, overwrite=True)
    assert "runs" in json.loads((other / "perturbation.json").read_text())


def test_noise_refuses_a_used_out(tmp_path, capsys, monkeypatch):
    from benchmarks import noise

    (tmp_path / "noise.json").write_text("{}")
    monkeypatch.setattr(noise, "run", lambda *a, **k: pytest.fail("ran into a used --out"))
    assert main(["noise", "--tasks", TASK, "--seeds", "0", "--out", str(tmp_path)]) == 2
    assert "already holds a noise table" in capsys.readouterr().err


def test_divergence_refuses_an_existing_out_file(tmp_path, capsys, monkeypatch):
    from benchmarks import divergence

    out = tmp_path / "d.json"
    out.write_text("{}")
    monkeypatch.setattr(divergence, "divergence", lambda *a, **k: pytest.fail("ran into a used --out"))
    assert main(["divergence", "--out", str(out)]) == 2
    assert "already exists" in capsys.readouterr().err and out.read_text() == "{}"


def test_result_files_name_the_command_as_it_was_typed(monkeypatch):
    from pathlib import Path

    from benchmarks import meta

    root = Path(meta.__file__).resolve().parent
    for argv0, said in ((root / "cli.py", "python -m benchmarks.cli"), (root / "speed" / "__main__.py", "python -m benchmarks.speed"),
                        ("/somewhere/bin/lfd-bench", "lfd-bench")):
        monkeypatch.setattr("sys.argv", [str(argv0), "evaluate"])
        assert meta.header()["command"] == f"{said} evaluate"
