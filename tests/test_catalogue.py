"""The task catalogue: one declaration per task beside its class, read by every tool."""

import subprocess
import sys

import gymnasium as gym
import pytest

import lfd_env
from benchmarks.perturbation import PAPER_TABLE
from benchmarks.tie import DEMO_FILES, shipped_demos
from lfd_env import catalogue
from policies.scripted import demonstrators


def test_every_declared_task_is_registered_in_order_with_its_limit():
    ids = catalogue.ids()
    assert ids == lfd_env.registered_tasks() == ["OverhandKnot-v0", "FigureEightKnot-v0", "DoubleOverhandKnot-v0",
                                                 "SquareKnot-v0", "CloveHitch-v0", "ShirtFold-v0", "PlatePick-v0"]
    for s in catalogue.specs():
        reg = gym.spec(s.id)
        assert reg.entry_point == s.entry_point and reg.max_episode_steps == s.max_episode_steps
        module, cls = s.entry_point.split(":")
        assert getattr(__import__(module, fromlist=[cls]), cls).TASK is s


def test_tools_read_the_catalogue():
    assert list(PAPER_TABLE) == catalogue.ids("table1")
    assert PAPER_TABLE["OverhandKnot-v0"] == {0.03: 5, 0.10: 4}
    assert DEMO_FILES == {s.id: s.demos for s in catalogue.specs() if s.demos}
    for t in DEMO_FILES:
        assert shipped_demos(t).exists()
    found = demonstrators()
    assert list(found) == [t for t in catalogue.ids() if t in found] and set(DEMO_FILES) <= set(found)
    import policies

    assert all(getattr(policies.load_class(s), "privileged", False) for s in found.values())


def test_a_second_class_for_an_id_and_an_unknown_id_are_refused():
    spec = catalogue.spec("OverhandKnot-v0")
    with pytest.raises(ValueError, match="declared by"):
        catalogue.task(spec)(type("Impostor", (), {}))
    with pytest.raises(ValueError, match="unknown task 'Nope-v0'; known: OverhandKnot-v0"):
        catalogue.spec("Nope-v0")


def test_the_world_imports_no_policy():
    code = "import sys, lfd_env, gymnasium as gym; gym.make('OverhandKnot-v0'); print(any(m.split('.')[0] in ('policies', 'benchmarks') for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
