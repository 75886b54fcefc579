"""``lfd-bench evaluate`` and ``leaderboard``: a policy from outside the package, on stored start
states, the same results for any worker count, failures named, cells not run shown as not run."""

import json
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest

import lfd_env  # noqa: F401
from benchmarks import evalset, leaderboard
from benchmarks.cli import main as bench
from benchmarks.perturbation import trial_seed
from lfd_env import evalsets

TASK = "OverhandKnot-v0"

POLICY_MODULE = '''
import numpy as np


class HoldStill:
    """Sends the middle of the action space (a policy outside lfd-env, for the test)."""

    def __init__(self, env, gain=0.0):
        self.space = env.action_space
        self.gain = gain

    def reset(self, seed=None):
        self.rng = np.random.default_rng(seed)

    def act(self, observation):
        assert observation["points"].shape[1] == 3
        return (self.gain * self.rng.uniform(-1, 1, self.space.shape)).astype(np.float32)


class Broken(HoldStill):
    def act(self, observation):
        raise RuntimeError("no idea what to do")


class NaNs(HoldStill):
    def act(self, observation):
        return np.full(self.space.shape, np.nan, dtype=np.float32)
'''


@pytest.fixture(scope="module")
def sets_dir(tmp_path_factory):
    """Two small sets of the task: three and two of its own layouts."""
    d = tmp_path_factory.mktemp("evalsets")
    env = gym.make(TASK, disable_env_checker=True).unwrapped
    for name, seeds in (("mini", [11, 12, 13]), ("other", [21, 22])):
        states = []
        for s in seeds:
            env.reset(seed=s)
            states.append(env.get_state())
        evalsets.save(d / f"{TASK}.h5", evalsets.EvalSet(TASK, name, np.array(states), np.array(seeds),
                                                          {"perturb": np.zeros(len(seeds))}, {"command": "test"}))
    return d


@pytest.fixture
def outside_policy(tmp_path, monkeypatch):
    (tmp_path / "outside_policy.py").write_text(textwrap.dedent(POLICY_MODULE))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path) + ":" + ":".join(sys.path))  # for worker processes
    return "outside_policy"


def _episodes(folder):
    rows = [json.loads(x) for x in (folder / "episodes.jsonl").read_text().splitlines()]
    return sorted(({k: v for k, v in r.items() if k not in ("seconds",)} for r in rows),
                  key=lambda r: (r["set"], r["index"]))


def test_an_outside_policy_is_evaluated_and_ranked(sets_dir, outside_policy, tmp_path):
    out1, out2 = tmp_path / "one", tmp_path / "two"
    common = ["evaluate", "--tasks", TASK, "--evalsets", str(sets_dir), "--max-steps", "3"]
    assert bench([*common, "--policy", f"{outside_policy}:HoldStill", "--policy-kwargs", '{"gain": 0.5}',
                  "--label", "jitter", "--sets", "mini,other", "--out", str(out1)]) == 0
    summary = json.loads((out1 / "summary.json").read_text())
    cell = {c["set"]: c for c in summary["cells"]}
    assert cell["mini"]["episodes"] == 3 and cell["mini"]["successes"] == 0
    assert cell["mini"]["failures"] == {"step_limit": 3}
    assert "| OverhandKnot-v0 | mini | 0/3 |" in (out1 / "summary.md").read_text()
    # the same episodes with two workers: the same results
    assert bench([*common, "--policy", f"{outside_policy}:HoldStill", "--policy-kwargs", '{"gain": 0.5}',
                  "--label", "jitter", "--sets", "mini,other", "--out", str(out2), "--workers", "2"]) == 0
    assert _episodes(out1) == _episodes(out2)
    # a second policy on one set only: its other cell is "not run"
    out3 = tmp_path / "three"
    assert bench([*common, "--policy", "random", "--sets", "mini", "--out", str(out3), "--episodes", "2"]) == 0
    board = tmp_path / "board"
    assert bench(["leaderboard", str(out1), str(out3), "--out", str(board)]) == 0
    md = (board / "leaderboard.md").read_text()
    row = next(x for x in md.splitlines() if x.startswith("| random"))
    assert "not run" in row and "0/2 (0-66 %) of 3, capped at 3 steps" in row
    assert (board / "leaderboard.png").stat().st_size > 0
    # a folder's episodes re-run and compared
    rows = leaderboard.verify(out1, 2)
    assert len(rows) == 2 and all(r["match"] for r in rows)


def test_policy_failures_are_named_per_episode(sets_dir, outside_policy, tmp_path):
    for cls, cause, text in (("Broken", "policy_error", "no idea what to do"), ("NaNs", "bad_action", "NaN")):
        out = tmp_path / cls
        assert bench(["evaluate", "--tasks", TASK, "--evalsets", str(sets_dir), "--max-steps", "3", "--sets", "other",
                      "--policy", f"{outside_policy}:{cls}", "--out", str(out)]) == 0
        eps = _episodes(out)
        assert [e["failure"] for e in eps] == [cause, cause]
        assert text in eps[0]["error"]


