"""Speed of trajectory optimisation (``lfd-bench speed --only trajopt``).

For one arm and for both arms, T = 30, in the table scene with a pole, with collision
constraints (d_safe = 2 cm): the SQP of :func:`policies.trajopt.plan` and, on the same targets
and from the same initial trajectory, a baseline of independent per-step damped least-squares
IK (no smoothness, no collisions). Side by side: solve time, iterations, largest pose errors,
joint-path length (sum over steps of ||q_{t+1} - q_t||) and the smallest signed distance;
ratio columns are SQP / DLS.

Cases: "track" follows the tool poses of a random smooth, collision-free joint trajectory from
a perturbed initialisation (sigma 0.05 rad); "table" sends the gripper 3 cm into the table over
the last third; "meet" (both arms) sends both grippers to the same point.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from benchmarks.speed import Section
from lfd_env.props import MjcfProp
from lfd_env.scene import SceneSpec, build_model
from policies.trajopt import plan, solve_ik
from policies.trajopt.collision import CollisionChecker
from policies.trajopt.kinematics import Kinematics
from policies.trajopt.pose_error import rotation_angle
from policies.trajopt.problem import TrajectoryProblem

T = 30
D_SAFE = 0.02
POLE = ('<body name="pole" pos="0.7 0 0.85"><geom name="pole" type="cylinder" size="0.02 0.15" '
        'contype="1" conaffinity="3"/></body>')
DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
TABLE_Z = 0.70 - 0.051  # table top in the base frame
CENTRE = {"right": np.array([-0.5, 0.3, -1.2, -1.5, 0.5, -1.0, 0.3]),
          "left": np.array([0.5, 0.3, 1.2, -1.5, -0.5, -1.0, -0.3])}


def _down(p: np.ndarray) -> np.ndarray:
    P = np.eye(4)
    P[:3, :3], P[:3, 3] = DOWN, p
    return P


def _problem(model: Any, arms: tuple[str, ...], targets: np.ndarray) -> TrajectoryProblem:
    kin = Kinematics(model, arms)
    return TrajectoryProblem(kin, CollisionChecker(kin), targets, pos_weight=1.0, rot_weight=1.0,
                             d_safe=D_SAFE, d_check=0.1, rows=1)


def _errors(model: Any, arms: tuple[str, ...], targets: np.ndarray,
            q: np.ndarray) -> tuple[float, float, float]:
    """Largest position error (m), rotation error (rad) and smallest signed distance (m)."""
    pr = _problem(model, arms, targets)
    e = pr.evaluate(q).errors
    dmin = float(pr.min_distances(q)[0].min())
    return float(np.linalg.norm(e[..., :3], axis=-1).max()), float(rotation_angle(e[..., 3:].reshape(-1, 3)).max()), dmin


def dls_ik(model: Any, targets: np.ndarray, init: np.ndarray, arms: tuple[str, ...], *, damping: float = 0.05,
           max_iter: int = 200, tol: float = 1e-6, max_step: float = 0.2) -> tuple[np.ndarray, int]:
    """Independent damped least-squares IK at every step (the baseline), from ``init`` (T, n).

    Returns the joint trajectory and the total number of iterations.
    """
    kin = Kinematics(model, arms)
    q = np.clip(init.copy(), kin.lower, kin.upper)
    total = 0
    for t in range(len(q)):
        for _ in range(max_iter):
            total += 1
            kin.set_q(q[t], jacobians=True)
            es, Js = [], []
            for k in range(len(arms)):
                p, R = kin.tool_pose(k)
                jp, jr = kin.tool_jacobian(k)
                tgt = targets[t, k]
                es.append(np.concatenate([tgt[:3, 3] - p, Rotation.from_matrix(tgt[:3, :3] @ R.T).as_rotvec()]))
                Js.append(np.vstack([jp, jr]))
            e, J = np.concatenate(es), np.vstack(Js)
            if np.linalg.norm(e) < tol:
                break
            dq = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(len(e)), e)
            dq *= min(1.0, max_step / max(np.abs(dq).max(), 1e-12))
            q[t] = np.clip(q[t] + dq, kin.lower, kin.upper)
    return q, total


def _smooth_case(model: Any, arms: tuple[str, ...], rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    kin = Kinematics(model, arms)
    s = np.linspace(0.0, 1.0, T)[:, None]
    for _ in range(200):
        q = np.concatenate([CENTRE[a] + rng.uniform(-0.4, 0.4, 7) * s
                            + rng.uniform(-0.3, 0.3, 7) * np.sin(np.pi * s) for a in arms], axis=1)
        q = np.clip(q, kin.lower + 1e-3, kin.upper - 1e-3)
        tg = np.stack([np.stack([kin.fk(qt, k) for k in range(len(arms))]) for qt in q])
        if _problem(model, arms, tg).min_distances(q)[0].min() > 0.03:
            return tg, q + rng.normal(0.0, 0.05, q.shape)
    raise RuntimeError("no collision-free random trajectory found")


def _table_case(model: Any) -> tuple[np.ndarray, np.ndarray]:
    ik = solve_ik(model, _down(np.array([0.6, -0.2, 0.85])), "right", init_q=CENTRE["right"])
    x = np.linspace(0.6, 0.75, T)
    z = np.concatenate([np.full(2 * T // 3, 0.85), np.linspace(0.85, TABLE_Z - 0.03, T - 2 * T // 3)])
    tg = np.stack([_down(np.array([xi, -0.2, zi])) for xi, zi in zip(x, z)])[:, None]
    return tg, np.tile(ik.q, (T, 1))


def _meet_case(model: Any) -> tuple[np.ndarray, np.ndarray]:
    iks = [solve_ik(model, _down(np.array([0.6, s * 0.25, 0.85])), a, init_q=CENTRE[a])
           for a, s in (("left", 1), ("right", -1))]
    y = np.linspace(0.25, 0.0, T)
    tg = np.stack([[_down(np.array([0.6, yi, 0.85])), _down(np.array([0.6, -yi, 0.85]))] for yi in y])
    return tg, np.concatenate([np.tile(r.q, (T, 1)) for r in iks], axis=1)


def _path(q: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(q, axis=0), axis=1).sum())


def _measure(model: Any, label: str, arms: tuple[str, ...], tg: np.ndarray, init: np.ndarray,
             reps: int) -> dict[str, Any]:
    times, res = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        res = plan(model, list(tg.transpose(1, 0, 2, 3)), init, arms=arms, d_safe=D_SAFE)
        times.append(time.perf_counter() - t0)
    assert res is not None
    dls_times, dls = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        dls, dls_iters = dls_ik(model, tg, init, arms)
        dls_times.append(time.perf_counter() - t0)
    assert dls is not None
    pe, re, dm = _errors(model, arms, tg, res.q)
    dpe, dre, ddm = _errors(model, arms, tg, dls)
    t_sqp, t_dls = float(np.median(times)), float(np.median(dls_times))
    return {
        "case": label, "arms": len(arms), "status": res.report.status,
        "sqp_time_s": t_sqp, "sqp_iters": res.report.iterations, "sqp_qp_solves": res.report.qp_solves,
        "dls_time_s": t_dls, "dls_iters": dls_iters, "time_ratio": t_sqp / t_dls,
        "sqp_pos_err_mm": pe * 1e3, "dls_pos_err_mm": dpe * 1e3,
        "sqp_rot_err_rad": re, "dls_rot_err_rad": dre,
        "sqp_path_rad": _path(res.q), "dls_path_rad": _path(dls),
        "path_ratio": _path(res.q) / max(_path(dls), 1e-12),
        "sqp_min_dist_mm": dm * 1e3, "dls_min_dist_mm": ddm * 1e3,
    }


def run(quick: bool) -> Section:
    """Measure trajectory-optimisation speed against the per-step DLS IK baseline.

    Args:
        quick: one timed repetition per case instead of five.

    Returns:
        The report :class:`Section`.
    """
    reps = 1 if quick else 5
    model = build_model(SceneSpec(props=(MjcfProp("pole", POLE),)))
    rng = np.random.default_rng(0)
    cases = [("track", ("right",), *_smooth_case(model, ("right",), rng)),
             ("table", ("right",), *_table_case(model)),
             ("track", ("left", "right"), *_smooth_case(model, ("left", "right"), rng)),
             ("meet", ("left", "right"), *_meet_case(model))]
    first = {}
    for label, arms, tg, init in cases:  # compile each problem shape once (cvxpy DPP), timed apart
        if len(arms) not in first:
            t0 = time.perf_counter()
            plan(model, list(tg.transpose(1, 0, 2, 3)), init, arms=arms, d_safe=D_SAFE)
            first[len(arms)] = time.perf_counter() - t0
    rows = [_measure(model, label, arms, tg, init, reps) for label, arms, tg, init in cases]
    notes = [
        f"T = {T} steps, d_safe = {D_SAFE} m, table + pole scene; median of {reps} run(s) after a first call per "
        f"problem shape that also compiles the cvxpy problem ({', '.join(f'{k} arm(s): {v:.2f} s' for k, v in first.items())}).",
        "Baseline (dls_*): independent damped least-squares IK per step (damping 0.05, up to 200 iterations, "
        "joint limits clipped, no smoothness, no collision avoidance) from the same initial trajectory.",
        "time_ratio = sqp_time / dls_time; path_ratio = SQP joint-path length / DLS joint-path length "
        "(path: sum over steps of ||q_{t+1} - q_t||, rad). min_dist: smallest signed distance of the arms "
        "to the table, pole, robot body and other arm (negative: penetration).",
        "Target (issue 5): one arm under 0.5 s.",
    ]
    return Section("Trajectory optimisation (policies.trajopt)", rows, notes)
