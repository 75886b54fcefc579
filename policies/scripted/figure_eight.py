"""A scripted demonstrator that ties a figure-eight knot in the rope lying on the table.

The figure-eight is the twist knot with two half twists: the overhand's clasp (the end inside a
loop, under the loop's strand) on a loop whose neck is twisted twice. Four segments, each planned
from the rope as it lies at the segment's start:

1. ``loop``: the overhand's loop (:func:`policies.scripted.overhand.make_loop`): the tail laid
   over the standing part, the first half twist.
2. ``twist``: the right gripper lifts the loop's apex (its point farthest from the crossing),
   turns it half a turn about the vertical and lays it back a little farther out. The loop's two
   sides wind once round each other: a second crossing, the standing side on top, which splits the
   loop into a small lobe at the neck and a far lobe.
3. ``place_end``: the overhand's end placement (:func:`policies.scripted.overhand.place_end`) at
   the far lobe's upper right, with a shorter drag than the overhand's: a long drag pulls the tail
   tight and untwists the loop.
4. ``cover``: the overhand's cover (:func:`policies.scripted.overhand.cover`) with the far lobe:
   the end inside it, under its strand.

The closure (both ends lifted) then reads ``4_1``. Why the twist comes before ``place_end``:
twisting a loop whose end lies beside it catches the tail in the twist.
"""

from __future__ import annotations

import numpy as np

from policies.scripted import demonstrates
from policies.scripted.base import READY, ScriptedDemonstrator
from policies.scripted.motion import Keyframe
from policies.scripted.overhand import (
    CLOSED,
    GRASP_HEIGHT,
    OPEN,
    TABLE_Z,
    Loop,
    cover,
    make_loop,
    place_end,
)
from policies.scripted.rope_features import arc_lengths, down_pose, frame_at

# segment 2 (twist)
TWIST_HEIGHT = 0.12  # m, the apex is lifted this high to turn (5 cm: the sides do not cross)
TWIST_TURN = np.pi  # rad about the vertical, counter-clockwise seen from above (the other way
#   round the new crossing has the tail's side on top and undoes the first one)
APEX_OUT = 0.03  # m, the apex is laid down this much farther from the crossing

# segment 3 (place_end)
END_SIDE = np.deg2rad(45.0)  # the end goes to the far lobe's vertex farthest up and to the right
END_DRAG_RUN = 0.09  # m (0.12: 15/20 seeded layouts, the loop untwisted on 2; the overhand's 0.22 untwists more)


def turned_pose(p: np.ndarray, across: np.ndarray, turn: float = 0.0, height: float = 0.0) -> np.ndarray:
    """Top-down tool pose at ``p`` with the pad opening ``across`` turned by ``turn`` rad about
    the vertical, ``height`` above the grasp height."""
    c, s = np.cos(turn), np.sin(turn)
    a = np.array([c * across[0] - s * across[1], s * across[0] + c * across[1], 0.0])
    return down_pose(np.array([p[0], p[1], TABLE_Z + GRASP_HEIGHT + height]), a)


def twist(rope: np.ndarray) -> list[Keyframe]:
    """Segment ``twist``: lift the loop's apex, turn it half a turn, lay it back farther out."""
    loop = Loop(rope)
    idx = loop.inner_vertices()
    i = idx[int(np.argmax(np.linalg.norm(rope[idx, :2] - loop.c.point[:2], axis=1)))]
    p, _, n = frame_at(rope, float(arc_lengths(rope)[i]))
    if n[0] < 0:  # pads opening away from the robot: the turn starts from a comfortable wrist
        n = -n
    out = rope[i] - loop.c.point
    out[2] = 0.0
    laid = p + APEX_OUT * out / np.linalg.norm(out)
    return [
        Keyframe({"right": turned_pose(p, n, 0.0, 0.08)}, {"right": OPEN}, 1.5),
        Keyframe({"right": turned_pose(p, n)}, {}, 0.8, d_safe=0.0),
        Keyframe({}, {"right": CLOSED}, 0.4, d_safe=0.0),
        Keyframe({"right": turned_pose(p, n, 0.0, TWIST_HEIGHT)}, {}, 1.0),
        # two quarter turns: each keyframe's IK then takes the wrist the intended way round
        Keyframe({"right": turned_pose(p, n, TWIST_TURN / 2, TWIST_HEIGHT)}, {}, 0.8),
        Keyframe({"right": turned_pose(p, n, TWIST_TURN, TWIST_HEIGHT)}, {}, 0.8),
        Keyframe({"right": turned_pose(laid, n, TWIST_TURN, 0.01)}, {}, 1.2, d_safe=0.0),
        Keyframe({}, {"right": OPEN}, 0.4, d_safe=0.0),
        Keyframe({"right": turned_pose(laid, n, TWIST_TURN, 0.10)}, {}, 0.6),
        Keyframe({"right": READY["right"]}, {}, 1.0),
    ]


def place_end_at_lobe(rope: np.ndarray) -> list[Keyframe]:
    """Segment ``place_end``: the end dragged in to the far lobe's upper right."""
    return place_end(rope, side=END_SIDE, drag_run=END_DRAG_RUN)


@demonstrates("FigureEightKnot-v0")
class FigureEightDemonstrator(ScriptedDemonstrator):
    """Ties a figure-eight knot (``4_1``) in four segments: loop, twist, place_end, cover.

    Reads ``observation["rope"]`` (privileged); every feature is found again from the rope at the
    start of each segment.
    """

    SEGMENTS = ("loop", "twist", "place_end", "cover")
    PARAMS = {"s_pin": (0, "s_pin"), "s_carry": (0, "s_carry"), "s_swing": (0, "s_swing"), "s_over": (0, "s_over"),
              "cover_lift": (3, "lift"), "cover_beyond": (3, "beyond")}

    def keyframes(self, k: int, rope: np.ndarray) -> list[Keyframe]:
        """Gripper keyframes of segment ``k`` given the rope's vertices (base frame)."""
        return [make_loop, twist, place_end_at_lobe, cover][k](rope, **self.segment_kwargs(k))
