"""The rope prop: a 1D flexcomp discrete elastic rod, its parameters, its MJCF and its handles.

:class:`RopeProp` is what a task puts in its scene: the rod, the mocap handles that drag it for
the paper's perturbation (:mod:`lfd_env.perturb`) and the grippers' grasp constraints
(:mod:`lfd_env.grasp`). Its elements are named ``rope/...`` in the scene (``rope/rope_0`` is the
first vertex's body, ``rope/rope`` the flex).

Physical parameters (measurements on MuJoCo 4.0.1: docs/simulation.md, docs/rope.md):

- length 1.2 m: the PR2 reaches a table top-down within about 0.8 m of its shoulder axes, and
  the Kinect sees about 1.1 m across the table there, so the rope must lie within about
  0.3 x 1.1 m to be both reachable and seen whole; a 1.2 m rope does so in a gentle wave
  (bend radius above 25 cm), a 1.5 m rope only in curls of 6 cm radius. The rope-handling
  measurements (loops, tails of 35-40 cm) were made with 1.2 m;
- radius 6 mm (1.2 cm thick, like the paper's rope), 64 vertices (1.9 cm apart: about 1.6
  diameters, so a tied knot's strands can lie against each other);
- mass 0.06 kg (a light cotton rope);
- ``young = 1e5`` Pa, i.e. a bending stiffness E I = E pi r^4 / 4 of about 1e-4 N m^2: with
  2e6 Pa the rope sprang back straight after release, with 1e5 a loop stays a loop;
- friction 1.0 (rope on wood and on itself);
- no rolling friction by default (``condim="3"``), though it is wrong: MuJoCo 4 gives an open
  rod a twist joint per edge, so a rope pushed sideways *rolls* across the table with nothing
  but its tiny twist inertia to stop it. Measured (session 19): a straight rope set sliding
  across its length at 0.1 m/s was still moving at 0.067 m/s 50 ms later (friction 1.0 stops it
  in 10 ms), and dragging its middle 10 cm moved its ends 10 cm, the whole rope rolling
  sideways. ``rolling_friction=ROLLING_RESISTANCE`` (friction x radius: the torque the sliding
  friction exerts about the rope's axis, ``condim="6"``) stops that: the slide stops within
  50 ms and the ends move 14 mm, the geometric minimum of a 10 cm V (docs/rope.md). A real rope
  does not roll freely: it is not round, and rolling one part twists the rest. It becomes the
  default only once a paired ablation shows it costs no knots (issue #29, item 5), with the
  demonstrations recorded again;
- inextensible edges (``<edge equality="true">``, stiff ``solref``) and stiff contact
  (``solref="0.002 1" solimp="0.95 0.99 0.0001"``): with softer contact strands passed through
  each other under a few newtons.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from lfd_env import grasp, integrity, perturb
from lfd_env.camera import ObjectSelector
from lfd_env.props.base import Prop

if TYPE_CHECKING:
    from lfd_env.physics import Physics
    from lfd_env.scene import TableParams


#: Rolling friction (m) that stops the rope rolling across the table: friction 1.0 x radius 6 mm.
ROLLING_RESISTANCE = 0.006


@dataclass(frozen=True)
class RopeParams:
    """Physical parameters of the rope (SI units)."""

    length: float = 1.2  # m
    radius: float = 0.006  # m
    vertices: int = 64
    mass: float = 0.06  # kg
    young: float = 1e5  # Pa
    poisson: float = 0.3
    damping: float = 0.0  # s, Rayleigh damping of the elasticity
    friction: float = 1.0
    rolling_friction: float = 0.0  # m; 0: free rolling (condim 3); ROLLING_RESISTANCE: the candidate
    rgba: tuple[float, float, float, float] = (0.85, 0.35, 0.15, 1.0)

    @property
    def spacing(self) -> float:
        """Rest distance between consecutive vertices (m)."""
        return self.length / (self.vertices - 1)


def rope_xml(params: RopeParams, name: str = "rope") -> str:
    """The ``<flexcomp>`` element of the rope, defined straight along x from the origin.

    The rod's rest shape is straight: bending stiffness pulls toward straight, as a real rope's
    does (weakly), whatever layout the rope is laid in; tasks lay it out through the vertex
    joints (:meth:`lfd_env.physics.Physics.set_rope_vertices`).
    """
    straight = np.zeros((params.vertices, 3))
    straight[:, 0] = np.linspace(0.0, params.length, params.vertices)
    pts = " ".join(f"{v:.6f}" for v in straight.ravel())
    r, g, b, a = params.rgba
    if not (np.isfinite(params.rolling_friction) and params.rolling_friction >= 0):
        raise ValueError(f"rolling_friction must be a finite length >= 0 (m), got {params.rolling_friction!r}")
    condim, roll = (6, params.rolling_friction) if params.rolling_friction > 0 else (3, 0.0001)
    return f"""
    <flexcomp name="{name}" type="direct" dim="1" point="{pts}" radius="{params.radius}"
              mass="{params.mass}" rgba="{r} {g} {b} {a}">
      <edge equality="true" solref="0.0005 1"/>
      <elasticity young="{params.young}" poisson="{params.poisson}" damping="{params.damping}"/>
      <contact solref="0.002 1" solimp="0.95 0.99 0.0001" friction="{params.friction} 0.005 {roll}"
               condim="{condim}" selfcollide="auto" contype="1" conaffinity="3"/>
    </flexcomp>"""



class RopeProp(Prop):
    """The rope with its perturbation handles and the grippers' grasp constraints.

    Args:
        params: the rope's physical parameters.
        grasp_strands: strands one gripper can hold at once (one grasp constraint per arm and strand).
        name: the prop's name (its elements' prefix).
    """

    #: The flexcomp's own name (the flex is ``<name>/rope``, vertex k's body ``<name>/rope_<k>``).
    FLEX = "rope"

    def __init__(self, params: RopeParams, grasp_strands: int = 1, name: str = "rope") -> None:
        super().__init__(name)
        self.params = params
        self.grasp_strands = int(grasp_strands)
        if self.grasp_strands < 1:
            raise ValueError(f"grasp_strands must be at least 1, got {grasp_strands}")

    @property
    def flex_name(self) -> str:
        """The flex's name in the scene."""
        return self.scoped(self.FLEX)

    def vertex_body(self, k: int) -> str:
        """The scene's name of vertex ``k``'s body."""
        return self.scoped(f"{self.FLEX}_{k}")

    @property
    def handle_names(self) -> list[str]:
        """The scene's names of the perturbation handles (each a mocap body and its constraint)."""
        return [self.scoped(perturb.handle_name(k)) for k in range(perturb.MAX_POINTS)]

    def worldbody(self, table: TableParams) -> str:
        return perturb.handles_xml(f"{self.FLEX}_0")[0] + rope_xml(self.params, self.FLEX)

    def equality(self) -> str:
        return perturb.handles_xml(f"{self.FLEX}_0")[1]

    def attach(self, spec: mujoco.MjSpec, table: TableParams) -> None:
        """The grippers' grasp constraints (in the scene, since they join the robot and the rope),
        then the rope and its handles."""
        grasp.add_grasp_equalities(spec, self.vertex_body(0), self.grasp_strands)
        super().attach(spec, table)

    def observed(self, model: mujoco.MjModel) -> ObjectSelector:
        """The rope's flex: the cloud is the rope's visible surface."""
        return ObjectSelector(flexes=(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_FLEX, self.flex_name),))

    def state_shapes(self, model: mujoco.MjModel) -> dict[str, tuple[int, ...]]:
        return {"rope": (self.params.vertices, 3)}

    def state_obs(self, physics: Physics) -> dict[str, np.ndarray]:
        """``rope``: the vertices (n, 3) in the base frame."""
        return {"rope": physics.rope_vertices().astype(np.float32)}

    def grasper(self, physics: Physics) -> grasp.Grasper:
        """The grippers' grasping of this rope (its constraints were added by :meth:`attach`)."""
        return grasp.Grasper(physics, self.grasp_strands)

    def monitor(self, physics: Physics, slab: integrity.TableSlab | None) -> integrity.RopeMonitor:
        """The rope's integrity check (stretch, through the table) for every physics step."""
        return integrity.RopeMonitor(physics.rope_bodies, self.params.spacing, slab)
