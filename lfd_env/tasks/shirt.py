"""T-shirt folding (issue #31, part 2): a shirt lies flat on the table, to be folded as in the paper:
both sleeves in, then the shirt in half, hem onto collar.

Success is judged from the cloth's vertices alone (no frame is remembered from the layout):

- each sleeve in: the sleeve's tip lies, seen from above, within :data:`SLEEVE_TOL` (a fraction of
  the body's length) of the point of the collar line it lands on when the sleeve is folded over
  at the shoulder (the collar-line vertex ``sleeve_length`` inside the body's side);
- folded in half: each hem corner lies within :data:`HEM_TOL` of its collar corner (the body's
  top corner on the same side);
- the top-down area at most :data:`AREA_MAX` of the flat shirt's (about 0.39 for an ideal fold of
  the L shirt: half the body).

Neither gripper may hold the cloth.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd_env.catalogue import TaskSpec, task
from lfd_env.env import LfdEnv
from lfd_env.props.cloth import SHIRT_SIZES, ClothProp, shirt_keypoints
from lfd_env.scene import RobotPose, SceneSpec

SLEEVE_TOL = 0.2
HEM_TOL = 0.2
AREA_MAX = 0.55
#: Grid (m) on which the top-down area is counted.
AREA_CELL = 0.01
#: m ahead of the base: the laid shirt lies between these (the near one 2 cm behind the table's
#: edge; the far one where the arms still reach the sleeves' corners top-down, see
#: :mod:`lfd_env.props.cloth`), placed uniformly along x within them.
REACH_X = (0.38, 0.71)
#: Up to this yaw (deg) either way: the L turned by 5 degrees spans 0.33 m along x, all of REACH_X.
MAX_YAW = 5.0
#: rad, the head's tilt (the knots' 1.0 sees the table only from about 0.37 m ahead).
HEAD_TILT = 1.2


def top_down_area(vertices: np.ndarray, faces: np.ndarray, cell: float = AREA_CELL) -> float:
    """The area (m^2) the triangles cover seen from above, counted on a ``cell`` grid."""
    xy = vertices[:, :2]
    lo, hi = xy.min(axis=0) - cell, xy.max(axis=0) + cell
    gx = np.arange(lo[0], hi[0], cell) + 0.5 * cell
    gy = np.arange(lo[1], hi[1], cell) + 0.5 * cell
    P = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1).reshape(-1, 2)
    a, b, c = xy[faces[:, 0]], xy[faces[:, 1]], xy[faces[:, 2]]
    covered = np.zeros(len(P), bool)

    for k in range(0, len(faces), 64):  # triangles in chunks: points x triangles sign tests
        A, B, C = a[k:k + 64], b[k:k + 64], c[k:k + 64]
        d1 = (B[:, 0] - A[:, 0]) * (P[:, None, 1] - A[:, 1]) - (B[:, 1] - A[:, 1]) * (P[:, None, 0] - A[:, 0])
        d2 = (C[:, 0] - B[:, 0]) * (P[:, None, 1] - B[:, 1]) - (C[:, 1] - B[:, 1]) * (P[:, None, 0] - B[:, 0])
        d3 = (A[:, 0] - C[:, 0]) * (P[:, None, 1] - C[:, 1]) - (A[:, 1] - C[:, 1]) * (P[:, None, 0] - C[:, 0])
        inside = ((d1 >= 0) & (d2 >= 0) & (d3 >= 0)) | ((d1 <= 0) & (d2 <= 0) & (d3 <= 0))
        covered |= inside.any(axis=1)
    return float(covered.sum() * cell * cell)


@task(TaskSpec("ShirtFold-v0", 400, demos="shirt_fold.h5", tags=("cloth",)))
class ShirtFoldEnv(LfdEnv):
    """A T-shirt lying flat on the table in front of the PR2, to be folded: both sleeves in, then the
    shirt in half, hem onto collar (the paper's T-shirt task).

    ## Description
    The shirt (:mod:`lfd_env.props.cloth`: a flexcomp shell on a 3 cm grid, sizes ``S``, ``M``,
    ``L``) lies flat, hem toward the robot, within reach of both arms and in view of the head
    camera. The robot sees it as a point cloud and pinches it with both grippers
    (:mod:`lfd_env.grasp`: a gripper closing on the cloth holds its nearest vertex).

    ## Action Space
    As the knot tasks (:class:`lfd_env.tasks.knots.KnotEnv`): ``pd_joint_pos`` (default)
    ``Box(-1, 1, (16,))`` mapped onto the joint ranges [left arm 7, left gripper gap, right arm 7,
    right gripper gap], ``pd_joint_delta_pos`` and ``pd_ee_delta_pose`` (``Box(-1, 1, (14,))``).
    NaN, infinite or wrongly shaped actions raise ``ValueError``.

    ## Observation Space
    ``Dict``: ``points`` float32 ``(obs_points, 3)``: the cloth's pixels in the head camera's depth
    image in the robot base frame (m); ``robot`` float32 ``(16,)``: measured joints.
    ``obs_mode="state"`` adds ``cloth`` float32 ``(n, 3)``: the shirt's vertices (privileged;
    n = 96, 114, 140 vertices for S, M, L).

    ## Rewards
    Sparse: 1.0 on the step the shirt is folded (see the module), else 0.

    ## Starting State and Randomisation
    The shirt turned up to :data:`MAX_YAW` degrees, placed uniformly along x within :data:`REACH_X`
    (m ahead of the base), its centre up to 3 cm sideways, flat on the table; the arms start
    raised to the sides and the head tilted to :data:`HEAD_TILT`. ``reset(options={"state": s})``
    restores a saved state. The cloth has no ``perturb`` option (its layout varies instead).

    ## Episode End
    Terminates on success; truncated by the time limit or by a physics error.

    ## Arguments
    ``size``: ``"S"``, ``"M"`` or ``"L"`` (:data:`lfd_env.props.cloth.SHIRT_SIZES`); the rest as
    :class:`lfd_env.env.LfdEnv`.

    ## Version History
    v0: initial release.
    """

    def __init__(self, size: str = "L", **kwargs: Any) -> None:
        if size not in SHIRT_SIZES:
            raise ValueError(f"unknown shirt size {size!r}; sizes: {sorted(SHIRT_SIZES)}")
        self.size = size
        self.shirt = SHIRT_SIZES[size]
        super().__init__(**kwargs)
        self._init_kwargs["size"] = size
        mesh = self.spec_scene.deformable.mesh
        self._faces = np.asarray(mesh.faces)
        self._keys = shirt_keypoints(mesh)
        self._targets = self._fold_targets(mesh.vertices)
        self._flat_area = top_down_area(np.asarray(mesh.vertices), self._faces)

    def _scene_spec(self) -> SceneSpec:
        return SceneSpec(robot=RobotPose(head_tilt=HEAD_TILT), props=(ClothProp(self.shirt),))

    def _fold_targets(self, v: np.ndarray) -> dict[str, int]:
        """Mesh vertices where each keypoint should end: the sleeve tips' landing points on the collar
        line, the hem corners' collar corners."""
        top = np.isclose(v[:, 0], v[:, 0].max())
        half = 0.5 * self.shirt.body_width
        inner = half - self.shirt.sleeve_length

        def nearest(mask: np.ndarray, y: float) -> int:
            idx = np.flatnonzero(mask)
            return int(idx[np.argmin(np.abs(v[idx, 1] - y))])

        return {"left_sleeve": nearest(top, inner), "right_sleeve": nearest(top, -inner),
                "left_hem": nearest(top, half), "right_hem": nearest(top, -half)}

    def _layout(self, rng: np.random.Generator) -> None:
        v = np.asarray(self.spec_scene.deformable.mesh.vertices, dtype=float)
        centre = 0.5 * (v.max(axis=0) + v.min(axis=0))
        yaw = np.deg2rad(rng.uniform(-MAX_YAW, MAX_YAW))
        c, s = np.cos(yaw), np.sin(yaw)
        xy = (v[:, :2] - centre[:2]) @ np.array([[c, s], [-s, c]])
        lo, hi = REACH_X[0] - xy[:, 0].min(), REACH_X[1] - xy[:, 0].max()
        if lo > hi + 0.005:
            raise RuntimeError(f"the {self.size} shirt turned {np.rad2deg(yaw):.1f} deg does not fit within {REACH_X}")
        # (the L turned by the full 5 degrees is 0.2 mm longer than REACH_X: it then lies between
        # the placements that touch either end)
        xy += np.array([rng.uniform(min(lo, hi), max(lo, hi)), rng.uniform(-0.03, 0.03)])
        z = self.spec_scene.table.height + self.shirt.radius + 0.001
        self.physics.set_rope_vertices(np.c_[xy, np.full(len(v), z)])  # the base's xy is the world's

    def _evaluate(self) -> dict[str, Any]:
        v = self.physics.rope_vertices("world")
        scale = self.shirt.body_length
        gaps = {k: float(np.linalg.norm(v[self._keys[k], :2] - v[t, :2]) / scale) for k, t in self._targets.items()}
        area = top_down_area(v, self._faces) / self._flat_area
        released = self.grasper is None or all(h is None for h in self.grasper.held.values())
        folded = (max(gaps["left_sleeve"], gaps["right_sleeve"]) <= SLEEVE_TOL
                  and max(gaps["left_hem"], gaps["right_hem"]) <= HEM_TOL and area <= AREA_MAX)
        return {"success": bool(folded and released), "area_ratio": area,
                **{f"{k}_gap": g for k, g in gaps.items()}}
