"""Features of a rope polyline for scripted demonstrators: points at arc-length positions, frames."""

from __future__ import annotations

import numpy as np


def arc_lengths(rope: np.ndarray) -> np.ndarray:
    """Cumulative arc length (n,) along the rope's vertices, 0 at the first."""
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(rope, axis=0), axis=1))])


def point_at(rope: np.ndarray, s: float) -> np.ndarray:
    """The rope point ``s`` metres along the rope from its first vertex (clamped to the ends)."""
    a = arc_lengths(rope)
    s = float(np.clip(s, 0.0, a[-1]))
    return np.array([np.interp(s, a, rope[:, k]) for k in range(3)])


def frame_at(rope: np.ndarray, s: float, window: float = 0.04) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(point, unit tangent, unit left normal) at ``s`` m; tangent and normal are horizontal.

    The tangent points toward increasing ``s``, averaged over ``window`` m; the normal is
    z x tangent.
    """
    p = point_at(rope, s)
    t = point_at(rope, s + window / 2) - point_at(rope, s - window / 2)
    t[2] = 0.0
    t /= np.linalg.norm(t)
    n = np.cross([0.0, 0.0, 1.0], t)
    return p, t, n


def nearest_vertex_s(rope: np.ndarray, p: np.ndarray) -> float:
    """Arc-length position of the rope vertex nearest ``p``."""
    return float(arc_lengths(rope)[int(np.argmin(np.linalg.norm(rope - p, axis=1)))])


def down_pose(p: np.ndarray, across: np.ndarray) -> np.ndarray:
    """Tool pose pointing straight down at ``p`` with the pads opening along ``across`` (horizontal).

    The tool frame's x axis is the approach direction (PR2 convention), y the pad opening.
    """
    x = np.array([0.0, 0.0, -1.0])
    y = np.asarray(across, dtype=float).copy()
    y[2] = 0.0
    y /= np.linalg.norm(y)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, y, np.cross(x, y)], axis=1)
    T[:3, 3] = p
    return T
