"""Knot and hitch identification from a rope polyline. Pure numpy: no mujoco, no gymnasium.

Public names:

* :func:`knot_type` - the knot tied in a rope (``"unknot"``, ``"3_1"``, ..., ``"other"``);
* :func:`is_clove_hitch` and :class:`Pole` - whether a rope is a clove hitch around a pole;
* :func:`alexander_polynomial`, :func:`jones_polynomial`, :func:`knot_signature` - the
  invariants behind :func:`knot_type`, for tests and diagnostics.
"""

from lfd_env.topology.hitch import Pole, is_clove_hitch
from lfd_env.topology.knots import (
    KNOT_TYPES,
    alexander_polynomial,
    crossing_number_upper_bound,
    jones_polynomial,
    knot_signature,
    knot_type,
)

__all__ = [
    "Pole",
    "is_clove_hitch",
    "KNOT_TYPES",
    "alexander_polynomial",
    "crossing_number_upper_bound",
    "jones_polynomial",
    "knot_signature",
    "knot_type",
]
