"""Input validation shared by the registration modules (clear ``ValueError`` messages)."""

from __future__ import annotations

import numpy as np


def as_cloud(points: object, name: str, min_points: int = 1) -> np.ndarray:
    """Return ``points`` as a float64 ``(n, 3)`` array after checking it.

    Args:
        points: array-like of shape ``(n, 3)``.
        name: what to call the argument in error messages.
        min_points: the least number of points accepted.

    Returns:
        A C-contiguous float64 array of shape ``(n, 3)``.

    Raises:
        ValueError: if the array is not 2-D with 3 columns, has fewer than ``min_points``
            rows, or holds NaN or infinite values.
    """
    try:
        arr = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array of shape (n, 3): {exc}") from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got {arr.shape}")
    if arr.shape[0] == 0:
        raise ValueError(f"{name} is empty: a point cloud needs at least {max(min_points, 1)} point(s)")
    if arr.shape[0] < min_points:
        raise ValueError(f"{name} has {arr.shape[0]} points; at least {min_points} are needed")
    if not np.all(np.isfinite(arr)):
        bad = int(np.count_nonzero(~np.isfinite(arr).all(axis=1)))
        raise ValueError(f"{name} contains NaN or infinite values ({bad} bad point(s))")
    return np.ascontiguousarray(arr)


def as_axis_coefs(coef: object, name: str) -> np.ndarray:
    """Return a scalar or length-3 non-negative coefficient as a length-3 float array.

    Raises:
        ValueError: if it is not a finite non-negative scalar or length-3 vector.
    """
    arr = np.asarray(coef, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise ValueError(f"{name} must be a scalar or have length 3, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"{name} must be finite and non-negative, got {arr.tolist()}")
    return arr


def as_scalar(value: object, name: str, positive: bool = False) -> float:
    """Return a finite non-negative (or positive) float.

    Raises:
        ValueError: if ``value`` is not such a number.
    """
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(v) or v < 0 or (positive and v == 0):
        kind = "positive" if positive else "non-negative"
        raise ValueError(f"{name} must be finite and {kind}, got {v}")
    return v
