"""Signed distances between the planned arms and everything else, and their linearisation.

Pairs checked (``mj_geomDistance`` ignores contype/conaffinity, so the robot's geoms, which do
not collide with each other in the physics, are checked here):

- every geom of a planned arm against every collidable geom outside the robot (table, floor,
  poles, props), except flexes (the rope: ``mj_geomDistance`` does not handle them) and bodies
  the caller excludes (the object being held);
- geoms of the bodies the caller marks ``props_only`` (the fingers, which must touch the table to
  grasp what lies on it) against props only: world bodies other than the table and the floor;
- every geom of a planned arm against every geom of the other arm (both arms planned: both move;
  one arm planned: the other is a fixed obstacle at its given configuration);
- the arm's geoms beyond the shoulder against the robot's body (base, torso, head).

A cheap broad phase (bounding spheres, boxes' oriented bounds, planes) skips pairs that are
farther apart than the check distance before calling ``mj_geomDistance``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import mujoco
import numpy as np

from policies.trajopt.kinematics import BASE_BODY, Kinematics

_PLANE = int(mujoco.mjtGeom.mjGEOM_PLANE)
_BOX = int(mujoco.mjtGeom.mjGEOM_BOX)
#: Arm bodies that stay next to the torso; they are not checked against the robot's own body.
_SHOULDER_BODIES = ("shoulder_pan_link", "shoulder_lift_link")


@dataclass
class PairDistances:
    """Distances of the pairs within the check distance at one configuration.

    Attributes:
        pair: indices into :attr:`CollisionChecker.pairs` (m,).
        dist: signed distances (m,), metres.
        fromto: nearest points (m, 6): on the first geom, then on the second (world frame).
    """

    pair: np.ndarray
    dist: np.ndarray
    fromto: np.ndarray


def _subtree(model: mujoco.MjModel, root: int) -> set[int]:
    out = {root}
    for b in range(root + 1, model.nbody):
        if model.body_parentid[b] in out:
            out.add(b)
    return out


class CollisionChecker:
    """Collision pairs of the planned arms, their distances and distance Jacobians.

    Args:
        kin: the planner's kinematics (its private ``MjData`` is where distances are measured).
        exclude_bodies: names of bodies (with their subtrees) not to check, e.g. a held object.
        props_only: names of arm bodies (with their subtrees) checked against props only, not
            against the table, the floor, the robot or the other arm. Their pairs come last, so
            a scene without props has exactly the pairs it would have with these bodies excluded.
    """

    def __init__(self, kin: Kinematics, exclude_bodies: Iterable[str] = (), props_only: Iterable[str] = ()) -> None:
        m = kin.model
        self.kin = kin
        self.model = m
        robot = _subtree(m, m.body(BASE_BODY).id)
        excluded: set[int] = set()
        for name in exclude_bodies:
            excluded |= _subtree(m, m.body(name).id)
        only_props: set[int] = set()
        for name in props_only:
            only_props |= _subtree(m, m.body(name).id)
        table = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "table")
        not_props = {0} | (_subtree(m, table) if table >= 0 else set())  # the floor and the table
        flex_bodies = set(int(b) for b in m.flex_vertbodyid) if m.nflex else set()
        arm_of_body: dict[int, str] = {}
        for arm in ("left", "right"):
            p = arm[0]
            for b in _subtree(m, m.body(f"{p}_shoulder_pan_link").id):
                arm_of_body[b] = arm
        collidable = [g for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]]
        world, body, arm_geoms = [], [], {"left": [], "right": []}
        prop_checked: dict[str, list[int]] = {"left": [], "right": []}
        for g in collidable:
            b = int(m.geom_bodyid[g])
            if b in excluded or b in flex_bodies:
                continue
            if b in only_props and b in arm_of_body:
                prop_checked[arm_of_body[b]].append(g)
            elif b in arm_of_body:
                arm_geoms[arm_of_body[b]].append(g)
            elif b in robot:
                body.append(g)
            else:
                world.append(g)
        shoulder = {m.body(f"{a[0]}_{s}").id for a in ("left", "right") for s in _SHOULDER_BODIES}
        planned = list(kin.arms)
        pairs: list[tuple[int, int]] = []
        for arm in planned:
            for g in arm_geoms[arm]:
                pairs += [(g, o) for o in world]
                if m.geom_bodyid[g] not in shoulder:
                    pairs += [(g, o) for o in body]
        if len(planned) == 2:
            pairs += [(g, h) for g in arm_geoms["left"] for h in arm_geoms["right"]]
        else:
            other = "left" if planned[0] == "right" else "right"
            pairs += [(g, h) for g in arm_geoms[planned[0]] for h in arm_geoms[other]]
        props = [o for o in world if int(m.geom_bodyid[o]) not in not_props]
        for arm in planned:
            pairs += [(g, o) for g in prop_checked[arm] for o in props]
        self.pairs = np.array(pairs, dtype=int).reshape(-1, 2)
        moving = {g for a in planned for g in arm_geoms[a]}
        self._moves2 = np.array([g2 in moving for _, g2 in pairs], dtype=bool)
        self._body1 = m.geom_bodyid[self.pairs[:, 0]].copy()
        self._body2 = m.geom_bodyid[self.pairs[:, 1]].copy()
        g2 = self.pairs[:, 1]
        self._plane2 = m.geom_type[g2] == _PLANE
        self._box2 = m.geom_type[g2] == _BOX
        self._rb1 = m.geom_rbound[self.pairs[:, 0]].copy()
        self._rb2 = m.geom_rbound[g2].copy()
        self._size2 = m.geom_size[g2].copy()
        self._fromto = np.zeros(6)

    def pair_names(self, k: int) -> tuple[str, str]:
        """Names of the two geoms of pair ``k``."""
        g1, g2 = self.pairs[k]
        return self.model.geom(int(g1)).name, self.model.geom(int(g2)).name

    def _lower_bounds(self) -> np.ndarray:
        """Cheap lower bounds on every pair's distance at the current configuration."""
        d = self.kin.data
        c1 = d.geom_xpos[self.pairs[:, 0]]
        c2 = d.geom_xpos[self.pairs[:, 1]]
        R2 = d.geom_xmat[self.pairs[:, 1]].reshape(-1, 3, 3)
        local = np.einsum("kji,kj->ki", R2, c1 - c2)  # centre of geom 1 in geom 2's frame
        lb = np.linalg.norm(c1 - c2, axis=1) - self._rb1 - self._rb2
        if self._box2.any():
            outside = np.maximum(np.abs(local) - self._size2, 0.0)
            lb = np.where(self._box2, np.maximum(lb, np.linalg.norm(outside, axis=1) - self._rb1), lb)
        # A plane's rbound is 0 (unbounded): use the height above it.
        lb = np.where(self._plane2, local[:, 2] - self._rb1, lb)
        return lb

    def distances(self, check: float) -> PairDistances:
        """Signed distances of all pairs closer than ``check`` (m), at the kinematics' state."""
        m, d = self.model, self.kin.data
        cand = np.flatnonzero(self._lower_bounds() < check)
        idx, dist, ft = [], [], []
        for k in cand:
            g1, g2 = self.pairs[k]
            r = mujoco.mj_geomDistance(m, d, int(g1), int(g2), check, self._fromto)
            if r < check:
                idx.append(k)
                dist.append(r)
                ft.append(self._fromto.copy())
        return PairDistances(np.array(idx, dtype=int), np.array(dist), np.array(ft).reshape(-1, 6))

    def gradients(self, pd: PairDistances) -> np.ndarray:
        """Jacobians (m, n) of the signed distances with respect to the planned joints.

        Requires the kinematics' state to include ``mj_comPos`` (``set_q(..., jacobians=True)``).
        The separating normal points from the first geom to the second, so the distance grows as
        the second geom's nearest point moves along it and the first's moves against it.
        """
        d = self.kin.data
        out = np.zeros((len(pd.pair), self.kin.n))
        for i, k in enumerate(pd.pair):
            a, b = pd.fromto[i, :3], pd.fromto[i, 3:]
            v = b - a
            nv = np.linalg.norm(v)
            if nv > 1e-9:
                normal = v / nv * (1.0 if pd.dist[i] >= 0 else -1.0)
            else:  # touching: fall back to the direction between the geoms' centres
                g1, g2 = self.pairs[k]
                c = d.geom_xpos[g2] - d.geom_xpos[g1]
                normal = c / max(np.linalg.norm(c), 1e-12)
            row = -normal @ self.kin.point_jacobian(a, int(self._body1[k]))
            if self._moves2[k]:
                row += normal @ self.kin.point_jacobian(b, int(self._body2[k]))
            out[i] = row
        return out
