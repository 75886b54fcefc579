"""The nearest-neighbour registration cost of section 4.

The cost of registering demonstration cloud ``x`` onto scene ``y`` is the bending energy of the
forward warp plus that of the inverse warp after :func:`tps_rpm_bij`,

    cost(x, y) = trace(W_f^T K_x W_f) + trace(W_g^T K_y W_g),

with ``K = -|p_i - p_j|`` and both warps in the common unit box of the pair (so the cost does
not depend on the units, and a rigid motion of either cloud costs ~0). This is the cost of the
original code's first version; the later one also adds the matching and rotation terms, which
:class:`RegistrationResult` reports separately (``match``, ``rot_f``, ``rot_g``).
By default the cheap "lookup" settings are used (10 iterations, <= 150 points, 40 modes).
"""

from __future__ import annotations

import numpy as np

from policies.registration.rpm import RpmSettings, tps_rpm_bij


def registration_cost(x: np.ndarray, y: np.ndarray, settings: str | RpmSettings = "lookup", **overrides: object) -> float:
    """Bending energy of f plus that of g after registering ``x`` onto ``y``.

    Args:
        x: ``(n, 3)`` demonstration cloud.
        y: ``(m, 3)`` scene cloud.
        settings: preset name or :class:`RpmSettings` (default "lookup").
        **overrides: :class:`RpmSettings` fields.

    Returns:
        The cost (>= 0; smaller means more alike).

    Raises:
        ValueError: as :func:`tps_rpm_bij`.
    """
    return tps_rpm_bij(x, y, settings, **overrides).cost
