"""Synthetic rope clouds for tests and speed measurements (no simulator needed).

The rope is a 1.5 m curve lying on a table (z = ``table_z``): a wiggly loop with one
crossing, where the upper strand rises by one rope diameter. Clouds are samples along the
arclength spread uniformly in a ball of radius ``thickness / 2`` around the centre line.
"""

from __future__ import annotations

import numpy as np


def rope_centerline(n: int = 400, length: float = 1.5, table_z: float = 0.75, shape: str = "loop") -> np.ndarray:
    """Points evenly spaced in arclength along a rope centre line.

    Args:
        n: number of points.
        length: rope length (m).
        table_z: height of the table top the rope lies on (m).
        shape: "loop" (a wiggly loop with one crossing) or "s" (an S-shaped curve, no crossing).

    Returns:
        ``(n, 3)`` points ordered from one end to the other.

    Raises:
        ValueError: on an unknown shape or ``n < 2``.
    """
    if n < 2:
        raise ValueError(f"n must be at least 2, got {n}")
    th = np.linspace(-4.5, 4.5, 4000)
    if shape == "loop":
        x = 0.1 * th - 0.2 * np.sin(th)
        y = -0.2 * np.cos(th) + 0.015 * np.sin(2.3 * th)
        z = 0.01 * np.exp(-(((th - 1.895) / 0.35) ** 2))  # the upper strand at the crossing
    elif shape == "s":
        x = 0.12 * th
        y = 0.18 * np.sin(0.8 * th) + 0.02 * np.sin(3.1 * th)
        z = np.zeros_like(th)
    else:
        raise ValueError(f"unknown rope shape {shape!r}; use 'loop' or 's'")
    pts = np.stack([x, y, z], axis=1)
    seg = np.linalg.norm(np.diff(pts[:, :2], axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    pts[:, :2] *= length / arc[-1]
    arc *= length / arc[-1]
    s = np.linspace(0.0, length, n)
    out = np.stack([np.interp(s, arc, pts[:, d]) for d in range(3)], axis=1)
    out[:, 2] += table_z
    out[:, :2] -= out[:, :2].mean(axis=0)
    return out


def rope_cloud(
    n: int = 300,
    seed: int = 0,
    thickness: float = 0.01,
    centerline: np.ndarray | None = None,
) -> np.ndarray:
    """A noisy cloud sampled around a rope centre line (evenly spread along its length).

    Args:
        n: number of points.
        seed: random seed.
        thickness: diameter of the ball the points are spread in (m).
        centerline: ``(k, 3)`` centre line (default :func:`rope_centerline`).

    Returns:
        ``(n, 3)`` points.
    """
    rng = np.random.default_rng(seed)
    line = rope_centerline() if centerline is None else np.asarray(centerline, dtype=np.float64)
    seg = np.linalg.norm(np.diff(line, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    # stratified along the arclength (one point per equal bin, jittered): the even density of
    # a camera image or a voxel grid rather than Poisson clumps
    s = (np.arange(n) + rng.uniform(0.0, 1.0, n)) * (arc[-1] / n)
    base = np.stack([np.interp(s, arc, line[:, d]) for d in range(3)], axis=1)
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    radius = 0.5 * thickness * rng.uniform(0.0, 1.0, n) ** (1.0 / 3.0)
    return base + direction * radius[:, None]


def rotz(angle: float) -> np.ndarray:
    """Rotation matrix about z by ``angle`` radians."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def corrupt(points: np.ndarray, missing: float, outliers: float, seed: int = 0) -> np.ndarray:
    """Drop a fraction of the points at random and add uniform outliers in the bounding box.

    Args:
        points: ``(n, 3)`` cloud.
        missing: fraction of points removed.
        outliers: number of outliers added, as a fraction of ``n``.
        seed: random seed.

    Returns:
        The corrupted cloud (outliers appended at the end).
    """
    rng = np.random.default_rng(seed)
    n = points.shape[0]
    keep = np.sort(rng.permutation(n)[: n - int(round(missing * n))])
    lo, hi = points.min(axis=0), points.max(axis=0)
    extra = rng.uniform(lo, hi, size=(int(round(outliers * n)), 3))
    return np.vstack([points[keep], extra])
