"""The convex subproblem of one SQP step, compiled once per shape (cvxpy DPP + Clarabel).

Over the step ``dq`` (``q = q0 + dq``, ``dq`` the variable, everything else parameters):

    minimise   ||V0 + diff(dq)||^2                       (joint velocities, V0 = diff(q0))
             + ||E0 + J dq||_1                           (pose errors, weights folded in)
             + sum pos(C0 - G dq)                        (collision hinges, penalty folded in)
    subject to  L <= dq <= U                             (trust region and joint limits)

``J dq`` is written row-wise as ``sum(multiply(J, R @ dq), axis=1)`` with a constant row
selector ``R``, so one dense ``(T*6, 7)`` parameter per arm holds all per-step Jacobians and
the problem stays DPP. Problems are cached by shape, so later calls only re-solve.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

JOINTS_PER_ARM = 7
ERR_ROWS = 6  # position (3) and quaternion xyz (3) per arm and step
_CACHE: OrderedDict[tuple[int, int, int], "ConvexSubproblem"] = OrderedDict()
_CACHE_SIZE = 16
#: Clarabel's tolerances (defaults 1e-8): the SQP needs far less than that per step.
CLARABEL_SETTINGS = {"tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7, "tol_feas": 1e-7}


def _row_selector(T: int, rows: int) -> sp.csr_matrix:
    """Sparse (T*rows, T) matrix that repeats each time step's row ``rows`` times."""
    return sp.csr_matrix((np.ones(T * rows), (np.arange(T * rows), np.repeat(np.arange(T), rows))),
                         shape=(T * rows, T))


@dataclass
class SubproblemData:
    """Values of the parameters for one solve (shapes as in :class:`ConvexSubproblem`)."""

    V0: np.ndarray
    E0: np.ndarray
    J: list[np.ndarray]
    C0: np.ndarray
    G: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


class ConvexSubproblem:
    """One compiled convex subproblem: ``T`` steps, ``arms`` arms of 7 joints, ``K`` collision
    rows per step.

    Each arm's 6 pose-error rows per step depend on its own 7 joints only, so the pose
    Jacobian is one ``(T*6, 7)`` parameter per arm; the collision rows (arm-arm pairs involve
    both arms) use all ``n = 7 * arms`` columns.
    """

    def __init__(self, T: int, arms: int, K: int) -> None:
        n = JOINTS_PER_ARM * arms
        self.shape = (T, arms, K)
        self.dq = cp.Variable((T, n))
        self.E0 = cp.Parameter(T * ERR_ROWS * arms)
        self.J = [cp.Parameter((T * ERR_ROWS, JOINTS_PER_ARM)) for _ in range(arms)]
        self.C0 = cp.Parameter(T * K)
        self.G = cp.Parameter((T * K, n))
        self.lower = cp.Parameter((T, n))
        self.upper = cp.Parameter((T, n))
        sel = _row_selector(T, ERR_ROWS)
        lin = cp.hstack([
            cp.sum(cp.multiply(J, sel @ self.dq[:, JOINTS_PER_ARM * a:JOINTS_PER_ARM * (a + 1)]), axis=1)
            for a, J in enumerate(self.J)])
        pose = cp.norm1(self.E0 + lin)
        hinge = cp.sum(cp.pos(self.C0 - cp.sum(cp.multiply(self.G, _row_selector(T, K) @ self.dq), axis=1)))
        objective = pose + hinge
        if T > 1:
            self.V0 = cp.Parameter((T - 1, n))
            objective = objective + cp.sum_squares(self.V0 + cp.diff(self.dq, axis=0))
        else:
            self.V0 = None
        self.problem = cp.Problem(cp.Minimize(objective), [self.dq >= self.lower, self.dq <= self.upper])
        assert self.problem.is_dcp(dpp=True)

    def solve(self, data: SubproblemData) -> tuple[np.ndarray, float]:
        """Solve for the step; returns ``(dq, model objective)``.

        Raises:
            cp.error.SolverError: if Clarabel fails.
        """
        if self.V0 is not None:
            self.V0.value = data.V0
        self.E0.value = data.E0
        for p, v in zip(self.J, data.J):
            p.value = v
        self.C0.value = data.C0
        self.G.value = data.G
        self.lower.value = data.lower
        self.upper.value = data.upper
        # warm_start=False: cvxpy would otherwise update the previous Clarabel solver in place, whose
        # result differs in the last digits from a fresh solver's: outcomes then depended on what the
        # process had solved before (a benchmark's results on its number of workers)
        self.problem.solve(solver=cp.CLARABEL, warm_start=False, **CLARABEL_SETTINGS)
        if self.dq.value is None or self.problem.status not in ("optimal", "optimal_inaccurate"):
            raise cp.error.SolverError(f"Clarabel returned status {self.problem.status}")
        return np.asarray(self.dq.value), float(self.problem.value)


def get_subproblem(T: int, arms: int, K: int) -> ConvexSubproblem:
    """The cached compiled subproblem of this shape (compiled on its first solve)."""
    key = (T, arms, K)
    sub = _CACHE.get(key)
    if sub is None:
        sub = ConvexSubproblem(T, arms, K)
        _CACHE[key] = sub
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    else:
        _CACHE.move_to_end(key)
    return sub
