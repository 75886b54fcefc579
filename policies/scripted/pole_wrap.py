"""Winding a rope end once round a vertical pole: a building block of the clove hitch.

The gripper picks the rope near one end, carries it low round the pole on an inward spiral
(starting wide, so the rope trails behind the gripper instead of bunching up beside the
pole) and lays the end down outside, then drags it a few centimetres farther out along the
table. That last pull takes up the slack: without it the rope springs back into a kink or a
wide loop beside the pole instead of lying round it.
Measured on the clove-hitch scene's seeds 0-9 (tests/test_pole_wrap.py runs 0 and 3): the strand from the rope's
middle to the end winds once round the pole's axis and crosses over the middle in front.

The spiral's keyframes keep one pad direction (``across``) all the way round: a pad direction
that follows the spiral (radial or tangent) turns the wrist by 180 degrees between two
keyframes where :func:`policies.scripted.overhand.grip_pose` flips it, and the arm swings wildly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from policies.scripted.motion import Keyframe
from policies.scripted.overhand import OPEN, grip_pose, pick
from policies.scripted.rope_features import frame_at


@dataclass(frozen=True)
class WrapParams:
    """Shape of one wrap round the pole (m, rad; angles about the pole's axis from the base's
    +x axis, counter-clockwise seen from above).

    Attributes:
        theta_start: where the spiral starts (e.g. pi/2, the pole's left, for the left end).
        theta_end: where it ends; ``theta_end < theta_start`` winds clockwise seen from above.
        r_start: the spiral's radius at its start (wide: the rope trails behind).
        r_end: its radius at its end.
        keyframes: poses along the spiral (a pose every 0.6 s).
        carry_height: height of the carried point above the grasp height (below the pole's top).
        out_theta: where the end is laid down outside the wrap ...
        out_r: ... at this distance from the axis ...
        pull: ... and then dragged this much farther out along the table before release.
        grip_from_end: the gripper holds the rope this far from its end.
    """

    theta_start: float
    theta_end: float
    out_theta: float
    r_start: float = 0.20
    r_end: float = 0.11
    keyframes: int = 9
    carry_height: float = 0.03
    out_r: float = 0.22
    pull: float = 0.08
    grip_from_end: float = 0.03


#: The pad direction kept along the spiral (pads opening away from the robot).
ACROSS = np.array([1.0, 0.0, 0.0])


def polar(axis_xy: np.ndarray, theta: float, r: float) -> np.ndarray:
    """The table point at angle ``theta`` and distance ``r`` from the pole's axis (z = 0)."""
    return np.array([axis_xy[0] + r * np.cos(theta), axis_xy[1] + r * np.sin(theta), 0.0])


def wrap_round_pole(arm: str, rope: np.ndarray, s_grip: float, axis_xy: np.ndarray,
                    p: WrapParams) -> list[Keyframe]:
    """Keyframes of ``arm``: pick the rope at arc length ``s_grip`` (m from vertex 0), carry it
    round the pole whose axis is at ``axis_xy`` (base frame) along ``p``'s spiral, lay it down
    outside, pull it taut and let go. The arm stays where it let go (the caller sends it back)."""
    if p.keyframes < 2:
        raise ValueError(f"a wrap needs at least 2 spiral keyframes, got {p.keyframes}")
    axis_xy = np.asarray(axis_xy, dtype=float)[:2]
    e, _, n = frame_at(rope, s_grip)
    h = p.carry_height
    spiral = [Keyframe({arm: grip_pose(polar(axis_xy, t, r), ACROSS, h)}, {}, 1.2 if i == 0 else 0.6)
              for i, (t, r) in enumerate(zip(np.linspace(p.theta_start, p.theta_end, p.keyframes),
                                             np.linspace(p.r_start, p.r_end, p.keyframes)))]
    out = polar(axis_xy, p.out_theta, p.out_r)
    pulled = polar(axis_xy, p.out_theta, p.out_r + p.pull)
    return [
        *pick(arm, e, n, reach=2.0),
        Keyframe({arm: grip_pose(e, n, h)}, {}, 0.6),
        *spiral,
        Keyframe({arm: grip_pose(out, ACROSS, h)}, {}, 0.8),
        Keyframe({arm: grip_pose(out, ACROSS, 0.005)}, {}, 0.6, d_safe=0.0),
        Keyframe({arm: grip_pose(pulled, ACROSS, 0.005)}, {}, 0.8, d_safe=0.0),
        Keyframe({}, {arm: OPEN}, 0.4, d_safe=0.0),
        Keyframe({arm: grip_pose(pulled, ACROSS, 0.10)}, {}, 0.6),
    ]


def winding_turns(rope: np.ndarray, axis_xy: np.ndarray, i0: int, i1: int) -> float:
    """How many times the rope winds round the vertical axis at ``axis_xy`` from vertex ``i0``
    to vertex ``i1`` (signed: positive counter-clockwise seen from above)."""
    rel = np.asarray(rope, dtype=float)[:, :2] - np.asarray(axis_xy, dtype=float)[:2]
    ang = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
    return float((ang[i1] - ang[i0]) / (2 * np.pi))
