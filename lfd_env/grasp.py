"""Simulated grasping: attach the rope point between the finger pads to the gripper.

When a gripper's command goes from open to closed, the rope vertex nearest the tool point
inside the grasp region (a box between the finger pads, in the tool frame) is attached to the
gripper's palm by a ``connect`` equality constraint whose anchors are set for the current
configuration, so attaching does not yank the rope. Opening releases it. A close that finds
no rope in the region is a miss. Which vertex each gripper holds is part of the environment's
state (:meth:`Grasper.get_state`), because MuJoCo's state does not include equality anchors.
"""

from __future__ import annotations

import mujoco
import numpy as np

from lfd_env import robot
from lfd_env.physics import Physics

#: Grasp region in the tool frame (x: approach, y: across the pads, z: pad height).
GRASP_DEPTH = 0.015  # m, half-depth along the approach axis (3 cm deep in all)
GRASP_HALF_HEIGHT = 0.01  # m, half the pad height
GRASP_MAX_HALF_WIDTH = 0.045  # m, never wider than the fully open pads

EQ_NAME = {"left": "l_grasp", "right": "r_grasp"}


def grasp_equalities_xml(first_rope_body: str) -> str:
    """The two inactive ``connect`` constraints the grasper re-targets at run time."""
    out = []
    for arm, name in EQ_NAME.items():
        palm = f"{robot._PREFIX[arm]}_gripper_palm_link"
        out.append(f'<connect name="{name}" body1="{first_rope_body}" body2="{palm}" anchor="0 0 0" '
                   f'active="false" solref="0.004 1" solimp="0.95 0.99 0.001"/>')
    return "\n    ".join(out)


class Grasper:
    """Decides and holds grasps for both grippers."""

    def __init__(self, physics: Physics) -> None:
        self.physics = physics
        m = physics.model
        self.eq = {arm: m.equality(name).id for arm, name in EQ_NAME.items()}
        self.palm = {arm: m.body(f"{robot._PREFIX[arm]}_gripper_palm_link").id for arm in robot.ARMS}
        self.held: dict[str, int | None] = {arm: None for arm in robot.ARMS}

    def region_candidates(self, arm: str, gap: float) -> np.ndarray:
        """Indices of rope vertices inside the grasp region of ``arm`` with pads ``gap`` apart."""
        ph = self.physics
        site = ph.tool_site[arm]
        R = ph.data.site_xmat[site].reshape(3, 3)
        local = (ph.rope_vertices("world") - ph.data.site_xpos[site]) @ R
        half_w = min(0.5 * gap, GRASP_MAX_HALF_WIDTH) + ph.rope_radius
        inside = ((np.abs(local[:, 0]) <= GRASP_DEPTH) & (np.abs(local[:, 1]) <= half_w)
                  & (np.abs(local[:, 2]) <= GRASP_HALF_HEIGHT + ph.rope_radius))
        idx = np.flatnonzero(inside)
        return idx[np.argsort(np.linalg.norm(local[idx], axis=1))]

    def close(self, arm: str, gap: float) -> int | None:
        """Try to grasp with ``arm`` whose pads are ``gap`` apart; returns the vertex or None (miss)."""
        if self.held[arm] is not None:
            return self.held[arm]
        cand = self.region_candidates(arm, gap)
        if len(cand) == 0:
            return None
        self.attach(arm, int(cand[0]))
        return self.held[arm]

    def attach(self, arm: str, vertex: int, anchor_palm: np.ndarray | None = None) -> None:
        """Attach rope vertex ``vertex`` to ``arm``'s palm where it is now (or at ``anchor_palm``)."""
        ph, m, d = self.physics, self.physics.model, self.physics.data
        body = int(ph.rope_bodies[vertex])
        palm = self.palm[arm]
        if anchor_palm is None:
            R = d.xmat[palm].reshape(3, 3)
            anchor_palm = (d.xpos[body] - d.xpos[palm]) @ R
        e = self.eq[arm]
        m.eq_obj1id[e] = body
        m.eq_obj2id[e] = palm
        m.eq_data[e, 0:3] = 0.0  # on the vertex body, at the vertex
        m.eq_data[e, 3:6] = anchor_palm
        d.eq_active[e] = 1
        self.held[arm] = vertex

    def open(self, arm: str) -> None:
        """Release whatever ``arm`` holds."""
        self.physics.data.eq_active[self.eq[arm]] = 0
        self.held[arm] = None

    def reset(self) -> None:
        """Release both grippers."""
        for arm in robot.ARMS:
            self.open(arm)

    # ---- state ------------------------------------------------------------------------------
    STATE_SIZE = 8  # per arm: held vertex (-1 for none), anchor in the palm frame (3)

    def get_state(self) -> np.ndarray:
        """What each gripper holds: [vertex_l, anchor_l(3), vertex_r, anchor_r(3)]."""
        out = []
        for arm in robot.ARMS:
            v = self.held[arm]
            anchor = self.physics.model.eq_data[self.eq[arm], 3:6] if v is not None else np.zeros(3)
            out += [-1.0 if v is None else float(v), *anchor]
        return np.array(out)

    def set_state(self, state: np.ndarray) -> None:
        """Restore a vector from :meth:`get_state`."""
        s = np.asarray(state, dtype=float)
        if s.shape != (self.STATE_SIZE,):
            raise ValueError(f"grasp state must have shape ({self.STATE_SIZE},), got {s.shape}")
        n = len(self.physics.rope_bodies)
        for k, arm in enumerate(robot.ARMS):
            v = int(s[4 * k])
            if v < 0:
                self.open(arm)
            elif v < n:
                self.attach(arm, v, anchor_palm=s[4 * k + 1:4 * k + 4])
            else:
                raise ValueError(f"grasp state names rope vertex {v} but the rope has {n}")
