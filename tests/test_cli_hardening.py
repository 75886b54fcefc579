"""Every bad input to ``lfd-bench`` and ``lfd-demos`` is named: argparse's usage message or one
line ``error: ...``, exit status 2 (1 stays "ran, knot not tied"); nothing runs on a bad value."""

import json
import shutil
import warnings
from pathlib import Path

import gymnasium as gym
import h5py
import pytest

import lfd_env
from benchmarks import perturbation, results_io
from benchmarks.cli import build_parser
from benchmarks.cli import main as bench
from benchmarks.tie import DEMO_FILES, shipped_demos
from lfd_env.demos import DemoFileError, load_demos
from lfd_env.demos.format import check_library
from lfd_env.demos.recorder import replay
from policies.scripted.cli import main as demos
from policies.scripted.cli import parse_seeds

OVERHAND = str(shipped_demos("OverhandKnot-v0"))


def _usage_error(argv, capsys, parse=None):
    """argparse refuses ``argv``: status 2 and its message."""
    with pytest.raises(SystemExit) as e:
        (parse or build_parser().parse_args)(argv)
    assert e.value.code == 2
    return capsys.readouterr().err


def _one_line_error(rc, capsys):
    err = capsys.readouterr().err
    assert rc == 2, err
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture
def no_trials(monkeypatch):
    """Any trial, episode or benchmark that would run fails the test."""
    from benchmarks import divergence, noise, tie

    def boom(*a, **k):
        pytest.fail("ran although the input was bad")

    monkeypatch.setattr(perturbation, "_run_trial", boom)
    monkeypatch.setattr(tie, "run_episode", boom)
    monkeypatch.setattr(divergence, "divergence", boom)
    monkeypatch.setattr(noise, "run", boom)


# --- 5: out-of-range values are refused before anything runs ----------------------------------

@pytest.mark.parametrize("argv, said", [
    (["perturbation", "--distances=-0.05"], "a distance in [0, 0.2] m"),
    (["perturbation", "--distances", "0.03,0.5"], "a distance in [0, 0.2] m"),
    (["perturbation", "--distances", "0.03,nan"], "finite"),
    (["perturbation", "--distances", "0.03,0.03"], "given twice"),
    (["perturbation", "--distances", ","], "no distances"),
    (["perturbation", "--trials", "0"], "must be >= 1"),
    (["perturbation", "--trials", "-3"], "must be >= 1"),
    (["perturbation", "--workers", "0"], "must be >= 1"),
    (["perturbation", "--seed", "-1"], "must be >= 0"),
    (["perturbation", "--obs-points", "0"], "must be >= 1"),
    (["perturbation", "--voxel", "0"], "voxel size in (0, 0.2]"),
    (["tie", "--perturb", "-0.05"], "a distance in [0, 0.2] m"),
    (["tie", "--seed", "-2"], "must be >= 0"),
    (["tie", "--demo", "-1"], "must be >= 0"),
    (["divergence", "--seed", "-1"], "must be >= 0"),
    (["noise", "--voxels", "0.02,-1"], "voxel size in (0, 0.2]"),
    (["noise", "--seeds", "0-3,2"], "given twice"),
])
def test_out_of_range_values_are_refused(argv, said, capsys):
    assert said in _usage_error(argv, capsys)


def test_valid_values_parse_as_before():
    args = build_parser().parse_args(["perturbation"])
    assert args.distances is None and args.trials == 5 and args.seed == 0 and args.workers == 1
    args = build_parser().parse_args(["perturbation", "--distances", "0,0.03,0.2", "--tasks",
                                      "OverhandKnot-v0,CloveHitch-v0", "--trials", "1"])
    assert args.distances == [0.0, 0.03, 0.2] and args.tasks == ["OverhandKnot-v0", "CloveHitch-v0"]
    assert build_parser().parse_args(["noise"]).seeds == list(range(8))
    assert build_parser().parse_args(["noise", "--seeds", "0-2,7"]).seeds == [0, 1, 2, 7]
    assert build_parser().parse_args(["speed", "--only", "env,agent"]).only == ["env", "agent"]
    assert parse_seeds("0-3,7") == [0, 1, 2, 3, 7]


def test_run_itself_refuses_bad_counts_and_distances(tmp_path, no_trials):
    for kw in ({"trials": 0}, {"workers": 0}, {"distances": [-0.05]}, {"distances": [float("nan")]}):
        args = {"tasks": ["OverhandKnot-v0"], "distances": [0.03], "trials": 1, "seed": 0, "workers": 1,
                "out": tmp_path, "resume": False, **kw}
        with pytest.raises(ValueError):
            perturbation.run(**args)
    assert not (tmp_path / "trials.jsonl").exists()


