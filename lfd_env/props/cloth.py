"""The cloth prop: a T-shirt as a 2-D flexcomp shell, meshed on a square grid (issue #31, part 2).

The shirt's outline is a T in its own frame: x runs from the hem (x = 0) to the collar
(x = ``body_length``), y across, centred; the sleeves stand out at the top, ``sleeve_width``
along x and ``sleeve_length`` beyond the body's sides. The outline is cut into square cells of
``spacing`` and each cell into two triangles (alternating diagonals, so that the mesh has no
preferred fold direction); :func:`shirt_mesh` returns it as a ``trimesh.Trimesh``.

Sizes (:data:`SHIRT_SIZES`) are a small child's shirts, not an adult's: the table's near edge is
0.36 m ahead of the robot's base and its arms reach the table top-down, 0.22 m to the side of
the centre line (where the L's sleeve corners lie), only to about 0.72 m ahead (IK of the pinch
pose, session 23), so the whole shirt must lie within about 0.34 m along x to be reached, seen
and on the table. The L (0.27 x 0.30 m body) does, turned by up to 5 degrees; the session-22 L
(0.32 x 0.36) did not, and its sleeves were missed.

The physics (measured on MuJoCo 4.0.1 with this mesh, scratch runs of session 21, a 3 cm grid
of the session-21 large shirt, 0.32 x 0.36 m: 186 vertices, 312 triangles): edges held by equality constraints (the cloth
does not stretch), bending only (``elastic2d="bend"``) with a Young's modulus of 5 kPa at 2 mm
thickness (a bending stiffness of about 3e-6 N m, a thin cotton jersey's order), contact with the
table and itself (``selfcollide="auto"``). Laid flat it stays flat; a sleeve tip pinched and
carried over the body folds the sleeve in; the hem corners carried to the collar fold the shirt
in half. A physics step of the cloth alone took about 4.5 ms under load (50 per env step).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np
import trimesh

from lfd_env import grasp, integrity
from lfd_env.camera import ObjectSelector
from lfd_env.props.base import Prop

if TYPE_CHECKING:
    from lfd_env.physics import Physics
    from lfd_env.scene import TableParams


@dataclass(frozen=True)
class ShirtParams:
    """A T-shirt's size (m), its mesh spacing and its material."""

    body_width: float = 0.27
    body_length: float = 0.30  # hem to collar
    sleeve_length: float = 0.09  # beyond the body's side
    sleeve_width: float = 0.12  # along the body, from the collar down
    spacing: float = 0.03  # grid cell
    mass: float = 0.12  # kg
    young: float = 5e3  # Pa (bending only)
    thickness: float = 0.002  # m
    radius: float = 0.003  # m, contact radius of the shell
    friction: float = 0.8
    rgba: tuple[float, float, float, float] = (0.2, 0.5, 0.8, 1.0)

    def cells(self) -> tuple[int, int, int, int]:
        """(cells along x, cells across the body, cells per sleeve across, cells of sleeve along x)."""
        n = lambda v: int(round(v / self.spacing))  # noqa: E731
        return n(self.body_length), n(self.body_width), n(self.sleeve_length), n(self.sleeve_width)


#: The sizes of the paper's generalisation test (a large shirt demonstrated, others executed).
#: Each is one 3 cm cell smaller than the next in width and length; their sleeves are three cells
#: long, as the L's: a sleeve two cells
#: (6 cm) long cannot bend flat over the shoulder on this grid and stood up as a flap (measured,
#: session 22: the M's sleeve tips stayed 0.26 of its length from their landing points).
SHIRT_SIZES = {
    "S": ShirtParams(body_width=0.21, body_length=0.24, sleeve_length=0.09, sleeve_width=0.09),
    "M": ShirtParams(body_width=0.24, body_length=0.27, sleeve_length=0.09, sleeve_width=0.09),
    "L": ShirtParams(),
}


def shirt_mesh(p: ShirtParams) -> trimesh.Trimesh:
    """The flat shirt (z = 0) in its own frame: hem at x = 0, collar at x = ``body_length``,
    centred in y. Vertex order: by x, then by y."""
    nx, nb, ns, nw = p.cells()
    if min(nx, nb) < 2 or ns < 1 or not 1 <= nw <= nx:
        raise ValueError(f"shirt too small for its spacing {p.spacing} m: {p}")
    ny = nb + 2 * ns
    cells = np.zeros((nx, ny), bool)
    cells[:, ns:ns + nb] = True
    cells[nx - nw:, :] = True
    used = np.zeros((nx + 1, ny + 1), bool)
    for i, j in zip(*np.nonzero(cells)):
        used[i:i + 2, j:j + 2] = True
    index = -np.ones(used.shape, int)
    index[used] = np.arange(int(used.sum()))
    ij = np.argwhere(used).astype(float)
    vertices = np.c_[ij[:, 0] * p.spacing, (ij[:, 1] - 0.5 * ny) * p.spacing, np.zeros(len(ij))]
    faces = []
    for i, j in zip(*np.nonzero(cells)):
        a, b, c, d = index[i, j], index[i + 1, j], index[i + 1, j + 1], index[i, j + 1]
        faces += [(a, b, c), (a, c, d)] if (i + j) % 2 else [(a, b, d), (b, c, d)]
    return trimesh.Trimesh(vertices, np.array(faces), process=False)