def test_bad_policies_and_sets_are_refused_before_running(sets_dir, outside_policy, tmp_path, capsys):
    common = ["evaluate", "--tasks", TASK, "--evalsets", str(sets_dir), "--sets", "mini", "--out", str(tmp_path / "x")]
    for policy, kwargs, match in (("nope", "{}", "unknown policy"), (f"{outside_policy}:Missing", "{}", "no attribute"),
                                  (f"{outside_policy}:HoldStill", '{"speed": 1}', "cannot be made")):
        assert bench([*common, "--policy", policy, "--policy-kwargs", kwargs]) == 2
        assert match in capsys.readouterr().err
    assert bench(["evaluate", "--tasks", TASK, "--evalsets", str(sets_dir), "--sets", "table9", "--policy", "random",
                  "--out", str(tmp_path / "y")]) == 2
    assert "no evaluation set 'table9'; it has ['mini', 'other']" in capsys.readouterr().err


def test_evalset_files_are_checked(sets_dir, tmp_path):
    with pytest.raises(evalsets.EvalSetError, match="not 'CloveHitch-v0'"):
        evalsets.load("CloveHitch-v0", "mini", sets_dir / f"{TASK}.h5")
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"not hdf5")
    with pytest.raises(evalsets.EvalSetError, match="cannot read"):
        evalsets.load(TASK, "mini", bad)
    with pytest.raises(evalsets.EvalSetError, match="NaN"):
        evalsets.EvalSet(TASK, "x", np.full((2, 3), np.nan), np.array([1, 2]))
    assert evalsets.names(TASK, sets_dir / f"{TASK}.h5") == ["mini", "other"]


def test_table1_sets_are_the_states_table1_trials_start_from(monkeypatch):
    """The recipe's seeds are Table 1's trial seeds, and a state is what reset with that seed and
    the perturbation leaves (two states of the 3 cm recipe, to keep the test short)."""
    r = evalset.RECIPES["table1-3cm"]
    assert [s for s, _ in evalset.draws(TASK, r)] == [trial_seed(0, TASK, 0.03, i) for i in range(20)]
    monkeypatch.setitem(evalset.RECIPES, "table1-3cm", evalset.Recipe((0.03,), 2, 0))
    es = evalset.make_set(TASK, "table1-3cm")
    assert len(es) == 2 and es.labels["perturb"].tolist() == [0.03, 0.03]
    from benchmarks.tie import shipped_demos
    from lfd_env.demos import load_demos

    lib = load_demos(shipped_demos(TASK), TASK)
    env = gym.make(TASK, disable_env_checker=True).unwrapped
    env.reset(seed=int(es.seeds[1]), options={"state": lib.demos[0].segments[0].state,
                                              "perturb": {"distance": 0.03, "points": 5}})
    assert np.array_equal(env.get_state(), es.states[1])
    test = evalset.draws(TASK, evalset.RECIPES["test"])
    assert len(test) == 50 and all(0 <= d <= 0.15 for _, d in test) and len({d for _, d in test}) == 50


def test_the_documented_example_policy_runs(sets_dir, tmp_path, monkeypatch):
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "policies.md").read_text()
    blocks = [b.split("```", 1)[0] for b in doc.split("```python\n")[1:]]
    example = next(b for b in blocks if "class HoldStill" in b)
    assert len([x for x in example.splitlines() if x.strip()]) <= 10
    (tmp_path / "my_policies.py").write_text(example)
    monkeypatch.syspath_prepend(str(tmp_path))
    out = tmp_path / "run"
    assert bench(["evaluate", "--policy", "my_policies:HoldStill", "--tasks", TASK, "--sets", "other",
                  "--evalsets", str(sets_dir), "--max-steps", "2", "--out", str(out)]) == 0
    assert [e["failure"] for e in _episodes(out)] == ["step_limit", "step_limit"]


@pytest.mark.parametrize("task", ["OverhandKnot-v0", "FigureEightKnot-v0", "DoubleOverhandKnot-v0", "SquareKnot-v0",
                                  "CloveHitch-v0"])
def test_the_shipped_sets(task):
    """Every knot ships table1-3cm and table1-10cm (Table 1's 20 trial seeds each, states of the
    task), sweep (5 at each distance) and test (50 at 0-15 cm, the recipe's seeds)."""
    env = gym.make(task, disable_env_checker=True).unwrapped
    for name, d in (("table1-3cm", 0.03), ("table1-10cm", 0.10)):
        es = evalsets.load(task, name)
        assert len(es) == 20 and es.states.shape[1] == env.state_size()
        assert es.seeds.tolist() == [trial_seed(0, task, d, i) for i in range(20)]
        assert np.allclose(es.labels["perturb"], d)
        env.set_state(es.states[0])  # a state of this task
    sweep = evalsets.load(task, "sweep")
    assert sorted(set(np.round(sweep.labels["perturb"], 4))) == list(evalset.SWEEP_DISTANCES) and len(sweep) == 30
    test = evalsets.load(task, "test")
    assert len(test) == 50 and 0 <= test.labels["perturb"].min() and test.labels["perturb"].max() <= 0.15
    assert [s for s, _ in evalset.draws(task, evalset.RECIPES["test"])] == test.seeds.tolist()
