"""The privileged diagnostic agent: its warp comes from the rope's true vertex correspondences."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import lfd_env  # noqa: F401
from benchmarks.agent_input import agent_input, describe_input
from benchmarks.tie import shipped_demos
from lfd_env.demos import load_demos
from policies.lfd.true_correspondence import TrueCorrespondenceAgent


@pytest.fixture(scope="module")
def setup():
    env = gym.make("OverhandKnot-v0", disable_env_checker=True).unwrapped
    lib = load_demos(shipped_demos("OverhandKnot-v0"))
    agent = TrueCorrespondenceAgent(env, lib)
    yield env, lib, agent
    env.close()


def _tool_points(seg):
    return seg.tool_poses[:, :, :3, 3].reshape(-1, 3)


def test_on_the_demonstrations_own_state_the_warp_is_the_identity(setup):
    env, lib, agent = setup
    seg = lib.demos[0].segments[1]
    env.reset(seed=0, options={"state": seg.state})
    f = agent._register(seg, np.zeros((0, 3)))
    p = _tool_points(seg)
    assert np.abs(f(p) - p).max() < 1e-6


def test_a_moved_rope_moves_the_warp_with_it(setup):
    env, lib, agent = setup
    seg = lib.demos[0].segments[0]
    env.reset(seed=0, options={"state": seg.state})
    before = env.physics.rope_vertices("base")
    env.physics.set_rope_vertices(env.physics.rope_vertices("world") + np.array([0.04, -0.03, 0.0]))
    mujoco.mj_forward(env.model, env.data)
    shift = env.physics.rope_vertices("base") - before
    assert np.allclose(shift, shift[0], atol=1e-9) and np.linalg.norm(shift[0]) > 0.04
    f = agent._register(seg, np.zeros((0, 3)))
    p = _tool_points(seg)
    assert np.abs(f(p) - (p + shift[0])).max() < 1e-4  # a translation of the rope is a translation of f


def test_it_is_labelled_a_privileged_diagnostic():
    assert TrueCorrespondenceAgent.privileged
    assert "privileged" in describe_input(agent_input(policy="true_correspondence"))
