"""Tests of lfd_env.topology: knot_type, invariants and is_clove_hitch (issue 3).

Test curves: parametric knots (trefoil, figure-eight, torus knot T(2,5)), closed braids (the
twist knot 5_2 = closure of s1^3 s2 s1^-1 s2, square s1^3 s2^-3, granny s1^3 s2^3), long knots
cut from them and tied in series along one rope (connected sums), flat table diagrams of
half knots tied with the two ends of one rope (reef and granny), hitches drawn on a cylinder
around a pole, and decoys. Ropes are about 1.5 m long with knots a few cm across and strands
1.2 cm apart at their closest, under random rotations, scalings, vertex counts and 1 mm noise.
"""

from __future__ import annotations

import time
import zlib

import numpy as np
import pytest

from lfd_env.topology import (
    Pole,
    alexander_polynomial,
    crossing_number_upper_bound,
    is_clove_hitch,
    jones_polynomial,
    knot_signature,
    knot_type,
)
from lfd_env.topology.diagram import close_rope, check_polyline, project, projection_directions, knot_diagram
from lfd_env.topology.invariants import mirror_jones, jones_product, signature_from_diagram
from lfd_env.topology.knots import JONES

# ----------------------------------------------------------------------------- curve fixtures

def _closed(f, k):
    t = np.linspace(0, 2 * np.pi, k, endpoint=False)
    return f(t)

def trefoil(t):
    return np.stack([np.sin(t) + 2 * np.sin(2 * t), np.cos(t) - 2 * np.cos(2 * t), -np.sin(3 * t)], 1)

def figure_eight(t):
    return np.stack([(2 + np.cos(2 * t)) * np.cos(3 * t), (2 + np.cos(2 * t)) * np.sin(3 * t), np.sin(4 * t)], 1)

def torus_knot(p, q):
    def f(t):
        return np.stack([(2 + np.cos(q * t)) * np.cos(p * t), (2 + np.cos(q * t)) * np.sin(p * t), np.sin(q * t)], 1)
    return f

