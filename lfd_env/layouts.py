"""Start layouts of the rope on the table: smooth curves of exactly the rope's length."""

from __future__ import annotations

import numpy as np


def arc_length_resample(curve: np.ndarray, n: int) -> np.ndarray:
    """Resample a polyline to ``n`` points equally spaced in arc length."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(curve, axis=0), axis=1))])
    t = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(t, s, curve[:, k]) for k in range(curve.shape[1])], axis=1)


def wave_layout(length: float, n: int, *, centre_x: float, amplitude: float, periods: float = 1.0,
                phase: float = 0.0, yaw: float = 0.0, offset: tuple[float, float] = (0.0, 0.0),
                z: float = 0.0) -> np.ndarray:
    """A rope across the table in a gentle wave: (n, 3) points, end to end, first point on the right.

    ``x = centre_x + amplitude * sin(2 pi periods u + phase)`` for ``y`` from right (-) to left (+),
    the width chosen so that the length is exactly ``length``; then rotated by ``yaw`` about the
    vertical through ``(centre_x, 0)`` and shifted by ``offset``.
    """
    u = np.linspace(0.0, 1.0, 4001)
    lo, hi = 0.05, length
    for _ in range(60):  # bisect the width for the requested length
        w = 0.5 * (lo + hi)
        c = np.stack([amplitude * np.sin(2 * np.pi * periods * u + phase), (u - 0.5) * w], axis=1)
        L = np.linalg.norm(np.diff(c, axis=0), axis=1).sum()
        lo, hi = (w, hi) if L < length else (lo, w)
    c = arc_length_resample(c, n)
    cy, sy = np.cos(yaw), np.sin(yaw)
    xy = c @ np.array([[cy, sy], [-sy, cy]]) + np.array([centre_x, 0.0]) + np.asarray(offset)
    return np.column_stack([xy, np.full(n, z)])