# --- 6: one line and status 2, not a traceback ------------------------------------------------

def test_bench_bad_arguments_are_usage_errors(capsys):
    assert "a number expected, got 'abc'" in _usage_error(["perturbation", "--distances", "abc"], capsys)
    assert "unknown speed sections 'foo'" in _usage_error(["speed", "--only", "foo"], capsys)
    err = _usage_error(["perturbation", "--tasks", "Nope-v0"], capsys)
    assert "unknown rope tasks 'Nope-v0'" in err and all(t in err for t in lfd_env.catalogue.ids("rope"))
    for cmd in (["perturbation", "--tasks"], ["evalset", "make", "--tasks"], ["noise", "--tasks"], ["tie", "--task"]):
        assert "ShirtFold-v0" in _usage_error([*cmd, "ShirtFold-v0"], capsys)  # rope experiments only
    err = _usage_error(["noise", "--tasks", "Nope-v0"], capsys)
    assert "Nope-v0" in err and "OverhandKnot-v0" in err
    assert "seeds are non-negative" in _usage_error(["noise", "--seeds=-1"], capsys)


def test_bench_bad_files_and_indices_are_one_line_errors(tmp_path, capsys, no_trials):
    line = _one_line_error(bench(["tie", "--demo", "5"]), capsys)
    assert "no demonstration 5: the file holds 1" in line
    line = _one_line_error(bench(["divergence", "--demo", "3"]), capsys)
    assert "no demonstration 3" in line
    line = _one_line_error(bench(["tie", "--demos", str(tmp_path / "none.h5")]), capsys)
    assert "no such demonstration file" in line
    truncated = tmp_path / "t.h5"
    truncated.write_bytes(Path(OVERHAND).read_bytes()[:5000])
    line = _one_line_error(bench(["tie", "--demos", str(truncated)]), capsys)
    assert str(truncated) in line and "corrupt or truncated" in line
    line = _one_line_error(bench(["tie", "--task", "CloveHitch-v0", "--demos", OVERHAND]), capsys)
    assert "not of 'CloveHitch-v0'" in line
    line = _one_line_error(bench(["perturbation", "--compare", str(tmp_path)]), capsys)
    assert "--against" in line
    line = _one_line_error(bench(["perturbation", "--compare", str(tmp_path), "--against", str(tmp_path / "b"),
                                  "--out", str(tmp_path / "c")]), capsys)
    assert "not a perturbation table" in line
    line = _one_line_error(bench(["perturbation", "--sweep", "--distances", "0.03"]), capsys)
    assert "exclude each other" in line
    line = _one_line_error(bench(["tie", "--voxel-min-fraction", "2"]), capsys)
    assert "voxel_min_fraction" in line


def test_genuine_bugs_still_propagate(monkeypatch):
    from benchmarks import tie

    def bug(*a, **k):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(tie, "run_episode", bug)
    with pytest.raises(ZeroDivisionError):
        bench(["tie"])


def test_demos_bad_arguments_are_usage_errors(capsys):
    from policies.scripted.cli import build_parser as demos_parser

    parse = demos_parser().parse_args
    for argv, said in ((["record", "--task", "OverhandKnot-v0", "--seeds=-1", "--out", "x.h5"], "non-negative"),
                       (["record", "--task", "OverhandKnot-v0", "--seeds", "5-2", "--out", "x.h5"], "ends before"),
                       (["record", "--task", "OverhandKnot-v0", "--seeds", "a", "--out", "x.h5"], "'a'"),
                       (["record", "--task", "Nope-v0", "--out", "x.h5"], "invalid choice"),
                       (["replay", OVERHAND, "--demo", "-1"], "must be >= 0, got -1"),
                       (["show", OVERHAND, "--every", "0"], ">= 1")):
        assert said in _usage_error(argv, capsys, parse)


