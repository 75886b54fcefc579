"""The plate prop: a rigid dinner plate with a free joint, its shape made with trimesh (issue #32).

A plate is a shallow dish: a flat floor on the table (the foot, ``foot`` of the rim's outline)
and a thin wall (``wall`` thick) rising from the floor's edge to the rim, ``height`` above the
table. MuJoCo collides with each mesh's convex hull, so the dish is made of convex parts
(:func:`plate_parts`): the floor, and one wall piece per outline edge. Under the wall there is
free space that narrows from the rim's edge to the foot, which is where a gripper's lower finger
gets under the rim. Outlines: ``round`` (a circle of ``width``), ``oval`` (an ellipse ``length``
x ``width``) and ``rect`` (a rectangle with corners rounded by ``corner``).

Material (typical figures for a glazed stoneware dinner plate, not a measured one): 27 cm across,
0.55 kg, rim 3 cm above the table, foot about 63 % of the width, 4 mm of stoneware (the parts'
volume then gives a density of about 2,400 kg/m^3, stoneware's order); glazed ceramic on a
wooden table slides at a friction coefficient of about 0.4 (a contact takes the larger of its two
geoms' coefficients: the grippers' pads, 1.5, against the plate).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import trimesh

from lfd_env.camera import ObjectSelector
from lfd_env.props.base import Prop

if TYPE_CHECKING:
    import mujoco

    from lfd_env.physics import Physics
    from lfd_env.scene import TableParams

SHAPES = ("round", "oval", "rect")


@dataclass(frozen=True)
class PlateParams:
    """A plate's shape (m), mass (kg) and friction."""

    shape: str = "round"
    width: float = 0.27  # across (y): the diameter of a round plate
    length: float = 0.27  # along x (oval and rect); a round plate uses width
    height: float = 0.03  # the rim above the table
    foot: float = 0.63  # the foot ring's outline as a fraction of the rim's
    corner: float = 0.03  # corner radius of a rect
    wall: float = 0.004  # thickness of the floor and the wall
    mass: float = 0.55
    friction: float = 0.4
    segments: int = 48  # outline vertices
    rgba: tuple[float, float, float, float] = (0.93, 0.92, 0.87, 1.0)

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"unknown plate shape {self.shape!r}; shapes: {SHAPES}")
        for name in ("width", "length", "height", "mass", "friction"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"plate {name} must be a positive number, got {v!r}")
        if not 0.2 <= self.foot < 1.0:
            raise ValueError(f"plate foot must be in [0.2, 1) of the rim, got {self.foot!r}")
        if self.shape == "rect" and not 0 <= 2 * self.corner < min(self.width, self.length):
            raise ValueError(f"a rect plate's corner radius {self.corner} does not fit its {self.length} x {self.width}")
        if self.segments < 8:
            raise ValueError(f"plate segments must be at least 8, got {self.segments}")


def outline(p: PlateParams) -> np.ndarray:
    """The rim's outline, ``(segments, 2)`` points (x along ``length``, y along ``width``), centred."""
    t = np.linspace(0.0, 2 * np.pi, p.segments, endpoint=False)
    if p.shape == "round":
        return 0.5 * p.width * np.c_[np.cos(t), np.sin(t)]
    if p.shape == "oval":
        return 0.5 * np.c_[p.length * np.cos(t), p.width * np.sin(t)]
    # rect: a rounded rectangle, the corner arcs sampled evenly
    hx, hy, r = 0.5 * p.length - p.corner, 0.5 * p.width - p.corner, p.corner
    per = p.segments // 4
    pts = []
    for k, (cx, cy) in enumerate(((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))):
        a = np.linspace(0.5 * np.pi * k, 0.5 * np.pi * (k + 1), per, endpoint=False)
        pts.append(np.c_[cx + r * np.cos(a), cy + r * np.sin(a)])
    return np.concatenate(pts)


def plate_parts(p: PlateParams) -> list[trimesh.Trimesh]:
    """The plate's convex parts in its own frame (origin at the floor's centre on the table): the
    floor (``wall`` thick), then one wall piece per outline edge, from the floor's edge to the rim,
    ``wall`` thick along z."""
    rim = outline(p)
    foot = p.foot * rim
    t = p.wall
    parts = [trimesh.convex.convex_hull(np.r_[np.c_[foot, np.zeros(len(foot))], np.c_[foot, np.full(len(foot), t)]])]
    for i in range(len(rim)):
        j = (i + 1) % len(rim)
        q = np.array([foot[i], foot[j], rim[j], rim[i]])
        z = np.array([0.0, 0.0, p.height - t, p.height - t])
        parts.append(trimesh.convex.convex_hull(np.r_[np.c_[q, z], np.c_[q, z + t]]))
    return parts


def plate_mesh(p: PlateParams) -> trimesh.Trimesh:
    """The plate's parts as one mesh (for pictures and measurements; not watertight as a whole)."""
    return trimesh.util.concatenate(plate_parts(p))


class PlateProp(Prop):
    """A plate with a free joint, lying on the table; body, joint and geom ``<name>/plate``."""

    def __init__(self, params: PlateParams = PlateParams(), name: str = "plate") -> None:
        super().__init__(name)
        self.params = params
        self.parts = plate_parts(params)
        self.mesh = trimesh.util.concatenate(self.parts)

    def asset(self) -> str:
        out = []
        for k, m in enumerate(self.parts):
            v = " ".join(f"{x:.6f}" for x in np.asarray(m.vertices).ravel())
            f = " ".join(str(int(i)) for i in np.asarray(m.faces).ravel())
            out.append(f'<mesh name="part{k}" vertex="{v}" face="{f}"/>')
        return "".join(out)

    def worldbody(self, table: TableParams) -> str:
        p = self.params
        r, g, b, a = p.rgba
        density = p.mass / sum(m.volume for m in self.parts)  # the parts' masses by their volumes
        geoms = "".join(f'<geom name="part{k}" type="mesh" mesh="part{k}" density="{density:.3f}" '
                        f'friction="{p.friction} 0.005 0.0001" rgba="{r} {g} {b} {a}" contype="1" conaffinity="3"/>'
                        for k in range(len(self.parts)))
        return f'<body name="plate" pos="0.55 0 {table.height + 0.0005:.4f}"><freejoint name="plate"/>{geoms}</body>'

    def observed(self, model: mujoco.MjModel) -> ObjectSelector:
        return ObjectSelector(geoms=tuple(model.geom(self.scoped(f"part{k}")).id for k in range(len(self.parts))))

    def state_shapes(self, model: mujoco.MjModel) -> dict[str, tuple[int, ...]]:
        return {"plate": (7,)}

    def state_obs(self, physics: Physics) -> dict[str, np.ndarray]:
        """The plate's pose in the robot base frame: position (3) and quaternion (w, x, y, z)."""
        return {"plate": physics.body_pose_in_base(self.scoped("plate")).astype(np.float32)}
