"""Simulated grasping: attach the rope between the finger pads to the gripper.

When a gripper's command goes from open to closed, the rope inside the grasp region (a box
between the finger pads, in the tool frame) is attached to the gripper's palm by ``connect``
equality constraints whose anchors are set for the current configuration, so attaching does not
yank the rope. A strand is a run of consecutive rope vertices in the region; the gripper holds
the vertex nearest the tool point of each of the nearest ``max_strands`` strands (a task
setting: 1 for most tasks, 2 where two turns are carried side by side between the pads, as a real
gripper carries them). Opening releases everything. A close that finds no rope in the region is a
miss. What each gripper holds is part of the environment's state (:meth:`Grasper.get_state`),
because MuJoCo's state does not include equality anchors.

A grasp holds up to :data:`HOLD_FORCE`: a strand whose constraint carries more after a physics
step slips out of the gripper (:meth:`Grasper.enforce_hold`), as rope slips between the pads of
a real parallel gripper. The bound is what this rope can carry without stretching: its edges are
soft constraints on light vertices, and pulled with 10 N between two grippers they begin to give
(measured), while the shipped demonstrations never pull harder than 4.7 N.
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
#: Largest force (N) a grasp constraint carries before the strand slips out of the gripper.
HOLD_FORCE = 8.0

_EQ_PREFIX = {"left": "l_grasp", "right": "r_grasp"}


def eq_names(arm: str, max_strands: int) -> tuple[str, ...]:
    """Names of ``arm``'s grasp constraints, one per strand it can hold."""
    p = _EQ_PREFIX[arm]
    return tuple(p if k == 0 else f"{p}_{k + 1}" for k in range(max_strands))


def add_grasp_equalities(spec: mujoco.MjSpec, first_rope_body: str, max_strands: int = 1) -> None:
    """Add the inactive ``connect`` constraints (per arm, one per strand) the grasper re-targets at
    run time to the scene's ``spec``; ``first_rope_body``: the scene's name of a rope vertex body.

    They compile as the MJCF ``<connect name=... body1=rope body2=palm anchor="0 0 0"
    active="false" solref="0.004 1" solimp="0.95 0.99 0.001"/>`` does, number for number."""
    if max_strands < 1:
        raise ValueError(f"max_strands must be at least 1, got {max_strands}")
    for arm in _EQ_PREFIX:
        palm = f"{robot._PREFIX[arm]}_gripper_palm_link"
        for name in eq_names(arm, max_strands):
            e = spec.add_equality(name=name, type=mujoco.mjtEq.mjEQ_CONNECT, objtype=mujoco.mjtObj.mjOBJ_BODY,
                                  name1=first_rope_body, name2=palm, active=False)
            e.solref = [0.004, 1.0]
            e.solimp = [0.95, 0.99, 0.001, 0.5, 2.0]  # the last two: MuJoCo's defaults
            e.data[0:3] = 0.0  # the anchor; the rest keeps the spec's defaults, as MJCF does


def strand_vertices(candidates: np.ndarray, max_strands: int) -> list[int]:
    """One vertex per strand among ``candidates`` (vertex indices sorted nearest first): a strand
    is a run of consecutive indices, represented by its nearest vertex; the strands are returned
    nearest first, at most ``max_strands``."""
    cand = np.asarray(candidates, dtype=int)
    if cand.size == 0:
        return []
    order = np.sort(cand)
    run_id = np.cumsum(np.r_[0, np.diff(order) > 1])  # run of each sorted index
    run_of = dict(zip(order.tolist(), run_id.tolist()))
    chosen: list[int] = []
    seen: set[int] = set()
    for v in cand.tolist():
        if run_of[v] not in seen:
            seen.add(run_of[v])
            chosen.append(v)
            if len(chosen) == max_strands:
                break
    return chosen


