"""The paper's agent on the shipped overhand demonstration (issue 8's acceptance, short form)."""

import gymnasium as gym
import pytest
from rigid import move_rope_rigidly

import lfd_env  # noqa: F401  (registers the tasks)
from benchmarks.tie import run_episode, shipped_demos
from lfd_env.demos import load_demos
from policies.lfd import TrajectoryTransferAgent


@pytest.fixture(scope="module")
def demos():
    return shipped_demos("OverhandKnot-v0")


def test_ties_the_knot_from_the_demonstration_start(demos):
    res = run_episode("OverhandKnot-v0", demos, seed=0, perturb=0.0)
    assert res["success"], (res["knot_type"], res["decisions"])


def test_ties_the_knot_from_a_3cm_perturbation(demos):
    # A regression check on one seed; the success rate over seeds is what lfd-bench perturbation measures.
    res = run_episode("OverhandKnot-v0", demos, seed=0, perturb=0.03)
    assert res["success"], (res["knot_type"], res["decisions"])


def test_ties_the_knot_from_a_rigidly_moved_start(demos):
    """The demonstration's start turned 20 degrees about the vertical and moved 10 cm along the table.

    (The issue asks for 30 degrees: the 1.2 m rope turned 30 degrees leaves the table's front edge.)
    """
    lib = load_demos(demos, "OverhandKnot-v0")
    env = gym.make("OverhandKnot-v0", disable_env_checker=True).unwrapped
    env.reset(seed=0, options={"state": lib.demos[0].segments[0].state})
    move_rope_rigidly(env, 20.0, (0.0, 0.10, 0.0))
    assert env.physics.rope_vertices()[:, 2].min() > 0.6  # still on the table
    obs = env._observation()
    agent = TrajectoryTransferAgent(env, lib)
    info = {}
    while True:
        action = agent.act(obs)
        if agent.done:
            break
        obs, _, terminated, truncated, info = env.step(action)
        assert not truncated, info.get("physics_error")
    assert info["is_success"], (info["knot_type"], agent.decisions())
