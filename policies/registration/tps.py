"""Smoothed thin-plate splines in 3-D (seed paper, appendix 9.1).

A spline is

    f(x) = sum_i w_i K(|x - x_i|) + lin^T x + trans,     K(r) = -r,

with control points ``x_i`` (rows of ``x_na``), nonlinear weights ``w_i`` (rows of ``w_ng``,
satisfying the affine constraint ``[1 X]^T W = 0``), linear part ``lin_ag`` (3 x 3, row-vector
convention: ``f(X) = K W + X lin_ag + 1 trans^T``; its transpose is the Jacobian of the affine
part) and translation ``trans_g``.

:func:`tps_fit` minimises (appendix 9.1, eq. 17, with per-point weights)

    sum_i v_i |f(x_i) - y_i|^2 + bend_coef * trace(W^T K W)
        + trace((lin - I)^T D (lin - I)),            D = diag(rot_coef),

subject to ``[1 X]^T W = 0``. ``D`` acts on the *input* axis: ``rot_coef[2]`` large keeps the
way f changes along the input z axis close to the identity, which is what a rope lying flat on
a table (no extent in z) needs. The constraint is removed by writing ``W = N z`` with ``N`` an
orthonormal basis of the null space of ``[1 X]^T``; the normal equations are symmetric positive
definite whenever the problem is well-posed; a Cholesky factorisation checks that and solves them.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist

from policies.registration._blas import single_threaded_blas
from policies.registration._checks import as_axis_coefs, as_cloud, as_scalar

#: Relative singular-value tolerance below which ``[1 X]`` counts as rank deficient.
RANK_TOL = 1e-9


def tps_kernel(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The 3-D thin-plate kernel matrix ``K[i, j] = -|a_i - b_j|``.

    Args:
        a: ``(n, 3)`` points.
        b: ``(m, 3)`` points.

    Returns:
        ``(n, m)`` kernel matrix.
    """
    return -cdist(a, b)


def affine_null_space(x: np.ndarray) -> tuple[np.ndarray, int]:
    """Orthonormal basis of the null space of ``[1 X]^T`` and the rank of ``[1 X]``.

    Args:
        x: ``(n, 3)`` points.

    Returns:
        ``(N, rank)``: ``N`` is ``(n, n - rank)`` with orthonormal columns and
        ``[1 X]^T N = 0``.
    """
    p = np.hstack([np.ones((x.shape[0], 1)), x])
    u, sv, _ = np.linalg.svd(p, full_matrices=True)
    rank = int(np.count_nonzero(sv > RANK_TOL * max(sv[0], 1e-300)))
    return u[:, rank:], rank


