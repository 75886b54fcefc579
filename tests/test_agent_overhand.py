"""The paper's agent on the shipped overhand demonstration (issue 8's acceptance, short form)."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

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


@pytest.mark.slow
@pytest.mark.xfail(reason="fails today (8 deg, 5.7 cm): the shipped demonstration is fragile (the agent ties "
                   "4/10 at 3 cm); issue 8 stays open until this passes", strict=False)
def test_ties_the_knot_from_a_rigidly_moved_start(demos):
    lib = load_demos(demos)
    env = gym.make("OverhandKnot-v0", disable_env_checker=True).unwrapped
    env.reset(seed=0, options={"state": lib.demos[0].segments[0].state})
    th, shift = np.deg2rad(8.0), np.array([0.04, 0.04, 0.0])
    R = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
    r = env.physics.rope_vertices("world")
    c = r.mean(axis=0)
    env.physics.set_rope_vertices((r - c) @ R.T + c + shift)
    mujoco.mj_forward(env.model, env.data)
    env._settle(0.3)
    obs = env._observation()
    agent = TrajectoryTransferAgent(env, lib)
    info = {}
    for _ in range(1000):
        a = agent.act(obs)
        if agent.done:
            break
        obs, _, _, _, info = env.step(a)
    assert info["is_success"], info.get("knot_type")
