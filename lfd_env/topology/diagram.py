"""Planar knot diagrams of a rope: input checks, closure, projection, crossings, Gauss code.

The pipeline used by :func:`lfd_env.topology.knot_type`:

1. :func:`check_polyline` validates the rope (``(n, 3)``, finite, ``n >= 4``, no repeated
   consecutive vertices).
2. :func:`close_rope` closes the open rope *outside its bounding sphere*: each end is
   extended radially away from the centroid ``c`` to twice the bounding radius ``R``, and the
   two far points are joined by a great-circle arc of radius ``2 R`` about ``c``.
3. :func:`knot_diagram` projects the closed polygon along a generic direction (see
   :func:`projection_directions`), finds all crossings (vectorised all-pairs test with a
   bounding-box prefilter), builds the signed Gauss code and simplifies it with Reidemeister I
   and II moves (:func:`simplify`).

Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Closure radius as a multiple of the rope's bounding radius about its centroid.
CLOSURE_FACTOR = 2.0
#: Number of segments of the closing great-circle arc.
CLOSURE_ARC_SEGMENTS = 8
# Degeneracy tolerances of a projection (relative).
_SIN_TOL = 1e-6  # crossing segments closer than this to parallel
_PARAM_TOL = 1e-7  # crossing closer than this (segment parameter) to a vertex or another crossing


def check_polyline(points: np.ndarray, name: str = "points") -> np.ndarray:
    """Validate a rope polyline and return it as a float64 ``(n, 3)`` array.

    Args:
        points: array-like ``(n, 3)``, the rope's vertices from one end to the other.
        name: name used in error messages.

    Returns:
        The points as a C-contiguous float64 array.

    Raises:
        ValueError: wrong shape, fewer than 4 points, NaN or inf, or two consecutive
            vertices that coincide (distance below ``1e-12`` times the rope's extent).
            Repeated points are rejected, not silently dropped.
    """
    try:
        p = np.ascontiguousarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric (n, 3) array: {exc}") from None
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got {p.shape}")
    if p.shape[0] < 4:
        raise ValueError(f"{name} needs at least 4 vertices, got {p.shape[0]}")
    if not np.isfinite(p).all():
        raise ValueError(f"{name} contains NaN or inf")
    extent = float(np.ptp(p, axis=0).max())
    if extent == 0.0:
        raise ValueError(f"{name}: all vertices coincide")
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    bad = np.flatnonzero(seg <= 1e-12 * extent)
    if bad.size:
        raise ValueError(
            f"{name}: consecutive vertices {int(bad[0])} and {int(bad[0]) + 1} coincide "
            f"({bad.size} repeated point(s)); remove repeated points first")
    return p


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _perpendicular(d: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to unit ``d`` (deterministic)."""
    axis = np.zeros(3)
    axis[int(np.argmin(np.abs(d)))] = 1.0
    return _unit(np.cross(d, axis))


@dataclass(frozen=True)
class Closure:
    """A closed polygon made from an open rope.

    Attributes:
        polygon: ``(m, 3)`` vertices of the closed polygon (the last joins the first).
        n_rope: the first ``n_rope`` vertices are the rope's own.
        normal: unit normal of the plane of the closing arc (used to pick projections).
        axis: unit vector in that plane (from the centroid to the first far point).
    """

    polygon: np.ndarray
    n_rope: int
    normal: np.ndarray
    axis: np.ndarray


def close_rope(points: np.ndarray, lift: np.ndarray | None = None) -> Closure:
    """Close an open rope through a closure outside its bounding sphere.

    Convention: let ``c`` be the centroid of the vertices and ``R`` the largest distance of a
    vertex from ``c``. Each end ``e`` is extended along ``(e - c) / |e - c|`` (the radial
    direction; the end tangent if the end sits at ``c``) to the far point ``c + 2 R u``, and
    the two far points are joined along the great circle of radius ``2 R`` about ``c``
    (the shorter way; if the far points are antipodal, through a deterministic perpendicular).
    Only the radial extensions can pass near the rope; the arc is outside the bounding sphere.

    With ``lift`` (a direction, e.g. ``(0, 0, 1)`` for a rope lying on a table) both ends are
    instead extended along ``lift`` to ``2 R`` beyond the rope's highest point in that
    direction and joined there by a straight segment: the rope is closed as if both ends were
    lifted straight up, so an end lying inside a loop on the table is judged by what lies
    above it (nothing, unless it was tucked under a strand), not by which way it points.

    Args:
        points: validated ``(n, 3)`` rope.
        lift: optional closure direction (any length; normalised here).

    Returns:
        The :class:`Closure`.
    """
    if lift is not None:
        return _close_upward(points, lift)
    c = points.mean(axis=0)
    rad = np.linalg.norm(points - c, axis=1)
    big = CLOSURE_FACTOR * float(rad.max())
    dirs = []
    for end, nxt in ((0, 1), (-1, -2)):
        d = points[end] - c
        if np.linalg.norm(d) < 1e-9 * big:
            d = points[end] - points[nxt]
        dirs.append(_unit(d))
    ua, ub = dirs  # start end, finish end
    # arc from the far point of the last vertex (ub) to that of the first (ua)
    cosang = float(np.clip(ub @ ua, -1.0, 1.0))
    w = ua - cosang * ub
    if np.linalg.norm(w) < 1e-6:  # parallel or antipodal far points
        w = _perpendicular(ub)
        ang = np.pi if cosang < 0 else 0.0
    else:
        w = _unit(w)
        ang = float(np.arccos(cosang))
    k = CLOSURE_ARC_SEGMENTS
    th = np.linspace(0.0, ang, k + 1)
    arc = c + big * (np.cos(th)[:, None] * ub + np.sin(th)[:, None] * w)
    if ang == 0.0:
        arc = arc[:1]
    poly = np.concatenate([points, arc], axis=0)
    normal = np.cross(ub, w)
    return Closure(poly, points.shape[0], _unit(normal), ub)


def _close_upward(points: np.ndarray, lift: np.ndarray) -> Closure:
    u = np.asarray(lift, dtype=float).reshape(-1)
    if u.shape != (3,) or not np.all(np.isfinite(u)) or np.linalg.norm(u) < 1e-12:
        raise ValueError(f"lift must be a finite non-zero 3-vector, got {lift!r}")
    u = _unit(u)
    c = points.mean(axis=0)
    big = CLOSURE_FACTOR * float(np.linalg.norm(points - c, axis=1).max())
    top = float((points @ u).max()) + big
    a, b = points[0], points[-1]
    far_a = a + (top - a @ u) * u
    far_b = b + (top - b @ u) * u
    across = (far_a - far_b) - ((far_a - far_b) @ u) * u
    axis = _unit(across) if np.linalg.norm(across) > 1e-9 * big else _perpendicular(u)
    poly = np.concatenate([points, far_b[None], far_a[None]], axis=0)
    return Closure(poly, points.shape[0], u, axis)


# Fixed, deterministic tilts of the projection direction in the closure frame.
_TILTS = np.array([[0.231, -0.143]] + np.random.default_rng(20240603).uniform(-0.6, 0.6, (11, 2)).tolist())


def projection_directions(closure: Closure) -> np.ndarray:
    """The candidate projection directions, tried in order, as ``(k, 3)`` unit vectors.

    They are the normal ``n`` of the closing arc's plane tilted by fixed, seeded-random
    amounts within the frame ``(n, a, n x a)`` attached to the closure, so the choice rotates
    with the rope (results do not depend on the rope's orientation in space) and the closing
    arc projects well outside the rope (tilts below 60 degrees).
    """
    n, a = closure.normal, closure.axis
    b = np.cross(n, a)
    v = n[None, :] + _TILTS[:, :1] * a[None, :] + _TILTS[:, 1:] * b[None, :]
    return v / np.linalg.norm(v, axis=1, keepdims=True)


@dataclass
class Projection:
    """The crossings of a closed polygon seen along one direction.

    Attributes:
        seq_cid: crossing id of each passage, in order along the curve (length ``2 k``).
        seq_over: whether each passage is the over strand.
        signs: ``(k,)`` crossing signs (+1 right-handed, -1 left-handed).
        quality: smallest degeneracy margin (>= 1 means generic enough).
    """

    seq_cid: np.ndarray
    seq_over: np.ndarray
    signs: np.ndarray
    quality: float


def _frame(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    e1 = _perpendicular(v)
    e2 = np.cross(v, e1)  # e1 x e2 = v: right-handed, viewer at +v
    return e1, e2


def project(polygon: np.ndarray, v: np.ndarray, closed: bool = True) -> Projection:
    """Find all crossings of a polygon projected along ``v`` (viewer at ``+v``).

    Segment pairs are prefiltered by overlapping 2D bounding boxes (vectorised over all pairs)
    and then intersected exactly; a crossing lies on segment ``i`` at parameter ``s`` in
    ``[0, 1)``. The quality is the smallest of: the sine of the crossing angles over
    ``1e-6``, the parameter distance of crossings (and near misses) to the segments' ends,
    and to other crossings on the same segment, over ``1e-7``.

    Args:
        polygon: ``(m, 3)`` vertices.
        v: unit projection direction.
        closed: whether the last vertex joins the first.

    Returns:
        The :class:`Projection`.
    """
    e1, e2 = _frame(v)
    x = polygon @ np.stack([e1, e2], axis=1)
    h = polygon @ v
    if closed:
        x1 = np.roll(x, -1, axis=0)
        h1 = np.roll(h, -1)
    else:
        x1, h1, x, h = x[1:], h[1:], x[:-1], h[:-1]
    m = x.shape[0]
    lo = np.minimum(x, x1)
    hi = np.maximum(x, x1)
    ov = ((lo[:, None, 0] <= hi[None, :, 0]) & (hi[:, None, 0] >= lo[None, :, 0])
          & (lo[:, None, 1] <= hi[None, :, 1]) & (hi[:, None, 1] >= lo[None, :, 1]))
    ov = np.triu(ov, 2)
    if closed and m > 2:
        ov[0, m - 1] = False
    ii, jj = np.nonzero(ov)
    r = x1[ii] - x[ii]
    s = x1[jj] - x[jj]
    q = x[jj] - x[ii]
    den = r[:, 0] * s[:, 1] - r[:, 1] * s[:, 0]
    nr = np.hypot(r[:, 0], r[:, 1])
    ns = np.hypot(s[:, 0], s[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        ti = (q[:, 0] * s[:, 1] - q[:, 1] * s[:, 0]) / den
        tj = (q[:, 0] * r[:, 1] - q[:, 1] * r[:, 0]) / den
        sin = np.abs(den) / (nr * ns)
    quality = np.inf
    near = (np.abs(den) > 0) & (ti > -1e-3) & (ti < 1 + 1e-3) & (tj > -1e-3) & (tj < 1 + 1e-3)
    if near.any():
        edge = np.minimum.reduce([np.abs(ti[near]), np.abs(1 - ti[near]), np.abs(tj[near]), np.abs(1 - tj[near])])
        quality = min(quality, float(edge.min()) / _PARAM_TOL, float(sin[near].min()) / _SIN_TOL)
    par = ~(np.abs(den) > _SIN_TOL * nr * ns)
    if par.any():  # nearly parallel overlapping-box pairs: degenerate only if nearly collinear
        dist = np.abs(q[par, 0] * r[par, 1] - q[par, 1] * r[par, 0]) / np.maximum(nr[par], 1e-300)
        scale = np.maximum(nr[par], ns[par])
        if (dist < _PARAM_TOL * scale).any():
            quality = 0.0
    hit = (ti >= 0) & (ti < 1) & (tj >= 0) & (tj < 1)
    ii, jj, ti, tj, r, s, den = ii[hit], jj[hit], ti[hit], tj[hit], r[hit], s[hit], den[hit]
    k = ii.size
    hi_ = h[ii] + ti * (h1[ii] - h[ii])
    hj_ = h[jj] + tj * (h1[jj] - h[jj])
    i_over = hi_ > hj_
    # sign = sign(d_over x d_under); cross(r, s) = den with r on i, s on j
    signs = np.where(i_over, np.sign(den), -np.sign(den)).astype(np.int64)
    pos = np.concatenate([ii + ti, jj + tj])
    cid = np.concatenate([np.arange(k), np.arange(k)])
    over = np.concatenate([i_over, ~i_over])
    order = np.argsort(pos, kind="stable")
    pos = pos[order]
    if k > 1:
        gaps = np.diff(pos)
        same = np.floor(pos[1:]) == np.floor(pos[:-1])
        if same.any():
            quality = min(quality, float(gaps[same].min()) / _PARAM_TOL)
    return Projection(cid[order], over[order], signs, float(quality))


@dataclass
class Diagram:
    """A signed Gauss code of a closed curve (a knot diagram), crossings numbered ``0..k-1``.

    Attributes:
        seq_cid: crossing id of each passage along the curve (length ``2 k``), cyclic.
        seq_over: ``True`` where the passage is the over strand.
        signs: ``(k,)`` crossing signs.
        direction: the projection direction it was made with (``None`` if synthetic).
    """

    seq_cid: list[int]
    seq_over: list[bool]
    signs: list[int]
    direction: np.ndarray | None = None

    @property
    def n_crossings(self) -> int:
        """Number of crossings."""
        return len(self.signs)

    def writhe(self) -> int:
        """Sum of the crossing signs."""
        return int(sum(self.signs))


def simplify(seq_cid: list[int], seq_over: list[bool], signs: list[int]) -> Diagram:
    """Remove crossings with Reidemeister I and II moves on a cyclic signed Gauss code.

    R I: the two passages of a crossing are consecutive (a kink; on the sphere the loop
    bounds a disc free of other crossings). R II: two crossings ``a, b`` whose over passages
    are consecutive and whose under passages are consecutive (a bigon face). Both moves keep
    the knot type. Repeats until neither applies; crossings are renumbered ``0..k-1``.
    """
    cid = list(seq_cid)
    ovr = list(seq_over)
    changed = True
    while changed and cid:
        changed = False
        n = len(cid)
        # R I
        for i in range(n):
            j = (i + 1) % n
            if cid[i] == cid[j] and n >= 2:
                for idx in sorted({i, j}, reverse=True):
                    del cid[idx], ovr[idx]
                changed = True
                break
        if changed:
            continue
        # R II
        where: dict[int, list[int]] = {}
        for i, c in enumerate(cid):
            where.setdefault(c, []).append(i)
        for i in range(n):
            j = (i + 1) % n
            a, b = cid[i], cid[j]
            if a == b or ovr[i] != ovr[j]:
                continue
            pa = where[a][0] if where[a][0] != i else where[a][1]
            pb = where[b][0] if where[b][0] != j else where[b][1]
            if (pa - pb) % n in (1, n - 1):
                for idx in sorted({i, j, pa, pb}, reverse=True):
                    del cid[idx], ovr[idx]
                changed = True
                break
    keep = sorted(set(cid), key=cid.index)
    ren = {c: k for k, c in enumerate(keep)}
    return Diagram([ren[c] for c in cid], ovr, [int(signs[c]) for c in keep])


def knot_diagram(points: np.ndarray, max_tries: int = 6, directions: np.ndarray | None = None,
                 lift: np.ndarray | None = None) -> Diagram:
    """Close a rope, project it generically and return its simplified knot diagram.

    Projection choice: the directions of :func:`projection_directions` are tried in order;
    the first whose crossings are all generic (quality >= 1: no crossing within ``1e-7`` of
    a vertex or of another crossing on the same segment, no crossing angle below ``1e-6``
    rad, no collinear overlaps) is used; if none of the first ``max_tries`` is, the most
    generic of them is. The direction is a fixed function of the rope's shape, so the result
    is deterministic and does not depend on the rope's orientation in space.

    Args:
        points: ``(n, 3)`` rope, end to end (validated here).
        max_tries: number of candidate directions to try at most.
        directions: ``(k, 3)`` candidate directions to use instead (tests, diagnostics).
        lift: close by lifting both ends along this direction (see :func:`close_rope`).

    Returns:
        The simplified :class:`Diagram`.
    """
    p = check_polyline(points)
    closure = close_rope(p, lift)
    best: tuple[float, Projection, np.ndarray] | None = None
    cands = projection_directions(closure) if directions is None else np.asarray(directions, float)
    for v in cands[:max_tries]:
        v = v / np.linalg.norm(v)
        pr = project(closure.polygon, v)
        if best is None or pr.quality > best[0]:
            best = (pr.quality, pr, v)
        if pr.quality >= 1.0:
            break
    assert best is not None
    pr, v = best[1], best[2]
    d = simplify(pr.seq_cid.tolist(), pr.seq_over.tolist(), pr.signs.tolist())
    d.direction = v
    return d
