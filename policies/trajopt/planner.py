"""Entry points: :func:`plan` (a joint trajectory following tool poses) and :func:`solve_ik`."""

from __future__ import annotations

import time
from dataclasses import replace
from collections.abc import Iterable, Sequence
from typing import Any

import mujoco
import numpy as np

from policies.trajopt import validate
from policies.trajopt.collision import CollisionChecker
from policies.trajopt.kinematics import Kinematics
from policies.trajopt.pose_error import rotation_angle
from policies.trajopt.problem import TrajectoryProblem
from policies.trajopt.result import PlanReport, PlanResult
from policies.trajopt.sqp import SQPSettings, optimise

#: Inset from the joint limits for the initial trajectory (rad).
_LIMIT_INSET = 1e-6


def plan(model: mujoco.MjModel, targets: Any, init_q: Any, *, arms: Sequence[str] = ("right",),
         d_safe: float = 0.02, qpos: Any = None, pos_weight: float = 100.0, rot_weight: float = 10.0,
         check_margin: float = 0.04, collision_rows: int | None = None,
         exclude_bodies: Iterable[str] = (), props_only: Iterable[str] = (), pos_tol: float = 0.005,
         rot_tol: float = 0.02, settings: SQPSettings | None = None) -> PlanResult:
    """Joint trajectory of one or both arms that follows tool-frame poses (paper section 3.2).

    Minimises ``sum_t ||q_{t+1} - q_t||^2 + sum_t ||w * err(T~_t^-1 fk(q_t))||_1`` (``err``:
    position and quaternion xyz of the relative pose; ``w``: ``pos_weight`` on the position,
    ``rot_weight`` on the quaternion part) subject to the joint limits and a hinge penalty on
    every signed distance below ``d_safe``, by sequential convex programming from ``init_q``.

    Args:
        model: the scene's compiled model (never modified; the planner has its own ``MjData``).
        targets: tool-frame poses in the robot base frame, per arm (T, 4, 4): a mapping arm ->
            poses, a sequence matching ``arms``, or for one arm a single array.
        init_q: initial joint trajectory (T, 7 * len(arms)), e.g. the demonstration's.
        arms: the planned arms, in the column order of ``init_q`` and the result.
        d_safe: safety distance (m) from the table, props, the robot's body and the other arm.
        qpos: full configuration (``model.nq``) giving the torso height, head, grippers and the
            unplanned arm; default: the model's ``home`` key or the scene's default pose.
        pos_weight: weight per metre of each position-error component.
        rot_weight: weight of each quaternion-xyz component (about half the angle in radians).
        check_margin: pairs closer than ``d_safe + check_margin`` enter the convex subproblem.
        collision_rows: linearised collision rows per time step (closest pairs first);
            default 8 per arm. Fixed, so the subproblem's shape does not change.
        exclude_bodies: bodies (with their subtrees) not checked for collision, e.g. the held object.
        props_only: arm bodies checked against props only (see :class:`CollisionChecker`), e.g.
            the finger links, which touch the table to grasp.
        pos_tol: position error (m) up to which a step counts as reached.
        rot_tol: rotation error (rad) up to which a step counts as reached.
        settings: SQP parameters.

    Returns:
        The trajectory and its report. An unreachable target gives the best trajectory found
        and status ``"unreachable"`` or ``"not_converged"``, not an exception.

    Raises:
        ValueError: on wrong shapes, NaN or infinite values, non-rigid poses, unknown arms.
    """
    t0 = time.perf_counter()
    arms = validate.check_arms(arms)
    tg = validate.check_targets(targets, arms)
    T = len(tg)
    q_init = validate.check_joints(init_q, (T, 7 * len(arms)), "init_q")
    full = None if qpos is None else validate.check_joints(qpos, (model.nq,), "qpos")
    d_safe = validate.check_positive(d_safe, "d_safe")
    check_margin = validate.check_positive(check_margin, "check_margin", allow_zero=False)
    rows = 8 * len(arms) if collision_rows is None else int(collision_rows)
    if rows < 1:
        raise ValueError(f"collision_rows must be at least 1, got {collision_rows}")
    settings = settings or SQPSettings()

    kin = Kinematics(model, arms, full)
    return _solve(kin, tg, q_init, d_safe=d_safe, pos_weight=pos_weight, rot_weight=rot_weight,
                  check_margin=check_margin, rows=rows, exclude_bodies=exclude_bodies,
                  props_only=props_only, pos_tol=pos_tol, rot_tol=rot_tol, settings=settings, t0=t0)


def _solve(kin: Kinematics, tg: np.ndarray, q_init: np.ndarray, *, d_safe: float, pos_weight: float,
           rot_weight: float, check_margin: float, rows: int, exclude_bodies: Iterable[str],
           pos_tol: float, rot_tol: float, settings: SQPSettings, t0: float,
           props_only: Iterable[str] = (), step_weight: np.ndarray | None = None,
           reported: slice = slice(None)) -> PlanResult:
    """Run the SQP on validated input; report on the steps ``reported``."""
    checker = CollisionChecker(kin, exclude_bodies, props_only)
    checked = None
    if step_weight is not None:
        checked = np.asarray(step_weight) > 0
    problem = TrajectoryProblem(kin, checker, tg, pos_weight=pos_weight, rot_weight=rot_weight,
                                d_safe=d_safe, d_check=d_safe + check_margin, rows=rows,
                                step_weight=step_weight, checked_steps=checked)
    q0 = prepare_init(q_init, kin)
    out = optimise(problem, q0, kin.lower, kin.upper, settings)
    report = _report(problem, out, pos_tol, rot_tol, settings, reported)
    report.solve_time = time.perf_counter() - t0
    return PlanResult(out.q[reported], kin.arms, kin.joint_names, report)


