"""The trajectory-following problem: its true merit and its linearisation at a trajectory.

    merit(q) = sum_t ||q_{t+1} - q_t||^2
             + sum_t sum_arms ||w * err(T~_t^-1 fk(q_t))||_1
             + penalty * sum_t sum_pairs max(0, d_safe - dist_pair(q_t))
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from policies.trajopt.collision import CollisionChecker
from policies.trajopt.convex import SubproblemData
from policies.trajopt.kinematics import Kinematics
from policies.trajopt.pose_error import pose_error, pose_error_jacobian


@dataclass
class Evaluation:
    """The true cost terms at one trajectory.

    Attributes:
        smooth: sum of squared joint steps.
        pose: weighted L1 pose error.
        hinge: sum of collision hinges (m), before the penalty.
        violation: largest ``d_safe - dist`` over all pairs and steps (m; <= 0 is safe).
        errors: raw pose errors (T, arms, 6): position (m) and quaternion xyz.
    """

    smooth: float
    pose: float
    hinge: float
    violation: float
    errors: np.ndarray

    def merit(self, penalty: float) -> float:
        """The merit at this penalty coefficient."""
        return self.smooth + self.pose + penalty * self.hinge


class TrajectoryProblem:
    """Targets, weights and collision model of one planning call.

    Args:
        kin: kinematics of the planned arms.
        checker: collision pairs of the planned arms.
        targets: (T, arms, 4, 4) target tool poses in the base frame.
        pos_weight: weight of each position-error component (per metre).
        rot_weight: weight of each quaternion-xyz component.
        d_safe: safety distance (m).
        d_check: pairs closer than this are linearised (m).
        rows: collision rows per step in the convex subproblem (closest pairs first).
        step_weight: factor on the pose weights per step (T,); default all ones.
        checked_steps: steps whose collisions count (T,) bool; default all.
    """

    def __init__(self, kin: Kinematics, checker: CollisionChecker, targets: np.ndarray, *,
                 pos_weight: float, rot_weight: float, d_safe: float, d_check: float, rows: int,
                 step_weight: np.ndarray | None = None, checked_steps: np.ndarray | None = None) -> None:
        self.kin = kin
        self.checker = checker
        self.targets = targets
        self.T, self.arms = targets.shape[:2]
        w = np.array([pos_weight] * 3 + [rot_weight] * 3)
        sw = np.ones(self.T) if step_weight is None else np.asarray(step_weight, dtype=float)
        self.w = sw[:, None] * w  # (T, 6)
        self.checked = np.ones(self.T, bool) if checked_steps is None else np.asarray(checked_steps, bool)
        self.d_safe = d_safe
        self.d_check = d_check
        self.rows = rows

    def evaluate(self, q: np.ndarray) -> Evaluation:
        """True cost terms at ``q`` (T, n)."""
        kin, errs = self.kin, np.zeros((self.T, self.arms, 6))
        hinge, worst = 0.0, -np.inf
        for t in range(self.T):
            kin.set_q(q[t])
            for k in range(self.arms):
                errs[t, k] = pose_error(self.targets[t, k], *kin.tool_pose(k))
            if not self.checked[t]:
                continue
            pd = self.checker.distances(self.d_safe + 1e-6)
            if len(pd.dist):
                gap = self.d_safe - pd.dist
                hinge += float(np.maximum(gap, 0.0).sum())
                worst = max(worst, float(gap.max()))
        smooth = float(np.sum(np.diff(q, axis=0) ** 2))
        pose = float(np.sum(np.abs(errs) * self.w[:, None, :]))
        return Evaluation(smooth, pose, hinge, worst if np.isfinite(worst) else -self.d_check, errs)

    def linearise(self, q: np.ndarray, penalty: float) -> SubproblemData:
        """Parameter values of the convex subproblem at ``q`` (bounds left at zero)."""
        T, A, K, n = self.T, self.arms, self.rows, self.kin.n
        kin = self.kin
        E0 = np.zeros((A, T, 6))
        J = np.zeros((A, T, 6, 7))
        C0 = np.zeros((T, K))
        G = np.zeros((T, K, n))
        for t in range(T):
            kin.set_q(q[t], jacobians=True)
            for k in range(A):
                jp, jr = kin.tool_jacobian(k)
                cols = slice(7 * k, 7 * k + 7)
                e, Je = pose_error_jacobian(self.targets[t, k], *kin.tool_pose(k), jp[:, cols], jr[:, cols])
                E0[k, t] = self.w[t] * e
                J[k, t] = self.w[t][:, None] * Je
            if not self.checked[t]:
                continue
            pd = self.checker.distances(self.d_check)
            if len(pd.dist):
                keep = np.argsort(pd.dist)[:K]
                pd.pair, pd.dist, pd.fromto = pd.pair[keep], pd.dist[keep], pd.fromto[keep]
                Gt = self.checker.gradients(pd)
                C0[t, :len(keep)] = penalty * (self.d_safe - pd.dist)
                G[t, :len(keep)] = penalty * Gt
        # Padding rows (C0 = 0, G = 0) add pos(0) = 0: inactive.
        return SubproblemData(
            V0=np.diff(q, axis=0), E0=np.concatenate([E0[k].ravel() for k in range(A)]),
            J=[J[k].reshape(T * 6, 7) for k in range(A)], C0=C0.ravel(), G=G.reshape(T * K, n),
            lower=np.zeros((T, n)), upper=np.zeros((T, n)))

    def min_distances(self, q: np.ndarray, reach: float = 1.0) -> tuple[np.ndarray, list[tuple[str, str] | None]]:
        """Smallest signed distance per step (capped at ``reach``) and the pair that has it."""
        out, names = np.full(self.T, reach), []
        for t in range(self.T):
            self.kin.set_q(q[t])
            pd = self.checker.distances(reach)
            if len(pd.dist):
                i = int(np.argmin(pd.dist))
                out[t] = pd.dist[i]
                names.append(self.checker.pair_names(int(pd.pair[i])))
            else:
                names.append(None)
        return out, names
