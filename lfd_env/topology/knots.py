"""Knot type of a rope: ``knot_type`` and the public invariants of a rope polyline."""

from __future__ import annotations

import numpy as np

from lfd_env.topology.diagram import Diagram, knot_diagram
from lfd_env.topology.invariants import (
    MAX_BRACKET_CROSSINGS,
    alexander_from_diagram,
    jones_from_diagram,
    jones_product,
    mirror_jones,
    signature_from_diagram,
)

#: Names returned by :func:`knot_type`.
KNOT_TYPES = ("unknot", "3_1", "4_1", "5_1", "5_2", "square", "granny", "other")

# Alexander polynomials (normalised as in invariants.normalize_alexander).
ALEXANDER = {
    "unknot": (1,),
    "3_1": (1, -1, 1),
    "4_1": (-1, 3, -1),
    "5_1": (1, -1, 1, -1, 1),
    "5_2": (2, -3, 2),
    "3_1#3_1": (1, -2, 3, -2, 1),
}

# Jones polynomials (one chirality; the mirror is t -> 1/t). Right-handed trefoil t + t^3 - t^4.
JONES_3_1 = {1: 1, 3: 1, 4: -1}
JONES = {
    "unknot": {0: 1},
    "3_1": JONES_3_1,
    "4_1": {-2: 1, -1: -1, 0: 1, 1: -1, 2: 1},
    "5_1": {-7: -1, -6: 1, -5: -1, -4: 1, -2: 1},
    "5_2": {-6: -1, -5: 1, -4: -1, -3: 2, -2: -1, -1: 1},
    "granny": jones_product(JONES_3_1, JONES_3_1),
    "square": jones_product(JONES_3_1, mirror_jones(JONES_3_1)),
}

#: Crossing count up to which a nontrivial Alexander match is confirmed by the Jones polynomial.
CONFIRM_CROSSINGS = 10


def _jones_is(v: dict[int, int], name: str) -> bool:
    ref = JONES[name]
    return v == ref or v == mirror_jones(ref)


def _jones(d: Diagram) -> dict[int, int] | None:
    """Jones polynomial, or ``None`` if the Gauss code is inconsistent (a degenerate curve)."""
    try:
        return jones_from_diagram(d)
    except ArithmeticError:
        return None


def classify_diagram(d: Diagram) -> str:
    """The knot type of a simplified diagram (see :func:`knot_type`).

    A diagram whose invariants cannot be evaluated consistently (only possible when the
    curve, or its closure, passes through itself) is ``"other"``.
    """
    n = d.n_crossings
    if n < 3:
        return "unknot"  # every diagram with fewer than 3 crossings is the unknot
    try:
        alex = alexander_from_diagram(d)
    except ArithmeticError:
        return "other"
    if alex == ALEXANDER["3_1#3_1"]:
        if n <= MAX_BRACKET_CROSSINGS:
            v = _jones(d)
            for name in ("square", "granny"):
                if v is not None and _jones_is(v, name):
                    return name
            return "other"
        try:
            sig = signature_from_diagram(d)
        except ArithmeticError:
            return "other"
        return "square" if sig == 0 else "granny" if abs(sig) == 4 else "other"
    for name in ("unknot", "3_1", "4_1", "5_1", "5_2"):
        if alex == ALEXANDER[name]:
            limit = MAX_BRACKET_CROSSINGS if name == "unknot" else CONFIRM_CROSSINGS
            if n <= limit:
                v = _jones(d)
                if v is None or not _jones_is(v, name):
                    return "other"
            return name
    return "other"


def knot_type(points: np.ndarray, *, lift: np.ndarray | None = None) -> str:
    """Identify the knot tied in a rope.

    The open rope is closed outside its bounding sphere (each end extended radially away from
    the centroid to twice the bounding radius, the far points joined by a great-circle arc;
    :func:`lfd_env.topology.diagram.close_rope`), projected along a generic direction (fixed
    seeded tilts of the closing arc's normal, the first with no near-degenerate crossing;
    :func:`lfd_env.topology.diagram.knot_diagram`) and its Gauss code simplified by
    Reidemeister I/II moves. Then:

    * the Alexander polynomial (exact integer coefficients, up to ``+-t^k``) selects the
      candidate: 3_1, 4_1, 5_1, 5_2 (4_1 and 5_1 share the determinant 5 but not Delta) or a
      composite with ``Delta = (t^2 - t + 1)^2``;
    * square vs granny is decided by the Jones polynomial (Kauffman bracket) when the
      diagram has at most 14 crossings, else by the signature (0 for the square knot, +-4
      for the granny);
    * a match is confirmed by the Jones polynomial when cheap (at most 10 crossings; up to
      14 for the unknot): a knot with the right Alexander but the wrong Jones is ``"other"``.

    Either chirality gives the same name.

    For a rope lying on a table pass ``lift=(0, 0, 1)`` (the table's up direction): the ends
    are then closed by lifting them straight up instead of radially, which is what the
    environments do (an end resting inside a loop is otherwise ambiguous).

    Args:
        points: ``(n, 3)`` rope vertices from one end to the other (n >= 4).
        lift: optional closure direction (see :func:`lfd_env.topology.diagram.close_rope`).

    Returns:
        One of ``"unknot", "3_1", "4_1", "5_1", "5_2", "square", "granny", "other"``.

    Raises:
        ValueError: bad input (see :func:`lfd_env.topology.diagram.check_polyline`).
    """
    return classify_diagram(knot_diagram(points, lift=lift))


def alexander_polynomial(points: np.ndarray) -> tuple[int, ...]:
    """Alexander polynomial of the closed rope (closure as in :func:`knot_type`).

    Returns:
        Integer coefficients from the lowest power, normalised up to units so that
        ``Delta(1) = 1`` and of the two symmetric readings the lexicographically smaller:
        unknot ``(1,)``, trefoil ``(1, -1, 1)``, figure-eight ``(-1, 3, -1)``.
    """
    return alexander_from_diagram(knot_diagram(points))


def jones_polynomial(points: np.ndarray) -> dict[int, int]:
    """Jones polynomial of the closed rope as ``{power of t: coefficient}``.

    Right-handed trefoil: ``{1: 1, 3: 1, 4: -1}``; the mirror image maps ``t -> 1/t``.

    Raises:
        ValueError: bad input, or more than 14 crossings remain after simplification.
    """
    return jones_from_diagram(knot_diagram(points))


def knot_signature(points: np.ndarray) -> int:
    """Signature of the closed rope (right-handed trefoil ``-2``; square 0, granny ``+-4``)."""
    return signature_from_diagram(knot_diagram(points))


def crossing_number_upper_bound(points: np.ndarray) -> int:
    """Crossings left in the simplified diagram used by :func:`knot_type`."""
    return knot_diagram(points).n_crossings
