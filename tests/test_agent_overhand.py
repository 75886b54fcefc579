"""The paper's agent on the shipped overhand demonstration (issue 8's acceptance, short form)."""

import pytest

from benchmarks.tie import run_episode, shipped_demos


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
    import gymnasium as gym
    import mujoco
    import numpy as np

    from lfd_env.demos import load_demos
    from policies.lfd import TrajectoryTransferAgent

    lib = load_demos(demos, "OverhandKnot-v0")
    env = gym.make("OverhandKnot-v0", disable_env_checker=True).unwrapped
    env.reset(seed=0, options={"state": lib.demos[0].segments[0].state})
    th = np.deg2rad(20.0)
    R = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
    r = env.physics.rope_vertices("world")
    c = r.mean(axis=0)
    env.physics.set_rope_vertices((r - c) @ R.T + c + np.array([0.0, 0.10, 0.0]))
    mujoco.mj_forward(env.model, env.data)
    env._settle(0.3)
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
