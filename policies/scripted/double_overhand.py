"""A scripted demonstrator that ties a double overhand knot (``5_1``) in the rope on the table.

The double overhand is the overhand whose end goes through the loop twice: seen from above, a
two-turn coil with the end passed in under both turns. Three segments, each planned from the rope
as it lies at the segment's start:

1. ``loop``: the overhand's loop (:func:`policies.scripted.overhand.make_loop`).
2. ``coil``: the left gripper pins the standing part 20 cm beyond the loop's neck; the right
   gripper carries the tail 20 cm from its end round the loop's near side and over the standing
   part just beyond the neck, and lays it down on the far side. The loop tightens into a small
   inner turn with a second turn round it; the end lies just outside the outer turn.
3. ``cover``: the left gripper closes across both turns where they lie nearest the end (pads
   9 cm open: it holds both strands, which needs the task's two-strand grasp), lifts them only
   3 cm, carries them past the end and lays them down. The end then lies inside the inner turn,
   under both.

The knot is sensitive to small differences in how the coil falls: the same settings tie it from
some layouts and leave the end outside the inner turn, or the coil dragged, from others. So the
demonstrator chooses its settings by rollout: before the coil it simulates the coil and the
cover of each setting in :data:`CANDIDATES` in a copy of the scene, from the state it is in,
and executes the first that ties the knot. This is planning with the task's own physics as the
model, as a person might try a knot in their head; the executed run is one ordinary episode, and
by determinism it ends as its rollout did. ``choose_by_rollout=False`` runs the first setting
open loop.

The paper's demonstration has five segments; here the second turn is made in one carry and the
end is passed under both turns in one cover, so three suffice. A higher lift or a longer carry
drags the whole coil along; a shorter one lets the end spring back out of the inner turn.
"""

from __future__ import annotations

import numpy as np

from policies.scripted import demonstrates
from policies.scripted.base import READY
from policies.scripted.motion import Keyframe
from policies.scripted.rollout import ChoosingDemonstrator
from policies.scripted.overhand import (
    OPEN,
    S_END,
    first_loop,
    grip_pose,
    lay_down_and_leave,
    make_loop,
    pick,
    pin_and_pick_up,
)
from policies.scripted.rope_features import arc_lengths, crossings, frame_at, point_at

# segment 2 (coil)
PIN_BEYOND = 0.20  # m along the rope past the neck, where the left gripper pins the standing part
S_COIL = 0.20  # m from the end, the tail point the right gripper carries
NEAR_OUT = 0.05  # m, the carry passes this far outside the loop's nearest point (robot side)
OVER_BEYOND_NECK = 0.06  # m along the standing part past the neck, where the carry crosses it ...
LAY_BEYOND = 0.08  # m, ... and is laid this far beyond it, on the far side
COIL_HEIGHT = 0.07  # m, the carried point above the grasp height

# segment 3 (cover)
COVER_GAP = 0.09  # m, pads open across both turns
COVER_LIFT = 0.03  # m
COVER_BEYOND = 0.16  # m, the turns are laid this far past the end
COVER_DWELL = 1.0  # s held down before letting go (the rope settles round the end)
TURN_APART = 0.12  # m along the rope: vertices closer than this belong to the same turn
MAX_TURN_SEP = 0.09  # m, turns farther apart than this where the end lies do not fit between the pads


def coil(rope: np.ndarray, s_coil: float = S_COIL) -> list[Keyframe]:
    """Segment ``coil``: pin the standing part; carry the tail point ``s_coil`` from the end round
    the loop's near side and over the standing part, laying a second turn round the loop."""
    c = first_loop(rope)
    a = arc_lengths(rope)
    pin, _, n_pin = frame_at(rope, c.s_hi + PIN_BEYOND)
    g, _, n_g = frame_at(rope, s_coil)
    in_loop = (a > c.s_lo) & (a < c.s_hi)
    near_x = float(rope[in_loop, 0].min()) - NEAR_OUT
    x, _, n_x = frame_at(rope, c.s_hi + OVER_BEYOND_NECK)
    far = n_x if n_x[0] >= 0 else -n_x  # across the standing part, away from the robot
    far = np.array([far[0], far[1], 0.0]) / np.linalg.norm(far[:2])
    drop = x + LAY_BEYOND * far
    h = COIL_HEIGHT
    return [
        *pin_and_pick_up(pin, n_pin, g, n_g),
        Keyframe({"right": grip_pose(np.array([near_x, g[1], g[2]]), n_g, h)}, {}, 1.2),
        Keyframe({"right": grip_pose(np.array([near_x, x[1], g[2]]), n_x, h)}, {}, 1.5),
        Keyframe({"right": grip_pose(x, n_x, h)}, {}, 1.0),
        *lay_down_and_leave(drop, n_x, pin, n_pin),
    ]


