"""A scripted demonstrator that ties a clove hitch round the pole of ``CloveHitch-v0``.

The rope starts in front of the pole, its middle just in front of it. Arc lengths are measured
from the rope's right end (vertex 0). Four segments, each planned from the rope as it lies:

1. ``bight``: the right gripper drags a point near the middle straight toward the robot,
   pulling the middle out into a bight in front of the pole. This bight becomes the hitch's
   rider, the strand between the two turns. Because it is long and lies away from the pole,
   the last segment can lay it over the end.
2. ``wrap_left``: the left gripper winds the left end clockwise (seen from above) once round
   the pole and lays it out to the front-left, over the bight's left leg (see
   :mod:`policies.scripted.pole_wrap`).
3. ``wrap_right``: the right gripper winds the right end counter-clockwise once round the pole.
   It passes over the strands in front and comes to rest just beside the bight, on the right.
   Going from one end to the other, both turns wind the same way.
4. ``cover``: the left gripper lifts the rider at its point nearest the right end's tip and
   lays it down just beyond the tip. The end now passes under the rider: the tuck of the
   clove hitch.

Why a cover: laying rope only ever puts the strand being laid on top. If every strand is laid
on top of those already there, the rope can be unwound from an end, so it cannot hold as a
hitch. One strand has to be laid over an end that is already down, as in the overhand
knot's cover. The rider is the strand that must lie over the end. Lying tight between two
turns it cannot be moved without dragging them, hence the bight.
"""

from __future__ import annotations

import numpy as np

from policies.scripted import demonstrates
from policies.scripted.base import READY, ScriptedDemonstrator
from policies.scripted.motion import Keyframe
from policies.scripted.overhand import NARROW, OPEN, grip_pose, pick
from policies.scripted.pole_wrap import WrapParams, polar, wrap_round_pole
from policies.scripted.rope_features import arc_lengths, frame_at, point_at

# segment 1 (bight)
BIGHT_OFFSET = 0.06  # m, the bight is picked this far from the middle toward the right end
#   (the middle itself lies too close to the pole for the gripper)
BIGHT_PULL = 0.14  # m, and dragged this far toward the robot, straight away from the pole
BIGHT_HEIGHT = 0.02  # m, carried this high above the grasp height
BIGHT_CLEAR = 0.07  # m, the picked point is at least this far from the pole's axis (with the pads
#   opened narrow, closer picks miss: the pole keeps the fingers off the rope) ...
BIGHT_S_MIN = 0.30  # m, ... looking for it no farther toward the right end than this

# segments 2-3 (the wraps)
LEFT_WRAP = WrapParams(theta_start=np.pi / 2, theta_end=-np.pi, out_theta=2.4)
RIGHT_WRAP = WrapParams(theta_start=-np.pi / 2, theta_end=np.pi, out_theta=np.pi + 0.6, out_r=0.12, pull=0.03)

# segment 4 (cover)
RIDER_SPAN = (0.40, 0.62)  # m from the right end: where the rider is looked for
COVER_LIFT = 0.06  # m, the rider is lifted this high ...
COVER_BEYOND = 0.04  # m, ... and laid this far beyond the end's tip


def pole_axis(env) -> np.ndarray:
    """The pole's axis (x, y) in the base frame."""
    return np.asarray(env.pole.base[:2], dtype=float)


def bight(rope: np.ndarray, axis_xy: np.ndarray) -> list[Keyframe]:
    """Segment ``bight``: drag a point near the middle straight toward the robot."""
    s = arc_lengths(rope)[-1] / 2 - BIGHT_OFFSET
    while np.linalg.norm(point_at(rope, s)[:2] - axis_xy) < BIGHT_CLEAR and s > BIGHT_S_MIN:
        s -= 0.01  # a rope lying askew passes closer to the pole on one side: pick farther out
    q, _, n = frame_at(rope, s)
    to = polar(axis_xy, np.pi, float(np.linalg.norm(q[:2] - axis_xy)) + BIGHT_PULL)
    return [
        *pick("right", q, n, reach=1.5, gap=NARROW),
        Keyframe({"right": grip_pose(q, n, BIGHT_HEIGHT)}, {}, 0.5),
        Keyframe({"right": grip_pose(to, n, BIGHT_HEIGHT)}, {}, 1.2),
        Keyframe({"right": grip_pose(to, n, 0.005)}, {}, 0.4, d_safe=0.0),
        Keyframe({}, {"right": OPEN}, 0.3, d_safe=0.0),
        Keyframe({"right": grip_pose(to, n, 0.10)}, {}, 0.5),
        Keyframe(dict(READY), {}, 1.0),
    ]


def wrap_left(rope: np.ndarray, axis_xy: np.ndarray) -> list[Keyframe]:
    """Segment ``wrap_left``: the left end once round the pole, clockwise seen from above."""
    s = arc_lengths(rope)[-1] - LEFT_WRAP.grip_from_end
    return [*wrap_round_pole("left", rope, s, axis_xy, LEFT_WRAP), Keyframe(dict(READY), {}, 1.0)]


def wrap_right(rope: np.ndarray, axis_xy: np.ndarray) -> list[Keyframe]:
    """Segment ``wrap_right``: the right end once round the pole, counter-clockwise."""
    return [*wrap_round_pole("right", rope, RIGHT_WRAP.grip_from_end, axis_xy, RIGHT_WRAP),
            Keyframe(dict(READY), {}, 1.0)]


def cover(rope: np.ndarray, axis_xy: np.ndarray) -> list[Keyframe]:
    """Segment ``cover``: lay the rider over the right end, just beyond its tip."""
    a = arc_lengths(rope)
    tip = rope[0]
    idx = np.flatnonzero((a > RIDER_SPAN[0]) & (a < RIDER_SPAN[1]))
    i = idx[int(np.argmin(np.linalg.norm(rope[idx, :2] - tip[:2], axis=1)))]
    q, _, n = frame_at(rope, float(a[i]))
    d = tip - q
    d[2] = 0.0
    dist = float(np.linalg.norm(d))
    if dist < 1e-6:
        raise ValueError("the rider lies on the end's tip: no direction to cover it in")
    laid = q + (dist + COVER_BEYOND) * d / dist
    return [
        *pick("left", q, n, reach=1.5, gap=NARROW),
        Keyframe({"left": grip_pose(q, n, COVER_LIFT)}, {}, 0.8),
        Keyframe({"left": grip_pose(laid, n, COVER_LIFT)}, {}, 1.0),
        Keyframe({"left": grip_pose(laid, n, 0.01)}, {}, 1.0, d_safe=0.0),
        Keyframe({}, {"left": OPEN}, 0.4, d_safe=0.0),
        Keyframe({"left": grip_pose(laid, n, 0.10)}, {}, 0.6),
        Keyframe(dict(READY), {}, 1.0),
    ]


@demonstrates("CloveHitch-v0")
class CloveHitchDemonstrator(ScriptedDemonstrator):
    """Ties a clove hitch round the pole in four segments: bight, wrap_left, wrap_right, cover.

    Reads ``observation["rope"]`` (privileged) and the pole's position from the environment.
    """

    SEGMENTS = ("bight", "wrap_left", "wrap_right", "cover")

    def keyframes(self, k: int, rope: np.ndarray) -> list[Keyframe]:
        """Gripper keyframes of segment ``k`` given the rope's vertices (base frame)."""
        return [bight, wrap_left, wrap_right, cover][k](rope, pole_axis(self.env))