def shirt_keypoints(mesh: trimesh.Trimesh) -> dict[str, int]:
    """Vertex indices of the shirt's outer corners: the sleeve tips on the collar's line (left: +y,
    right: -y) and the hem's corners."""
    v = mesh.vertices
    top, hem = v[:, 0].max(), v[:, 0].min()
    at = lambda mask, key: int(np.flatnonzero(mask)[key(v[mask, 1])])  # noqa: E731
    return {
        "left_sleeve": at(np.isclose(v[:, 0], top), np.argmax),
        "right_sleeve": at(np.isclose(v[:, 0], top), np.argmin),
        "left_hem": at(np.isclose(v[:, 0], hem), np.argmax),
        "right_hem": at(np.isclose(v[:, 0], hem), np.argmin),
    }


#: Contact bits. The cloth (contype 2, conaffinity 3) touches the table, the floor, itself and the
#: robot's links, but not the fingers and pads (contype 8, conaffinity 1 in a cloth scene; the
#: table still stops them): a pinch is the grasp constraint, and finger contacts with a 3 mm
#: shell snagged it. Measured (session 22, the L shirt, layout seed 3): the pads closed on a
#: vertex pushed it into the cloth around them; opened, they carried the sleeve up and dragged
#: the body's corner 9 cm as the arm left.
CLOTH_CONTYPE, CLOTH_CONAFFINITY, FINGER_CONTYPE = 2, 3, 8


class ClothProp(Prop):
    """A T-shirt lying flat on the table (its vertices are placed by the task's layout).

    Its flex is ``<name>/cloth``; vertex k's body ``<name>/cloth_<k>`` (three slide joints each,
    like the rope's).
    """

    FLEX = "cloth"

    def __init__(self, params: ShirtParams = ShirtParams(), name: str = "shirt") -> None:
        super().__init__(name)
        self.params = params
        self.mesh = shirt_mesh(params)

    @property
    def flex_name(self) -> str:
        """The flex's name in the scene."""
        return self.scoped(self.FLEX)

    #: The cloth has no perturbation handles (its tasks vary its placement instead).
    handle_names: list[str] = []

    def attach(self, spec: mujoco.MjSpec, table: TableParams) -> None:
        """The grippers' grasp constraints (one per arm: a pinch holds one vertex), the fingers'
        contact bits (see :data:`FINGER_CONTYPE`), then the shirt."""
        grasp.add_grasp_equalities(spec, self.scoped(f"{self.FLEX}_0"), 1)
        fingers = [g for g in spec.geoms if g.name.endswith(("_finger_col", "_pad_col"))]
        if not fingers:
            raise ValueError("the cloth prop needs the PR2's finger geoms (*_finger_col, *_pad_col) in the scene")
        for g in fingers:
            g.contype = FINGER_CONTYPE
        super().attach(spec, table)

    def grasper(self, physics: Physics) -> grasp.Grasper:
        """Pinching: a closing gripper holds the cloth's vertex nearest its tool point between the pads."""
        return grasp.Grasper(physics, 1)

    def monitor(self, physics: Physics, slab: integrity.TableSlab | None) -> integrity.RopeMonitor:
        """The cloth's integrity check: no mesh edge stretched, no vertex through the table."""
        e = self.mesh.edges_unique
        rest = np.linalg.norm(self.mesh.vertices[e[:, 1]] - self.mesh.vertices[e[:, 0]], axis=1)
        return integrity.RopeMonitor(physics.rope_bodies, rest, slab, edges=e, name="cloth")

    def worldbody(self, table: TableParams) -> str:
        p = self.params
        rest = self.mesh.vertices + np.array([table.front + 0.06, 0.0, table.height + p.radius + 0.001])
        pts = " ".join(f"{x:.6f}" for x in rest.ravel())
        elems = " ".join(str(int(i)) for i in self.mesh.faces.ravel())
        r, g, b, a = p.rgba
        return f"""
    <flexcomp name="{self.FLEX}" type="direct" dim="2" point="{pts}" element="{elems}" radius="{p.radius}"
              mass="{p.mass}" rgba="{r} {g} {b} {a}">
      <edge equality="true" solref="0.002 1"/>
      <elasticity young="{p.young}" poisson="0.2" thickness="{p.thickness}" elastic2d="bend"/>
      <contact solref="0.004 1" solimp="0.95 0.99 0.0001" friction="{p.friction} 0.005 0.0001" condim="3"
               selfcollide="auto" contype="{CLOTH_CONTYPE}" conaffinity="{CLOTH_CONAFFINITY}"/>
    </flexcomp>"""

    def _flex(self, model: mujoco.MjModel) -> int:
        f = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, self.flex_name)
        if f < 0:
            raise ValueError(f"the model has no flex {self.flex_name!r} (was the cloth prop attached?)")
        return f

    def vertices(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """The cloth's vertex positions (n, 3), world frame, in the mesh's order."""
        f = self._flex(model)
        a, n = model.flex_vertadr[f], model.flex_vertnum[f]
        return data.flexvert_xpos[a:a + n].copy()

    def observed(self, model: mujoco.MjModel) -> ObjectSelector:
        """The cloth's flex: the cloud is the shirt's visible surface."""
        return ObjectSelector(flexes=(self._flex(model),))

    def state_shapes(self, model: mujoco.MjModel) -> dict[str, tuple[int, ...]]:
        return {"cloth": (len(self.mesh.vertices), 3)}

    def state_obs(self, physics: Physics) -> dict[str, np.ndarray]:
        """``cloth``: the vertices (n, 3) in the base frame."""
        return {"cloth": physics.world_to_base(self.vertices(physics.model, physics.data)).astype(np.float32)}