def coil_vertices(rope: np.ndarray) -> np.ndarray:
    """Indices of the vertices in the coil: between the first and last crossing along the rope,
    2 cm in from each."""
    cs = crossings(rope)
    if not cs:
        raise ValueError("the rope has no crossing: no coil to cover")
    a = arc_lengths(rope)
    lo, hi = min(c.s_lo for c in cs), max(c.s_hi for c in cs)
    return np.flatnonzero((a > lo + 0.02) & (a < hi - 0.02))


def turns_nearest(rope: np.ndarray, p: np.ndarray) -> tuple[int, int]:
    """(the coil vertex nearest ``p`` seen from above, the nearest vertex of the other turn to it)."""
    a = arc_lengths(rope)
    idx = coil_vertices(rope)
    i1 = int(idx[np.argmin(np.linalg.norm(rope[idx, :2] - p[:2], axis=1))])
    other = idx[np.abs(a[idx] - a[i1]) > TURN_APART]
    if other.size == 0:
        raise ValueError("the coil has a single turn: no second turn to cover with")
    i2 = int(other[np.argmin(np.linalg.norm(rope[other, :2] - rope[i1, :2], axis=1))])
    return i1, i2


def cover_both(rope: np.ndarray, lift: float = COVER_LIFT, beyond: float = COVER_BEYOND) -> list[Keyframe]:
    """Segment ``cover``: the left gripper holds both turns where they lie nearest the end, lifts
    them ``lift`` and lays them ``beyond`` past the end: the end inside the inner turn, under both."""
    end = point_at(rope, S_END)
    i1, i2 = turns_nearest(rope, end)
    q1, q2 = rope[i1], rope[i2]
    sep = float(np.linalg.norm((q2 - q1)[:2]))
    if sep > MAX_TURN_SEP:
        raise ValueError(f"the turns lie {sep:.3f} m apart near the end: too far apart for one grasp")
    mid, across = 0.5 * (q1 + q2), q2 - q1
    out = end - mid
    out[2] = 0.0
    d = float(np.linalg.norm(out))
    out /= d
    laid = mid + (d + 0.5 * sep + beyond) * out
    return [
        *pick("left", mid, across, reach=1.5, gap=COVER_GAP),
        Keyframe({"left": grip_pose(mid, across, lift)}, {}, 1.0),
        Keyframe({"left": grip_pose(laid, across, lift)}, {}, 1.0),
        Keyframe({"left": grip_pose(laid, across, 0.01)}, {}, 1.5, d_safe=0.0),
        Keyframe({"left": grip_pose(laid, across, 0.01)}, {}, COVER_DWELL, d_safe=0.0),
        Keyframe({}, {"left": OPEN}, 0.4, d_safe=0.0),
        Keyframe({"left": grip_pose(laid, across, 0.01)}, {}, 0.1, d_safe=0.0),
        Keyframe({"left": grip_pose(laid, across, 0.10)}, {}, 0.6),
        Keyframe(dict(READY), {}, 1.5),
    ]


#: The (coil, cover) settings tried, in order, when choosing by rollout: the tail point carried
#: (m from the end) and the cover's (lift, beyond) in m. The first is the open-loop choice.
CANDIDATES: tuple[tuple[float, tuple[float, float]], ...] = tuple(
    (s_coil, cover) for s_coil in (S_COIL, 0.17) for cover in ((COVER_LIFT, COVER_BEYOND), (COVER_LIFT, 0.12), (0.05, 0.16)))


@demonstrates("DoubleOverhandKnot-v0")
class DoubleOverhandDemonstrator(ChoosingDemonstrator):
    """Ties a double overhand knot in three segments: loop, coil, cover (see the module).

    Args:
        env: the task's environment (``obs_mode="state"``).
        choose_by_rollout: before the coil, simulate the coil and cover of each setting in
            :data:`CANDIDATES` in a copy of the scene (the task's own physics, from the state now)
            and execute the first that ties the knot (the first setting if none does). False: the
            first setting, open loop.

    Attributes:
        chosen: index into :data:`CANDIDATES` of the setting executed (None before the coil).
        rollouts: how many candidate rollouts were simulated.
    """

    SEGMENTS = ("loop", "coil", "cover")
    GUARD_REFINE = True

    def keyframes(self, k: int, rope: np.ndarray) -> list[Keyframe]:
        """Gripper keyframes of segment ``k`` given the rope's vertices (base frame)."""
        if k == 0:
            return make_loop(rope)
        if self.chosen is None:
            if self.choose_by_rollout:
                rope = self.choose([[lambda r, s=s_coil: coil(r, s), lambda r, a=lift, b=beyond: cover_both(r, a, b)]
                                    for s_coil, (lift, beyond) in CANDIDATES])
            else:
                self.chosen = 0
        s_coil, (lift, beyond) = CANDIDATES[self.chosen]
        return coil(rope, s_coil) if k == 1 else cover_both(rope, lift, beyond)
