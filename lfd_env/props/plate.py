"""The plate prop: a rigid dinner plate with a free joint, its shape made with trimesh (issue #32).

A plate is a shallow dish: a flat foot ring on the table and a rim ``height`` above it, wider
than the foot. MuJoCo collides with a mesh's convex hull, so the plate is that hull, a frustum
from the foot's outline (z = 0) to the rim's (z = ``height``); its underside rises from the foot
to the rim's edge, which is where a gripper's lower finger gets under it. Outlines: ``round``
(a circle of ``width``), ``oval`` (an ellipse ``length`` x ``width``) and ``rect`` (a rectangle
with corners rounded by ``corner``).

Material (typical figures for a glazed stoneware dinner plate, not a measured one): 27 cm across,
0.55 kg, rim 2.5 cm above the table, foot ring about 63 % of the width; glazed ceramic on a
wooden table slides at a friction coefficient of about 0.4 (the contact takes the larger of the
two geoms' coefficients: the grippers' pads, 1.5, against the plate).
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
    height: float = 0.025  # the rim above the table
    foot: float = 0.63  # the foot ring's outline as a fraction of the rim's
    corner: float = 0.03  # corner radius of a rect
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


def plate_mesh(p: PlateParams) -> trimesh.Trimesh:
    """The plate as a closed convex mesh: the hull of the foot's outline at z = 0 and the rim's at
    z = ``height`` (the plate's frame: origin at the foot's centre on the table)."""
    rim = outline(p)
    pts = np.r_[np.c_[p.foot * rim, np.zeros(len(rim))], np.c_[rim, np.full(len(rim), p.height)]]
    return trimesh.convex.convex_hull(pts)


class PlateProp(Prop):
    """A plate with a free joint, lying on the table; body, joint and geom ``<name>/plate``."""

    def __init__(self, params: PlateParams = PlateParams(), name: str = "plate") -> None:
        super().__init__(name)
        self.params = params
        self.mesh = plate_mesh(params)

    def asset(self) -> str:
        v = " ".join(f"{x:.6f}" for x in np.asarray(self.mesh.vertices).ravel())
        f = " ".join(str(int(i)) for i in np.asarray(self.mesh.faces).ravel())
        return f'<mesh name="plate" vertex="{v}" face="{f}"/>'

    def worldbody(self, table: TableParams) -> str:
        p = self.params
        r, g, b, a = p.rgba
        return (f'<body name="plate" pos="0.55 0 {table.height + 0.001:.4f}"><freejoint name="plate"/>'
                f'<geom name="plate" type="mesh" mesh="plate" mass="{p.mass}" friction="{p.friction} 0.005 0.0001" '
                f'rgba="{r} {g} {b} {a}" contype="1" conaffinity="3"/></body>')

    def observed(self, model: mujoco.MjModel) -> ObjectSelector:
        return ObjectSelector(geoms=(model.geom(self.scoped("plate")).id,))

    def state_shapes(self, model: mujoco.MjModel) -> dict[str, tuple[int, ...]]:
        return {"plate": (7,)}

    def state_obs(self, physics: Physics) -> dict[str, np.ndarray]:
        """The plate's pose in the robot base frame: position (3) and quaternion (w, x, y, z)."""
        return {"plate": physics.body_pose_in_base(self.scoped("plate")).astype(np.float32)}
