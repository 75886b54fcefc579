"""The scripted clove-hitch demonstrator: the bight segment and a whole hitch."""

import gymnasium as gym
import numpy as np
import pytest
from segments import run_segments

import lfd_env  # noqa: F401  (registers the tasks)
import policies
from lfd_env.camera import CameraParams
from policies.scripted.clove_hitch import BIGHT_CLEAR, BIGHT_PULL, CloveHitchDemonstrator, bight
from policies.scripted.pole_wrap import winding_turns

TASK = "CloveHitch-v0"
SMALL = CameraParams(160, 120)  # the demonstrator reads the rope state; a small camera is faster


def test_loads_through_policies_make_and_is_privileged():
    env = gym.make(TASK, obs_mode="state")
    pol = policies.make("policies.scripted.clove_hitch:CloveHitchDemonstrator", env)
    assert pol.privileged and pol.SEGMENTS == ("bight", "wrap_left", "wrap_right", "cover")
    with pytest.raises(ValueError):
        CloveHitchDemonstrator(gym.make(TASK))


def test_bight_pick_keeps_clear_of_the_pole_when_the_rope_lies_close():
    axis = np.array([0.64, 0.0])
    y = np.linspace(-0.6, 0.6, 64)  # vertex 0 is the right end
    rope = np.column_stack([np.full(64, 0.605), y, np.full(64, 0.655)])  # 3.5 cm from the pole's axis
    pick_xy = bight(rope, axis)[1].poses["right"][:2, 3]  # the grasp keyframe
    assert np.linalg.norm(pick_xy - axis) >= BIGHT_CLEAR - 0.005
    assert pick_xy[1] < -0.065  # farther right than the usual 6 cm from the middle: 6 cm is too near
    drag_xy = bight(rope, axis)[4].poses["right"][:2, 3]
    assert np.linalg.norm(drag_xy - axis) == pytest.approx(np.linalg.norm(pick_xy - axis) + BIGHT_PULL, abs=0.01)


def test_ties_a_clove_hitch_round_the_pole():
    """One seeded layout (the closing note of issue 7 reports 20): the bight pulled out, both
    turns wound the same way round the pole, the hitch recognised and nothing held."""
    env = gym.make(TASK, obs_mode="state", camera=SMALL, obs_points=128).unwrapped
    obs, _ = env.reset(seed=3)
    pol = CloveHitchDemonstrator(env)
    rope0 = obs["rope"].astype(float)
    ax = np.asarray(env.pole.base[:2])
    obs, info = run_segments(env, pol, obs, segments=1)
    mid = len(rope0) // 2
    assert np.linalg.norm(obs["rope"][mid - 3, :2] - ax) > np.linalg.norm(rope0[mid - 3, :2] - ax) + 0.08
    obs, info = run_segments(env, pol, obs, segments=len(pol.SEGMENTS))
    hold = env.controller.normalise(env.controller.target).astype(np.float32)
    for _ in range(15):
        obs, _, _, _, info = env.step(hold)
    rope = obs["rope"].astype(float)
    assert winding_turns(rope, ax, 0, mid) < -0.8 and winding_turns(rope, ax, mid, len(rope) - 1) < -0.8
    assert info["clove_hitch"] and info["is_success"], info
    assert info["holding"] == {"left": None, "right": None}
    env.close()
