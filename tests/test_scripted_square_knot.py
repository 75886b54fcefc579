"""The square knot task and its scripted demonstrator: the check, the segments, whole knots."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from test_topology import table_knot

import lfd_env  # noqa: F401  (registers the tasks)
import policies
from lfd_env.camera import CameraParams
from policies.scripted.overhand import S_END, TABLE_Z
from policies.scripted.square_knot import (
    CANDIDATES,
    END_CLEAR,
    PULL_DIR,
    SquareKnotDemonstrator,
    TailsLoop,
    end_grasp,
    knot_span,
    strand_over,
    tighten,
)

TASK = "SquareKnot-v0"
SMALL = CameraParams(160, 120)  # the demonstrator reads the rope state; a small camera is faster


@pytest.mark.parametrize("name, success", [("reef", True), ("granny", False), ("half", False)])
def test_only_a_reef_is_a_success_and_a_granny_is_reported_as_one(name, success):
    env = gym.make(TASK, obs_mode="state", camera=SMALL).unwrapped
    env.reset(seed=0)
    knot = table_knot(name)  # a flat diagram, m; put it on the table in front of the robot
    pts = knot - knot.mean(axis=0) + [0.6, 0.0, 0.0]
    pts[:, 2] = 0.66 + knot[:, 2] - knot[:, 2].min()
    base = env.physics.base_pose()
    world = pts @ base[:3, :3].T + base[:3, 3]
    env.physics.set_rope_vertices(world)
    mujoco.mj_forward(env.model, env.data)
    ev = env._evaluate()
    assert ev["success"] is success
    assert ev["knot_type"] == {"reef": "square", "granny": "granny", "half": "3_1"}[name]
    env.close()


def test_loads_through_policies_make_and_is_privileged():
    env = gym.make(TASK, obs_mode="state")
    pol = policies.make("policies.scripted.square_knot:SquareKnotDemonstrator", env)
    assert pol.privileged and len(pol.SEGMENTS) == 7 and pol.SEGMENTS[3] == "tighten"
    with pytest.raises(ValueError):
        SquareKnotDemonstrator(gym.make(TASK))


def test_a_straight_rope_is_refused_with_a_clear_error():
    rope = np.c_[np.linspace(0.3, 0.9, 64), np.zeros(64), np.full(64, 0.66)]
    with pytest.raises(ValueError, match="no crossing"):
        knot_span(rope)
    with pytest.raises(ValueError, match="no crossing"):
        TailsLoop(rope, (0.4, 0.6))


def _end_under_a_strand(gap: float) -> np.ndarray:
    """A rope along x on the table whose far part comes back over it, ``gap`` beside the end."""
    z = TABLE_Z + 0.006
    out = np.c_[np.linspace(0.5, 0.8, 16), np.zeros(16), np.full(16, z)]
    back = np.c_[np.linspace(0.8, 0.45, 18), np.full(18, gap), np.full(18, z + 0.014)]
    turn = np.array([[0.82, gap / 2, z + 0.01]])
    return np.vstack([out, turn, back])


def test_the_end_is_taken_clear_of_a_strand_lying_over_it():
    """A strand over other rope within the open pads of the end's grasp moves the grasp away from
    it; one farther away leaves the grasp at S_END."""
    near = _end_under_a_strand(0.018)
    assert strand_over(near, S_END) < END_CLEAR
    p, _ = end_grasp(near)
    assert p[1] < -0.005  # moved off the rope's line, away from the strand at y = +0.018
    assert np.linalg.norm(p[:2] - near[0, :2]) < 0.05  # still at the end
    far = _end_under_a_strand(0.04)
    assert strand_over(far, S_END) >= END_CLEAR
    p, _ = end_grasp(far)
    assert abs(p[1]) < 1e-9 and abs(p[0] - (0.5 + S_END)) < 1e-3
    flat = far.copy()
    flat[:, 2] = TABLE_Z + 0.006  # a strand on the table beside the end is not lying over it
    assert strand_over(flat, S_END) == np.inf


def test_a_back_drag_splits_the_pull_between_the_arms():
    """With ``back``, the right end goes ``pull - back`` and the left drags the pin ``back`` the
    other way; without it, the left stays put while the right pulls."""
    rope = _end_under_a_strand(0.04)
    rope = np.vstack([rope[:16], [[0.62, -0.03, TABLE_Z + 0.006]], rope[16:]])  # a zigzag: a crossing
    for back in (0.0, 0.2):
        kfs = tighten(rope, pull=0.55, back=back)
        pull = kfs[4]
        right_start = kfs[1].poses["right"][:3, 3]
        assert np.allclose(pull.poses["right"][:2, 3] - right_start[:2], (0.55 - back) * PULL_DIR[:2], atol=1e-9)
        if back:
            left_start = kfs[1].poses["left"][:3, 3]
            assert np.allclose(pull.poses["left"][:2, 3] - left_start[:2], -back * PULL_DIR[:2], atol=1e-9)
        else:
            assert "left" not in pull.poses


def _tie(seed, choose_by_rollout):
    env = gym.make(TASK, obs_mode="state", camera=SMALL).unwrapped
    obs, _ = env.reset(seed=seed)
    pol = SquareKnotDemonstrator(env, choose_by_rollout=choose_by_rollout)
    info: dict = {}
    kinds = []
    while True:
        a = pol.act(obs)
        if pol.done:
            break
        if pol.segment_started:
            kinds.append(info.get("knot_type"))
        obs, _, term, trunc, info = env.step(a)
        assert not trunc, info.get("physics_error")
        if term:
            break
    env.close()
    return info, pol, kinds


def test_ties_a_square_knot_open_loop():
    """Seed 0, the first setting: the overhand knot stands after three segments and the tightening;
    the last segment closes the second half knot, released."""
    info, pol, kinds = _tie(0, choose_by_rollout=False)
    assert kinds[3:5] == ["3_1", "3_1"], kinds  # the overhand knot before and after tightening
    assert info["is_success"] and info["knot_type"] == "square"
    assert pol.chosen == 0 and pol.rollouts == 0


def test_choosing_by_rollout_ties_a_layout_the_first_setting_does_not():
    """Seed 1: the first setting's rollout does not tie; the rollouts find a later setting that
    does, and the executed run ends as its rollout did."""
    info, pol, _ = _tie(1, choose_by_rollout=True)
    assert 0 < pol.chosen < len(CANDIDATES) and pol.rollouts == pol.chosen + 1
    assert info["is_success"] and info["knot_type"] == "square"
    assert pol.record_attrs() == {"candidate": pol.chosen, "rollouts": pol.rollouts}
