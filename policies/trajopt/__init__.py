"""Trajectory optimisation for the PR2's arms (paper section 3.2, step 3).

:func:`plan` turns tool-frame pose targets into a smooth, collision-free joint trajectory by
sequential convex programming on the MuJoCo model (cvxpy + Clarabel); :func:`solve_ik` is the
single-pose case for scripted demonstrations.

Modules: :mod:`.kinematics` (FK and Jacobians on a private MjData), :mod:`.pose_error` (the
paper's error function), :mod:`.collision` (signed distances and their gradients),
:mod:`.problem` (merit and linearisation), :mod:`.convex` (the compiled convex subproblem),
:mod:`.sqp` (the trust-region loop), :mod:`.planner` (the entry points).
"""

from policies.trajopt.planner import plan, solve_ik
from policies.trajopt.result import STATUSES, PlanReport, PlanResult
from policies.trajopt.sqp import SQPSettings

__all__ = ["plan", "solve_ik", "PlanResult", "PlanReport", "SQPSettings", "STATUSES"]