class ThinPlateSpline:
    """A 3-D thin-plate spline warp ``f(x) = K(x, x_na) w_ng + x lin_ag + trans_g``.

    Attributes:
        x_na: ``(n, 3)`` control points.
        w_ng: ``(n, 3)`` nonlinear weights (``[1 x_na]^T w_ng = 0``).
        lin_ag: ``(3, 3)`` linear part, row-vector convention (Jacobian of the affine part is
            ``lin_ag.T``).
        trans_g: ``(3,)`` translation.
    """

    def __init__(self, x_na: np.ndarray, w_ng: np.ndarray, lin_ag: np.ndarray, trans_g: np.ndarray) -> None:
        """Args:
            x_na: ``(n, 3)`` control points.
            w_ng: ``(n, 3)`` nonlinear weights.
            lin_ag: ``(3, 3)`` linear part.
            trans_g: ``(3,)`` translation.

        Raises:
            ValueError: on inconsistent shapes or non-finite values.
        """
        self.x_na = as_cloud(x_na, "x_na")
        self.w_ng = np.asarray(w_ng, dtype=np.float64)
        self.lin_ag = np.asarray(lin_ag, dtype=np.float64)
        self.trans_g = np.asarray(trans_g, dtype=np.float64).reshape(-1)
        if self.w_ng.shape != self.x_na.shape:
            raise ValueError(f"w_ng must have shape {self.x_na.shape}, got {self.w_ng.shape}")
        if self.lin_ag.shape != (3, 3) or self.trans_g.shape != (3,):
            raise ValueError(f"lin_ag must be (3, 3) and trans_g (3,), got {self.lin_ag.shape}, {self.trans_g.shape}")
        for name in ("w_ng", "lin_ag", "trans_g"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"{name} contains NaN or infinite values")
        self._bending: float | None = None

    @classmethod
    def identity(cls, x_na: np.ndarray) -> "ThinPlateSpline":
        """The identity map with control points ``x_na``."""
        x = as_cloud(x_na, "x_na")
        return cls(x, np.zeros_like(x), np.eye(3), np.zeros(3))

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """Map points.

        Args:
            points: ``(m, 3)``.

        Returns:
            ``(m, 3)`` warped points.

        Raises:
            ValueError: if ``points`` is not a finite ``(m, 3)`` array.
        """
        p = as_cloud(points, "points")
        return tps_kernel(p, self.x_na) @ self.w_ng + p @ self.lin_ag + self.trans_g

    def jacobian(self, points: np.ndarray) -> np.ndarray:
        """Analytic Jacobians.

        ``J[k, g, d] = d f_g / d x_d = lin_ag[d, g] - sum_i w_ng[i, g] (p_kd - x_id) / |p_k - x_i|``.
        At a control point itself the kernel -r has a cone point; its term is taken as 0 there
        (the symmetric subgradient).

        Args:
            points: ``(m, 3)``.

        Returns:
            ``(m, 3, 3)`` Jacobians.

        Raises:
            ValueError: if ``points`` is not a finite ``(m, 3)`` array.
        """
        p = as_cloud(points, "points")
        out = np.empty((p.shape[0], 3, 3))
        step = max(1, int(2_000_000 // max(self.x_na.shape[0], 1)))  # bound the (m, n, 3) temporary
        for s in range(0, p.shape[0], step):
            diff = p[s : s + step, None, :] - self.x_na[None, :, :]
            r = np.sqrt(np.einsum("kid,kid->ki", diff, diff))
            inv = np.divide(1.0, r, out=np.zeros_like(r), where=r > 0)
            out[s : s + step] = -np.einsum("kid,ki,ig->kgd", diff, inv, self.w_ng, optimize=True)
        out += self.lin_ag.T
        return out

    @property
    def bending_energy(self) -> float:
        """``trace(w_ng^T K w_ng)`` with ``K = -|x_i - x_j|``: 0 exactly for affine maps."""
        if self._bending is None:
            k = tps_kernel(self.x_na, self.x_na)
            self._bending = float(max(np.einsum("ig,ij,jg->", self.w_ng, k, self.w_ng, optimize=True), 0.0))
        return self._bending

    def rotation_cost(self, rot_coef: float | np.ndarray) -> float:
        """``trace((lin_ag - I)^T D (lin_ag - I))`` for ``D = diag(rot_coef)``."""
        d = as_axis_coefs(rot_coef, "rot_coef")
        dev = self.lin_ag - np.eye(3)
        return float(np.sum(d[:, None] * dev**2))

    def rescaled(self, src_scale: float, src_center: np.ndarray, dst_scale: float, dst_center: np.ndarray) -> "ThinPlateSpline":
        """This spline, fitted in box coordinates, expressed in original coordinates.

        If this spline is ``f`` acting on ``z = src_scale (x - src_center)`` and producing box
        coordinates of the target frame, the result is ``F(x) = f(z) / dst_scale + dst_center``.
        Because ``K(r) = -r`` is homogeneous of degree 1, ``F`` is again a thin-plate spline,
        with control points ``x = z / src_scale + src_center``.

        Returns:
            The spline ``F`` in original coordinates.
        """
        k = src_scale / dst_scale
        x = self.x_na / src_scale + np.asarray(src_center)
        lin = self.lin_ag * k
        trans = self.trans_g / dst_scale + np.asarray(dst_center) - np.asarray(src_center) @ lin
        return ThinPlateSpline(x, self.w_ng * k, lin, trans)

    def __repr__(self) -> str:
        return f"ThinPlateSpline(n_controls={self.x_na.shape[0]})"


def _cholesky_solve(chol: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve ``L L^T z = rhs`` given the lower Cholesky factor ``L``.

    numpy.linalg only (no scipy.linalg): numpy and scipy each bundle an OpenBLAS with its own
    thread pool, and alternating between them on this 2-core machine was measured 10-100x
    slower for these small matrices than staying with one.
    """
    return np.linalg.solve(chol.T, np.linalg.solve(chol, rhs))


def tps_fit(
    x: np.ndarray,
    y: np.ndarray,
    bend_coef: float,
    rot_coef: float | np.ndarray,
    weights: np.ndarray | None = None,
) -> ThinPlateSpline:
    """Fit the smoothed thin-plate spline of appendix 9.1 with known correspondences.

    Minimises ``sum_i v_i |f(x_i) - y_i|^2 + bend_coef trace(W^T K W)
    + trace((B - I)^T diag(rot_coef) (B - I))`` subject to ``[1 X]^T W = 0``.

    Args:
        x: ``(n, 3)`` source points (the control points of the spline), ``n >= 4``.
        y: ``(n, 3)`` target points.
        bend_coef: smoothing weight ``>= 0`` (0 interpolates the landmarks).
        rot_coef: scalar or length-3 regularisation of the linear part toward identity, per
            input axis.
        weights: optional ``(n,)`` non-negative per-point weights (default all 1).

    Returns:
        The fitted :class:`ThinPlateSpline` (control points ``x``).

    Raises:
        ValueError: on empty, non-finite or mis-shaped clouds; fewer than 4 points; mismatched
            or negative weights; coplanar (or collinear) ``x`` unless every ``rot_coef`` is
            positive (the linear part is then pinned by the regulariser and the fit is
            well-posed); or any other ill-posed combination (e.g. too many zero weights with
            ``bend_coef == 0``).
    """
    with single_threaded_blas():
        return _tps_fit(x, y, bend_coef, rot_coef, weights)


def _tps_fit(x: np.ndarray, y: np.ndarray, bend_coef: float, rot_coef: float | np.ndarray, weights: np.ndarray | None) -> ThinPlateSpline:
    x = as_cloud(x, "x", min_points=4)
    y = as_cloud(y, "y")
    if y.shape != x.shape:
        raise ValueError(f"x and y must have the same shape, got {x.shape} and {y.shape}")
    bend = as_scalar(bend_coef, "bend_coef")
    d = as_axis_coefs(rot_coef, "rot_coef")
    n = x.shape[0]
    if weights is None:
        v = np.ones(n)
    else:
        v = np.asarray(weights, dtype=np.float64)
        if v.shape != (n,):
            raise ValueError(f"weights must have shape ({n},) to match x, got {v.shape}")
        if not np.all(np.isfinite(v)) or np.any(v < 0):
            raise ValueError("weights must be finite and non-negative")
        if not np.any(v > 0):
            raise ValueError("weights are all zero: nothing to fit")

    nullb, rank = affine_null_space(x)
    if rank < 4 and not np.all(d > 0):
        raise ValueError(
            f"x is degenerate ([1 X] has rank {rank} < 4: points coplanar or collinear), so the "
            "3-D affine part is undetermined; pass a positive rot_coef on every axis to regularise it"
        )
    kxx = tps_kernel(x, x)
    kn = kxx @ nullb
    # Unknowns theta = [c (1), B (3), z (n - rank)]; f(X) = Q theta with Q = [1 X KN].
    q = np.hstack([np.ones((n, 1)), x, kn])
    qw = q * v[:, None]
    m = q.T @ qw
    m[4:, 4:] += bend * (nullb.T @ kn)
    m[1:4, 1:4] += np.diag(d)
    rhs = qw.T @ y
    rhs[1:4] += np.diag(d)
    m = 0.5 * (m + m.T)
    try:
        chol = np.linalg.cholesky(m)
    except np.linalg.LinAlgError:
        raise ValueError("tps_fit is ill-posed for these points, weights and coefficients (singular system)") from None
    piv = np.diag(chol) ** 2
    if piv.min() <= 1e-13 * piv.max():
        raise ValueError("tps_fit is ill-posed for these points, weights and coefficients (near-singular system)")
    theta = _cholesky_solve(chol, rhs)
    return ThinPlateSpline(x, nullb @ theta[4:], theta[1:4], theta[0])


def tps_interpolate(x: np.ndarray, values: np.ndarray) -> ThinPlateSpline:
    """The interpolating spline (no smoothing) through ``values`` at non-degenerate ``x``.

    Args:
        x: ``(n, 3)`` points with ``[1 X]`` of rank 4.
        values: ``(n, 3)`` values.

    Returns:
        The spline with ``f(x) = values``.

    Raises:
        ValueError: if ``x`` is degenerate.
    """
    x = as_cloud(x, "x", min_points=4)
    nullb, rank = affine_null_space(x)
    if rank < 4:
        raise ValueError("tps_interpolate needs points that are not coplanar")
    kxx = tps_kernel(x, x)
    if nullb.shape[1]:
        z = _cholesky_solve(np.linalg.cholesky(nullb.T @ kxx @ nullb), nullb.T @ values)
        w = nullb @ z
    else:
        w = np.zeros_like(values)
    p = np.hstack([np.ones((x.shape[0], 1)), x])
    aff = np.linalg.lstsq(p, values - kxx @ w, rcond=None)[0]
    return ThinPlateSpline(x, w, aff[1:4], aff[0])
