"""Speed of registration (``lfd-bench speed --only registration``).

Measures, in one run: a single ``tps_fit`` of 300 points (the baseline every ratio refers
to); ``tps_rpm_bij`` on synthetic rope clouds of 150, 300 and 1000 points ("default" and
"transfer" settings); nearest-neighbour lookup (``RegistrationLibrary.costs``) over libraries
of 10, 50 and 148 segments of 150 points; and, side by side on the same clouds with ground-truth
correspondences, pycpd's deformable CPD (imported lazily; reported as not installed if absent).
"""

from __future__ import annotations

import time
from typing import Any, Callable

import numpy as np

from benchmarks.speed import Section
from policies.registration import RegistrationLibrary, tps_fit, tps_rpm_bij
from policies.registration.synthetic import corrupt, rope_centerline, rope_cloud, rotz


def _best_time(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _rigid(p: np.ndarray) -> np.ndarray:
    return p @ rotz(np.deg2rad(20.0)).T + np.array([0.08, -0.05, 0.0])


def _bend(p: np.ndarray) -> np.ndarray:
    q = p.copy()
    q[:, 0] += 0.04 * np.sin(3.0 * p[:, 1])
    q[:, 1] += 0.05 * np.sin(2.0 * p[:, 0]) + 0.02
    return q


def _held_out_mm(warp: Callable[[np.ndarray], np.ndarray], truth: Callable[[np.ndarray], np.ndarray]) -> tuple[float, float]:
    line = rope_centerline(157)
    err = np.linalg.norm(warp(line) - truth(line), axis=1) * 1e3
    return float(err.mean()), float(err.max())


def _library(n_segments: int, n_points: int = 150) -> list[np.ndarray]:
    rng = np.random.default_rng(0)
    clouds = []
    for i in range(n_segments):
        line = rope_centerline(300, shape="loop" if i % 3 else "s") @ rotz(rng.uniform(-0.6, 0.6)).T
        line[:, :2] += rng.normal(0.0, 0.03, 2)
        clouds.append(rope_cloud(n_points, seed=100 + i, centerline=line))
    return clouds


def _cpd(x: np.ndarray, y: np.ndarray, beta: float) -> Callable[[np.ndarray], np.ndarray] | str:
    try:
        from pycpd import DeformableRegistration
    except ImportError:
        return "not installed"
    reg = DeformableRegistration(X=y, Y=x, alpha=2.0, beta=beta, w=0.1, max_iterations=100, tolerance=1e-5)
    reg.register()
    src, w, b2 = np.asarray(reg.Y), np.asarray(reg.W), 2.0 * beta**2

    def warp(p: np.ndarray) -> np.ndarray:
        # CPD's displacement field v(p) = G(p, Y) W; pycpd 2.0's transform_point_cloud(Y=...)
        # reuses the source kernel and so cannot evaluate new points.
        d2 = np.sum((p[:, None, :] - src[None]) ** 2, axis=2)
        return p + np.exp(-d2 / b2) @ w

    return warp


def run(quick: bool) -> Section:
    """Measure registration speed.

    Args:
        quick: one repetition per case instead of three (and no 1000-point "transfer" case).

    Returns:
        The report :class:`Section`.
    """
    reps = 1 if quick else 3
    rows: list[dict[str, Any]] = []
    rng = np.random.default_rng(0)
    x300 = rope_cloud(300, seed=1)
    y300 = _bend(x300) + rng.normal(0.0, 0.001, x300.shape)
    tps_fit(x300, y300, 0.1, 1e-3)  # warm-up (thread pools, imports)
    base, _ = _best_time(lambda: tps_fit(x300, y300, 0.1, 1e-3), max(reps, 3))
    rows.append({"case": "tps_fit (baseline)", "points": 300, "settings": "bend 0.1", "time_s": base, "x_baseline": 1.0, "held_out_mean_mm": None, "held_out_max_mm": None})

    for n in (150, 300, 1000):
        x = rope_cloud(n, seed=1)
        y = corrupt(_rigid(rope_cloud(n, seed=2)), missing=0.1, outliers=0.1, seed=3)
        for name in ("default", "transfer"):
            if quick and n == 1000 and name == "transfer":
                continue
            t, res = _best_time(lambda: tps_rpm_bij(x, y, settings=name), reps)
            mean, mx = _held_out_mm(res.f, _rigid)
            rows.append({"case": "tps_rpm_bij rigid+10% missing+10% outliers", "points": n, "settings": name, "time_s": t, "x_baseline": t / base, "held_out_mean_mm": mean, "held_out_max_mm": mx})

    scene = rope_cloud(150, seed=7, centerline=_rigid(rope_centerline(300)))
    for k in (10, 50, 148):
        clouds = _library(k)
        t_build, lib = _best_time(lambda: RegistrationLibrary(clouds), 1)
        lib.costs(scene)
        t, _ = _best_time(lambda: lib.costs(scene), reps)
        rows.append({"case": f"lookup: costs() over {k} segments (build {t_build:.2f} s)", "points": 150, "settings": "lookup", "time_s": t, "x_baseline": t / base, "held_out_mean_mm": None, "held_out_max_mm": None})

    for label, truth in (("rigid", _rigid), ("bend", _bend)):
        x = rope_cloud(300, seed=1)
        y = corrupt(truth(rope_cloud(300, seed=2)), missing=0.1, outliers=0.1, seed=3)
        t, res = _best_time(lambda: tps_rpm_bij(x, y, settings="transfer"), reps)
        mean, mx = _held_out_mm(res.f, truth)
        rows.append({"case": f"vs CPD ({label}): ours tps_rpm_bij", "points": 300, "settings": "transfer", "time_s": t, "x_baseline": t / base, "held_out_mean_mm": mean, "held_out_max_mm": mx})
        for beta in (0.1, 0.3):
            t, warp = _best_time(lambda: _cpd(x, y, beta), reps)
            if isinstance(warp, str):
                rows.append({"case": f"vs CPD ({label}): pycpd deformable", "points": 300, "settings": warp, "time_s": None, "x_baseline": None, "held_out_mean_mm": None, "held_out_max_mm": None})
                break
            mean, mx = _held_out_mm(warp, truth)
            rows.append({"case": f"vs CPD ({label}): pycpd deformable", "points": 300, "settings": f"alpha 2, beta {beta}, w 0.1", "time_s": t, "x_baseline": t / base, "held_out_mean_mm": mean, "held_out_max_mm": mx})

    notes = [
        f"x_baseline: time relative to one tps_fit of 300 points measured in this run ({base * 1e3:.1f} ms). "
        f"Best of {reps} run(s).",
        "Clouds: synthetic 1.5 m rope (loop with one crossing) on a table, 1 cm thick, evenly sampled; "
        "target = independently sampled copy moved rigidly (20 deg about z, 9 cm) or bent smoothly, "
        "10 % of its points dropped and 10 % uniform outliers added.",
        "held_out: error of f on 157 centre-line points (none in either cloud) against the true motion.",
        "Lookup: 150-point segments vs one 150-point scene, settings 'lookup' (10 iterations, 40 eigenmodes, "
        "float32 correspondences, 2 threads). Target: 148 segments in under 1 s.",
    ]
    return Section("Registration (policies.registration)", rows, notes)
