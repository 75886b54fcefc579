"""A scripted demonstrator that ties an overhand knot in the rope lying on the table.

Three segments, each planned from the rope as it lies at the segment's start:

1. ``loop``: the left gripper pins the standing part; the right gripper picks the rope up
   between the right end and the middle, swings it on the near side and lays it over the
   standing part, making a loop with one crossing (tail over standing part).
2. ``cover``: the right gripper lays the tail's end beside the loop's standing-side strand,
   outside the loop; the left gripper then lifts that strand and lays it beyond the end, so the
   end lies inside the loop and the tail passes *under* the loop's standing-side strand.
3. ``pull_through``: the right gripper picks the end up inside the loop and carries it *over*
   the loop's tail-side strand and out, well clear of the knot, while the left gripper pins the
   loop; both ends then lie outside and lifting them closes an alternating trefoil.
"""

from __future__ import annotations

import numpy as np

from policies.scripted.base import READY, ScriptedDemonstrator
from lfd_env import robot
from policies.scripted.motion import Keyframe, plan_segment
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

# segment 2 (cover); loop fractions run from the crossing's tail side (0) to its standing side (1)
S_END = 0.02  # m, where a gripper holds the tail's end
TAIL_PIN = 0.08  # m, the left gripper pins the tail this far before the crossing (clear of it:
#   pinning right at the crossing pinches the standing part and the loop cannot grow) ...
TAIL_PIN_FALLBACK = (0.05, 0.03)  # m, ... or closer, if the arms cannot reach around that pin
COVER_AT = 0.75 # loop fraction of the standing-side strand that covers the end
END_OUT = 0.05  # m, the end is laid this far outside that strand
COVER_LIFT = 0.03  # m, the strand is lifted this high ...
COVER_OUT = 0.12  # m, ... and laid this far out from where it was

# segment 3 (pull_through)
EXIT_AT = 0.3  # loop fraction of the tail-side strand the end is carried over
EXIT_OUT = 0.12  # m, the end is laid this far beyond that strand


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


def place(arm: str, p: np.ndarray, across: np.ndarray, height: float = 0.01,
          lift: float = APPROACH) -> list[Keyframe]:
    """Keyframes that lower ``arm`` to ``height`` above the grasp height at ``p``, open it and
    rise to ``lift``."""
    return [
        Keyframe({arm: grip_pose(p, across, height)}, {}, 0.6, d_safe=0.0),
        Keyframe({}, {arm: OPEN}, 0.4, d_safe=0.0),
        Keyframe({arm: grip_pose(p, across, lift)}, {}, 0.6),
    ]


def first_loop(rope: np.ndarray) -> Crossing:
    """The crossing that closes the loop: the one whose strands are closest along the rope."""
    cs = crossings(rope)
    if not cs:
        raise ValueError("the rope has no crossing: no loop to work with")
    return min(cs, key=lambda c: c.s_hi - c.s_lo)