class Grasper:
    """Decides and holds grasps for both grippers, each holding up to ``max_strands`` strands."""

    def __init__(self, physics: Physics, max_strands: int = 1) -> None:
        self.physics = physics
        self.max_strands = int(max_strands)
        m = physics.model
        self.eq = {arm: [m.equality(name).id for name in eq_names(arm, self.max_strands)] for arm in robot.ARMS}
        self.palm = {arm: m.body(f"{robot._PREFIX[arm]}_gripper_palm_link").id for arm in robot.ARMS}
        #: Every vertex each gripper holds, one per strand, nearest the tool point first.
        self.strands: dict[str, tuple[int, ...]] = {arm: () for arm in robot.ARMS}

    @property
    def held(self) -> dict[str, int | None]:
        """The vertex each gripper holds nearest its tool point (None: nothing)."""
        return {arm: (s[0] if s else None) for arm, s in self.strands.items()}

    @property
    def state_size(self) -> int:
        """Length of :meth:`get_state`: per arm and strand slot, [vertex, anchor (3)]."""
        return 8 * self.max_strands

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
        """Try to grasp with ``arm`` whose pads are ``gap`` apart: the nearest strands between the
        pads (at most ``max_strands``) are held. Returns the vertex nearest the tool point, or None
        (a miss)."""
        if self.strands[arm]:
            return self.strands[arm][0]
        for vertex in strand_vertices(self.region_candidates(arm, gap), self.max_strands):
            self.attach(arm, vertex)
        return self.held[arm]

    def attach(self, arm: str, vertex: int, anchor_palm: np.ndarray | None = None) -> None:
        """Attach rope vertex ``vertex`` to ``arm``'s palm where it is now (or at ``anchor_palm``),
        as one more strand held."""
        k = len(self.strands[arm])
        if k >= self.max_strands:
            raise ValueError(f"the {arm} gripper already holds {k} strand(s), the most this task allows")
        ph, m, d = self.physics, self.physics.model, self.physics.data
        body = int(ph.rope_bodies[vertex])
        palm = self.palm[arm]
        if anchor_palm is None:
            R = d.xmat[palm].reshape(3, 3)
            anchor_palm = (d.xpos[body] - d.xpos[palm]) @ R
        e = self.eq[arm][k]
        m.eq_obj1id[e] = body
        m.eq_obj2id[e] = palm
        m.eq_data[e, 0:3] = 0.0  # on the vertex body, at the vertex
        m.eq_data[e, 3:6] = anchor_palm
        d.eq_active[e] = 1
        self.strands[arm] += (int(vertex),)

    def enforce_hold(self, max_force: float = HOLD_FORCE) -> list[str]:
        """Release every strand whose grasp constraint carried more than ``max_force`` (N) in the
        last physics step (it slips out of the gripper); returns the arms that lost their grasp.

        An arm that loses one strand lets go of all (a parallel gripper holding two strands side
        by side loses its pinch on both). Reading the forces does not change the simulation.
        """
        if not (self.strands["left"] or self.strands["right"]):
            return []
        d = self.physics.data
        ne = d.ne  # equality rows come first among the constraint rows
        if ne == 0:
            return []
        ids, forces = d.efc_id[:ne], d.efc_force[:ne]
        eq_rows = d.efc_type[:ne] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        slipped = []
        for arm in robot.ARMS:
            for e in self.eq[arm][:len(self.strands[arm])]:
                rows = eq_rows & (ids == e)
                if np.dot(forces[rows], forces[rows]) > max_force * max_force:
                    slipped.append(arm)
                    break
        for arm in slipped:
            self.open(arm)
        return slipped

    def open(self, arm: str) -> None:
        """Release whatever ``arm`` holds."""
        for e in self.eq[arm]:
            self.physics.data.eq_active[e] = 0
        self.strands[arm] = ()

    def reset(self) -> None:
        """Release both grippers."""
        for arm in robot.ARMS:
            self.open(arm)

    # ---- state ------------------------------------------------------------------------------
    def get_state(self) -> np.ndarray:
        """What each gripper holds: per arm (left, right) and strand slot, [vertex (-1: none), anchor
        in the palm frame (3)]."""
        out: list[float] = []
        for arm in robot.ARMS:
            for k in range(self.max_strands):
                if k < len(self.strands[arm]):
                    out += [float(self.strands[arm][k]), *self.physics.model.eq_data[self.eq[arm][k], 3:6]]
                else:
                    out += [-1.0, 0.0, 0.0, 0.0]
        return np.array(out)

    def set_state(self, state: np.ndarray) -> None:
        """Restore a vector from :meth:`get_state`."""
        s = np.asarray(state, dtype=float)
        if s.shape != (self.state_size,):
            raise ValueError(f"grasp state must have shape ({self.state_size},), got {s.shape}")
        n = len(self.physics.rope_bodies)
        for arm, slots in zip(robot.ARMS, s.reshape(2, self.max_strands, 4)):
            self.open(arm)
            for slot in slots:
                v = int(slot[0])
                if v < 0:
                    break
                if v >= n:
                    raise ValueError(f"grasp state names rope vertex {v} but the rope has {n}")
                self.attach(arm, v, anchor_palm=slot[1:4])
