"""The scripted figure-eight demonstrator: the twist segment and whole knots."""

import gymnasium as gym
import numpy as np
import pytest
from segments import run_segments

import lfd_env  # noqa: F401  (registers the tasks)
import policies
from lfd_env.camera import CameraParams
from policies.scripted.figure_eight import FigureEightDemonstrator, turned_pose
from policies.scripted.rope_features import crossings

TASK = "FigureEightKnot-v0"
SMALL = CameraParams(160, 120)  # the demonstrator reads the rope state; a small camera is faster


def test_turned_pose_turns_the_pads_about_the_vertical():
    T0 = turned_pose(np.array([0.5, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    T1 = turned_pose(np.array([0.5, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), np.pi / 2, 0.1)
    assert np.allclose(T0[:3, 0], [0, 0, -1]) and np.allclose(T1[:3, 0], [0, 0, -1])  # pointing down
    assert np.allclose(T0[:3, 1], [1, 0, 0]) and np.allclose(T1[:3, 1], [0, 1, 0])  # pads turned
    assert np.isclose(T1[2, 3] - T0[2, 3], 0.1)


def test_loads_through_policies_make_and_is_privileged():
    env = gym.make(TASK, obs_mode="state")
    pol = policies.make("policies.scripted.figure_eight:FigureEightDemonstrator", env)
    assert pol.privileged and pol.SEGMENTS == ("loop", "twist", "place_end", "cover")
    with pytest.raises(ValueError):
        FigureEightDemonstrator(gym.make(TASK))


def test_twist_adds_a_crossing_with_the_standing_side_on_top():
    env = gym.make(TASK, obs_mode="state", camera=SMALL).unwrapped
    obs, _ = env.reset(seed=0)
    pol = FigureEightDemonstrator(env)
    obs, info = run_segments(env, pol, obs, segments=2)
    cs = crossings(env.physics.rope_vertices())
    # along the rope from the tail's end: the loop's crossing (tail over), then the twist's
    # (the strand nearer the tail's end under)
    assert [c.lo_over for c in cs] == [True, False], [(c.s_lo, c.s_hi, c.lo_over) for c in cs]
    assert info["knot_type"] == "unknot" and info["holding"] == {"left": None, "right": None}


def test_ties_the_knot_from_most_varied_layouts():
    """Three seeded layouts (the closing note of issue 7 reports 20): at least two tied, released."""
    tied = []
    for seed in (1, 3, 4):
        env = gym.make(TASK, obs_mode="state", camera=SMALL).unwrapped
        obs, _ = env.reset(seed=seed)
        pol = FigureEightDemonstrator(env)
        obs, info = run_segments(env, pol, obs, segments=len(pol.SEGMENTS))
        tied.append(bool(info.get("is_success")) and info["knot_type"] == "4_1")
    assert sum(tied) >= 2, tied
