"""What :func:`policies.trajopt.plan` returns."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Status values of :class:`PlanReport`.
STATUSES = ("ok", "unreachable", "not_converged", "collision")


@dataclass
class PlanReport:
    """How well the trajectory follows its targets, and how the solve went.

    Attributes:
        status: ``"ok"`` (every step within the pose tolerances and the safety distance kept);
            ``"collision"`` (the safety distance is violated by more than the tolerance after
            all penalty increases); ``"unreachable"`` (the optimiser converged, safely, but some
            step misses its target: out of reach, or held off by a collision constraint);
            ``"not_converged"`` (the iteration limit was reached and some step misses).
        converged: the SQP stopped on a convergence test rather than its iteration limit.
        pos_err: position error per step and arm (T, arms), metres.
        rot_err: rotation error per step and arm (T, arms), radians.
        min_distance: smallest signed distance between a planned arm and anything it is checked
            against, over all steps (m), capped at 1 m.
        min_distance_per_step: the same per step (T,).
        closest_pair: geom names of the pair at ``min_distance`` (None if nothing within 1 m).
        iterations: SQP linearisations.
        qp_solves: convex subproblems solved (Clarabel calls).
        penalty: final collision penalty coefficient.
        merit: final merit (cost plus penalty times hinge).
        solve_time: wall time of the call, seconds.
    """

    status: str
    converged: bool
    pos_err: np.ndarray
    rot_err: np.ndarray
    min_distance: float
    min_distance_per_step: np.ndarray
    closest_pair: tuple[str, str] | None
    iterations: int
    qp_solves: int
    penalty: float
    merit: float
    solve_time: float


@dataclass
class PlanResult:
    """A joint trajectory and its report.

    Attributes:
        q: joint trajectory (T, 7 * len(arms)) in the order of ``arms`` (for :func:`solve_ik`:
            the 7 joints of the arm, shape (7,)).
        arms: the planned arms.
        joint_names: MuJoCo names of the columns of ``q``.
        report: errors, distances and solver statistics.
    """

    q: np.ndarray
    arms: tuple[str, ...]
    joint_names: list[str]
    report: PlanReport

    @property
    def ok(self) -> bool:
        """Whether the status is ``"ok"``."""
        return self.report.status == "ok"
