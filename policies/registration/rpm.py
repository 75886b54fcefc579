"""Bidirectional TPS-RPM (seed paper, appendix 9.2): fit f: x -> y and g: y -> x jointly.

Each iteration ``i`` (radius ``r_i`` and regularisation ``lam_i`` log-spaced from their
initial to their final values):

1. soft correspondences ``C_ij ~ exp(-(|f(x_i) - y_j| + |x_i - g(y_j)|) / (2 r_i))`` on an
   ``(n+1) x (m+1)`` matrix whose extra row and column (entries ``outlier_prior``) absorb
   outliers; Sinkhorn scaling (``sinkhorn_iters`` sweeps) toward row sums 1 for the x points,
   column sums ``n/m`` for the y points, and ``outlier_frac * n`` for the outlier row/column;
2. targets are correspondence-weighted means: f is refitted to
   ``x_i -> sum_j C_ij y_j / sum_j C_ij`` with weight ``sum_j C_ij``, g to
   ``y_j -> sum_i C_ij x_i / sum_i C_ij`` with weight ``(m/n) sum_i C_ij``, both with bending
   coefficient ``lam_i`` and the linear-part regulariser ``rot_reg`` (see :func:`tps_fit`).

Both clouds are first put in a common "unit box": each is centred on its own bounding-box
centre and both are multiplied by one scale ``1 / max(extent of x, extent of y)`` (the largest
bounding-box side of either cloud). A shared scale keeps rigid motions rigid in box
coordinates. The returned ``f`` and ``g`` are unscaled, i.e. they map original-frame points to
original-frame points; the cost terms are in box coordinates (scale-free).

The refits use precomputed per-cloud operators (:mod:`policies.registration._operators`):
kernel matrices, null-space bases and bending-energy matrices are built once per cloud, and each
iteration only solves one SPD system per warp. Clouds that are (nearly) flat fall back to
:func:`tps_fit` at every iteration.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import Protocol

import numpy as np

from policies.registration._blas import single_threaded_blas
from policies.registration._checks import as_axis_coefs, as_cloud, as_scalar
from policies.registration._operators import CloudOps, cloud_ops, is_flat
from policies.registration.downsample import cap_points
from policies.registration.tps import ThinPlateSpline, tps_fit, tps_interpolate


@dataclass(frozen=True)
class RpmSettings:
    """Parameters of :func:`tps_rpm_bij` (defaults: the original code's, docs/original_code.md).

    Attributes:
        n_iter: annealing iterations.
        reg_init: initial bending regularisation (box units).
        reg_final: final bending regularisation.
        rad_init: initial correspondence radius ``r`` (box units).
        rad_final: final radius.
        rot_reg: linear-part regulariser toward identity, scalar or per input axis (x, y, z).
        outlier_prior: kernel value of the outlier row and column.
        outlier_frac: mass of the outlier row/column as a fraction of the number of x points.
        sinkhorn_iters: Sinkhorn sweeps per iteration.
        max_points: cap each cloud at this many points (farthest-point subset); ``None``: no cap.
        n_modes: fit in the ``n_modes`` smoothest eigenmodes of the bending matrix (a cheaper
            approximation); ``None``: exact.
        corr_dtype: float type of the correspondence matrices ("float64" or "float32").
    """

    n_iter: int = 20
    reg_init: float = 0.1
    reg_final: float = 0.001
    rad_init: float = 0.1
    rad_final: float = 0.005
    rot_reg: float | tuple[float, float, float] = 1e-3
    outlier_prior: float = 0.1
    outlier_frac: float = 0.2
    sinkhorn_iters: int = 10
    max_points: int | None = None
    n_modes: int | None = None
    corr_dtype: str = "float64"

    def validated(self) -> "RpmSettings":
        """Check every field.

        Returns:
            ``self``.

        Raises:
            ValueError: naming the first bad field.
        """
        for name in ("n_iter", "sinkhorn_iters"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"{name} must be a positive integer, got {v!r}")
        for name in ("reg_init", "reg_final", "rad_init", "rad_final"):
            as_scalar(getattr(self, name), name, positive=True)
        as_scalar(self.outlier_prior, "outlier_prior", positive=True)
        as_scalar(self.outlier_frac, "outlier_frac", positive=True)
        as_axis_coefs(self.rot_reg, "rot_reg")
        for name in ("max_points", "n_modes"):
            v = getattr(self, name)
            if v is not None and (not isinstance(v, (int, np.integer)) or v < 5):
                raise ValueError(f"{name} must be None or an integer >= 5, got {v!r}")
        if self.corr_dtype not in ("float32", "float64"):
            raise ValueError(f"corr_dtype must be 'float32' or 'float64', got {self.corr_dtype!r}")
        return self


#: Named presets. "default": the original registration defaults. "transfer": the original
#: trajectory-transfer settings (50 iterations, regularisation 10 -> 0.1, tilting expensive).
#: "lookup": the cheap mode for nearest-neighbour search (10 iterations, <= 150 points, like the
#: original GPU version; 40 eigenmodes; float32 correspondences).
SETTINGS: dict[str, RpmSettings] = {
    "default": RpmSettings(),
    "transfer": RpmSettings(n_iter=50, reg_init=10.0, reg_final=0.1, rot_reg=(1e-4, 1e-4, 1e-1)),
    "lookup": RpmSettings(n_iter=10, max_points=150, n_modes=40, corr_dtype="float32"),
}


def resolve_settings(settings: str | RpmSettings = "default", **overrides: object) -> RpmSettings:
    """A preset name or :class:`RpmSettings`, with keyword overrides applied and checked.

    Raises:
        ValueError: on an unknown preset or field, or a bad value.
    """
    if isinstance(settings, str):
        if settings not in SETTINGS:
            raise ValueError(f"unknown settings preset {settings!r}; known: {sorted(SETTINGS)}")
        base = SETTINGS[settings]
    elif isinstance(settings, RpmSettings):
        base = settings
    else:
        raise ValueError(f"settings must be a preset name or RpmSettings, got {type(settings).__name__}")
    known = {f.name for f in fields(RpmSettings)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise ValueError(f"unknown tps_rpm_bij parameter(s) {unknown}; known: {sorted(known)}")
    if "rot_reg" in overrides and np.ndim(overrides["rot_reg"]) == 1:
        overrides["rot_reg"] = tuple(float(v) for v in overrides["rot_reg"])  # type: ignore[arg-type]
    return replace(base, **overrides).validated()  # type: ignore[arg-type]


@dataclass
class RegistrationResult:
    """What :func:`tps_rpm_bij` returns.

    Attributes:
        f: forward warp, original frame of x -> original frame of y.
        g: inverse warp, original frame of y -> original frame of x.
        corr: ``(n, m)`` final soft correspondence matrix (rows: ``x_used``, cols: ``y_used``).
        x_used: the source points registered (``x`` after any ``max_points`` cap).
        y_used: the target points registered.
        bending_f: ``trace(W^T K W)`` of f in box coordinates.
        bending_g: same for g.
        rot_f: ``trace((B - I)^T D (B - I))`` of f's linear part (box coordinates).
        rot_g: same for g.
        match: ``sum_ij C_ij (|f(x_i) - y_j|^2 + |g(y_j) - x_i|^2)`` in box coordinates.
        scale: the unit-box scale (box = scale * (point - centre)).
        settings: the settings used.
    """

    f: ThinPlateSpline
    g: ThinPlateSpline
    corr: np.ndarray
    x_used: np.ndarray
    y_used: np.ndarray
    bending_f: float
    bending_g: float
    rot_f: float
    rot_g: float
    match: float
    scale: float
    settings: RpmSettings = field(repr=False)

    @property
    def cost(self) -> float:
        """The nearest-neighbour cost: ``bending_f + bending_g`` (see :mod:`.cost`)."""
        return self.bending_f + self.bending_g


# --------------------------------------------------------------------------- internals


class _Fitter(Protocol):
    def solve(self, w: np.ndarray, t: np.ndarray, lam: float) -> np.ndarray: ...

    def bending(self, u: np.ndarray) -> np.ndarray: ...


class ExactFitter:
    """Batched exact value-space refits: ``(diag(w) + lam H + Hrot) u = w t + Rrot``.

    Args:
        h: ``(D, n, n)`` bending matrices (zero-padded).
        hrot: ``(D, n, n)``.
        rrot: ``(D, n, 3)``.
        mask: ``(D, n)`` which rows are real points.
    """

    def __init__(self, h: np.ndarray, hrot: np.ndarray, rrot: np.ndarray, mask: np.ndarray) -> None:
        self.h, self.hrot, self.rrot, self.mask = h, hrot, rrot, mask
        self._pad = np.where(mask, 0.0, 1.0)

    def solve(self, w: np.ndarray, t: np.ndarray, lam: float) -> np.ndarray:
        m = lam * self.h + self.hrot
        idx = np.arange(m.shape[1])
        m[:, idx, idx] += w + self._pad
        rhs = w[..., None] * t + self.rrot
        rhs[~self.mask] = 0.0
        return np.linalg.solve(m, rhs)

    def bending(self, u: np.ndarray) -> np.ndarray:
        return np.einsum("dng,dnm,dmg->d", u, self.h, u, optimize=True)


class SpectralFitter:
    """Batched refits restricted to the ``k`` smoothest bending eigenmodes (Galerkin).

    Args:
        v: ``(D, n, k)`` eigenvectors (zero rows for padded points, zero columns for missing
            modes).
        evals: ``(D, k)`` eigenvalues.
        hrot_k: ``(D, k, k)``.
        rrot_k: ``(D, k, 3)``.
        mode_mask: ``(D, k)`` which modes exist.
    """

    def __init__(self, v: np.ndarray, evals: np.ndarray, hrot_k: np.ndarray, rrot_k: np.ndarray, mode_mask: np.ndarray) -> None:
        self.v, self.evals, self.hrot_k, self.rrot_k = v, evals, hrot_k, rrot_k
        self._pad = np.where(mode_mask, 0.0, 1.0)
        self._alpha: np.ndarray | None = None

    def solve(self, w: np.ndarray, t: np.ndarray, lam: float) -> np.ndarray:
        vw = self.v * w[..., None]
        vwt = vw.transpose(0, 2, 1)
        m = vwt @ self.v + self.hrot_k
        idx = np.arange(m.shape[1])
        m[:, idx, idx] += lam * self.evals + self._pad
        alpha = np.linalg.solve(m, vwt @ t + self.rrot_k)
        self._alpha = alpha
        return self.v @ alpha

    def bending(self, u: np.ndarray) -> np.ndarray:
        alpha = np.einsum("dnk,dng->dkg", self.v, u)
        return np.einsum("dk,dkg->d", self.evals, alpha**2)


class DirectFitter:
    """Unbatched fallback (flat clouds): :func:`tps_fit` at every iteration."""

    def __init__(self, x: np.ndarray, rot: np.ndarray) -> None:
        self.x, self.rot = x, rot
        self.spline = ThinPlateSpline.identity(x)

    def solve(self, w: np.ndarray, t: np.ndarray, lam: float) -> np.ndarray:
        self.spline = tps_fit(self.x, t[0], lam, self.rot, np.maximum(w[0], 1e-12))
        return self.spline(self.x)[None]

    def bending(self, u: np.ndarray) -> np.ndarray:
        return np.array([self.spline.bending_energy])


def make_fitter(ops: list[CloudOps], n_max: int, spectral: bool) -> _Fitter:
    """Stack per-cloud operators (zero-padded to ``n_max`` points) into a batched fitter."""
    d = len(ops)
    mask = np.zeros((d, n_max), dtype=bool)
    for i, o in enumerate(ops):
        mask[i, : o.h.shape[0]] = True
    if not spectral:
        h = np.zeros((d, n_max, n_max))
        hrot = np.zeros((d, n_max, n_max))
        rrot = np.zeros((d, n_max, 3))
        for i, o in enumerate(ops):
            n = o.h.shape[0]
            h[i, :n, :n], hrot[i, :n, :n], rrot[i, :n] = o.h, o.hrot, o.rrot
        return ExactFitter(h, hrot, rrot, mask)
    k = max(o.evecs.shape[1] for o in ops)  # type: ignore[union-attr]
    v = np.zeros((d, n_max, k))
    evals = np.zeros((d, k))
    hrot_k = np.zeros((d, k, k))
    rrot_k = np.zeros((d, k, 3))
    mode_mask = np.zeros((d, k), dtype=bool)
    for i, o in enumerate(ops):
        n, kk = o.evecs.shape  # type: ignore[union-attr]
        v[i, :n, :kk], evals[i, :kk] = o.evecs, o.evals
        hrot_k[i, :kk, :kk], rrot_k[i, :kk] = o.hrot_k, o.rrot_k
        mode_mask[i, :kk] = True
    return SpectralFitter(v, evals, hrot_k, rrot_k, mode_mask)


def _pairwise_dist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(D, n, m)`` Euclidean distances between ``(D, n, 3)`` and ``(D, m, 3)`` points."""
    d = a @ b.transpose(0, 2, 1)
    d *= -2.0
    d += np.einsum("dni,dni->dn", a, a)[:, :, None]
    d += np.einsum("dmi,dmi->dm", b, b)[:, None, :]
    np.maximum(d, 0.0, out=d)
    return np.sqrt(d, out=d)


def soft_correspondence(
    fx: np.ndarray,
    y: np.ndarray,
    x: np.ndarray,
    gy: np.ndarray,
    rad: float,
    xmask: np.ndarray,
    ymask: np.ndarray,
    outlier_prior: float,
    outlier_frac: float,
    sinkhorn_iters: int,
) -> np.ndarray:
    """Batched soft correspondences with an outlier row and column (see module docstring).

    Args:
        fx: ``(D, n, 3)`` f applied to x.
        y: ``(D, m, 3)`` target points.
        x: ``(D, n, 3)`` source points.
        gy: ``(D, m, 3)`` g applied to y.
        rad: correspondence radius ``r``.
        xmask: ``(D, n)`` real (not padded) x points.
        ymask: ``(D, m)`` real y points.
        outlier_prior: kernel value of the outlier row/column.
        outlier_frac: outlier mass as a fraction of the number of x points.
        sinkhorn_iters: Sinkhorn sweeps.

    Returns:
        ``(D, n, m)`` correspondence matrix (same dtype as the inputs).
    """
    dt = fx.dtype
    nb, n, m = fx.shape[0], fx.shape[1], y.shape[1]
    dist = _pairwise_dist(fx, y)
    dist += _pairwise_dist(x, gy)
    aug = np.empty((nb, n + 1, m + 1), dtype=dt)
    np.multiply(dist, dt.type(-0.5 / rad), out=aug[:, :n, :m])
    np.exp(aug[:, :n, :m], out=aug[:, :n, :m])
    aug[:, n, :] = outlier_prior
    aug[:, :, m] = outlier_prior
    padded = not (xmask.all() and ymask.all())
    if padded:
        aug[:, :n, :] *= xmask[:, :, None]
        aug[:, :, :m] *= ymask[:, None, :]
    n_eff = xmask.sum(axis=1).astype(dt)
    m_eff = ymask.sum(axis=1).astype(dt)
    row_mass = np.empty((nb, n + 1), dtype=dt)
    row_mass[:, :n] = xmask
    row_mass[:, n] = outlier_frac * n_eff
    col_mass = np.empty((nb, m + 1), dtype=dt)
    col_mass[:, :m] = ymask * (n_eff / m_eff)[:, None]
    col_mass[:, m] = outlier_frac * n_eff
    tiny = dt.type(1e-30)
    v = np.ones((nb, m + 1, 1), dtype=dt)
    for _ in range(sinkhorn_iters):
        u = row_mass[:, :, None] / np.maximum(aug @ v, tiny)
        v = col_mass[:, :, None] / np.maximum(u.transpose(0, 2, 1) @ aug, tiny).transpose(0, 2, 1)
    corr = aug[:, :n, :m]
    corr *= u[:, :n, :]
    corr *= v[:, :m, 0][:, None, :]
    return corr


@dataclass
class LoopOutput:
    """Final state of :func:`run_rpm`: values ``f(x)``, ``g(y)`` (box coords) and ``C``."""

    fx: np.ndarray
    gy: np.ndarray
    corr: np.ndarray


def run_rpm(
    xb: np.ndarray,
    xmask: np.ndarray,
    yb: np.ndarray,
    ymask: np.ndarray,
    fit_f: _Fitter,
    fit_g: _Fitter,
    s: RpmSettings,
) -> LoopOutput:
    """The annealing loop of appendix 9.2 on a batch of box-coordinate cloud pairs.

    Args:
        xb: ``(D, n, 3)`` source clouds (zero-padded), box coordinates.
        xmask: ``(D, n)`` real points of ``xb``.
        yb: ``(D, m, 3)`` target clouds.
        ymask: ``(D, m)``.
        fit_f: refits f given weights, targets and the bending coefficient.
        fit_g: same for g.
        s: settings.

    Returns:
        The final :class:`LoopOutput`.
    """
    dt = np.dtype(s.corr_dtype)
    regs = np.geomspace(s.reg_init, s.reg_final, s.n_iter)
    rads = np.geomspace(s.rad_init, s.rad_final, s.n_iter)
    xc, yc = xb.astype(dt), yb.astype(dt)
    fx, gy = xb.copy(), yb.copy()
    n_eff = xmask.sum(axis=1)
    m_eff = ymask.sum(axis=1)
    ratio = (m_eff / n_eff)[:, None]
    eps = 1e-12
    corr = np.zeros((xb.shape[0], xb.shape[1], yb.shape[1]), dtype=dt)
    for it in range(s.n_iter):
        corr = soft_correspondence(
            fx.astype(dt), yc, xc, gy.astype(dt), float(rads[it]), xmask, ymask,
            s.outlier_prior, s.outlier_frac, s.sinkhorn_iters,
        )
        rows = corr.sum(axis=2, dtype=np.float64)
        cols = corr.sum(axis=1, dtype=np.float64)
        xt = ((corr @ yc).astype(np.float64) + eps * fx) / (rows + eps)[..., None]
        yt = ((corr.transpose(0, 2, 1) @ xc).astype(np.float64) + eps * gy) / (cols + eps)[..., None]
        fx = fit_f.solve(rows, xt, float(regs[it]))
        gy = fit_g.solve(cols * ratio, yt, float(regs[it]))
    return LoopOutput(fx, gy, corr)


def unit_box(x: np.ndarray, y: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """The common box: ``(scale, centre of x, centre of y)`` (bounding-box centres).

    Raises:
        ValueError: if both clouds are a single point repeated (no extent).
    """
    ext = max(float(np.ptp(x, axis=0).max()), float(np.ptp(y, axis=0).max()))
    if ext <= 0:
        raise ValueError("clouds have no spatial extent (all points identical)")
    cx = 0.5 * (x.min(axis=0) + x.max(axis=0))
    cy = 0.5 * (y.min(axis=0) + y.max(axis=0))
    return 1.0 / ext, cx, cy


def _single_fitter(pts: np.ndarray, rot: np.ndarray, s: RpmSettings) -> tuple[_Fitter, bool]:
    if is_flat(pts):
        return DirectFitter(pts, rot), True
    ops = cloud_ops(pts, rot, s.n_modes)
    return make_fitter([ops], pts.shape[0], spectral=s.n_modes is not None), False


def tps_rpm_bij(x: np.ndarray, y: np.ndarray, settings: str | RpmSettings = "default", **overrides: object) -> RegistrationResult:
    """Register cloud ``x`` onto cloud ``y``: forward warp f and inverse g, fitted jointly.

    Args:
        x: ``(n, 3)`` source cloud (e.g. the demonstration's), ``n >= 4``.
        y: ``(m, 3)`` target cloud (e.g. the test scene's), ``m >= 4``.
        settings: a preset name from :data:`SETTINGS` ("default", "transfer", "lookup") or an
            :class:`RpmSettings`.
        **overrides: any :class:`RpmSettings` field, e.g. ``n_iter=30``, ``reg_init=...``,
            ``reg_final``, ``rad_init``, ``rad_final``, ``rot_reg``, ``outlier_prior``,
            ``outlier_frac``, ``sinkhorn_iters``.

    Returns:
        A :class:`RegistrationResult` whose ``f`` maps original-frame x points to the
        original frame of y.

    Raises:
        ValueError: on bad clouds (empty, NaN, wrong shape, fewer than 4 points, no extent),
            unknown or bad settings, or a flat cloud with a zero ``rot_reg`` component.
    """
    with single_threaded_blas():
        return _tps_rpm_bij(x, y, resolve_settings(settings, **overrides))


def _tps_rpm_bij(x: np.ndarray, y: np.ndarray, s: RpmSettings) -> RegistrationResult:
    x = cap_points(as_cloud(x, "x", min_points=4), s.max_points)
    y = cap_points(as_cloud(y, "y", min_points=4), s.max_points)
    rot = as_axis_coefs(s.rot_reg, "rot_reg")
    scale, cx, cy = unit_box(x, y)
    xb, yb = (x - cx) * scale, (y - cy) * scale
    fit_f, flat_x = _single_fitter(xb, rot, s)
    fit_g, flat_y = _single_fitter(yb, rot, s)
    for flat, name in ((flat_x, "x"), (flat_y, "y")):
        if flat and not np.all(rot > 0):
            raise ValueError(f"{name} is (nearly) coplanar: tps_rpm_bij needs a positive rot_reg on every axis for it")
    out = run_rpm(xb[None], np.ones((1, len(x)), bool), yb[None], np.ones((1, len(y)), bool), fit_f, fit_g, s)
    f_box = fit_f.spline if flat_x else tps_interpolate(xb, out.fx[0])  # type: ignore[attr-defined]
    g_box = fit_g.spline if flat_y else tps_interpolate(yb, out.gy[0])  # type: ignore[attr-defined]
    corr = out.corr[0].astype(np.float64)
    fxb, gyb = out.fx[0], out.gy[0]
    match = float(
        np.sum(corr * (np.sum((fxb[:, None, :] - yb[None]) ** 2, axis=2) + np.sum((gyb[None, :, :] - xb[:, None]) ** 2, axis=2)))
    )
    return RegistrationResult(
        f=f_box.rescaled(scale, cx, scale, cy),
        g=g_box.rescaled(scale, cy, scale, cx),
        corr=corr,
        x_used=x,
        y_used=y,
        bending_f=float(fit_f.bending(out.fx)[0]),
        bending_g=float(fit_g.bending(out.gy)[0]),
        rot_f=f_box.rotation_cost(rot),
        rot_g=g_box.rotation_cost(rot),
        match=match,
        scale=scale,
        settings=s,
    )


__all__: list[str] = ["RpmSettings", "SETTINGS", "RegistrationResult", "resolve_settings", "tps_rpm_bij", "run_rpm", "soft_correspondence", "unit_box"]
