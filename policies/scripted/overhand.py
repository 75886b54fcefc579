"""A scripted demonstrator that ties an overhand knot in the rope lying on the table.

Three segments, each planned from the rope as it lies at the segment's start:

1. ``loop``: the left gripper pins the standing part; the right gripper picks the rope up
   between the right end and the middle, swings it on the near side and lays it over the
   standing part, making a loop with one crossing (tail over standing part).
2. ``place_end``: the right gripper carries the tail's end around and drags it along the table
   toward the loop's side away from the standing part, so the tail lies straight behind it;
   released, the end springs back a little and comes to rest outside the loop.
3. ``cover``: the left gripper lifts the loop strand nearest the end high, carries it over the
   end and lays it down beyond: the end now lies inside the loop and the tail passes *under*
   the loop's strand. Lifting the ends (the task's closure) pulls the end up through the loop:
   with the tail over the standing part at the first crossing, an alternating trefoil.

Why not a gripper pulling the end under a strand: the grippers grasp top-down, so the end can
only pass under a strand if the strand is laid over it. Why the end is not held during the
cover: the strand has to pass over the tail beyond the end, where the holding arm would be.
"""

from __future__ import annotations

import numpy as np

from policies.scripted import demonstrates
from policies.scripted.base import READY, ScriptedDemonstrator
from policies.scripted.motion import Keyframe
from policies.scripted.rope_features import (
    Crossing,
    arc_lengths,
    crossings,
    down_pose,
    frame_at,
    point_at,
    polygon_contains,
)

TABLE_Z = 0.649  # m, table top in the base frame
GRASP_HEIGHT = 0.016  # m, tool point above the table for a top-down grasp
OPEN = 0.08  # m, gripper gap when open
NARROW = 0.05  # m, gripper gap for a pick beside other rope (pads clear of rope 3 cm away)
CLOSED = 0.0  # m, gripper gap command that grasps
APPROACH = 0.08  # m, height above the grasp height from which a gripper descends

# segment 1 (loop), arc lengths from the right end (vertex 0)
S_PIN = 0.92  # m, where the left gripper pins the standing part
S_CARRY = 0.44  # m, where the right gripper picks the rope up
S_SWING = 0.60  # m, the near-side swing passes this rope point ...
SWING_OUT = 0.15  # m, ... this far toward the robot
S_OVER = 0.78  # m, the carried point crosses the standing part here ...
OVER_BEYOND = 0.09  # m, ... and is put down this far beyond it (far side)
CARRY_HEIGHT = 0.07  # m, height of the carried point above the grasp height

# segment 2 (place_end)
S_END = 0.02  # m, where the right gripper holds the tail's end
END_OUT = 0.05  # m, the end is dragged to this far outside the loop ...
DRAG_RUN = 0.22  # m, ... along a straight run this long on the table ...
DRAG_TILT = 2.0  # ... coming from the far side (tan of the angle from the outward direction):
#   the tail's slack then curls away from the robot, clear of the loop's near side (with 1.0,
#   16/20 seeded layouts tied: in the others the slack curled under the loop's near side)

# segment 3 (cover)
COVER_LIFT = 0.14  # m, the loop strand is lifted this high (clear of the end) ...
COVER_BEYOND = 0.05  # m, ... and laid this far beyond the end
END_CLEAR = 0.03  # m, the strand picked is at least this far along the loop from its crossing


def grip_pose(p: np.ndarray, across: np.ndarray, height: float = 0.0) -> np.ndarray:
    """Top-down tool pose at rope point ``p`` (xy), ``height`` above the grasp height.

    The pad opening ``across`` is flipped to point away from the robot (+x half-plane) so
    consecutive poses of one arm differ by small wrist rotations.
    """
    q = np.array([p[0], p[1], TABLE_Z + GRASP_HEIGHT + height])
    a = np.asarray(across, dtype=float).copy()
    a[2] = 0.0
    if a[0] < -1e-9 or (abs(a[0]) <= 1e-9 and a[1] < 0):
        a = -a
    return down_pose(q, a)


def pick(arm: str, p: np.ndarray, across: np.ndarray, reach: float = 1.2,
         above: float = APPROACH, gap: float = OPEN) -> list[Keyframe]:
    """Keyframes that move ``arm`` to ``above`` over ``p``, descend with the gripper ``gap`` open
    and close it."""
    return [
        Keyframe({arm: grip_pose(p, across, above)}, {arm: gap}, reach),
        Keyframe({arm: grip_pose(p, across)}, {}, 0.8, d_safe=0.0),
        Keyframe({}, {arm: CLOSED}, 0.4, d_safe=0.0),
    ]


