"""Clove hitch recognition: ``is_clove_hitch(points, pole)``.

Model. The pole is a vertical cylinder; topologically it is its axis, a vertical line. The
rope is drawn on the cylinder around that axis: each point gets cylindrical coordinates
``(r, theta, z)`` about the axis, the *cylinder diagram* is the projection ``(theta, z)``
(an annulus), and at a crossing of the diagram the strand farther from the axis is over.
Rope ends under tension are pulled away from the pole: each end is continued by a ray going
radially to infinity, which projects to a point lying over everything (so a diagram end may
slide back over crossings where it is the over strand, but not out from under a strand).
Every crossing ``c`` records its *turn* ``k_c``: the number of times the rope winds around
the axis between its two passages through ``c`` (``(theta_2 - theta_1) / 2 pi``).

Reduction (each move is an isotopy of the rope in the complement of the axis, ends kept at
infinity):

* an end whose first crossing is an over passage is retracted past it (crossing removed);
* Reidemeister I on a kink that does not wind around the axis (``k_c = 0``);
* Reidemeister II on a bigon whose boundary does not wind around the axis.

Criterion. The rope is a clove hitch when the reduced diagram is exactly
``U_a O_a O_b U_b`` along the rope (both ends under, the middle strand - the rider - over
both), the two locking loops each wind once around the pole in the *same* sense
(``k_a = k_b = +-1``) with crossings of the same sign (two half hitches of the same
handedness), and the part of the rope
from the first to the last of these passages lies within the pole's height (a hitch slid
off the top is not around the pole). This rejects a single wrap and a round turn (no
essential crossing: their ends slide off), a cow hitch (``k_a = -k_b``), a rope near but
not around the pole (``k = 0``: the kinks undo) and a hitch above or below the pole.

Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from lfd_env.topology.diagram import check_polyline

#: Largest change of angle about the axis per segment; longer segments are subdivided.
MAX_DTHETA = 0.2
#: Tolerance (metres) on the height range of the hitch relative to the pole.
HEIGHT_TOL = 0.005


@dataclass(frozen=True)
class Pole:
    """A vertical cylinder.

    Attributes:
        base: ``(3,)`` centre of the bottom face, in the rope's frame (z up).
        radius: radius in metres.
        height: height in metres (the pole spans ``base[2] .. base[2] + height``).
    """

    base: tuple[float, float, float]
    radius: float
    height: float

    @staticmethod
    def of(pole: "Pole | Sequence") -> "Pole":
        """Accept a :class:`Pole` or a tuple ``(base, radius, height)``."""
        if isinstance(pole, Pole):
            p = pole
        else:
            try:
                base, radius, height = pole
            except (TypeError, ValueError):
                raise ValueError("pole must be a Pole or a tuple (base, radius, height)") from None
            p = Pole(tuple(np.asarray(base, dtype=float).reshape(-1).tolist()), float(radius), float(height))
        b = np.asarray(p.base, dtype=float)
        if b.shape != (3,) or not np.isfinite(b).all():
            raise ValueError(f"pole base must be a finite (3,) point, got {p.base!r}")
        if not (np.isfinite(p.radius) and p.radius > 0 and np.isfinite(p.height) and p.height > 0):
            raise ValueError(f"pole radius and height must be positive, got {p.radius}, {p.height}")
        return Pole(tuple(b.tolist()), float(p.radius), float(p.height))


@dataclass
class CylinderDiagram:
    """The reduced cylinder diagram of a rope around a pole axis.

    Attributes:
        cid: crossing id of each passage in order along the rope.
        over: whether each passage is the over strand (farther from the axis).
        theta: unwrapped angle about the axis at each passage.
        pos: position along the (subdivided) rope of each passage (segment index + fraction).
        signs: sign of each crossing by id (viewer outside the cylinder).
        points: the subdivided rope the positions refer to.
    """

    cid: list[int]
    over: list[bool]
    theta: list[float]
    pos: list[float]
    signs: dict[int, int]
    points: np.ndarray

    def turns(self) -> dict[int, int]:
        """Winding ``k_c`` of the rope between the two passages of each crossing."""
        first: dict[int, float] = {}
        out: dict[int, int] = {}
        for c, th in zip(self.cid, self.theta):
            if c in first:
                out[c] = int(round((th - first[c]) / (2 * np.pi)))
            else:
                first[c] = th
        return out


def _subdivide(p: np.ndarray, axis_xy: np.ndarray) -> np.ndarray:
    """Split segments so that no segment turns by more than MAX_DTHETA about the axis."""
    rel = p[:, :2] - axis_xy
    ang = np.arctan2(rel[:, 1], rel[:, 0])
    d = np.abs(np.angle(np.exp(1j * np.diff(ang))))
    k = np.maximum(1, np.ceil(d / MAX_DTHETA).astype(int))
    if (k == 1).all():
        return p
    out = [p[0:1]]
    for i in range(len(p) - 1):
        if k[i] == 1:
            out.append(p[i + 1:i + 2])
        else:
            s = np.arange(1, k[i] + 1)[:, None] / k[i]
            out.append(p[i] + s * (p[i + 1] - p[i]))
    return np.concatenate(out)


def cylinder_diagram(points: np.ndarray, pole: "Pole | Sequence") -> CylinderDiagram:
    """Compute and reduce the cylinder diagram of a rope about a pole's axis (see module doc).

    Args:
        points: ``(n, 3)`` rope, end to end.
        pole: the pole (:class:`Pole` or ``(base, radius, height)``).

    Returns:
        The reduced :class:`CylinderDiagram`.

    Raises:
        ValueError: bad rope or pole, or a rope vertex on the pole's axis.
    """
    pl = Pole.of(pole)
    p = check_polyline(points)
    axis_xy = np.asarray(pl.base[:2])
    rr = np.linalg.norm(p[:, :2] - axis_xy, axis=1)
    if (rr < 1e-9).any():
        raise ValueError("a rope vertex lies on the pole's axis")
    p = _subdivide(p, axis_xy)
    rel = p[:, :2] - axis_xy
    r = np.hypot(rel[:, 0], rel[:, 1])
    ang = np.arctan2(rel[:, 1], rel[:, 0])
    th = ang[0] + np.concatenate([[0.0], np.cumsum(np.angle(np.exp(1j * np.diff(ang))))])
    z = p[:, 2]
    m = len(p) - 1  # segments
    t0, t1, z0, z1, r0, r1 = th[:-1], th[1:], z[:-1], z[1:], r[:-1], r[1:]
    mid = 0.5 * (t0 + t1)
    shift = 2 * np.pi * np.round((mid[:, None] - mid[None, :]) / (2 * np.pi))  # add to j
    lo_t, hi_t = np.minimum(t0, t1), np.maximum(t0, t1)
    lo_z, hi_z = np.minimum(z0, z1), np.maximum(z0, z1)
    ov = ((lo_t[:, None] <= hi_t[None, :] + shift) & (hi_t[:, None] >= lo_t[None, :] + shift)
          & (lo_z[:, None] <= hi_z[None, :]) & (hi_z[:, None] >= lo_z[None, :]))
    ov = np.triu(ov, 2)
    ii, jj = np.nonzero(ov)
    sh = shift[ii, jj]
    ax, ay = t0[ii], z0[ii]
    rx, ry = t1[ii] - t0[ii], z1[ii] - z0[ii]
    bx, by = t0[jj] + sh, z0[jj]
    sx, sy = t1[jj] - t0[jj], z1[jj] - z0[jj]
    qx, qy = bx - ax, by - ay
    den = rx * sy - ry * sx
    with np.errstate(divide="ignore", invalid="ignore"):
        si = (qx * sy - qy * sx) / den
        sj = (qx * ry - qy * rx) / den
    hit = (si >= 0) & (si < 1) & (sj >= 0) & (sj < 1)
    ii, jj, si, sj, den = ii[hit], jj[hit], si[hit], sj[hit], den[hit]
    k = ii.size
    ri = r0[ii] + si * (r1[ii] - r0[ii])
    rj = r0[jj] + sj * (r1[jj] - r0[jj])
    i_over = ri > rj
    signs = np.where(i_over, np.sign(den), -np.sign(den)).astype(int)
    posv = np.concatenate([ii + si, jj + sj])
    thv = np.concatenate([t0[ii] + si * (t1[ii] - t0[ii]), t0[jj] + sj * (t1[jj] - t0[jj])])
    cid = np.concatenate([np.arange(k), np.arange(k)])
    over = np.concatenate([i_over, ~i_over])
    order = np.argsort(posv, kind="stable")
    d = CylinderDiagram(cid[order].tolist(), over[order].tolist(), thv[order].tolist(),
                        posv[order].tolist(), {c: int(signs[c]) for c in range(k)}, p)
    _reduce(d)
    return d


def _remove(d: CylinderDiagram, cids: set[int]) -> None:
    keep = [i for i, c in enumerate(d.cid) if c not in cids]
    d.cid = [d.cid[i] for i in keep]
    d.over = [d.over[i] for i in keep]
    d.theta = [d.theta[i] for i in keep]
    d.pos = [d.pos[i] for i in keep]


def _reduce(d: CylinderDiagram) -> None:
    """Apply end retraction, R I and R II moves (module docstring) until none applies."""
    two_pi = 2 * np.pi
    changed = True
    while changed and d.cid:
        changed = False
        if d.over[0]:
            _remove(d, {d.cid[0]})
            changed = True
            continue
        if d.over[-1]:
            _remove(d, {d.cid[-1]})
            changed = True
            continue
        n = len(d.cid)
        for i in range(n - 1):
            if d.cid[i] == d.cid[i + 1] and abs(d.theta[i + 1] - d.theta[i]) < 0.5 * two_pi:
                _remove(d, {d.cid[i]})
                changed = True
                break
        if changed:
            continue
        where: dict[int, list[int]] = {}
        for i, c in enumerate(d.cid):
            where.setdefault(c, []).append(i)
        for i in range(n - 1):
            a, b = d.cid[i], d.cid[i + 1]
            if a == b or d.over[i] != d.over[i + 1]:
                continue
            pa = [x for x in where[a] if x != i][0]
            pb = [x for x in where[b] if x != i + 1][0]
            if abs(pa - pb) != 1:
                continue
            # the bigon: along strand 1 from a to b, back along strand 2 from b to a
            wind = (d.theta[i + 1] - d.theta[i]) - (d.theta[pb] - d.theta[pa])
            if abs(wind) < 0.5 * two_pi:
                _remove(d, {a, b})
                changed = True
                break


def is_clove_hitch(points: np.ndarray, pole: "Pole | Sequence") -> bool:
    """Whether a rope is tied in a clove hitch around a vertical pole.

    Criterion (details in the module docstring): in the rope's diagram on the cylinder
    around the pole's axis, with the ends pulled radially away from the pole and the diagram
    reduced by moves that do not pass the rope through the axis, exactly two crossings remain
    in the order ``U_a O_a O_b U_b`` (both ends tucked under one rider), each of the two loops
    ``a`` and ``b`` winds once around the pole, both in the same sense and with crossings of
    the same sign, and that part of the
    rope lies within the pole's height (``HEIGHT_TOL`` = 5 mm slack).

    Args:
        points: ``(n, 3)`` rope vertices end to end, z up, same frame as the pole.
        pole: :class:`Pole` or a tuple ``(base, radius, height)``.

    Returns:
        ``True`` for a clove hitch (either handedness), ``False`` otherwise (single wrap,
        round turn, cow hitch, rope beside the pole, hitch off the end of the pole, ...).

    Raises:
        ValueError: bad rope (see :func:`lfd_env.topology.diagram.check_polyline`) or pole.
    """
    pl = Pole.of(pole)
    d = cylinder_diagram(points, pl)
    if len(d.cid) != 4:
        return False
    a, b = d.cid[0], d.cid[3]
    if a == b or d.cid[1] != a or d.cid[2] != b or d.over != [False, True, True, False]:
        return False
    turns = d.turns()
    if abs(turns[a]) != 1 or turns[a] != turns[b] or d.signs[a] != d.signs[b]:
        return False
    lo, hi = int(np.floor(d.pos[0])), int(np.ceil(d.pos[-1]))
    zs = d.points[lo:hi + 1, 2]
    zb = pl.base[2]
    return bool(zs.min() >= zb - HEIGHT_TOL and zs.max() <= zb + pl.height + HEIGHT_TOL)
