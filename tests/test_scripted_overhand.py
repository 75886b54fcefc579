"""The scripted overhand demonstrator: rope features, the loop segment and whole knots."""

import gymnasium as gym
import numpy as np
import pytest
from segments import run_segments

import lfd_env  # noqa: F401  (registers the tasks)
import policies
from policies.scripted.overhand import Loop, OverhandDemonstrator
from policies.scripted.rope_features import crossings, polygon_contains


def test_crossings_and_polygon():
    t = np.linspace(0, 2 * np.pi, 80)
    # a loop: circle of radius 0.05 whose ends overshoot and cross, the first strand above
    rope = np.stack([np.linspace(-0.1, 0.1, 80) + 0.05 * np.sin(t), 0.05 * np.cos(t), 0.01 * np.cos(t / 2)], axis=1)
    cs = crossings(rope)
    assert len(cs) == 1
    assert cs[0].s_lo < cs[0].s_hi and cs[0].lo_over
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert polygon_contains(square, np.array([[0.5, 0.5], [1.5, 0.5]])).tolist() == [True, False]


def test_loads_through_policies_make_and_is_privileged():
    env = gym.make("OverhandKnot-v0", obs_mode="state")
    pol = policies.make("policies.scripted.overhand:OverhandDemonstrator", env)
    assert pol.privileged and pol.SEGMENTS == ("loop", "place_end", "cover")
    with pytest.raises(ValueError):
        OverhandDemonstrator(gym.make("OverhandKnot-v0"))


@pytest.mark.parametrize("seed", [0, 7])
def test_loop_segment_makes_one_crossing_tail_over(seed):
    env = gym.make("OverhandKnot-v0", obs_mode="state").unwrapped
    obs, _ = env.reset(seed=seed)
    pol = OverhandDemonstrator(env)
    obs, info = run_segments(env, pol, obs, segments=1)
    rope = env.physics.rope_vertices()
    cs = crossings(rope)
    assert len(cs) == 1, [(c.s_lo, c.s_hi) for c in cs]
    assert cs[0].lo_over  # the tail side lies over the standing part
    loop = Loop(rope)
    assert loop.c.s_lo > 0.35  # enough tail left to tie with (m)
    assert info["holding"] == {"left": None, "right": None}


def test_ties_the_knot_from_most_varied_layouts():
    """Three seeded layouts (the closing note of issue 6 reports 20): at least two tied, released."""
    tied = []
    for seed in (2, 3, 4):
        env = gym.make("OverhandKnot-v0", obs_mode="state").unwrapped
        obs, _ = env.reset(seed=seed)
        pol = OverhandDemonstrator(env)
        obs, info = run_segments(env, pol, obs, segments=len(pol.SEGMENTS))
        tied.append(bool(info.get("is_success")))
    assert sum(tied) >= 2, tied
