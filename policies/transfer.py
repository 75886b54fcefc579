"""Trajectory transfer (seed paper, section 3.2, equations 3-4): warp gripper poses through f.

Positions go through the warp, ``p -> f(p)``; orientations through its Jacobian,
``R -> orth(J_f(p) R)``, where ``orth`` is the nearest rotation matrix (polar factor by SVD,
with the sign fixed so that the determinant is +1). If ``f`` is a rigid transform ``T_f`` this is
exactly ``T -> T_f T`` (equation 6). Pure numpy: no mujoco, no gymnasium.
"""

from __future__ import annotations

import numpy as np

from policies.registration.warp import Warp


def nearest_rotation(matrices: np.ndarray) -> np.ndarray:
    """The rotation nearest (Frobenius norm) to each 3 x 3 matrix.

    ``M = U S V^T`` gives ``R = U diag(1, 1, det(U V^T)) V^T``.

    Args:
        matrices: ``(..., 3, 3)``.

    Returns:
        ``(..., 3, 3)`` rotations (orthonormal, determinant +1).

    Raises:
        ValueError: on a wrong shape or non-finite entries.
    """
    m = np.asarray(matrices, dtype=np.float64)
    if m.shape[-2:] != (3, 3):
        raise ValueError(f"expected (..., 3, 3) matrices, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError("matrices contain NaN or infinite values")
    u, _, vt = np.linalg.svd(m)
    d = np.sign(np.linalg.det(u @ vt))
    d[d == 0] = 1.0
    u = u.copy()
    u[..., :, 2] *= d[..., None]
    return u @ vt


def warp_poses(f: Warp, poses: np.ndarray) -> np.ndarray:
    """Warp homogeneous gripper poses through ``f``.

    Args:
        f: a warp with ``f(points)`` and ``f.jacobian(points)`` (e.g. the ``f`` of
            :func:`policies.registration.tps_rpm_bij`).
        poses: ``(..., 4, 4)`` homogeneous transforms: ``(T, 4, 4)`` for one arm, ``(T, 2, 4, 4)``
            for both, or any other leading shape.

    Returns:
        Warped poses with the same shape: translation ``f(p)``, rotation
        ``nearest_rotation(J_f(p) R)``, last row ``[0, 0, 0, 1]``.

    Raises:
        ValueError: if ``poses`` is not ``(..., 4, 4)``, is empty, is non-finite, or its last
            rows are not ``[0, 0, 0, 1]``; or if ``f`` returns wrongly shaped arrays.
    """
    t = np.asarray(poses, dtype=np.float64)
    if t.ndim < 2 or t.shape[-2:] != (4, 4):
        raise ValueError(f"poses must have shape (..., 4, 4), got {t.shape}")
    if t.size == 0:
        raise ValueError("poses is empty")
    if not np.all(np.isfinite(t)):
        raise ValueError("poses contain NaN or infinite values")
    if not np.allclose(t[..., 3, :], [0.0, 0.0, 0.0, 1.0], atol=1e-9):
        raise ValueError("poses must be homogeneous transforms with last row [0, 0, 0, 1]")
    flat = t.reshape(-1, 4, 4)
    p = flat[:, :3, 3]
    fp = np.asarray(f(p), dtype=np.float64)
    jac = np.asarray(f.jacobian(p), dtype=np.float64)
    if fp.shape != p.shape or jac.shape != (p.shape[0], 3, 3):
        raise ValueError(f"warp returned shapes {fp.shape} and {jac.shape}; expected {p.shape} and {(p.shape[0], 3, 3)}")
    out = np.zeros_like(flat)
    out[:, :3, :3] = nearest_rotation(jac @ flat[:, :3, :3])
    out[:, :3, 3] = fp
    out[:, 3, 3] = 1.0
    return out.reshape(t.shape)


def warp_points(f: Warp, points: np.ndarray) -> np.ndarray:
    """Warp points of any leading shape ``(..., 3)`` through ``f``.

    Args:
        f: the warp.
        points: ``(..., 3)``.

    Returns:
        Warped points, same shape.

    Raises:
        ValueError: on a wrong shape.
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim < 1 or p.shape[-1] != 3 or p.size == 0:
        raise ValueError(f"points must have shape (..., 3) and not be empty, got {p.shape}")
    return np.asarray(f(p.reshape(-1, 3))).reshape(p.shape)
