"""A scripted demonstrator that ties a square (reef) knot with the two ends of the rope.

A reef is two half knots of opposite hands between the rope's two ends; the middle of the rope
is the bight they close. Seven segments, each planned from the rope as it lies at its start:

1.-3. ``loop``, ``place_end``, ``cover``: the overhand's (:mod:`policies.scripted.overhand`).
   The overhand knot is the first half knot with a long bight, and it leaves 5-8 cm of free
   right tail: too little for a second half knot.
4. ``tighten``: the left gripper pins the left tail just past the knot; the right pulls the right
   end 55 cm away along the table. Rope runs from the bight through the knot into the right
   tail: the bight closes to a few centimetres, and the tails are 0.4-0.45 m each. The rope now
   lies nearly straight, with the first half knot as a small lump in the middle. Where the
   overhand's cover strand lies over the end, the end is taken where it is clear of it
   (:func:`end_grasp`): the pads would close on that strand and drag the knot apart.
5. ``loop2``: the overhand's loop on that rope, with the first half knot in it. The right
   gripper carries the right tail just before the knot round the *far* side and lays it over the
   left tail, 0.27 m past the knot; the left pins the left tail near its end. The loop closed by
   this tails' crossing is made of the left tail, with the first half knot at its neck.
6. ``place_end2``: the right gripper sets the right end down 5 cm outside that loop's right side.
7. ``cover2``: the overhand's cover on that loop, lifted 8 cm: the right end now lies inside it,
   under the left tail. Lifting the ends closes the second half knot: the right end round the
   left tail.

Why the far side: the overhand's loop goes round the near side; the same moves reflected front
to back (round the far side, laid down on the near side) tie the mirror image, the second half
knot of the opposite hand: a reef, not a granny. The paper's demonstration has six segments;
here the first half knot takes the overhand's three and a tightening, because the overhand
leaves too little free rope for the second.

The second half knot is sensitive to how the loop falls round the small first knot (the knot
slides along the rope as the loop is carried), and on some layouts a long pull undoes the first.
So, like the double overhand's demonstrator, this one chooses by rollout: once the overhand knot
stands, before ``tighten``, it simulates segments 4-7 of each setting in :data:`CANDIDATES` in
a copy of the scene (:mod:`policies.scripted.rollout`) and executes the first that ties a square
knot. ``choose_by_rollout=False`` runs the first setting open loop.

Measured on seeded layouts 0-19 (``lfd-demos record --seeds 0-9`` and ``10-19``, 2026-12-19):
17/20 tie a square knot. The others: no setting ties (9 and 14: the first setting's pull ends out
of the right arm's reach, and the others do not close the second half knot; pulled straight right,
they ended in a 5_2 and a 5_1; 15: the second half knot does not close), and the overhand's
segments themselves leave no trefoil (19).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lfd_env.tasks.knots import UP
from lfd_env.topology import knot_type

from policies.scripted import demonstrates
from policies.scripted.base import READY
from policies.scripted.motion import Keyframe
from policies.scripted.overhand import (
    CLOSED,
    NARROW,
    GRASP_HEIGHT,
    OPEN,
    S_END,
    TABLE_Z,
    Loop,
    cover,
    grip_pose,
    make_loop,
    pick,
    place_end,
)
from policies.scripted.rollout import ChoosingDemonstrator, KeyframeFn
from policies.scripted.rope_features import arc_lengths, crossings, frame_at

# segment 4 (tighten)
PIN_PAST_KNOT = 0.06  # m along the left tail past the knot's last crossing, where the left pins
PULL = 0.55  # m the right end is pulled along the table ...
PULL_DIR = np.array([0.3, -1.0, 0.0]) / np.linalg.norm([0.3, -1.0])  # ... this way (right, a little away)
PULL_LIFT = 0.045  # m above the grasp height while pulling (3 cm: the right arm's IK found the pull unreachable)
BACK_LIFT = 0.01  # m above the grasp height while the left drags the pin back
RAISED = 0.01  # m: a strand this much higher than the end lies over other rope
END_CLEAR = 0.5 * NARROW  # m: such a strand this close to the end's grasp (within the pads) ...
END_SEARCH = (0.0, 0.01, 0.02, 0.03, 0.04)  # ... and the end is taken where it is clearest of these ...
END_SHIFT = 0.01  # ... with the tool point moved up to this far from the nearest strand
FOREIGN_APART = 0.08  # m along the rope: vertices farther than this from a point are other strands

# segment 5 (loop2): arc lengths from the first knot's ends (the overhand's loop, shifted)
CARRY_BEFORE = 0.03  # m along the right tail before the knot, the point carried
SWING_PAST = 0.09  # m along the left tail past the knot, the rope point the far-side swing passes
OVER_PAST = 0.27  # m along the left tail past the knot, where the carried point crosses it
PIN2_PAST = 0.41  # m along the left tail past the knot, where the left gripper pins it

# segment 6 (place_end2)
END2_OUT = 0.05  # m outside the loop's right side, where the right end is set down
END2_HEIGHT = 0.05  # m, carried this high

# segment 7 (cover2)
COVER2_LIFT = 0.08  # m (in trials on layouts 0-5 it closed the second half knot on 3, the overhand's 0.14 on 2)
KNOT_CLEAR = 0.06  # m along the rope: strands this close to the first knot are not lifted


def knot_span(rope: np.ndarray) -> tuple[float, float]:
    """(first, last) arc length of the rope's crossings: the stretch the knot occupies."""
    cs = crossings(rope)
    if not cs:
        raise ValueError("the rope has no crossing: no knot to work on")
    return min(c.s_lo for c in cs), max(c.s_hi for c in cs)


