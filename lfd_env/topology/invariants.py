"""Knot invariants of a signed Gauss code: Alexander polynomial, Kauffman bracket / Jones
polynomial and signature (Gordon-Litherland form of the Goeritz matrix).

Conventions. A :class:`~lfd_env.topology.diagram.Diagram` lists the passages of a closed
curve; edge ``k`` runs from passage ``k`` to passage ``k + 1``. A crossing is positive
(right-handed) when ``d_over x d_under`` points at the viewer. The Alexander polynomial is
returned as its integer coefficients from the lowest power, normalised up to units ``+-t^k``
so that ``Delta(1) = +1``; the Jones polynomial as ``{exponent: coefficient}`` in ``t``, with
the right-handed trefoil ``t + t^3 - t^4``.

Pure numpy.
"""

from __future__ import annotations

import numpy as np

from lfd_env.topology.diagram import Diagram

#: Largest crossing count for which the Kauffman-bracket state sum (2^k states) is evaluated.
MAX_BRACKET_CROSSINGS = 14


def _arcs(d: Diagram) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each crossing: over arc, incoming under arc, outgoing under arc."""
    n = d.n_crossings
    L = 2 * n
    under_pos = [i for i in range(L) if not d.seq_over[i]]
    # arc a starts at under passage under_pos[a] and runs to the next under passage
    arc_of = np.empty(L, dtype=np.int64)
    start = under_pos[0]
    a = -1
    for k in range(L):
        i = (start + k) % L
        if not d.seq_over[i]:
            a += 1
        arc_of[i] = a
    over = np.empty(n, dtype=np.int64)
    inc = np.empty(n, dtype=np.int64)
    out = np.empty(n, dtype=np.int64)
    for i in range(L):
        c = d.seq_cid[i]
        if d.seq_over[i]:
            over[c] = arc_of[i]
        else:
            out[c] = arc_of[i]
            inc[c] = arc_of[(i - 1) % L]
    return over, inc, out


def alexander_from_diagram(d: Diagram) -> tuple[int, ...]:
    """Alexander polynomial of a diagram (see the module docstring for the normalisation).

    Builds the Alexander matrix from the Wirtinger presentation by Fox calculus (crossing
    ``c`` with over arc ``k`` and under arcs ``i -> j``: ``(1 - t) x_k + t x_i - x_j`` when
    positive, ``(t - 1) x_k + x_i - t x_j`` when negative), deletes one row and column, and
    recovers the integer coefficients of the determinant from its values at roots of unity
    (inverse FFT).

    Raises:
        ArithmeticError: the coefficients could not be recovered to integer precision
            (only for diagrams with very many crossings).
    """
    n = d.n_crossings
    if n <= 1:
        return (1,)
    over, inc, out = _arcs(d)
    a0 = np.zeros((n, n))
    a1 = np.zeros((n, n))
    rows = np.arange(n)
    pos = np.asarray(d.signs) > 0
    # A(t) = a0 + t a1
    np.add.at(a0, (rows, over), np.where(pos, 1.0, -1.0))
    np.add.at(a1, (rows, over), np.where(pos, -1.0, 1.0))
    np.add.at(a1, (rows[pos], inc[pos]), 1.0)
    np.add.at(a0, (rows[~pos], inc[~pos]), 1.0)
    np.add.at(a0, (rows[pos], out[pos]), -1.0)
    np.add.at(a1, (rows[~pos], out[~pos]), -1.0)
    a0, a1 = a0[:-1, :-1], a1[:-1, :-1]
    size = 1 << max(1, int(np.ceil(np.log2(n + 1))))
    t = np.exp(2j * np.pi * np.arange(size) / size)
    vals = np.linalg.det(a0[None] + t[:, None, None] * a1[None])
    coef = np.fft.fft(vals) / size  # vals_k = sum_j c_j w^jk  ->  c_j = (1/N) sum_k vals_k w^-jk
    ints = np.rint(coef.real)
    if np.abs(coef - ints).max() > 1e-3:
        raise ArithmeticError("Alexander polynomial coefficients lost precision")
    return normalize_alexander([int(c) for c in ints])


def normalize_alexander(coeffs: list[int]) -> tuple[int, ...]:
    """Strip zero ends, make ``Delta(1) > 0`` and pick the lexicographically smaller of the
    polynomial and its reverse (``Delta(t)`` vs ``Delta(1/t)``)."""
    c = list(coeffs)
    while c and c[-1] == 0:
        c.pop()
    while c and c[0] == 0:
        c.pop(0)
    if not c:
        return (0,)
    if sum(c) < 0:
        c = [-x for x in c]
    return min(tuple(c), tuple(reversed(c)))


def _smoothing_nodes(d: Diagram) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Edge-end nodes at each crossing: over-in, over-out, under-in, under-out.

    Node ``2 k`` is the start of edge ``k`` (at passage ``k``), node ``2 k + 1`` its end (at
    passage ``k + 1``).
    """
    n = d.n_crossings
    L = 2 * n
    o_in = np.empty(n, dtype=np.int64)
    o_out = np.empty(n, dtype=np.int64)
    u_in = np.empty(n, dtype=np.int64)
    u_out = np.empty(n, dtype=np.int64)
    for i in range(L):
        c = d.seq_cid[i]
        if d.seq_over[i]:
            o_out[c] = 2 * i
            o_in[c] = 2 * ((i - 1) % L) + 1
        else:
            u_out[c] = 2 * i
            u_in[c] = 2 * ((i - 1) % L) + 1
    return o_in, o_out, u_in, u_out


