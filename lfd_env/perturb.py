"""The paper's perturbation: points evenly spaced along the rope, each dragged horizontally.

The chosen vertices are dragged one after another, as a person would: each is held by a
``connect`` constraint to a mocap body that moves in a straight line by ``distance`` in a
random horizontal direction, then released; the rope settles at the end. (Dragging all points at
once pulls the rope taut between handles that move apart, and it springs back when released.)

The handle holds its point at the point's starting height. When a dragged point runs into another
strand, the stiff handle can force rope down through the table top (seen at 10 and 15 cm: the rope
then falls to the floor). :func:`drag` with a ``floor`` detects this and raises
:class:`ThroughTheTable`; the environment then restores the rope and draws new directions.
"""

from __future__ import annotations

import mujoco
import numpy as np

from lfd_env.physics import Physics

MAX_POINTS = 10  # mocap handles allocated in every rope scene
DRAG_SPEED = 0.15  # m/s
MIN_DRAG_TIME = 0.3  # s


def handle_name(k: int) -> str:
    """The rope prop's own name of handle ``k``: its mocap body and its constraint."""
    return f"perturb_{k}"


def handles_xml(first_rope_body: str) -> tuple[str, str]:
    """World-body mocap handles and their inactive constraints, in the rope prop's own names:
    (worldbody xml, equality xml)."""
    bodies = "\n    ".join(f'<body name="{handle_name(k)}" mocap="true" pos="0 0 -1"/>' for k in range(MAX_POINTS))
    eqs = "\n    ".join(
        f'<connect name="{handle_name(k)}" body1="{handle_name(k)}" body2="{first_rope_body}" anchor="0 0 0" '
        f'active="false" solref="0.01 1"/>' for k in range(MAX_POINTS))
    return bodies, eqs


def perturbation_indices(n_vertices: int, points: int) -> np.ndarray:
    """Vertex indices of ``points`` points uniformly spaced along the rope, ends included."""
    return np.round(np.linspace(0, n_vertices - 1, points)).astype(int)


class ThroughTheTable(RuntimeError):
    """A drag pushed a rope vertex below the floor height given to :func:`drag`."""


def drag(physics: Physics, distance: float, points: int, rng: np.random.Generator,
         step: "callable", floor: float | None = None) -> np.ndarray:
    """Drag ``points`` evenly spaced rope vertices by ``distance`` (m) in random horizontal directions.

    Args:
        physics: the scene (must have a rope).
        distance: how far each point is dragged (m).
        points: how many points (at most :data:`MAX_POINTS`).
        rng: the environment's random generator (directions come from it).
        step: callable advancing the simulation by one physics step (robot servos held).
        floor: if given (world z, m), a drag that takes any rope vertex's centre below it raises
            :class:`ThroughTheTable` (the handles are released first). Checking only reads the
            state: a drag that stays above it runs exactly as without the check.

    Returns:
        The (points, 2) horizontal displacements applied.
    """
    if not 1 <= points <= MAX_POINTS:
        raise ValueError(f"perturb points must be in 1..{MAX_POINTS}, got {points}")
    if not (np.isfinite(distance) and distance >= 0):
        raise ValueError(f"perturb distance must be a finite non-negative number (m), got {distance}")
    m, d = physics.model, physics.data
    idx = perturbation_indices(len(physics.rope_bodies), points)
    theta = rng.uniform(0.0, 2 * np.pi, size=points)
    disp = distance * np.stack([np.cos(theta), np.sin(theta)], axis=1)
    if distance == 0:
        return disp
    n_steps = int(np.ceil(max(MIN_DRAG_TIME, distance / DRAG_SPEED) / m.opt.timestep))
    for k in range(points):
        mocap = hold_vertices(physics, idx[k:k + 1])[0]
        start = d.mocap_pos[mocap].copy()
        for i in range(1, n_steps + 1):
            s = i / n_steps
            s = s * s * (3 - 2 * s)  # smooth start and stop
            d.mocap_pos[mocap, :2] = start[:2] + s * disp[k]
            step()
            if floor is not None:
                z = d.xpos[physics.rope_bodies, 2]
                if z.min() < floor:
                    release_vertices(physics)
                    raise ThroughTheTable(f"dragging rope vertex {idx[k]} by {distance} m took vertex "
                                          f"{int(np.argmin(z))} to z {z.min():.3f} m, below {floor:.3f} m")
        release_vertices(physics)
    return disp


def hold_vertices(physics: Physics, indices: np.ndarray) -> list[int]:
    """Hold rope vertices where they are by mocap handles; returns the handles' mocap ids.

    Move a vertex by writing ``physics.data.mocap_pos[id]``; :func:`release_vertices` lets go.
    """
    if len(indices) > MAX_POINTS:
        raise ValueError(f"at most {MAX_POINTS} vertices can be held, got {len(indices)}")
    m, d = physics.model, physics.data
    mocap = []
    for k, v in enumerate(indices):
        e, mid = physics.rope_handles[k]
        m.eq_obj2id[e] = physics.rope_bodies[v]
        m.eq_data[e, :6] = 0.0
        d.mocap_pos[mid] = d.xpos[physics.rope_bodies[v]]
        d.eq_active[e] = 1
        mocap.append(mid)
    return mocap


def release_vertices(physics: Physics) -> None:
    """Release every vertex held by :func:`hold_vertices`."""
    m, d = physics.model, physics.data
    for e, mid in physics.rope_handles:
        d.eq_active[e] = 0
        d.mocap_pos[mid] = (0.0, 0.0, -1.0)
    mujoco.mj_forward(m, d)
