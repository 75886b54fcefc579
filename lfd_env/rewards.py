"""The optional dense reward for learning (``reward_mode="dense"``), from privileged state.

The benchmark's reward is sparse (1 on the step the task succeeds). For reinforcement learning the
knot tasks also offer a shaped one, built from two potentials so that the shaping does not change
which policies are optimal (potential-based shaping, Ng, Harada and Russell 1999):

- **progress** ``phi``: how far along the task's shipped demonstration the rope is. With ``E_k``
  the rope's vertices at the end of demonstration segment ``k`` (k = 0 .. K-1) and ``d_k`` the
  mean distance between the current rope's vertices and ``E_k`` (vertex by vertex, base frame),
  ``phi = max_k (k + 1) exp(-d_k / PROGRESS_SCALE)``: about k + 1 once the rope lies as the
  demonstration's did after segment k, near 0 far from every one of them;
- **approach** ``psi``: minus the distance from the nearer open gripper's tool point to the rope
  (0 while a gripper holds rope), so that reaching for the rope pays before anything is tied.

Per step: ``r = SUCCESS_BONUS * success + (phi' - phi) + APPROACH_WEIGHT (psi' - psi) +
GRASP_BONUS * (grasps this step)``.
"""

from __future__ import annotations

import numpy as np

#: m: the mean vertex distance at which a segment's progress term has fallen to 1/e.
PROGRESS_SCALE = 0.05
APPROACH_WEIGHT = 1.0
GRASP_BONUS = 0.1
SUCCESS_BONUS = 10.0


class DemoProgress:
    """The progress potential from the demonstration's segment-end ropes ``targets`` (K, n, 3)."""

    def __init__(self, targets: np.ndarray, scale: float = PROGRESS_SCALE) -> None:
        t = np.asarray(targets, dtype=float)
        if t.ndim != 3 or t.shape[2] != 3 or len(t) == 0:
            raise ValueError(f"targets must be (segments, vertices, 3), got {t.shape}")
        if not np.isfinite(t).all():
            raise ValueError("targets contain NaN or infinite values")
        if not scale > 0:
            raise ValueError(f"scale must be positive, got {scale}")
        self.targets, self.scale = t, float(scale)

    def distances(self, rope: np.ndarray) -> np.ndarray:
        """Mean vertex distance (m) from ``rope`` (n, 3) to each segment's end rope (K,)."""
        r = np.asarray(rope, dtype=float)
        if r.shape != self.targets.shape[1:]:
            raise ValueError(f"rope must be {self.targets.shape[1:]}, got {r.shape}")
        return np.linalg.norm(self.targets - r, axis=2).mean(axis=1)

    def potential(self, rope: np.ndarray) -> float:
        """``max_k (k + 1) exp(-d_k / scale)``."""
        k = np.arange(1, len(self.targets) + 1)
        return float(np.max(k * np.exp(-self.distances(rope) / self.scale)))


def approach_potential(tool_points: np.ndarray, rope: np.ndarray, holding: bool) -> float:
    """Minus the distance (m) from the nearest of ``tool_points`` (arms, 3) to the rope's vertices;
    0 while some gripper holds rope."""
    if holding:
        return 0.0
    d = np.linalg.norm(np.asarray(tool_points)[:, None, :] - np.asarray(rope)[None, :, :], axis=2)
    return -float(d.min())


def dense_reward(success: bool, phi: tuple[float, float], psi: tuple[float, float], grasps: int) -> float:
    """The shaped reward of one step from the potentials before and after it (see the module)."""
    return (SUCCESS_BONUS * float(success) + (phi[1] - phi[0]) + APPROACH_WEIGHT * (psi[1] - psi[0])
            + GRASP_BONUS * grasps)