def _count_cycles(perm: np.ndarray) -> np.ndarray:
    """Number of cycles of each row of a batch of permutations ``(S, m)`` (pointer doubling)."""
    S, m = perm.shape
    lab = np.broadcast_to(np.arange(m), (S, m)).copy()
    p = perm.copy()
    steps = max(1, int(np.ceil(np.log2(m))))
    for _ in range(steps):
        lab = np.minimum(lab, np.take_along_axis(lab, p, axis=1))
        p = np.take_along_axis(p, p, axis=1)
    return (lab == np.arange(m)).sum(axis=1)


def bracket_from_diagram(d: Diagram) -> dict[int, int]:
    """Kauffman bracket ``<D>`` as ``{power of A: coefficient}`` (``<O> = 1``).

    State sum over all ``2^k`` smoothings, vectorised: the loops of a state are counted as
    half the cycles of the permutation ``smoothing o edge`` on edge ends. At a positive
    crossing the A-smoothing is the oriented one (over-in to under-out); at a negative one
    the B-smoothing is.

    Raises:
        ValueError: more than :data:`MAX_BRACKET_CROSSINGS` crossings.
    """
    n = d.n_crossings
    if n == 0:
        return {0: 1}
    if n > MAX_BRACKET_CROSSINGS:
        raise ValueError(f"{n} crossings: too many for the bracket state sum (max {MAX_BRACKET_CROSSINGS})")
    o_in, o_out, u_in, u_out = _smoothing_nodes(d)
    S = 1 << n
    states = np.arange(S, dtype=np.int64)
    bits = (states[:, None] >> np.arange(n)[None, :]) & 1  # 1 = B smoothing
    pos = np.asarray(d.signs) > 0
    oriented = (bits == 0) == pos[None, :]  # True: pairs {o_in,u_out},{u_in,o_out}
    m = 4 * n
    partner = np.empty((S, m), dtype=np.int64)
    partner[:, o_in] = np.where(oriented, u_out, u_in)
    partner[:, u_out] = np.where(oriented, o_in, o_out)
    partner[:, o_out] = np.where(oriented, u_in, u_out)
    partner[:, u_in] = np.where(oriented, o_out, o_in)
    edge_mate = np.arange(m) ^ 1
    perm = partner[:, edge_mate]
    loops = _count_cycles(perm) // 2
    nb = bits.sum(axis=1)
    # A^(n - 2 nb) * dd^(loops - 1), dd = -A^2 - A^-2
    hist = np.zeros((n + 1, 2 * n + 2), dtype=np.int64)
    np.add.at(hist, (nb, loops), 1)
    off = 4 * n + 2 * n + 4  # exponent offset
    total = np.zeros(2 * off + 1, dtype=object)
    dd_pow = [np.zeros(2 * off + 1, dtype=object) for _ in range(2 * n + 2)]
    dd_pow[0][off] = 1
    for k in range(1, 2 * n + 2):
        prev = dd_pow[k - 1]
        cur = np.zeros_like(prev)
        cur[2:] -= prev[:-2]
        cur[:-2] -= prev[2:]
        dd_pow[k] = cur
    for b in range(n + 1):
        for lp in np.flatnonzero(hist[b]):
            cnt = int(hist[b, lp])
            shift = n - 2 * b
            poly = dd_pow[lp - 1]
            total += cnt * np.roll(poly, shift)
    return {int(e - off): int(c) for e, c in enumerate(total) if c != 0}


