"""Sequential convex programming with a trust region and an increasing collision penalty.

The scheme of the original trajopt (docs/original_code.md): linearise, solve the convex subproblem
inside a box trust region, accept the step if the true merit improved by at least a quarter of
what the model predicted (then grow the box x1.5), else shrink the box x0.1 and re-solve;
stop when the predicted improvement is negligible or the box is tiny. If the safety distance
is still violated, raise the penalty x10 (at most 5 times) and continue. At most 50
linearisations in all.
"""

from __future__ import annotations

from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from policies.trajopt.convex import get_subproblem
from policies.trajopt.problem import Evaluation, TrajectoryProblem


@dataclass(frozen=True)
class SQPSettings:
    """Parameters of the SQP loop (defaults: the original trajopt's, docs/original_code.md).

    Attributes:
        trust_size: initial half-width of the box trust region on each joint step (rad).
        trust_shrink: factor applied to the box after a rejected step.
        trust_expand: factor applied after an accepted step.
        min_trust_size: below this the loop counts as converged.
        max_trust_size: the box never grows beyond this.
        max_iter: maximum number of linearisations (over all penalty values).
        penalty: initial collision penalty coefficient (per metre of hinge).
        penalty_increase: factor when the safety distance stays violated.
        max_penalty_increases: how often the penalty may be raised.
        min_approx_improve: a predicted merit improvement below this counts as converged.
        min_approx_improve_frac: same, relative to the merit.
        improve_ratio: accept a step if true / predicted improvement exceeds this.
        violation_tol: a safety-distance shortfall up to this (m) counts as satisfied.
        start_fixed: keep the first time step at its initial value.
    """

    trust_size: float = 0.1
    trust_shrink: float = 0.1
    trust_expand: float = 1.5
    min_trust_size: float = 1e-4
    max_trust_size: float = 1.0
    max_iter: int = 50
    penalty: float = 1000.0
    penalty_increase: float = 10.0
    max_penalty_increases: int = 5
    min_approx_improve: float = 1e-4
    min_approx_improve_frac: float = 1e-4
    improve_ratio: float = 0.25
    violation_tol: float = 5e-4
    start_fixed: bool = False


@dataclass
class SQPOutcome:
    """What the loop ended with.

    Attributes:
        q: best trajectory found (T, n).
        evaluation: its true cost terms.
        iterations: linearisations done.
        qp_solves: convex subproblems solved.
        penalty: final collision penalty coefficient.
        converged: the loop stopped on a convergence test, not on the iteration limit.
        solver_failures: subproblems Clarabel could not solve (each counted as a rejected step).
    """

    q: np.ndarray
    evaluation: Evaluation
    iterations: int
    qp_solves: int
    penalty: float
    converged: bool
    solver_failures: int = 0


def optimise(problem: TrajectoryProblem, q_init: np.ndarray, lower: np.ndarray, upper: np.ndarray,
             settings: SQPSettings = SQPSettings()) -> SQPOutcome:
    """Run the SQP from ``q_init`` (T, n) within joint bounds ``lower``/``upper`` (n,).

    ``q_init`` must lie within the bounds.
    """
    s = settings
    T, n = q_init.shape
    sub = get_subproblem(T, problem.arms, problem.rows)
    q = q_init.copy()
    ev = problem.evaluate(q)
    penalty, trust = s.penalty, s.trust_size
    iterations = solves = failures = 0
    converged = False
    for increase in range(s.max_penalty_increases + 1):
        converged = False
        while iterations < s.max_iter and not converged:
            iterations += 1
            data = problem.linearise(q, penalty)
            merit = ev.merit(penalty)
            while True:
                data.lower = np.maximum(-trust, lower - q)
                data.upper = np.minimum(trust, upper - q)
                if s.start_fixed:
                    data.lower[0] = data.upper[0] = 0.0
                solves += 1
                try:
                    dq, model = sub.solve(data)
                except cp.error.SolverError:
                    # Clarabel gives up on some badly scaled subproblems (a large collision penalty);
                    # the zero step is always feasible, so treat it as a rejected step: a smaller box
                    failures += 1
                    trust *= s.trust_shrink
                    if trust < s.min_trust_size:
                        converged = True
                        break
                    continue
                approx = merit - model
                if approx < s.min_approx_improve or approx < s.min_approx_improve_frac * abs(merit):
                    converged = True
                    break
                q_new = q + dq
                ev_new = problem.evaluate(q_new)
                exact = merit - ev_new.merit(penalty)
                if exact > s.improve_ratio * approx:
                    q, ev = q_new, ev_new
                    trust = min(trust * s.trust_expand, s.max_trust_size)
                    break
                trust *= s.trust_shrink
                if trust < s.min_trust_size:
                    converged = True
                    break
        if ev.violation <= s.violation_tol or iterations >= s.max_iter or increase == s.max_penalty_increases:
            break
        penalty *= s.penalty_increase
        trust = max(trust, s.min_trust_size / s.trust_shrink * 1.5)
    return SQPOutcome(q, ev, iterations, solves, penalty, converged, failures)