def test_demos_bad_files_are_one_line_errors_with_status_2(tmp_path, capsys):
    truncated = tmp_path / "truncated.h5"
    truncated.write_bytes(Path(OVERHAND).read_bytes()[: Path(OVERHAND).stat().st_size // 2])
    line = _one_line_error(demos(["replay", str(truncated)]), capsys)
    assert str(truncated) in line and "corrupt or truncated" in line
    line = _one_line_error(demos(["replay", str(tmp_path / "none.h5")]), capsys)
    assert "no such demonstration file" in line
    line = _one_line_error(demos(["replay", OVERHAND, "--demo", "5"]), capsys)
    assert "no demonstration 5: the file holds 1" in line
    line = _one_line_error(demos(["show", OVERHAND, "--demo", "5"]), capsys)
    assert "no demonstration 5" in line
    line = _one_line_error(demos(["record", "--task", "OverhandKnot-v0", "--demonstrator", "nope_pkg:X",
                                  "--out", str(tmp_path / "x.h5")]), capsys)
    assert "no module 'nope_pkg'" in line
    assert not (tmp_path / "x.h5").exists()


# --- 7: a file must hold its task's data ------------------------------------------------------

def _copy(src, tmp_path, edit, name="edited.h5"):
    out = tmp_path / name
    shutil.copy(src, out)
    with h5py.File(out, "a") as f:
        edit(f)
    return out


def test_a_file_labelled_with_another_task_is_refused(tmp_path, capsys):
    # the clove hitch's data (a pole: longer states) labelled as the overhand's
    fake = _copy(shipped_demos("CloveHitch-v0"), tmp_path, lambda f: f.attrs.__setitem__("task_id", "OverhandKnot-v0"))
    env = gym.make("OverhandKnot-v0", obs_mode="state", disable_env_checker=True).unwrapped
    with pytest.raises(DemoFileError, match=r"edited\.h5: demo 0, segment 0 \('\w+'\): state vector of length "
                                            r"2719, but OverhandKnot-v0 has states of length 2713"):
        load_demos(fake, "OverhandKnot-v0", env=env)
    with pytest.raises(DemoFileError, match="state vector of length 2719"):
        replay(env, load_demos(fake), 0)
    line = _one_line_error(demos(["replay", str(fake)]), capsys)
    assert "demo 0, segment 0" in line and "2719" in line
    with pytest.raises(DemoFileError, match="not of 'FigureEightKnot-v0'"):
        check_library(load_demos(OVERHAND), task_id="FigureEightKnot-v0")
    env.close()


def test_a_file_of_an_unregistered_task_is_refused(tmp_path, capsys):
    fake = _copy(OVERHAND, tmp_path, lambda f: f.attrs.__setitem__("task_id", "Nope-v0"))
    line = _one_line_error(demos(["replay", str(fake)]), capsys)
    assert "'Nope-v0', which is not a registered task" in line and "OverhandKnot-v0" in line


def test_actions_outside_the_action_space_are_refused(tmp_path, capsys):
    def edit(f):
        a = f["demo_000/seg_01/actions"]
        data = a[()]
        data[4, 3] = 1.5
        a[...] = data

    bad = _copy(OVERHAND, tmp_path, edit)
    load_demos(bad)  # the file itself is well formed
    with pytest.raises(DemoFileError, match=r"demo 0, segment 1 \('\w+'\): 1 recorded action values outside the "
                                            r"action space \[-1, 1\], the first at step 4, joint 3: 1\.5"):
        load_demos(bad, "OverhandKnot-v0")
    line = _one_line_error(demos(["replay", str(bad)]), capsys)
    assert "outside the action space" in line


# --- what was valid still is ------------------------------------------------------------------

@pytest.mark.parametrize("task", sorted(DEMO_FILES))
def test_every_shipped_demonstration_fits_its_env(task):
    env = gym.make(task, obs_mode="state", obs_points=64, disable_env_checker=True).unwrapped
    lib = load_demos(shipped_demos(task), task, env=env)
    assert check_library(lib, env) is lib
    env.close()


def test_every_stored_run_still_reads():
    root = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
    runs = sorted(p.parent for p in root.rglob("trials.jsonl"))
    assert runs
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for folder in runs:
            rows = results_io.read_records(folder / "trials.jsonl", repair=False)
            assert rows and all("task" in r for r in rows), folder
            if (folder / "selection.json").exists():  # an lfd-bench select-demo run
                assert json.loads((folder / "selection.json").read_text())["rows"], folder
            elif rows[0]["task"] in ("ShirtFold-v0", "PlatePick-v0"):  # an lfd-bench shirt or plate run, with its table
                summary = json.loads((folder / "table.json").read_text())["summary"]
                assert sum(r["trials"] for r in summary.values()) == len(rows), folder
            else:
                perturbation.read_run(folder, "cells", "trials")