def prepare_init(q: np.ndarray, kin: Kinematics) -> np.ndarray:
    """Unwrap the continuous joints along time (no 2 pi jumps) and clip the others to their limits."""
    q = q.copy()
    c = np.flatnonzero(kin.continuous)
    q[:, c] = np.unwrap(q[:, c], axis=0)
    lo = np.where(np.isfinite(kin.lower), kin.lower + _LIMIT_INSET, -np.inf)
    hi = np.where(np.isfinite(kin.upper), kin.upper - _LIMIT_INSET, np.inf)
    return np.clip(q, lo, hi)


def _report(problem: TrajectoryProblem, out: Any, pos_tol: float, rot_tol: float,
            settings: SQPSettings, reported: slice) -> PlanReport:
    errs = out.evaluation.errors[reported]
    pos_err = np.linalg.norm(errs[..., :3], axis=-1)
    rot_err = rotation_angle(errs[..., 3:].reshape(-1, 3)).reshape(pos_err.shape)
    dmin, names = problem.min_distances(out.q)
    dmin, names = dmin[reported], names[reported]
    i = int(np.argmin(dmin))
    reached = bool((pos_err <= pos_tol).all() and (rot_err <= rot_tol).all())
    if out.evaluation.violation > settings.violation_tol:
        status = "collision"
    elif reached:
        status = "ok"
    elif out.converged:
        status = "unreachable"
    else:
        status = "not_converged"
    return PlanReport(status=status, converged=out.converged, pos_err=pos_err, rot_err=rot_err,
                      min_distance=float(dmin[i]), min_distance_per_step=dmin, closest_pair=names[i],
                      iterations=out.iterations, qp_solves=out.qp_solves, penalty=out.penalty,
                      merit=out.evaluation.merit(out.penalty), solve_time=0.0)


def solve_ik(model: mujoco.MjModel, target_pose: Any, arm: str, init_q: Any = None, qpos: Any = None,
             *, restarts: int = 5, seed: int = 0, d_safe: float = 0.02, pos_weight: float = 100.0,
             rot_weight: float = 10.0, check_margin: float = 0.04, exclude_bodies: Iterable[str] = (),
             pos_tol: float = 0.005, rot_tol: float = 0.02, settings: SQPSettings | None = None) -> PlanResult:
    """Joint values of one arm that put its tool frame at ``target_pose``, near ``init_q``.

    The same SQP as :func:`plan` on a two-step trajectory whose first step is held at
    ``init_q`` (and carries no pose cost): the joint-step cost then keeps the solution close to
    ``init_q`` among the arm's redundant solutions.

    Args:
        model: the scene's compiled model.
        target_pose: 4x4 tool-frame pose in the robot base frame.
        arm: ``"left"`` or ``"right"``.
        init_q: starting joint values (7,); default: the arm's values in ``qpos``.
        qpos: full configuration for everything else (see :func:`plan`).
        restarts: random restarts (uniform within the joint limits) tried while the result
            misses the target or collides; the best result is returned.
        seed: seed of the restarts' random generator.
        d_safe, pos_weight, rot_weight, check_margin, exclude_bodies, pos_tol, rot_tol,
            settings: as for :func:`plan`.

    Returns:
        The best result found; its ``q`` has shape (7,) and its report covers the one pose.

    Raises:
        ValueError: on a malformed pose, ``init_q`` or ``qpos``.
    """
    t0 = time.perf_counter()
    arms = validate.check_arms((arm,))
    pose = validate.check_pose(target_pose, "target_pose")
    full = None if qpos is None else validate.check_joints(qpos, (model.nq,), "qpos")
    d_safe = validate.check_positive(d_safe, "d_safe")
    kin = Kinematics(model, arms, full)
    q = kin.nominal_q if init_q is None else validate.check_joints(init_q, (7,), "init_q")
    settings = replace(settings or SQPSettings(), start_fixed=True)
    rng = np.random.default_rng(seed)
    lo = np.where(kin.continuous, -np.pi, kin.lower)
    hi = np.where(kin.continuous, np.pi, kin.upper)
    best: PlanResult | None = None
    for _ in range(restarts + 1):
        res = _solve(kin, np.stack([pose, pose])[:, None], np.stack([q, q]), d_safe=d_safe,
                     pos_weight=pos_weight, rot_weight=rot_weight, check_margin=check_margin, rows=8,
                     exclude_bodies=exclude_bodies, pos_tol=pos_tol, rot_tol=rot_tol, settings=settings,
                     t0=t0, step_weight=np.array([0.0, 1.0]), reported=slice(1, 2))
        if best is None or _ik_score(res) < _ik_score(best):
            best = res
        if best.ok:
            break
        q = rng.uniform(lo, hi)
    assert best is not None
    best.q = best.q[0]
    best.report.solve_time = time.perf_counter() - t0
    return best


def _ik_score(res: PlanResult) -> tuple[int, float]:
    r = res.report
    rank = {"ok": 0, "unreachable": 1, "not_converged": 1, "collision": 2}[r.status]
    return rank, float(r.pos_err.sum() + 0.1 * r.rot_err.sum())
