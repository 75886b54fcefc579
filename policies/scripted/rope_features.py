"""Features of a rope polyline for scripted demonstrators: points at arc-length positions, frames."""

from __future__ import annotations

from dataclasses import dataclass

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


@dataclass
class Crossing:
    """A crossing of the rope's top-view projection with itself.

    Attributes:
        s_lo: arc length (m) of the strand with the smaller arc length at the crossing.
        s_hi: arc length (m) of the other strand.
        lo_over: True if the ``s_lo`` strand is the upper one.
        point: (3,) the crossing's position (on the lower strand's projection, z of the upper).
    """

    s_lo: float
    s_hi: float
    lo_over: bool
    point: np.ndarray


def crossings(rope: np.ndarray, min_separation: int = 2) -> list[Crossing]:
    """All self-crossings of the rope seen from above, sorted by ``s_lo``.

    Args:
        rope: (n, 3) vertices.
        min_separation: segments closer than this along the rope are not tested (neighbours).
    """
    a = arc_lengths(rope)
    p, q = rope[:-1, :2], rope[1:, :2]
    d = q - p
    out: list[Crossing] = []
    n = len(d)
    for k in range(n):
        ls = np.arange(k + min_separation, n)
        if len(ls) == 0:
            break
        # solve p_k + u d_k = p_l + v d_l
        den = d[k, 0] * d[ls, 1] - d[k, 1] * d[ls, 0]
        ok = np.abs(den) > 1e-12
        w = p[ls] - p[k]
        u = np.where(ok, (w[:, 0] * d[ls, 1] - w[:, 1] * d[ls, 0]) / np.where(ok, den, 1.0), -1.0)
        v = np.where(ok, (w[:, 0] * d[k, 1] - w[:, 1] * d[k, 0]) / np.where(ok, den, 1.0), -1.0)
        hit = ok & (u >= 0) & (u < 1) & (v >= 0) & (v < 1)
        for l_, uu, vv in zip(ls[hit], u[hit], v[hit]):
            za = rope[k, 2] + uu * (rope[k + 1, 2] - rope[k, 2])
            zb = rope[l_, 2] + vv * (rope[l_ + 1, 2] - rope[l_, 2])
            s_lo = a[k] + uu * (a[k + 1] - a[k])
            s_hi = a[l_] + vv * (a[l_ + 1] - a[l_])
            pt = np.array([*(p[k] + uu * d[k]), max(za, zb)])
            out.append(Crossing(float(s_lo), float(s_hi), bool(za > zb), pt))
    return sorted(out, key=lambda c: c.s_lo)


def polygon_contains(poly_xy: np.ndarray, pts_xy: np.ndarray) -> np.ndarray:
    """Even-odd test: which of ``pts_xy`` (m, 2) lie inside the closed polygon ``poly_xy`` (k, 2)."""
    x, y = pts_xy[:, 0][:, None], pts_xy[:, 1][:, None]
    x0, y0 = poly_xy[:, 0][None], poly_xy[:, 1][None]
    x1, y1 = np.roll(poly_xy[:, 0], -1)[None], np.roll(poly_xy[:, 1], -1)[None]
    cond = (y0 > y) != (y1 > y)
    xi = x0 + (y - y0) * (x1 - x0) / np.where(y1 != y0, y1 - y0, 1.0)
    return (np.sum(cond & (x < xi), axis=1) % 2) == 1