def clearance(rope: np.ndarray, s: float) -> tuple[float, np.ndarray]:
    """(distance on the table from the rope point at arc length ``s`` to the nearest other strand,
    that strand's nearest vertex)."""
    p = frame_at(rope, s)[0]
    others = rope[np.abs(arc_lengths(rope) - s) > FOREIGN_APART]
    d = np.linalg.norm(others[:, :2] - p[:2], axis=1)
    j = int(np.argmin(d))
    return float(d[j]), others[j]


def strand_over(rope: np.ndarray, s: float) -> float:
    """Distance from the tool point of a top-down grasp at arc length ``s`` to the nearest vertex
    of another strand lying over other rope (at least :data:`RAISED` higher; inf if none)."""
    p = frame_at(rope, s)[0]
    tool = np.array([p[0], p[1], TABLE_Z + GRASP_HEIGHT])
    raised = (np.abs(arc_lengths(rope) - s) > FOREIGN_APART) & (rope[:, 2] > p[2] + RAISED)
    return float(np.linalg.norm(rope[raised] - tool, axis=1).min()) if raised.any() else np.inf


def end_grasp(rope: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(tool point, pad direction) where the right gripper takes the right end for the pull.

    At :data:`S_END`, unless a strand lying over other rope passes within :data:`END_CLEAR` of
    the tool point there (the overhand's cover strand can pass over the end: on seeded layouts
    6, 9 and 16, 1.7-2.4 cm away, the pads closed on it, and the pull dragged the knot apart).
    Then at the point of :data:`END_SEARCH` clearest of other strands on the table, with the tool
    point moved away from the nearest by up to :data:`END_SHIFT` (half the clearance at most), so
    that the end is the rope nearest the closing pads.
    """
    if strand_over(rope, S_END) >= END_CLEAR:
        end, _, n_e = frame_at(rope, S_END)
        return end, n_e
    s = max(END_SEARCH, key=lambda s: clearance(rope, s)[0])
    d, other = clearance(rope, s)
    end, _, n_e = frame_at(rope, s)
    away = end[:2] - other[:2]
    q = end.copy()
    q[:2] += min(END_SHIFT, 0.5 * d) * away / max(float(np.linalg.norm(away)), 1e-9)
    return q, n_e


def tighten(rope: np.ndarray, pull: float = PULL, back: float = 0.0) -> list[Keyframe]:
    """Segment ``tighten``: pin the left tail past the knot; pull the right end ``pull`` m along
    the table (the end taken as :func:`end_grasp` says). With ``back`` > 0 the right end goes
    only ``pull - back`` and the left drags the pin ``back`` the other way (where the full pull
    is out of the right arm's reach)."""
    _, hi = knot_span(rope)
    pin, _, n_pin = frame_at(rope, hi + PIN_PAST_KNOT)
    end, n_e = end_grasp(rope)
    target = end + (pull - back) * PULL_DIR
    pull_to = {"right": grip_pose(target, PULL_DIR, PULL_LIFT)}
    if back > 0:
        pull_to["left"] = grip_pose(pin - back * PULL_DIR, n_pin, BACK_LIFT)
    return [
        Keyframe({"left": grip_pose(pin, n_pin, 0.08), "right": grip_pose(end, n_e, 0.08)},
                 {"left": OPEN, "right": NARROW}, 2.5),
        Keyframe({"left": grip_pose(pin, n_pin), "right": grip_pose(end, n_e)}, {}, 0.8, d_safe=0.0),
        Keyframe({}, {"left": CLOSED, "right": CLOSED}, 0.4, d_safe=0.0),
        Keyframe({"right": grip_pose(end, n_e, PULL_LIFT)}, {}, 0.5),
        Keyframe(pull_to, {}, 2.5),
        Keyframe({"right": grip_pose(target, PULL_DIR, 0.005)}, {}, 0.5, d_safe=0.0),
        Keyframe({}, {"right": OPEN}, 0.4, d_safe=0.0),
        Keyframe({"right": grip_pose(target, PULL_DIR, 0.10)}, {}, 0.6),
        Keyframe({}, {"left": OPEN}, 0.4),
        Keyframe(dict(READY), {}, 1.5),
    ]


def loop2(rope: np.ndarray, knot: tuple[float, float], over_past: float = OVER_PAST) -> list[Keyframe]:
    """Segment ``loop2``: the overhand's loop round the far side, with the first knot (the rope
    between arc lengths ``knot``) just past the carried point, crossing the left tail
    ``over_past`` past the knot."""
    lo, hi = knot
    return make_loop(rope, s_pin=hi + over_past + PIN2_PAST - OVER_PAST, s_carry=lo - CARRY_BEFORE,
                     s_swing=hi + SWING_PAST, s_over=hi + over_past, side=-1.0)


class TailsLoop(Loop):
    """The loop closed by the crossing of the two tails (the crossing spanning the most rope),
    with the first knot (arc lengths ``knot``) in it.

    Its strands for lifting (:meth:`inner_vertices` with ``clear > 0``) leave out the first knot
    and :data:`KNOT_CLEAR` either side of it.
    """

    def __init__(self, rope: np.ndarray, knot: tuple[float, float]) -> None:
        cs = crossings(rope)
        if not cs:
            raise ValueError("the rope has no crossing: no loop to work with")
        self.rope = rope
        self.knot = knot
        self.c = max(cs, key=lambda c: c.s_hi - c.s_lo)
        self.polygon = np.vstack([self.c.point[:2], rope[self.inner_vertices(), :2]])
        self.centroid = np.array([*self.polygon.mean(axis=0), self.c.point[2]])

    def inner_vertices(self, clear: float = 0.0) -> np.ndarray:
        idx = super().inner_vertices(clear)
        if clear > 0:
            a = arc_lengths(self.rope)[idx]
            lo, hi = self.knot
            idx = idx[(a < lo - KNOT_CLEAR) | (a > hi + KNOT_CLEAR)]
        if idx.size == 0:
            raise ValueError("the tails' loop has no strand clear of the first knot")
        return idx


def place_end2(rope: np.ndarray, knot: tuple[float, float], side: float = 0.0) -> list[Keyframe]:
    """Segment ``place_end2``: the right gripper sets the right end down :data:`END2_OUT`
    outside the tails' loop, beside its vertex farthest in direction ``side`` (see
    :meth:`Loop.side_point`; 0: the robot's right)."""
    q, out = TailsLoop(rope, knot).side_point(side)
    end, _, n_e = frame_at(rope, S_END)
    target = q + END2_OUT * out
    return [
        *pick("right", end, n_e, reach=2.0),
        Keyframe({"right": grip_pose(end, n_e, END2_HEIGHT)}, {}, 0.8),
        Keyframe({"right": grip_pose(target, out, END2_HEIGHT)}, {}, 1.5),
        Keyframe({"right": grip_pose(target, out, 0.005)}, {}, 0.6, d_safe=0.0),
        Keyframe({}, {"right": OPEN}, 0.4, d_safe=0.0),
        Keyframe({"right": grip_pose(target, out, 0.10)}, {}, 0.6),
        Keyframe({"right": READY["right"]}, {}, 1.0),
    ]


def cover2(rope: np.ndarray, knot: tuple[float, float], lift: float = COVER2_LIFT) -> list[Keyframe]:
    """Segment ``cover2``: the overhand's cover of the right end with the tails' loop."""
    return cover(rope, loop=TailsLoop(rope, knot), lift=lift)


@dataclass(frozen=True)
class Setting:
    """One way to tie from the overhand knot on: how far to pull (and how much of it the left drags
    back), where the tails cross, where the end goes and how high the cover lifts
    (see :func:`tighten`, :func:`loop2`, :func:`place_end2`, :func:`cover2`)."""

    pull: float = PULL
    back: float = 0.0
    over_past: float = OVER_PAST
    end_side: float = 0.0
    cover_lift: float = COVER2_LIFT


#: The settings tried, in order, when choosing by rollout. The first is the open-loop choice. The
#: last splits the pull between the arms (chosen on seeded layouts 4, 10, 16 and 17 of 0-19).
CANDIDATES: tuple[Setting, ...] = (
    Setting(),
    Setting(over_past=0.22),
    Setting(over_past=0.32),
    Setting(pull=0.45),
    Setting(end_side=0.5),
    Setting(cover_lift=0.12),
    Setting(pull=0.45, over_past=0.22, end_side=0.5),
    Setting(over_past=0.32, end_side=-0.5, cover_lift=0.12),
    Setting(back=0.2),
)


def from_tighten(setting: Setting) -> list[KeyframeFn]:
    """The keyframe functions of segments 4-7 (``tighten`` to ``cover2``) for ``setting``.

    The first knot's stretch of rope is read at the start of ``loop2`` and kept for the last two
    (the loop's strands next to the knot are not lifted).
    """
    knot: list[tuple[float, float]] = []

    def _loop2(rope: np.ndarray) -> list[Keyframe]:
        knot[:] = [knot_span(rope)]
        return loop2(rope, knot[0], setting.over_past)

    return [lambda r: tighten(r, setting.pull, setting.back), _loop2,
            lambda r: place_end2(r, knot[0], setting.end_side),
            lambda r: cover2(r, knot[0], setting.cover_lift)]


@demonstrates("SquareKnot-v0")
class SquareKnotDemonstrator(ChoosingDemonstrator):
    """Ties a square knot in seven segments (see the module).

    Args:
        env: the task's environment (``obs_mode="state"``).
        choose_by_rollout: before ``tighten``, if the overhand knot is tied, simulate segments
            4-7 of each setting in :data:`CANDIDATES` in a copy of the scene and execute the first
            that ties a square knot (the first setting if none does). False: the first setting,
            open loop.
        **params: fields of one :class:`Setting` (``pull``, ``back``, ``over_past``, ``end_side``,
            ``cover_lift``; the others keep their defaults): that setting is executed open loop,
            with no choice by rollout.

    Attributes:
        chosen: index into :data:`CANDIDATES` of the setting executed (None before ``tighten``,
            and when ``params`` set it).
        rollouts: how many candidate rollouts were simulated.
    """

    SEGMENTS = ("loop", "place_end", "cover", "tighten", "loop2", "place_end2", "cover2")
    PARAMS = {"pull": (3, "pull"), "back": (3, "back"), "over_past": (4, "over_past"),
              "end_side": (5, "end_side"), "cover_lift": (6, "cover_lift")}

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self._rest: list[KeyframeFn] = []

    def keyframes(self, k: int, rope: np.ndarray) -> list[Keyframe]:
        """Gripper keyframes of segment ``k`` given the rope's vertices (base frame)."""
        if k < 3:
            return [make_loop, place_end, cover][k](rope)
        if k == 3 and self.params:
            self._rest = from_tighten(Setting(**self.params))
        elif k == 3:
            self.chosen = 0
            if self.choose_by_rollout and knot_type(rope, lift=UP) == "3_1":
                rope = self.choose([from_tighten(c) for c in CANDIDATES])
            self._rest = from_tighten(CANDIDATES[self.chosen])
        return self._rest[k - 3](rope)
