"""Physics integrity: detect the rope breaking down (stretching, passing through the table).

MuJoCo's rope is a chain of light vertices held together by soft equality constraints. Pulled
hard enough between two heavy, stiffly servoed arms it stretches (measured: 15 % to 5,000 % when
both grippers hold it and the arms are driven apart), and pressed hard into the table it is pushed
through the top. Neither happens with a real rope, so neither may pass silently: the environment
checks these bounds and truncates the episode, naming the cause in ``info["physics_error"]``:
the table after every physics step (a strand can pass through the 4 cm top within one env step),
the stretch after every env step (a stretched rope stays stretched, while contacts pushing apart
strands laid overlapping stretch an edge for a few milliseconds: 23 % for 6 ms, measured on an
ideal clove hitch laid round the pole, settled to 1.6 % within 20 ms).

Measured on the shipped demonstrations' replays (MuJoCo 4.0.1): the longest edge stays within
0.8 % of its rest length, and no vertex centre goes below the table top (the deepest, 0.5 mm
above it, a gripper pad pressing the rope). The bounds leave an order of magnitude of margin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: An edge longer than this fraction above its rest length means the rope has stretched.
STRETCH_BOUND = 0.10
#: A vertex centre this far (m) below the table's top surface, over the table, is inside the table.
PENETRATION_BOUND = 0.005


@dataclass(frozen=True)
class TableSlab:
    """The table top as an axis-aligned box in the world frame (m)."""

    x_range: tuple[float, float]
    y_range: tuple[float, float]
    top: float
    thickness: float


def rope_stretch(points: np.ndarray, rest: float) -> float:
    """Largest relative stretch of an edge of the rope polyline ``points`` (n, 3): 0 at rest length."""
    edges = np.linalg.norm(np.diff(points, axis=0), axis=1)
    return float(edges.max() / rest - 1.0)


def table_penetration(points: np.ndarray, slab: TableSlab) -> float:
    """How deep (m) the deepest vertex centre over the table lies below its top surface, counting
    only vertices within the table top's slab (rope fallen to the floor is not in the table); 0 if none."""
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    inside = ((x > slab.x_range[0]) & (x < slab.x_range[1]) & (y > slab.y_range[0]) & (y < slab.y_range[1])
              & (z < slab.top) & (z > slab.top - slab.thickness))
    if not inside.any():
        return 0.0
    return float(slab.top - z[inside].min())


def rope_integrity_error(points: np.ndarray, rest: float, slab: TableSlab | None,
                         stretch_bound: float = STRETCH_BOUND,
                         penetration_bound: float = PENETRATION_BOUND) -> str | None:
    """``"rope_stretched"``, ``"rope_through_table"`` or None for rope vertices ``points`` (world frame)."""
    if rope_stretch(points, rest) > stretch_bound:
        return "rope_stretched"
    if slab is not None and table_penetration(points, slab) > penetration_bound:
        return "rope_through_table"
    return None


class RopeMonitor:
    """:func:`rope_integrity_error` made cheap enough for every physics step: squared edge
    lengths against one threshold, and the table test only when some vertex is below the top.

    ``edges`` (E, 2) and ``rest`` (E,) give another object's edges (a cloth's mesh) and their
    rest lengths; by default the edges join consecutive vertices, all ``rest`` long (a rope).
    ``name`` starts the errors' names (``"rope_stretched"``, ``"cloth_through_table"``).
    """

    def __init__(self, bodies: np.ndarray, rest: float | np.ndarray, slab: TableSlab | None,
                 stretch_bound: float = STRETCH_BOUND, penetration_bound: float = PENETRATION_BOUND,
                 edges: np.ndarray | None = None, name: str = "rope") -> None:
        self.bodies = np.asarray(bodies, dtype=int)
        self.rest, self.slab = rest, slab
        self.stretch_bound, self.penetration_bound = stretch_bound, penetration_bound
        self._edges = None if edges is None else np.asarray(edges, dtype=int)
        self._edge2_max = ((1.0 + stretch_bound) * np.asarray(rest, dtype=float)) ** 2
        self._z_alarm = slab.top - penetration_bound if slab is not None else -np.inf
        self._stretched, self._through = f"{name}_stretched", f"{name}_through_table"

    def error(self, xpos: np.ndarray) -> str | None:
        """The integrity error of the rope given all bodies' world positions ``xpos`` (nbody, 3)."""
        return self.stretch_error(xpos) or self.penetration_error(xpos)

    def stretch_error(self, xpos: np.ndarray) -> str | None:
        """``"rope_stretched"`` if an edge is longer than the bound allows, else None."""
        p = xpos[self.bodies]
        d = p[1:] - p[:-1] if self._edges is None else p[self._edges[:, 1]] - p[self._edges[:, 0]]
        return self._stretched if np.any(np.einsum("ij,ij->i", d, d) > self._edge2_max) else None

    def penetration_error(self, xpos: np.ndarray) -> str | None:
        """``"rope_through_table"`` if a vertex centre is deeper in the table than the bound, else None."""
        z = xpos[self.bodies, 2]
        if z.min() < self._z_alarm and table_penetration(xpos[self.bodies], self.slab) > self.penetration_bound:
            return self._through
        return None