class OverhandDemonstrator(ScriptedDemonstrator):
    """Ties an overhand knot (trefoil) in three segments: loop, cover, pull_through.

    Reads ``observation["rope"]`` (privileged); every feature (loop, crossing, strands, end) is
    found again from the rope at the start of each segment.
    """

    SEGMENTS = ("loop", "cover", "pull_through")

    def keyframes(self, k: int, rope: np.ndarray) -> list[Keyframe]:
        """Gripper keyframes of segment ``k`` given the rope's vertices (base frame)."""
        return [self._loop, self._cover, self._pull_through][k](rope)

    def _loop(self, rope: np.ndarray) -> list[Keyframe]:
        pin, _, n_pin = frame_at(rope, S_PIN)
        g, _, n_g = frame_at(rope, S_CARRY)
        sw, _, n_sw = frame_at(rope, S_SWING)
        c, _, n_c = frame_at(rope, S_OVER)
        drop = c - OVER_BEYOND * n_c  # far side of the standing part
        swing = sw + SWING_OUT * n_sw  # near side
        kfs = [
            Keyframe({"left": grip_pose(pin, n_pin, APPROACH), "right": grip_pose(g, n_g, APPROACH)},
                     {"left": OPEN, "right": OPEN}, 2.5),
            Keyframe({"left": grip_pose(pin, n_pin), "right": grip_pose(g, n_g)}, {}, 1.0, d_safe=0.0),
            Keyframe({}, {"left": CLOSED, "right": CLOSED}, 0.5, d_safe=0.0),
            Keyframe({"right": grip_pose(g, n_g, 0.06)}, {}, 0.8),
            Keyframe({"right": grip_pose(swing, n_g, CARRY_HEIGHT)}, {}, 1.5),
            Keyframe({"right": grip_pose(c, n_c, CARRY_HEIGHT)}, {}, 1.0),
            Keyframe({"right": grip_pose(drop, n_c, 0.02)}, {}, 1.0),
            Keyframe({}, {"right": OPEN}, 0.5),
            Keyframe({"right": grip_pose(drop, n_c, 0.10)}, {}, 0.8),
            Keyframe({}, {"left": OPEN}, 0.5),
            Keyframe({"left": grip_pose(pin, n_pin, 0.10)}, {}, 0.8),
            Keyframe(dict(READY), {}, 1.5),
        ]
        return kfs

    def act(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """The next joint-target action; a segment whose keyframes cannot be reached is planned
        again with its fallback parameters (see :meth:`keyframe_options`)."""
        c = self.env.controller
        starting = not self.done and (self.segment < 0 or self._step >= len(self.plans[-1].joints))
        if not starting or self.segment + 1 >= len(self.SEGMENTS):
            return super().act(observation)
        rope = np.asarray(observation["rope"], dtype=float)
        gaps = {a: float(c.target[c.grip_idx[a]]) for a in robot.ARMS}
        err: ValueError | None = None
        for kfs in self.keyframe_options(self.segment + 1, rope):
            try:
                plan = plan_segment(self.env.model, self.env.data.qpos.copy(), c.target.copy(), gaps, kfs,
                                    self.env.control_dt)
            except ValueError as e:
                err = e
                continue
            self.segment += 1
            self.plans.append(plan)
            self._step = 1
            self.segment_started = True
            return c.normalise(plan.joints[0]).astype(np.float32)
        raise err  # every option unreachable

    def keyframe_options(self, k: int, rope: np.ndarray):
        """Keyframe lists for segment ``k``, preferred first."""
        if k == 1:
            for pin in (TAIL_PIN, *TAIL_PIN_FALLBACK):
                yield self._cover(rope, pin)
        else:
            yield self.keyframes(k, rope)

    def _cover(self, rope: np.ndarray, tail_pin: float = TAIL_PIN) -> list[Keyframe]:
        loop = Loop(rope)
        q, out_q = loop.strand_point(COVER_AT)
        _, _, n_q = frame_at(rope, loop.s_at(COVER_AT))
        target = q + END_OUT * out_q
        cover = q + COVER_OUT * out_q
        end, _, n_e = frame_at(rope, S_END)
        pin, _, n_pin = frame_at(rope, loop.c.s_lo - tail_pin)
        kfs = [
            Keyframe({"left": grip_pose(pin, n_pin, APPROACH), "right": grip_pose(end, n_e, APPROACH)},
                     {"left": OPEN, "right": OPEN}, 2.0),
            Keyframe({"left": grip_pose(pin, n_pin), "right": grip_pose(end, n_e)}, {}, 0.8, d_safe=0.0),
            Keyframe({}, {"left": CLOSED, "right": CLOSED}, 0.4, d_safe=0.0),
            Keyframe({"right": grip_pose(end, n_e, CARRY_HEIGHT)}, {}, 0.8),
            Keyframe({"right": grip_pose(target, n_q, CARRY_HEIGHT)}, {}, 1.5),
            *place("right", target, n_q, lift=0.04),
            *pick("right", q, n_q, reach=0.6, above=0.04, gap=NARROW),
            Keyframe({"right": grip_pose(q, n_q, COVER_LIFT)}, {}, 0.6),
            Keyframe({"right": grip_pose(cover, n_q, COVER_LIFT)}, {}, 1.5),
            *place("right", cover, n_q),
            Keyframe({}, {"left": OPEN}, 0.4),
            Keyframe(dict(READY), {}, 1.5),
        ]
        return kfs

    def _pull_through(self, rope: np.ndarray) -> list[Keyframe]:
        loop = Loop(rope)
        p_i, out_i = loop.strand_point(EXIT_AT)
        _, _, n_i = frame_at(rope, loop.s_at(EXIT_AT))
        end, _, n_e = frame_at(rope, S_END)
        exit_ = p_i + EXIT_OUT * out_i
        kfs = [
            *pick("right", end, n_e, reach=1.5),
            Keyframe({"right": grip_pose(end, n_e, CARRY_HEIGHT)}, {}, 0.8),
            Keyframe({"right": grip_pose(p_i, n_i, CARRY_HEIGHT)}, {}, 1.0),
            Keyframe({"right": grip_pose(exit_, n_i, CARRY_HEIGHT)}, {}, 1.0),
            *place("right", exit_, n_i),
            Keyframe(dict(READY), {}, 1.2),
        ]
        return kfs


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
        a = arc_lengths(rope)
        inside = (a > self.c.s_lo) & (a < self.c.s_hi)
        self.polygon = np.vstack([self.c.point[:2], rope[inside, :2]])
        self.centroid = np.array([*self.polygon.mean(axis=0), self.c.point[2]])

    def s_at(self, fraction: float) -> float:
        """Arc length of the loop point ``fraction`` of the way from the tail side to the standing side."""
        return self.c.s_lo + fraction * (self.c.s_hi - self.c.s_lo)

    def strand_point(self, fraction: float) -> tuple[np.ndarray, np.ndarray]:
        """(point, unit horizontal outward direction from the centroid) at loop ``fraction``."""
        p = point_at(self.rope, self.s_at(fraction))
        out = p - self.centroid
        out[2] = 0.0
        return p, out / np.linalg.norm(out)

    def contains(self, pts: np.ndarray) -> np.ndarray:
        """Which points lie inside the loop, seen from above."""
        return polygon_contains(self.polygon, np.atleast_2d(pts)[:, :2])