def jones_from_diagram(d: Diagram) -> dict[int, int]:
    """Jones polynomial ``V(t) = (-A^3)^(-w) <D>`` at ``A = t^(-1/4)``, as ``{power of t: coeff}``.

    Raises:
        ValueError: too many crossings for the bracket (see :func:`bracket_from_diagram`).
    """
    br = bracket_from_diagram(d)
    w = d.writhe()
    sgn = -1 if w % 2 else 1
    out: dict[int, int] = {}
    for e, c in br.items():
        ea = e - 3 * w  # power of A after multiplying by A^(-3w)
        if ea % 4:
            raise ArithmeticError("bracket exponents inconsistent with a knot")
        out[-ea // 4] = out.get(-ea // 4, 0) + sgn * c
    return {k: v for k, v in sorted(out.items()) if v}


def mirror_jones(v: dict[int, int]) -> dict[int, int]:
    """The Jones polynomial of the mirror image: ``t -> 1/t``."""
    return {-k: c for k, c in sorted(v.items(), key=lambda kv: -kv[0])}


def jones_product(a: dict[int, int], b: dict[int, int]) -> dict[int, int]:
    """Product of two Laurent polynomials (Jones of a connected sum)."""
    out: dict[int, int] = {}
    for ea, ca in a.items():
        for eb, cb in b.items():
            out[ea + eb] = out.get(ea + eb, 0) + ca * cb
    return {k: v for k, v in sorted(out.items()) if v}


def _faces(d: Diagram) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Faces of the planar 4-valent graph of a diagram.

    Returns:
        ``face[h]`` for every edge-end node ``h`` (the face traced when arriving at the
        crossing along ``h`` and turning to the next half-edge counterclockwise, i.e. the
        face in the corner between ``h`` and ``rot(h)``), the rotation ``rot`` and the node
        arrays of :func:`_smoothing_nodes`.
    """
    n = d.n_crossings
    o_in, o_out, u_in, u_out = _smoothing_nodes(d)
    m = 4 * n
    rot = np.empty(m, dtype=np.int64)
    pos = np.asarray(d.signs) > 0
    # counterclockwise: positive [o_out, u_out, o_in, u_in], negative [o_out, u_in, o_in, u_out]
    ring = np.where(pos[:, None], np.stack([o_out, u_out, o_in, u_in], 1), np.stack([o_out, u_in, o_in, u_out], 1))
    for k in range(4):
        rot[ring[:, k]] = ring[:, (k + 1) % 4]
    phi = (rot ^ 1)  # arrive at h, leave along rot(h), arrive at the other end of that edge
    face = -np.ones(m, dtype=np.int64)
    f = 0
    for h0 in range(m):
        if face[h0] >= 0:
            continue
        h = h0
        while face[h] < 0:
            face[h] = f
            h = phi[h]
        f += 1
    return face, rot, np.stack([o_in, o_out, u_in, u_out])


def signature_from_diagram(d: Diagram) -> int:
    """Knot signature by the Gordon-Litherland formula.

    The faces are checkerboard-coloured; ``G`` is the reduced Goeritz matrix of the white
    faces, with incidence ``eta(c) = +1`` when the A-corners of crossing ``c`` are white;
    ``mu`` sums ``eta`` over the crossings whose oriented smoothing joins the black corners.
    Then ``sigma = mu - sign(G)`` (the sign of the Gordon-Litherland ``sign(G) - mu`` flipped
    so that the right-handed trefoil has signature ``-2``). The result does not depend on
    which colour is called white (checked during development on torus knots and 4_1; the
    tests check known values and independence of the projection).
    """
    n = d.n_crossings
    if n == 0:
        return 0
    face, rot, (o_in, o_out, u_in, u_out) = _faces(d)
    nf = int(face.max()) + 1
    # checkerboard colouring: the faces on the two sides of an edge differ
    adj: list[list[int]] = [[] for _ in range(nf)]
    for h in range(0, 4 * n, 2):
        a, b = face[h], face[h + 1]
        adj[a].append(b)
        adj[b].append(a)
    color = -np.ones(nf, dtype=np.int64)
    color[0] = 0
    stack = [0]
    while stack:
        u = stack.pop()
        for w in adj[u]:
            if color[w] < 0:
                color[w] = 1 - color[u]
                stack.append(w)
            elif color[w] == color[u]:
                raise ArithmeticError("diagram faces are not 2-colourable (not planar)")
    white = np.flatnonzero(color == 0)
    idx = {int(f): k for k, f in enumerate(white)}
    G = np.zeros((white.size, white.size))
    mu = 0
    for c in range(n):
        fa = (face[o_out[c]], face[o_in[c]])  # A corners
        fb = (face[rot[o_out[c]]], face[rot[o_in[c]]])  # B corners
        a_white = color[fa[0]] == 0
        eta = 1 if a_white else -1
        w1, w2 = fa if a_white else fb
        if w1 != w2:
            i, j = idx[int(w1)], idx[int(w2)]
            G[i, j] -= eta
            G[j, i] -= eta
            G[i, i] += eta
            G[j, j] += eta
        # the oriented smoothing is A at positive crossings; mu counts the crossings where it
        # joins the black corners (type II)
        if (d.signs[c] > 0) != a_white:
            mu += eta
    Gr = G[1:, 1:]
    if Gr.size == 0:
        sig = 0
    else:
        ev = np.linalg.eigvalsh(Gr)
        sig = int((ev > 1e-9).sum() - (ev < -1e-9).sum())
    return mu - sig  # orientation of the plane: right-handed trefoil -> -2
