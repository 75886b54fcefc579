"""The dense reward (reward_mode="dense", lfd_env.rewards): it rises along the shipped demonstration."""

import gymnasium as gym
import numpy as np
import pytest

import lfd_env  # noqa: F401
from lfd_env import rewards
from lfd_env.demos import load_demos
from lfd_env.paths import asset_path


def test_progress_potential_is_k_plus_one_at_segment_k_end_and_small_far_away():
    rng = np.random.default_rng(0)
    targets = rng.normal(size=(3, 10, 3))
    p = rewards.DemoProgress(targets)
    assert [p.potential(t) for t in targets] == pytest.approx([1, 2, 3])
    assert p.potential(targets[0] + 1.0) < 1e-6
    with pytest.raises(ValueError, match="rope must be"):
        p.potential(np.zeros((9, 3)))
    with pytest.raises(ValueError, match="NaN"):
        rewards.DemoProgress(np.full((1, 2, 3), np.nan))


def test_approach_potential_is_the_nearest_gap_unless_holding():
    rope = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    tools = np.array([[0.0, 0.3, 0], [1.0, 0.0, 0.2]])
    assert rewards.approach_potential(tools, rope, holding=False) == pytest.approx(-0.2)
    assert rewards.approach_potential(tools, rope, holding=True) == 0.0


def test_dense_reward_rises_along_the_shipped_demonstration():
    env = gym.make("OverhandKnot-v0", reward_mode="dense", obs_mode="state", disable_env_checker=True).unwrapped
    demo = load_demos(asset_path("demos", "overhand.h5")).demos[0]
    env.reset(seed=0, options={"state": demo.segments[0].state})
    phi0 = env._potentials[0]
    total, at_ends = 0.0, []
    for seg in demo.segments:
        for a in seg.actions:
            _, r, term, trunc, info = env.step(a)
            total += r
            assert np.isfinite(r) and not trunc
        at_ends.append(env._potentials[0])
    assert info["is_success"] and term
    assert np.all(np.diff([phi0, *at_ends]) > 0)  # every segment moves the rope on along the demonstration
    assert at_ends[-1] > len(demo.segments) - 0.5  # the end: about as the demonstration's end
    assert total > rewards.SUCCESS_BONUS + len(demo.segments) - 1
    env.close()


def test_dense_needs_a_rope_task_with_a_demonstration_and_bad_modes_are_named():
    with pytest.raises(ValueError, match="reward_mode"):
        gym.make("OverhandKnot-v0", reward_mode="shaped", disable_env_checker=True)
    sparse = gym.make("OverhandKnot-v0", disable_env_checker=True).unwrapped
    sparse.reset(seed=0)
    _, r, *_ = sparse.step(sparse.hold_action())
    assert r == 0.0
    sparse.close()