def first_loop(rope: np.ndarray) -> Crossing:
    """The crossing that closes the loop: the one whose strands are closest along the rope."""
    cs = crossings(rope)
    if not cs:
        raise ValueError("the rope has no crossing: no loop to work with")
    return min(cs, key=lambda c: c.s_hi - c.s_lo)


def make_loop(rope: np.ndarray, *, s_pin: float = S_PIN, s_carry: float = S_CARRY, s_swing: float = S_SWING,
              s_over: float = S_OVER, side: float = 1.0) -> list[Keyframe]:
    """Segment ``loop``: pin the standing part, carry the rope round the near side and over it.

    The arc lengths default to the overhand's; ``side=-1`` swings round the far side instead and
    lays the carried point down on the near side of the standing part.
    """
    pin, _, n_pin = frame_at(rope, s_pin)
    g, _, n_g = frame_at(rope, s_carry)
    sw, _, n_sw = frame_at(rope, s_swing)
    c, _, n_c = frame_at(rope, s_over)
    drop = c - side * OVER_BEYOND * n_c  # far side of the standing part (side 1)
    swing = sw + side * SWING_OUT * n_sw  # near side (side 1)
    return [
        *pin_and_pick_up(pin, n_pin, g, n_g),
        Keyframe({"right": grip_pose(swing, n_g, CARRY_HEIGHT)}, {}, 1.5),
        Keyframe({"right": grip_pose(c, n_c, CARRY_HEIGHT)}, {}, 1.0),
        *lay_down_and_leave(drop, n_c, pin, n_pin),
    ]


def pin_and_pick_up(pin: np.ndarray, n_pin: np.ndarray, g: np.ndarray, n_g: np.ndarray) -> list[Keyframe]:
    """Keyframes in which the left gripper pins the rope at ``pin`` while the right grasps it at
    ``g`` and raises it 6 cm (pads across ``n_pin`` and ``n_g``)."""
    return [
        Keyframe({"left": grip_pose(pin, n_pin, APPROACH), "right": grip_pose(g, n_g, APPROACH)},
                 {"left": OPEN, "right": OPEN}, 2.5),
        Keyframe({"left": grip_pose(pin, n_pin), "right": grip_pose(g, n_g)}, {}, 1.0, d_safe=0.0),
        Keyframe({}, {"left": CLOSED, "right": CLOSED}, 0.5, d_safe=0.0),
        Keyframe({"right": grip_pose(g, n_g, 0.06)}, {}, 0.8),
    ]


def lay_down_and_leave(drop: np.ndarray, n_drop: np.ndarray, pin: np.ndarray, n_pin: np.ndarray) -> list[Keyframe]:
    """Keyframes in which the right gripper lays what it carries at ``drop`` and lets go, then the
    left lets go of its pin at ``pin``, and both return to :data:`READY`."""
    return [
        Keyframe({"right": grip_pose(drop, n_drop, 0.02)}, {}, 1.0),
        Keyframe({}, {"right": OPEN}, 0.5),
        Keyframe({"right": grip_pose(drop, n_drop, 0.10)}, {}, 0.8),
        Keyframe({}, {"left": OPEN}, 0.5),
        Keyframe({"left": grip_pose(pin, n_pin, 0.10)}, {}, 0.8),
        Keyframe(dict(READY), {}, 1.5),
    ]


def place_end(rope: np.ndarray, *, side: float = 0.0, drag_run: float = DRAG_RUN,
              drag_tilt: float = DRAG_TILT, end_out: float = END_OUT) -> list[Keyframe]:
    """Segment ``place_end``: the right gripper drags the tail's end in along the table to
    ``end_out`` outside the loop's vertex farthest in direction ``side`` (see
    :meth:`Loop.side_point`), along a straight run ``drag_run`` long coming from the far side
    (``drag_tilt``: tan of its angle from the outward direction), and lets go."""
    loop = Loop(rope)
    q, out = loop.side_point(side)
    end, _, n_e = frame_at(rope, S_END)
    target = q + end_out * out
    run = out + np.array([drag_tilt, 0.0, 0.0])
    run[2] = 0.0
    start = target + drag_run * run / np.linalg.norm(run)
    return [
        *pick("right", end, n_e, reach=2.0),
        Keyframe({"right": grip_pose(end, n_e, CARRY_HEIGHT)}, {}, 0.8),
        Keyframe({"right": grip_pose(start, out, CARRY_HEIGHT)}, {}, 1.5),
        Keyframe({"right": grip_pose(start, out, 0.005)}, {}, 0.6, d_safe=0.0),
        Keyframe({"right": grip_pose(target, out, 0.005)}, {}, 1.5, d_safe=0.0),
        Keyframe({}, {"right": OPEN}, 0.4, d_safe=0.0),
        Keyframe({"right": grip_pose(target, out, 0.10)}, {}, 0.6),
        Keyframe({"right": READY["right"]}, {}, 1.0),
    ]


