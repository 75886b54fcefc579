"""Per-cloud operators for fitting splines in "value space" (used inside TPS-RPM).

For control points X (not coplanar), a thin-plate spline is determined by its values
``u = f(X)``. In those coordinates (with ``N`` the null-space basis of ``[1 X]^T``):

* bending energy ``trace(W^T K W) = trace(u^T H u)``, ``H = N (N^T K N)^-1 N^T``
  (the classical bending-energy matrix);
* linear part ``B = E u`` with ``E`` = rows 1..3 of ``pinv([1 X]) (I - K H)``.

So the weighted fit of appendix 9.1 becomes the SPD system
``(diag(v) + lam H + E^T D E) u = v * targets + E^T D``, whose matrices are computed once per
cloud and reused at every TPS-RPM iteration (only ``v`` and ``lam`` change). Truncating to the
``k`` smoothest eigenvectors of ``H`` (the affine ones included) gives a cheaper Galerkin
approximation used by the "lookup" settings.

Only numpy.linalg is used (see :func:`policies.registration.tps._cholesky_solve` for why).

Scaling: for points ``s X`` the operators are ``H / s``, ``E / s``; they are built at native
scale and rescaled per pair (see :func:`scale_ops`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from policies.registration.tps import affine_null_space, tps_kernel

#: Clouds whose centred coordinates have singular-value ratio below this are "flat": the value
#: space is then ill-conditioned and the direct (null-space) fit is used instead.
FLAT_TOL = 1e-4


def is_flat(x: np.ndarray) -> bool:
    """Whether ``x`` is (nearly) coplanar or collinear, or has fewer than 5 points."""
    if x.shape[0] < 5:
        return True
    sv = np.linalg.svd(x - x.mean(axis=0), compute_uv=False)
    return bool(sv[-1] < FLAT_TOL * sv[0])


@dataclass
class CloudOps:
    """Value-space operators of one cloud (see module docstring).

    Attributes:
        h: ``(n, n)`` bending-energy matrix.
        hrot: ``(n, n)`` ``E^T D E``.
        rrot: ``(n, 3)`` ``E^T D``.
        evecs: ``(n, k)`` smoothest eigenvectors of ``h`` (or ``None`` when not truncated).
        evals: ``(k,)`` their eigenvalues.
        hrot_k: ``(k, k)`` ``evecs^T hrot evecs``.
        rrot_k: ``(k, 3)`` ``evecs^T rrot``.
    """

    h: np.ndarray
    hrot: np.ndarray
    rrot: np.ndarray
    evecs: np.ndarray | None = None
    evals: np.ndarray | None = None
    hrot_k: np.ndarray | None = None
    rrot_k: np.ndarray | None = None


def cloud_ops(x: np.ndarray, rot_coef: np.ndarray, n_modes: int | None) -> CloudOps:
    """Build the operators of a non-flat cloud.

    Args:
        x: ``(n, 3)`` points (``is_flat(x)`` must be False).
        rot_coef: length-3 ``D``.
        n_modes: keep this many eigenmodes (``None``: no truncation).

    Returns:
        The :class:`CloudOps`.
    """
    n = x.shape[0]
    nullb, rank = affine_null_space(x)
    if rank < 4:
        raise ValueError("value-space operators need a cloud that is not coplanar")
    k = tps_kernel(x, x)
    if nullb.shape[1]:
        chol = np.linalg.cholesky(nullb.T @ k @ nullb)
        g = np.linalg.solve(chol, nullb.T)
        h = g.T @ g
    else:
        h = np.zeros((n, n))
    p = np.hstack([np.ones((n, 1)), x])
    e = (np.linalg.pinv(p) @ (np.eye(n) - k @ h))[1:4]
    hrot = e.T @ (rot_coef[:, None] * e)
    rrot = e.T * rot_coef[None, :]
    ops = CloudOps(0.5 * (h + h.T), 0.5 * (hrot + hrot.T), rrot)
    if n_modes is not None:
        kk = min(int(n_modes), n)
        evals, evecs = np.linalg.eigh(ops.h)
        evals, evecs = np.maximum(evals[:kk], 0.0), np.ascontiguousarray(evecs[:, :kk])
        ops.evecs, ops.evals = evecs, evals
        ops.hrot_k = evecs.T @ ops.hrot @ evecs
        ops.rrot_k = evecs.T @ ops.rrot
    return ops


def scale_ops(ops: CloudOps, s: float) -> CloudOps:
    """Operators of the cloud scaled by ``s`` (``H/s``, ``E^T D E / s^2``, ``E^T D / s``)."""
    out = CloudOps(ops.h / s, ops.hrot / s**2, ops.rrot / s)
    if ops.evecs is not None:
        out.evecs, out.evals = ops.evecs, ops.evals / s
        out.hrot_k, out.rrot_k = ops.hrot_k / s**2, ops.rrot_k / s
    return out
