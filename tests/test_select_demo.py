"""``lfd-bench select-demo``: the choice among candidate demonstrations follows the validation trials."""


import pytest

from benchmarks import select_demo
from benchmarks.cli import main as bench
from benchmarks.tie import shipped_demos
from lfd_env.demos import load_demos, save_demos

TASK = "OverhandKnot-v0"


@pytest.fixture
def candidates(tmp_path):
    """Three candidates: the shipped demonstration three times, with made-up layout seeds."""
    lib = load_demos(shipped_demos(TASK), TASK)
    demos = []
    for seed in (7, 8, 9):
        d = load_demos(shipped_demos(TASK), TASK).demos[0]
        d.attrs = {**d.attrs, "seed": seed}
        demos.append(d)
    return save_demos(tmp_path / "cands.h5", TASK, demos, lib.attrs)


def _trial(c, d, i, success, failure=None):
    return {"candidate": c, "perturb": d, "trial": i, "success": success,
            "failure": None if success else (failure or "wrong_or_no_knot")}


def _summary(candidates, tmp_path, done):
    folders = select_demo.candidate_files(candidates, TASK, tmp_path / "c")
    return select_demo.summarise(TASK, candidates, folders, done, [0.03], 3, 2000, [0.1, 0.1, 0.1])


def test_the_candidate_that_ties_most_is_chosen_among_those_that_tie_unperturbed(candidates, tmp_path):
    done = {(0, 0.0, 0): _trial(0, 0.0, 0, False),  # out: fails unperturbed
            (1, 0.0, 0): _trial(1, 0.0, 0, True), (2, 0.0, 0): _trial(2, 0.0, 0, True)}
    for i in range(3):
        done[(1, 0.03, i)] = _trial(1, 0.03, i, i == 0)
        done[(2, 0.03, i)] = _trial(2, 0.03, i, i < 2)
    s = _summary(candidates, tmp_path, done)
    assert s["chosen"] == 2
    rows = {r["candidate"]: r for r in s["rows"]}
    assert rows[0]["score"] is None and rows[0]["unperturbed_failure"] == "wrong_or_no_knot"
    assert rows[1]["cells"]["0.03"] == [1, 3] and rows[2]["cells"]["0.03"] == [2, 3]
    assert [r["layout_seed"] for r in s["rows"]] == [7, 8, 9]


def test_equal_ties_go_to_fewer_trajopt_failures_then_the_earlier_candidate(candidates, tmp_path):
    done = {(c, 0.0, 0): _trial(c, 0.0, 0, True) for c in range(3)}
    for c in range(3):
        for i in range(3):
            fail = "trajopt_failure" if (c == 0 and i == 2) else None
            done[(c, 0.03, i)] = _trial(c, 0.03, i, i == 0, fail)
    assert _summary(candidates, tmp_path, done)["chosen"] == 1


def test_nothing_is_chosen_when_no_candidate_ties_unperturbed(candidates, tmp_path):
    done = {(c, 0.0, 0): _trial(c, 0.0, 0, False) for c in range(3)}
    s = _summary(candidates, tmp_path, done)
    assert s["chosen"] is None
    with pytest.raises(ValueError, match="none tied unperturbed"):
        select_demo.write_chosen(s, tmp_path / "chosen.h5")


def test_the_chosen_demonstration_is_written_with_its_selection(candidates, tmp_path):
    done = {(c, 0.0, 0): _trial(c, 0.0, 0, c == 1) for c in range(3)}
    done.update({(1, 0.03, i): _trial(1, 0.03, i, True) for i in range(3)})
    s = _summary(candidates, tmp_path, done)
    select_demo.write_tables(s | {"input": {}}, tmp_path)
    assert "| 1 | 8 | tied | 3/3 |" in (tmp_path / "selection.md").read_text()
    path = select_demo.write_chosen(s, tmp_path / "chosen.h5")
    lib = load_demos(path, TASK)
    assert len(lib.demos) == 1 and lib.demos[0].attrs["seed"] == 8
    sel = lib.attrs["selection"]
    assert sel["chosen"] == 1 and sel["base_seed"] == 2000
    assert "candidate" not in lib.attrs


def test_largest_joint_step_is_measured_per_candidate(candidates):
    steps = select_demo.largest_joint_step(candidates, TASK)
    assert len(steps) == 3 and steps[0] == steps[1] == steps[2] > 0


def test_table_1_seeds_and_unperturbed_stage_2_distances_are_refused(candidates, tmp_path, capsys):
    rc = bench(["select-demo", "--task", TASK, "--candidates", str(candidates), "--out", str(tmp_path / "o"),
                "--seed", "0"])
    assert rc == 2 and "Table 1's base seed" in capsys.readouterr().err
    with pytest.raises(ValueError, match="perturbed ones"):
        select_demo.run(TASK, candidates, [0.0, 0.03], 1, 2000, 1, tmp_path / "o2")