def cover(rope: np.ndarray, *, loop: Loop | None = None, lift: float = COVER_LIFT,
          beyond: float = COVER_BEYOND) -> list[Keyframe]:
    """Segment ``cover``: the left gripper lifts the loop strand nearest the end ``lift`` high,
    carries it over the end and lays it down ``beyond`` past it, so the end lies inside the loop,
    under its strand. ``loop`` defaults to the rope's first loop (:class:`Loop`)."""
    loop = Loop(rope) if loop is None else loop
    end = point_at(rope, S_END)
    if loop.contains(end)[0]:
        raise ValueError("the rope's end already lies inside the loop: nothing to cover")
    s_q, q = loop.nearest_strand_point(end, clear=END_CLEAR)
    out = end - q
    out[2] = 0.0
    d = float(np.linalg.norm(out))
    out /= d
    _, _, n_q = frame_at(rope, s_q)
    laid = q + (d + beyond) * out
    return [
        *pick("left", q, n_q, reach=1.5, gap=NARROW),
        Keyframe({"left": grip_pose(q, n_q, lift)}, {}, 1.0),
        Keyframe({"left": grip_pose(laid, n_q, lift)}, {}, 1.0),
        Keyframe({"left": grip_pose(laid, n_q, 0.01)}, {}, 1.5, d_safe=0.0),
        Keyframe({}, {"left": OPEN}, 0.4, d_safe=0.0),
        Keyframe({"left": grip_pose(laid, n_q, 0.10)}, {}, 0.6),
        Keyframe(dict(READY), {}, 1.5),
    ]


@demonstrates("OverhandKnot-v0")
class OverhandDemonstrator(ScriptedDemonstrator):
    """Ties an overhand knot (trefoil) in three segments: loop, place_end, cover.

    Reads ``observation["rope"]`` (privileged); every feature (loop, crossing, strands, end) is
    found again from the rope at the start of each segment.
    """

    SEGMENTS = ("loop", "place_end", "cover")
    PARAMS = {"s_pin": (0, "s_pin"), "s_carry": (0, "s_carry"), "s_swing": (0, "s_swing"), "s_over": (0, "s_over"),
              "end_out": (1, "end_out"), "drag_run": (1, "drag_run"), "drag_tilt": (1, "drag_tilt"),
              "cover_lift": (2, "lift"), "cover_beyond": (2, "beyond")}

    def keyframes(self, k: int, rope: np.ndarray) -> list[Keyframe]:
        """Gripper keyframes of segment ``k`` given the rope's vertices (base frame)."""
        return [make_loop, place_end, cover][k](rope, **self.segment_kwargs(k))


class Loop:
    """The loop closed by the rope's first crossing (tail strand over standing strand).

    Attributes:
        c: the closing crossing.
        polygon: (k, 2) the loop's outline seen from above.
        centroid: (3,) its centroid.
    """

    def __init__(self, rope: np.ndarray) -> None:
        self.rope = rope
        self.c = first_loop(rope)
        self.polygon = np.vstack([self.c.point[:2], rope[self.inner_vertices(), :2]])
        self.centroid = np.array([*self.polygon.mean(axis=0), self.c.point[2]])

    def inner_vertices(self, clear: float = 0.0) -> np.ndarray:
        """Indices of the rope vertices on the loop, at least ``clear`` along the rope from its crossing."""
        a = arc_lengths(self.rope)
        return np.where((a > self.c.s_lo + clear) & (a < self.c.s_hi - clear))[0]

    def side_point(self, side: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(point, unit outward direction) of the loop's vertex farthest in the horizontal
        direction ``side`` rad from the robot's right toward the far side (0: the robot's right,
        the side away from the standing part, where the tail's end is brought)."""
        idx = self.inner_vertices()
        i = idx[np.argmax(self.rope[idx] @ np.array([np.sin(side), -np.cos(side), 0.0]))]
        out = self.rope[i] - self.centroid
        out[2] = 0.0
        return self.rope[i].copy(), out / np.linalg.norm(out)

    def nearest_strand_point(self, p: np.ndarray, clear: float = 0.0) -> tuple[float, np.ndarray]:
        """(arc length, point) of the loop vertex nearest ``p`` seen from above, at least ``clear``
        along the rope from the crossing."""
        idx = self.inner_vertices(clear)
        i = idx[np.argmin(np.linalg.norm(self.rope[idx, :2] - np.asarray(p)[:2], axis=1))]
        return float(arc_lengths(self.rope)[i]), self.rope[i].copy()

    def contains(self, pts: np.ndarray) -> np.ndarray:
        """Which points lie inside the loop, seen from above."""
        return polygon_contains(self.polygon, np.atleast_2d(pts)[:, :2])
