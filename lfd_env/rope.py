"""The rope: a 1D flexcomp discrete elastic rod, its parameters and its MJCF.

Physical parameters (see DESIGN.md's measurements on MuJoCo 4.0.1):

- length 1.2 m: the PR2 reaches a table top-down within about 0.8 m of its shoulder axes, and
  the Kinect sees about 1.1 m across the table there, so the rope must lie within about
  0.3 x 1.1 m to be both reachable and seen whole; a 1.2 m rope does so in a gentle wave
  (bend radius above 25 cm), a 1.5 m rope only in curls of 6 cm radius. DESIGN's rope-handling
  measurements (loops, tails of 35-40 cm) were made with 1.2 m;
- radius 6 mm (1.2 cm thick, like the paper's rope), 64 vertices (1.9 cm apart: about 1.6
  diameters, so a tied knot's strands can lie against each other);
- mass 0.06 kg (a light cotton rope);
- ``young = 1e5`` Pa, i.e. a bending stiffness E I = E pi r^4 / 4 of about 1e-4 N m^2: with
  2e6 Pa the rope sprang back straight after release, with 1e5 a loop stays a loop;
- friction 1.0 (rope on wood and on itself);
- inextensible edges (``<edge equality="true">``, stiff ``solref``) and stiff contact
  (``solref="0.002 1" solimp="0.95 0.99 0.0001"``): with softer contact strands passed through
  each other under a few newtons.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
    return f"""
    <flexcomp name="{name}" type="direct" dim="1" point="{pts}" radius="{params.radius}"
              mass="{params.mass}" rgba="{r} {g} {b} {a}">
      <edge equality="true" solref="0.0005 1"/>
      <elasticity young="{params.young}" poisson="{params.poisson}" damping="{params.damping}"/>
      <contact solref="0.002 1" solimp="0.95 0.99 0.0001" friction="{params.friction} 0.005 0.0001"
               condim="3" selfcollide="auto" contype="1" conaffinity="3"/>
    </flexcomp>"""
