"""Splice two demonstrations of one task: the first's segments up to a point, the second's after.

For ablations of one segment: a candidate demonstration recorded from the same start by a
demonstrator whose earlier segments are unchanged (``lfd-demos record --params`` on a later
segment's parameters) reaches the same state there, up to rounding. Spliced onto the shipped
demonstration's earlier segments (their actions, looks and states kept bit for bit), it makes a
file whose transfer differs from the shipped one's only from that segment on, so paired trials
isolate it.
"""

from __future__ import annotations

import numpy as np

from lfd_env.demos.format import Demonstration, Segment

#: Largest difference between the earlier segments' actions (in [-1, 1]): a recording made again
#: reproduces them up to float rounding.
ACTION_TOL = 1e-6
#: Largest difference (state units: m, rad, m/s) between the two demonstrations' states at the
#: splice point; more means the earlier segments did not bring the scene to the same state.
STATE_TOL = 1e-6


def splice(first: Demonstration, second: Demonstration, at: int, state_tol: float = STATE_TOL) -> Demonstration:
    """``first``'s segments ``< at`` and ``second``'s from ``at`` on.

    The spliced segment ``at`` keeps ``first``'s look and state (the scene the earlier segments
    left, bit for bit) with ``second``'s motion; the end (final look and state) and the
    demonstration's attributes are ``second``'s.

    Raises:
        ValueError: ``at`` is not a segment index of both (or is 0: nothing to keep), the segment
            names differ, the earlier segments' actions differ by more than :data:`ACTION_TOL`, or
            the states at ``at`` differ by more than ``state_tol``.
    """
    n1, n2 = len(first.segments), len(second.segments)
    if isinstance(at, bool) or not isinstance(at, (int, np.integer)) or not 0 < at < min(n1, n2):
        raise ValueError(f"splice point {at} must be a segment index of both demonstrations after the first "
                         f"(they have {n1} and {n2} segments)")
    names1, names2 = [s.name for s in first.segments], [s.name for s in second.segments]
    if names1[:at + 1] != names2[:at + 1]:
        raise ValueError(f"the demonstrations' segments differ by name: {names1} and {names2}")
    for k in range(at):
        a, b = first.segments[k].actions, second.segments[k].actions
        if a.shape != b.shape or not np.allclose(a, b, rtol=0.0, atol=ACTION_TOL):
            raise ValueError(f"segment {k} ({names1[k]}) has other actions in the two demonstrations: the "
                             "scenes at the splice point are not the same")
    gap = float(np.max(np.abs(first.segments[at].state - second.segments[at].state)))
    if not gap <= state_tol:
        raise ValueError(f"the states at segment {at} ({names1[at]}) differ by {gap:.3g} (more than {state_tol:g})")
    segs = list(first.segments[:at])
    for k in range(at, n2):
        s = second.segments[k]
        scene = first.segments[k] if k == at else s
        segs.append(Segment(name=s.name, look_points=scene.look_points, state=scene.state, actions=s.actions,
                            joints=s.joints, tool_poses=s.tool_poses, gripper=s.gripper))
    attrs = dict(second.attrs)
    attrs["spliced_at"] = int(at)
    return Demonstration(segs, attrs, final_points=second.final_points, final_state=second.final_state)


__all__ = ["ACTION_TOL", "STATE_TOL", "splice"]
