"""The pole wrap (a building block of the clove hitch): one turn round the pole, pulled taut."""

import numpy as np
import pytest

import lfd_env  # noqa: F401  (sets up rendering before mujoco renders)
from lfd_env.camera import CameraParams
from lfd_env.tasks.clove import CloveHitchEnv
from policies.scripted.base import READY, ScriptedDemonstrator
from policies.scripted.motion import Keyframe
from policies.scripted.pole_wrap import WrapParams, winding_turns, wrap_round_pole
from policies.scripted.rope_features import arc_lengths, crossings

LEFT_WRAP = WrapParams(theta_start=np.pi / 2, theta_end=-np.pi, out_theta=2.4)


class LeftWrap(ScriptedDemonstrator):
    """The left gripper winds the rope's left end clockwise (seen from above) once round the pole."""

    SEGMENTS = ("wrap_left",)

    def keyframes(self, k, rope):
        ax = np.asarray(self.env.pole.base[:2])
        s = arc_lengths(rope)[-1] - LEFT_WRAP.grip_from_end
        return [*wrap_round_pole("left", rope, s, ax, LEFT_WRAP), Keyframe(dict(READY), {}, 1.0)]


def test_winding_turns_counts_signed_turns_round_an_axis():
    t = np.linspace(0.0, 2.5 * np.pi, 200)
    helix = np.column_stack([0.3 + 0.05 * np.cos(t), 0.1 + 0.05 * np.sin(t), np.zeros_like(t)])
    assert winding_turns(helix, (0.3, 0.1), 0, 199) == pytest.approx(1.25, abs=1e-6)
    assert winding_turns(helix[::-1], (0.3, 0.1), 0, 199) == pytest.approx(-1.25, abs=1e-6)
    assert abs(winding_turns(helix, (0.5, 0.1), 0, 199)) < 0.5  # an axis outside the circle


def test_wrap_needs_two_spiral_keyframes():
    rope = np.column_stack([np.zeros(10), np.linspace(-0.3, 0.3, 10), np.full(10, 0.655)])
    with pytest.raises(ValueError, match="at least 2"):
        wrap_round_pole("left", rope, 0.5, (0.64, 0.0), WrapParams(0.0, -1.0, 2.0, keyframes=1))


@pytest.mark.parametrize("seed", [0, 3])
def test_left_wrap_winds_once_round_the_pole_and_crosses_over_the_middle(seed):
    env = CloveHitchEnv(obs_mode="state", camera=CameraParams(160, 120), obs_points=128)
    obs, _ = env.reset(seed=seed)
    pol = LeftWrap(env)
    while not pol.done:
        obs, _, _, _, info = env.step(pol.act(obs))
        assert info["physics_error"] is None
    rope = obs["rope"].astype(float)
    ax = np.asarray(env.pole.base[:2])
    mid, end = len(rope) // 2, len(rope) - 1
    assert -1.3 < winding_turns(rope, ax, mid, end) < -0.9  # once round, clockwise
    cs = crossings(rope)
    assert len(cs) == 1 and not cs[0].lo_over  # the end's strand lies over the middle
    s_mid = arc_lengths(rope)[mid]
    assert cs[0].s_lo < s_mid + 0.08 < cs[0].s_hi
    r = np.hypot(*(rope[:, :2] - ax).T)
    assert r.min() < env.pole.radius + 0.015  # lying against the pole, not in a wide loop
    assert not info["clove_hitch"]
    env.close()