def min_strand_distance(c, skip=None):
    k = len(c)
    skip = skip or max(3, k // 20)
    d = np.linalg.norm(c[:, None] - c[None], axis=2)
    i, j = np.indices(d.shape)
    gap = np.minimum(np.abs(i - j), k - np.abs(i - j))
    return d[gap > skip].min()

def long_knot(f, k, spacing=0.012):
    """Cut the closed curve f at its max-x point p and return the knot arc (k points) from just
    left of p, around the knot, to just right of p, in a frame where p = origin, the tangent at p
    is +x and the knot lies in y >= 0; scaled so the closest strands are `spacing` apart."""
    t = np.linspace(0, 2 * np.pi, 4000, endpoint=False)
    t0 = t[int(np.argmax(f(t)[:, 0]))]
    c = f(t0 + np.linspace(0.03, 2 * np.pi - 0.03, k))[::-1]
    p = f(np.array([t0]))[0]
    T = f(np.array([t0 + 1e-4]))[0] - f(np.array([t0 - 1e-4]))[0]
    ex = T / np.linalg.norm(T)
    ey = -np.array([1.0, 0, 0]) + ex[0] * ex
    ey /= np.linalg.norm(ey)
    ez = np.cross(ex, ey)
    arc = (c - p) @ np.stack([ex, ey, ez], 1)
    return arc * (spacing / min_strand_distance(arc))

def rope(arcs, tail=0.7, gap=0.03, n_tail=2):
    """Long-knot arcs in series along the line y = -drop, with straight tails of length `tail`."""
    drop = 0.02
    x = 0.0
    pts = []
    for a in arcs:
        a = a.copy()
        a[:, 0] += x - a[:, 0].min()
        xl, xr = a[0, 0] - 0.01, a[-1, 0] + 0.01
        if not pts:
            pts.append(np.linspace([xl - tail, -drop, 0], [xl, -drop, 0], n_tail + 1))
        else:
            pts.append(np.array([[xl, -drop, 0.0]]))
        pts.append(a)
        pts.append(np.array([[xr, -drop, 0.0]]))
        x = a[:, 0].max() + gap
    pts.append(np.linspace(pts[-1][-1], pts[-1][-1] + [tail, 0, 0], n_tail + 1)[1:])
    return np.concatenate(pts)

def random_rotation(rng):
    q = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    return q * np.sign(np.linalg.det(q))

def perturb(points, rng, noise=0.001, scale=True):
    R = random_rotation(rng)
    s = rng.uniform(0.5, 2.0) if scale else 1.0
    p = points @ R.T * s + rng.normal(size=3)
    return p + rng.normal(scale=noise * s, size=p.shape)

def closed_braid(word, strands, per_step=10, r0=1.0, w=0.5, h=0.35):
    """The closure of a braid (generators +-i, 1-based) as one closed polygon (must be a knot)."""
    L = len(word) + 1
    slot = list(range(strands))  # slot[strand]
    paths = [[] for _ in range(strands)]
    for j in range(L):
        g = word[j] if j < len(word) else 0
        s = np.linspace(0, 1, per_step, endpoint=False)
        phi = 2 * np.pi * (j + s) / L
        new = slot.copy()
        for k in range(strands):
            a = slot[k]
            if g and a in (abs(g) - 1, abs(g)):
                b = abs(g) - 1 if a == abs(g) else abs(g)
                out = b > a
                rr = r0 + w * (a + (b - a) * (1 - np.cos(np.pi * s)) / 2)
                zz = h * np.sin(np.pi * s) * (1 if out == (g > 0) else -1)
                new[k] = b
            else:
                rr = np.full(per_step, r0 + w * a)
                zz = np.zeros(per_step)
            paths[k].append(np.stack([rr * np.cos(phi), rr * np.sin(phi), zz], 1))
        slot = new
    seg = [np.concatenate(p) for p in paths]
    start_slot = list(range(strands))  # strand k starts at slot k, ends at slot[k]
    by_start = {k: k for k in range(strands)}
    out, k, seen = [], 0, 0
    while True:
        out.append(seg[k])
        seen += 1
        k = by_start[slot[k]]
        if k == 0:
            break
    if seen != strands:
        raise ValueError("braid closure is a link, not a knot")
    return np.concatenate(out)

def open_closed(c, tail=0.7, spread=0.3, size=0.08):
    """Cut a closed curve at its max-x vertex and attach straight tails going out to +x (diverging);
    the curve is first scaled to `size` across."""
    c = np.asarray(c, float)
    c = (c - c.mean(0)) * (size / np.ptp(c, 0).max())
    i = int(np.argmax(c[:, 0]))
    c = np.roll(c, -i, axis=0)
    p = c[0]
    arc = c[1:]  # from just after p around to just before p (gap at p)
    T = arc[0] - arc[-1]
    T = T - T[0] * np.array([1.0, 0, 0])
    T /= np.linalg.norm(T)
    x = np.array([1.0, 0, 0])
    head = p + tail * (x - spread * T)  # attached before arc[-1]... start tail attaches to arc[0]
    a = np.linspace(p + tail * (x + spread * T), arc[0], 3)[:-1]
    b = np.linspace(arc[-1], p + tail * (x - spread * T), 3)[1:]
    return np.concatenate([a, arc, b])

# ----------------------------------------------------------------------------- hitch fixtures
R_POLE, UNIT = 0.025, 0.015
RHO1, RHO2 = R_POLE + 0.006, R_POLE + 0.018
PI = np.pi

def _piece(u0, z0, u1, z1, n):
    s = np.linspace(0, 1, n, endpoint=False)
    return np.stack([u0 + (u1 - u0) * s, z0 + (z1 - z0) * s], 1)

def _path(knots, per_rad=12):
    out = []
    for (u0, z0), (u1, z1) in zip(knots[:-1], knots[1:]):
        out.append(_piece(u0, z0, u1, z1, max(2, int(abs(u1 - u0) * per_rad) + 2)))
    out.append(np.array([knots[-1]], float))
    return np.concatenate(out)

def _radius(uz, riders):
    """rho1 everywhere, rho2 on rider stretches (u intervals) near the front."""
    r = np.full(len(uz), RHO1)
    for a, b in riders:
        m = (uz[:, 0] >= a) & (uz[:, 0] <= b)
        w = np.sin(np.pi * (uz[m, 0] - a) / (b - a))
        r[m] = RHO1 + (RHO2 - RHO1) * np.clip(2 * w, 0, 1)
    return r

def _to_xyz(uz, r, zc=0.5):
    th = -uz[:, 0]  # u clockwise from the front (+x)
    return np.stack([r * np.cos(th), r * np.sin(th), zc + UNIT * uz[:, 1]], 1)

def _tails(core, tail=0.6):
    """Straight tails: 5 cm along the rope's tangent, then sideways (+-y, away from the front)."""
    out = []
    for end, nxt in ((0, 1), (-1, -2)):
        a = core[end] - core[nxt]
        a[2] = 0
        a /= np.linalg.norm(a)
        f = np.array([0.0, np.sign(a[1]), 0.0])
        out.append([core[end] + 0.05 * a + tail * f, core[end] + 0.05 * a])
    return np.concatenate([np.array(out[0]), core, np.array(out[1][::-1])])


def clove(zc=0.5):
    kn = [(-PI / 3, 1.3), (PI / 2, 0), (3 * PI / 2, 0), (5 * PI / 2, 2), (7 * PI / 2, 2), (4 * PI + PI / 3, 0.7)]
    uz = _path(kn)
    return _tails(_to_xyz(uz, _radius(uz, [(3 * PI / 2, 5 * PI / 2)]), zc))

def cow(zc=0.5):
    kn = [(-PI / 3, 1.3), (PI / 2, 0), (3 * PI / 2, 0), (2 * PI, 1)]
    kn2 = [(2 * PI, 1), (3 * PI / 2, 2), (PI / 2, 2), (-PI / 3, 0.7)]
    uz = np.concatenate([_path(kn)[:-1], _path(kn2)])
    # rider: u in [3pi/2, 2pi] on both halves
    r = np.full(len(uz), RHO1)
    m = (uz[:, 0] >= 3 * PI / 2)
    r[m] = RHO2
    return _tails(_to_xyz(uz, r, zc))

def helix(turns, rise=2.5, zc=0.5):
    kn = [(-PI / 3, 0), (2 * PI * turns + PI / 3, rise)]
    uz = _path(kn)
    return _tails(_to_xyz(uz, np.full(len(uz), RHO1), zc))

def resample(p, n):
    s = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    t = np.linspace(0, s[-1], n)
    return np.stack([np.interp(t, s, p[:, k]) for k in range(3)], 1)

def place(p, rng, base, noise=0.001):
    a = rng.uniform(0, 2 * np.pi)
    c, s = np.cos(a), np.sin(a)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return p @ R.T + base + rng.normal(scale=noise, size=p.shape)


# ----------------------------------------------------------------------------- reef knot on a table
#: Flat diagrams of knots tied with the two ends of one rope lying on a table (x away from the
#: robot, y to its left, z up; x and y in units of 0.4 m, z in layers of 1.2 cm, one rope's
#: thickness: 0 on the table, 1 or 2 where a strand lies over others). The
#: middle of the rope is the bight (x 0.2-0.6); each half knot is one end wrapped once round the
#: other strand, entering the region between the knot and the bight under it.
_HALF_1 = [  # the left strand runs straight toward the bight; the right end crosses over it at
    # x = 0.2, goes back under it at x = 0.3, and leaves over its own strand
    (0.0, 0.15, 0), (0.15, 0.15, 0), (0.2, 0.15, 0), (0.25, 0.15, 0), (0.3, 0.15, 2), (0.35, 0.15, 0),
    (0.5, 0.15, 0), (0.6, 0.0, 0), (0.5, -0.15, 0), (0.35, -0.15, 0), (0.28, -0.15, 0),
    (0.2, 0.0, 1), (0.2, 0.15, 1), (0.2, 0.3, 1), (0.3, 0.3, 0), (0.3, 0.15, 0), (0.3, 0.0, 0),
    (0.26, -0.04, 1), (0.15, -0.15, 1)]
_LEFT_WRAPS = [  # second half knot, mirror image of the first: the left end wraps the right strand
    (-0.4, 0.3, 1), (-0.25, 0.15, 1), (-0.14, 0.04, 1), (-0.1, 0.0, 0), (-0.1, -0.15, 0), (-0.1, -0.3, 0),
    (-0.2, -0.3, 1), (-0.2, -0.15, 1), (-0.2, 0.0, 1), (-0.12, 0.15, 0)]
_RIGHT_PASSES = [(0.05, -0.15, 0), (-0.1, -0.15, 1), (-0.2, -0.15, 0), (-0.5, -0.15, 0)]
_LEFT_PASSES = [(-0.5, 0.15, 0), (-0.2, 0.15, 0), (-0.1, 0.15, 2)]
_RIGHT_WRAPS = [  # second half knot tied like the first: the right end wraps the left strand again
    (0.05, -0.15, 0), (-0.12, -0.15, 0), (-0.2, 0.0, 1), (-0.2, 0.15, 1), (-0.2, 0.3, 1),
    (-0.1, 0.3, 0), (-0.1, 0.15, 0), (-0.1, 0.0, 0), (-0.14, -0.06, 1), (-0.3, -0.3, 1)]


def table_knot(name):
    """A one-rope knot lying on a table: ``"half"`` (one half knot: 3_1), ``"reef"`` (square) or
    ``"granny"`` (the second half knot tied like the first); in m, 1.2-1.7 m long."""
    wps = {"half": [(-0.3, 0.15, 0)] + _HALF_1 + [(-0.3, -0.15, 0)],
           "reef": _LEFT_WRAPS + _HALF_1 + _RIGHT_PASSES,
           "granny": _LEFT_PASSES + _HALF_1 + _RIGHT_WRAPS}[name]
    w = np.array(wps, dtype=float) * [0.4, 0.4, 0.012]
    return resample(w, 64)


# ----------------------------------------------------------------------------- decoys
def loop_with_end_over():
    """A rope makes a loop (one crossing) and its end then lies across the loop, above it."""
    u = np.linspace(0, 2 * np.pi, 60)
    loop = np.stack([0.04 * np.sin(u), 0.04 * (1 - np.cos(u)), 0.006 * np.sin(u / 2)], 1)
    tail_in = np.linspace([-0.7, -0.01, 0.0], [-0.01, -0.002, 0.0], 5)
    out = np.array([[0.05, 0.0, 0.0], [0.1, 0.03, 0.02], [0.0, 0.1, 0.03], [-0.1, 0.05, 0.03], [-0.7, 0.3, 0.03]])
    return np.concatenate([tail_in, loop[1:-1] + [0, 0, 0], out])


def coil(turns=3, radius=0.08):
    """Rope coiled on itself: `turns` loops, each lying on the previous one, drifting sideways."""
    u = np.linspace(0, 2 * np.pi * turns, 60 * turns)
    c = np.stack([radius * np.sin(u) + 0.02 * u / (2 * np.pi), radius * (1 - np.cos(u)),
                  0.012 * u / (2 * np.pi)], 1)
    tin = np.linspace([-0.7, 0, 0], [-0.01, 0, 0], 4)
    tout = c[-1] + np.linspace(0, 0.7, 5)[1:, None] * np.array([1.0, 0, 0])
    return np.concatenate([tin, c, tout])


def zigzag(passes=3):
    """Rope lying over itself: each pass crosses the previous ones diagonally, above them."""
    pts = []
    for k in range(passes):
        y0, y1 = 0.0, 0.15
        x0, x1 = (-0.5, 0.5) if k % 2 == 0 else (0.5, -0.5)
        x = np.linspace(x0, x1, 30)
        pts.append(np.stack([x, np.linspace(y0, y1, 30) + 0.03 * k, np.full(30, 0.015 * k)], 1))
    return np.concatenate(pts)


def slip_knot(k=90, frac=0.55):
    """A slipped overhand: a bight, not the end, passes through the loop. Returns
    (slipped rope, the same rope with the end pulled through = overhand, the end pulled out
    before the tuck)."""
    a = long_knot(trefoil, k)
    a[:, 0] -= a[:, 0].min()
    i = int(frac * k)
    tin = np.linspace([-0.7, -0.02, 0], [a[0, 0] - 0.01, -0.02, 0], 4)
    tang = np.gradient(a, axis=0)
    nrm = np.stack([-tang[:, 1], tang[:, 0], np.zeros(k)], 1)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    back = (a + 0.003 * nrm)[i:][::-1]
    up = back[-1] + np.array([[0, 0, 0.1], [0.0, -0.2, 0.1], [0.0, -0.7, 0.1]])
    slipped = np.concatenate([tin, a, back, up])
    full = np.concatenate([tin, a, a[-1] + np.array([[0.01, -0.02, 0], [0.7, -0.02, 0]])])
    pulled = np.concatenate([tin, a[:i], a[i - 1] + np.array([[0, 0, 0.1], [0.0, -0.2, 0.1], [0.0, -0.7, 0.1]])])
    return slipped, full, pulled


# ----------------------------------------------------------------------------- knot ropes
TRE = long_knot(trefoil, 90)
MIRROR = np.array([1.0, 1.0, -1.0])


def knot_rope(name, k=None):
    """A 1.4-1.5 m rope tied in the named knot (long knots in series for composites)."""
    if name == "3_1":
        return rope([long_knot(trefoil, k or 90)])
    if name == "3_1_mirror":
        return rope([long_knot(trefoil, k or 90) * MIRROR])
    if name == "4_1":
        return rope([long_knot(figure_eight, k or 120)])
    if name == "5_1":
        return rope([long_knot(torus_knot(2, 5), k or 150)])
    if name == "5_2":
        return open_closed(closed_braid([1, 1, 1, 2, -1, 2], 3, per_step=max(4, (k or 210) // 21)))
    t = long_knot(trefoil, k or 90)
    if name == "square":
        return rope([t, t * MIRROR])
    if name == "granny":
        return rope([t, t])
    if name == "granny_mirror":
        return rope([t * MIRROR, t * MIRROR])
    raise KeyError(name)


EXPECTED = {"3_1": "3_1", "3_1_mirror": "3_1", "4_1": "4_1", "5_1": "5_1", "5_2": "5_2",
            "square": "square", "granny": "granny", "granny_mirror": "granny"}


# ============================================================================= tests: knots
@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_knot_ropes_under_rotation_scaling_noise(name):
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    r = knot_rope(name)
    assert 90 <= len(r) <= 260
    for _ in range(12):
        assert knot_type(perturb(r, rng)) == EXPECTED[name]


@pytest.mark.parametrize("name,counts", [
    ("3_1", (20, 30, 60, 200, 500)),
    ("4_1", (40, 100, 500)),
    ("5_1", (50, 150, 500)),
    ("square", (60, 200, 480)),
    ("granny", (60, 200, 480)),
])
def test_vertex_counts(name, counts):
    """Few vertices: dense in the knot, 2-vertex tails. Many: uniform along the rope (3 mm
    spacing at 500; denser sampling under 1 mm noise would tie real knots in the noise)."""
    rng = np.random.default_rng(7)
    f = {"3_1": trefoil, "4_1": figure_eight, "5_1": torus_knot(2, 5), "square": trefoil, "granny": trefoil}[name]
    for n in counts:
        composite = name in ("square", "granny")
        k = (n - 6) // 2 if composite else n - 4
        if n > 100:
            k = 200
        t = long_knot(f, k)
        arcs = ([t, t * MIRROR] if name == "square" else [t, t]) if composite else [t]
        r = rope(arcs, n_tail=1)
        if n > 100:
            r = resample(r, n)
        assert abs(len(r) - n) <= 2
        assert knot_type(r) == name
        for _ in range(3):
            assert knot_type(perturb(r, rng, scale=False)) == name


def test_closed_braid_fixtures():
    """Knots made as closed braids, opened into ropes (5_2 is the twist knot with 3 half twists)."""
    rng = np.random.default_rng(3)
    cases = {(1, 1, 1): "3_1", (1, -2, 1, -2): "4_1", (1, 1, 1, 1, 1): "5_1",
             (1, 1, 1, 2, -1, 2): "5_2", (1, 1, 1, -2, -2, -2): "square", (1, 1, 1, 2, 2, 2): "granny",
             (1, 1, 2, -1, -3, 2, -3): "other", (1, 1, 1, 1, 1, 1, 1): "other", (1, -1, 1): "unknot"}
    for word, exp in cases.items():
        m = max(abs(g) for g in word) + 1
        r = open_closed(closed_braid(list(word), m))
        for _ in range(4):
            assert knot_type(perturb(r, rng)) == exp, word


def test_alexander_values():
    assert alexander_polynomial(knot_rope("3_1")) == (1, -1, 1)
    assert alexander_polynomial(knot_rope("3_1_mirror")) == (1, -1, 1)
    assert alexander_polynomial(knot_rope("4_1")) == (-1, 3, -1)
    assert alexander_polynomial(knot_rope("5_1")) == (1, -1, 1, -1, 1)
    assert alexander_polynomial(knot_rope("5_2")) == (2, -3, 2)
    # 4_1 and 5_1 share the determinant |Delta(-1)| = 5 but not the polynomial
    d41 = abs(sum(c * (-1) ** i for i, c in enumerate((-1, 3, -1))))
    d51 = abs(sum(c * (-1) ** i for i, c in enumerate((1, -1, 1, -1, 1))))
    assert d41 == d51 == 5
    assert alexander_polynomial(knot_rope("square")) == alexander_polynomial(knot_rope("granny")) == (1, -2, 3, -2, 1)
    assert alexander_polynomial(np.array([[0, 0, 0], [1, 0, 0], [2, 0.1, 0], [3, 0, 0.1]])) == (1,)


def test_jones_values_and_chirality():
    v = jones_polynomial(knot_rope("3_1"))
    vm = jones_polynomial(knot_rope("3_1_mirror"))
    assert {tuple(sorted(v.items())), tuple(sorted(vm.items()))} == {
        tuple(sorted(JONES["3_1"].items())), tuple(sorted(mirror_jones(JONES["3_1"]).items()))}
    assert vm == mirror_jones(v) and v != vm  # mirror: t -> 1/t, and the trefoil is chiral
    assert jones_polynomial(knot_rope("4_1")) == {-2: 1, -1: -1, 0: 1, 1: -1, 2: 1}
    for name in ("5_1", "5_2"):
        w = jones_polynomial(knot_rope(name))
        assert w in (JONES[name], mirror_jones(JONES[name]))
    # every Jones polynomial of a knot satisfies V(1) = 1
    for name in EXPECTED:
        assert sum(jones_polynomial(knot_rope(name)).values()) == 1


def test_square_and_granny_constructions():
    """The fixtures themselves: square = 3_1 # mirror(3_1), granny = 3_1 # 3_1."""
    vs = jones_polynomial(knot_rope("square"))
    vg = jones_polynomial(knot_rope("granny"))
    v1 = jones_polynomial(knot_rope("3_1"))
    assert vs != vg
    assert vs == mirror_jones(vs)  # the square knot is amphichiral: symmetric under t -> 1/t
    assert vg != mirror_jones(vg)
    assert vs == jones_product(v1, mirror_jones(v1))
    assert vg == jones_product(v1, v1)
    assert jones_polynomial(knot_rope("granny_mirror")) == mirror_jones(vg)


@pytest.mark.parametrize("name,expected", [("half", "3_1"), ("reef", "square"), ("granny", "granny")])
def test_knots_tied_with_the_two_ends_of_one_rope(name, expected):
    """The square knot of the knot tasks: two half knots between the rope's two ends,
    of opposite handedness, read "square" with the ends lifted; tied alike, "granny"."""
    p = table_knot(name)
    for seed in range(8):
        rng = np.random.default_rng(seed)
        assert knot_type(place(p, rng, np.array([0.5, 0.0, 0.66])), lift=(0, 0, 1)) == expected


def test_signature():
    assert abs(knot_signature(knot_rope("3_1"))) == 2
    assert knot_signature(knot_rope("3_1")) == -knot_signature(knot_rope("3_1_mirror"))
    assert knot_signature(knot_rope("4_1")) == 0
    assert abs(knot_signature(knot_rope("5_1"))) == 4
    assert abs(knot_signature(knot_rope("5_2"))) == 2
    assert knot_signature(knot_rope("square")) == 0
    assert abs(knot_signature(knot_rope("granny"))) == 4
    # positive braid closures have negative signature (right-handed trefoil: -2)
    assert knot_signature(open_closed(closed_braid([1, 1, 1], 2))) == -2
    assert knot_signature(open_closed(closed_braid([1] * 7, 2))) == -6


def test_signature_independent_of_colouring_and_projection():
    rng = np.random.default_rng(11)
    for name in ("3_1", "4_1", "5_2", "granny", "square"):
        r = knot_rope(name)
        sigs = set()
        for _ in range(4):
            sigs.add(knot_signature(perturb(r, rng, scale=False) @ np.eye(3)))
        # rotations are proper, so chirality and signature are preserved
        assert len(sigs) == 1, (name, sigs)


def test_square_granny_by_signature_fallback(monkeypatch):
    """With the bracket disabled (as for > 14 crossings), square vs granny uses the signature."""
    import lfd_env.topology.knots as K
    monkeypatch.setattr(K, "MAX_BRACKET_CROSSINGS", 0)
    rng = np.random.default_rng(5)
    for name in ("square", "granny", "granny_mirror"):
        for _ in range(3):
            assert knot_type(perturb(knot_rope(name), rng)) == EXPECTED[name]


def test_tight_rope_strand_spacing():
    """Fixtures are tight: closest non-adjacent strands 1.2 cm apart, knots a few cm across."""
    for name in ("3_1", "4_1", "5_1", "square"):
        r = knot_rope(name)
        core = r[3:-3]
        assert min_strand_distance(core, skip=6) < 0.0125
        assert 1.3 < np.ptp(r[:, 0]) < 1.6


def test_unknots_that_look_knotted():
    rng = np.random.default_rng(21)
    slipped, full, pulled = slip_knot()
    decoys = {"loop": loop_with_end_over(), "coil2": coil(2), "coil3": coil(3), "zigzag3": zigzag(3),
              "zigzag2": zigzag(2), "slip": slipped, "pulled": pulled,
              "flipped_overhand": open_closed(closed_braid([1, 1, -1], 2))}
    for name, r in decoys.items():
        assert crossing_number_upper_bound(r) >= 0
        for _ in range(6):
            assert knot_type(perturb(r, rng)) == "unknot", name
    assert knot_type(full) == "3_1"  # pulling the bight's end through makes it an overhand
    # the decoys do look knotted: their raw projections have crossings
    for name, k in (("coil3", 6), ("coil2", 3), ("zigzag3", 2), ("slip", 5)):
        cl = close_rope(check_polyline(decoys[name]))
        assert len(project(cl.polygon, projection_directions(cl)[0]).signs) >= k, name


def test_straight_and_trivial_ropes():
    x = np.linspace(0, 1.5, 100)
    straight = np.stack([x, 0.01 * np.sin(7 * x), 0 * x], 1)
    assert knot_type(straight) == "unknot"
    assert knot_type(straight[:4]) == "unknot"
    assert jones_polynomial(straight) == {0: 1}


def test_degenerate_direction_is_rejected():
    r = knot_rope("3_1")
    cl = close_rope(check_polyline(r))
    good = projection_directions(cl)[0]
    # a direction along which a vertex projects exactly onto the middle of another segment
    a, b = 20, 60
    bad = r[a] - 0.5 * (r[b] + r[b + 1])
    bad /= np.linalg.norm(bad)
    q = project(cl.polygon, bad).quality
    assert q < 1
    d = knot_diagram(r, directions=np.stack([bad, good]))
    assert np.allclose(d.direction, good)
    assert project(cl.polygon, good).quality >= 1
    # a triple point (three strands through one point in the projection) is degenerate too
    tri = np.array([[-1, 0, 0], [1, 0, 0], [1, 1, 1], [0, -1, 1], [0, 1, 1], [1, 1, 2],
                    [-1, -1, 2], [1, 1, 2.5], [2, 3, 0]], float)
    assert project(tri, np.array([0, 0, 1.0]), closed=False).quality < 1


def test_near_degenerate_geometry():
    """A strand almost vertical, two crossings almost on top of each other: answer unchanged."""
    rng = np.random.default_rng(31)
    r = knot_rope("3_1")
    # insert an almost vertical 10 cm strand (up and back down) in a tail
    up = np.array([[-0.3, -0.02, 0.0], [-0.3 + 1e-5, -0.02, 0.1], [-0.3 + 2e-5, -0.02 + 1e-5, 0.0]])
    i = int(np.searchsorted(r[:3, 0], -0.3))
    rr = np.concatenate([r[:i], up, r[i:]])
    assert knot_type(rr) == "3_1"
    # every candidate projection gives the same answer
    cl = close_rope(check_polyline(r))
    for v in projection_directions(cl):
        from lfd_env.topology.knots import classify_diagram
        assert classify_diagram(knot_diagram(r, directions=v[None])) == "3_1"
    # two crossings almost on top of each other: the rope's end comes back over the knot
    # (5 cm above it) through a crossing point of the knot as seen from above (+z): a triple
    # point of the top view, 1e-9 m off
    core = r[3:-2]
    x2 = core[:, :2]
    hit = None
    for i in range(len(x2) - 1):
        for j in range(i + 2, len(x2) - 1):
            a, b, c, d = x2[i], x2[i + 1], x2[j], x2[j + 1]
            m = np.array([b - a, c - d]).T
            if abs(np.linalg.det(m)) < 1e-12:
                continue
            st = np.linalg.solve(m, c - a)
            if 0 < st[0] < 1 and 0 < st[1] < 1:
                hit = a + st[0] * (b - a)
                break
        if hit is not None:
            break
    assert hit is not None
    end = r[-1]
    back = np.array([[end[0], end[1] - 0.05, 0.05], [hit[0] + 0.3, hit[1] + 1e-9, 0.05],
                     [hit[0] - 0.3, hit[1] + 1e-9, 0.05], [-0.9, -0.1, 0.05]])
    rr = np.concatenate([r, back])
    z = np.array([0.0, 0.0, 1.0])
    cl = close_rope(check_polyline(rr))
    assert project(cl.polygon, z).quality < 1
    d = knot_diagram(rr, directions=np.stack([z, projection_directions(cl)[0]]))
    assert not np.allclose(d.direction, z)
    assert knot_type(rr) == "3_1"
    for _ in range(5):
        assert knot_type(perturb(rr, rng)) == "3_1"


def test_deterministic():
    rng = np.random.default_rng(2)
    p = perturb(knot_rope("square"), rng)
    outs = {(knot_type(p), tuple(sorted(jones_polynomial(p.copy()).items()))) for _ in range(3)}
    assert len(outs) == 1


@pytest.mark.parametrize("bad,msg", [
    (np.zeros((3, 3)), "at least 4"),
    (np.zeros((10, 2)), "shape"),
    (np.zeros(30), "shape"),
    (np.array([[0, 0, 0], [1, 0, 0], [np.nan, 0, 0], [2, 0, 0]]), "NaN"),
    (np.array([[0, 0, 0], [1, 0, 0], [np.inf, 0, 0], [2, 0, 0]]), "NaN"),
    (np.array([[0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 0], [3, 1, 0]]), "coincide"),
    ([["a", "b", "c"]] * 5, "numeric"),
])
def test_bad_input(bad, msg):
    with pytest.raises(ValueError, match=msg):
        knot_type(bad)
    with pytest.raises(ValueError, match=msg):
        is_clove_hitch(bad, Pole((0, 0, 0), 0.02, 1.0))


def test_speed_budget():
    """knot_type on a 100-vertex tied rope: median well under the 2 ms target (loose 5 ms bound
    here because the test machine is shared)."""
    rng = np.random.default_rng(0)
    p = perturb(rope([long_knot(trefoil, 94)]), rng)
    assert len(p) == 100
    ts = []
    for _ in range(60):
        t0 = time.perf_counter()
        knot_type(p)
        ts.append(time.perf_counter() - t0)
    assert np.median(ts) < 5e-3


# ============================================================================= tests: hitches
POLE_H = 1.0


def _hitch_cases():
    return {
        "clove": (clove(), True),
        "clove_mirror_x": (clove() * [1, -1, 1], True),
        "clove_mirror_z": (clove() * [1, 1, -1] + [0, 0, 1.0], True),
        "cow": (cow(), False),
        "round_turn": (helix(2), False),
        "single_wrap": (helix(1), False),
        "three_turns": (helix(3), False),
        "beside_pole": (clove() + [0.1, 0, 0], False),
        "slid_off_top": (clove(zc=POLE_H + 0.05), False),
        "below_base": (clove(zc=-0.05), False),
    }


@pytest.mark.parametrize("name", sorted(_hitch_cases()))
def test_hitches(name):
    r, expected = _hitch_cases()[name]
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    for n in (60, 120, 400):
        for _ in range(4):
            base = rng.uniform(-1, 1, 3)
            p = place(resample(r, n), rng, base)
            pole = Pole(tuple(base), R_POLE, POLE_H) if n != 120 else (base, R_POLE, POLE_H)
            assert is_clove_hitch(p, pole) is expected, (name, n)


def test_hitch_fixture_geometry():
    """The clove fixture: rope outside the pole, ends leaving in opposite directions; the
    cow hitch's ends leave in the same direction; the slid-off hitch is entirely above the pole."""
    c = clove()
    assert (np.hypot(c[:, 0], c[:, 1]) > R_POLE).all()
    da, db = c[0] - c[2], c[-1] - c[-3]
    assert da[:2] @ db[:2] < -0.9 * np.linalg.norm(da[:2]) * np.linalg.norm(db[:2])
    w = cow()
    da, db = w[0] - w[2], w[-1] - w[-3]
    assert da[:2] @ db[:2] > 0.9 * np.linalg.norm(da[:2]) * np.linalg.norm(db[:2])
    assert clove(zc=POLE_H + 0.05)[:, 2].min() > POLE_H


def test_clove_knot_type_without_pole_is_unknot():
    """Off the pole a clove hitch falls apart: as a knot it is trivial."""
    assert knot_type(clove()) == "unknot"


def test_bad_pole():
    c = clove()
    for bad in [((0, 0), 0.02, 1.0), ((0, 0, 0), -1.0, 1.0), ((0, 0, 0), 0.02, 0.0), "pole", ((0, 0, np.nan), 0.02, 1)]:
        with pytest.raises(ValueError):
            is_clove_hitch(c, bad)


# ----------------------------------------------------------------------------- lifted closure

def test_lift_closure_on_a_flat_table():
    """A rope on a table closed by lifting its ends: knots stay knots, an end resting on top of a
    loop is not a knot whichever way it points, and the lift direction is validated."""
    flat = rope([long_knot(trefoil, 200, spacing=0.02)], tail=0.3)
    flat[:, 2] *= 0.3  # nearly flat, still layered at the crossings
    assert knot_type(flat, lift=(0, 0, 1)) == "3_1"
    over = loop_with_end_over()
    assert knot_type(over - [0, 0, over[:, 2].min()], lift=(0, 0, 1)) == "unknot"
    with pytest.raises(ValueError, match="lift"):
        knot_type(flat, lift=(0, 0, 0))
    with pytest.raises(ValueError, match="lift"):
        knot_type(flat, lift=(0, np.nan, 1))
