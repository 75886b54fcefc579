"""Checks of the planner's inputs, with messages that name the offending argument."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from lfd_env.robot import ARMS


def check_arms(arms: Any) -> tuple[str, ...]:
    """``arms`` as a tuple of distinct arm names."""
    if isinstance(arms, str):
        arms = (arms,)
    arms = tuple(arms)
    if not arms or len(set(arms)) != len(arms) or any(a not in ARMS for a in arms):
        raise ValueError(f"arms must be distinct names from {ARMS}, got {arms!r}")
    return arms


def check_pose(pose: Any, what: str) -> np.ndarray:
    """A finite rigid 4x4 transform, or ValueError naming ``what``."""
    P = np.asarray(pose, dtype=float)
    if P.shape != (4, 4):
        raise ValueError(f"{what} must be a 4x4 pose, got shape {P.shape}")
    return check_poses(P[None], what)[0]


def check_poses(poses: Any, what: str) -> np.ndarray:
    """A (T, 4, 4) array of finite rigid transforms, or ValueError naming ``what``."""
    P = np.asarray(poses, dtype=float)
    if P.ndim != 3 or P.shape[1:] != (4, 4) or len(P) == 0:
        raise ValueError(f"{what} must have shape (T>=1, 4, 4), got {P.shape}")
    bad = ~np.isfinite(P).all(axis=(1, 2))
    if bad.any():
        raise ValueError(f"{what} contains NaN or infinite values (steps {np.flatnonzero(bad)[:5].tolist()})")
    if np.abs(P[:, 3] - [0, 0, 0, 1]).max() > 1e-6:
        raise ValueError(f"{what}: the last row of every pose must be [0, 0, 0, 1]")
    R = P[:, :3, :3]
    ortho = np.abs(np.einsum("tji,tjk->tik", R, R) - np.eye(3)).max(axis=(1, 2))
    bad = (ortho > 1e-4) | (np.linalg.det(R) < 0)
    if bad.any():
        raise ValueError(f"{what}: rotation is not orthonormal with det +1 at steps {np.flatnonzero(bad)[:5].tolist()}")
    return P


def check_targets(targets: Any, arms: tuple[str, ...]) -> np.ndarray:
    """Targets as a (T, arms, 4, 4) array.

    Accepts a mapping arm -> (T, 4, 4), a sequence of (T, 4, 4) arrays matching ``arms``, or
    for one arm a single (T, 4, 4) array.
    """
    if isinstance(targets, Mapping):
        missing = [a for a in arms if a not in targets]
        if missing:
            raise ValueError(f"targets has no entry for arms {missing}")
        seq = [targets[a] for a in arms]
    elif isinstance(targets, np.ndarray) and targets.ndim == 3:
        if len(arms) != 1:
            raise ValueError(f"a single (T, 4, 4) target array needs one arm, planning for {arms}")
        seq = [targets]
    elif isinstance(targets, (Sequence, np.ndarray)):
        seq = list(targets)
        if len(seq) != len(arms):
            raise ValueError(f"targets has {len(seq)} entries, expected one per arm {arms}")
    else:
        raise ValueError(f"targets must be a mapping arm -> (T, 4, 4) or a sequence; got {type(targets).__name__}")
    arrs = [check_poses(p, f"targets[{a!r}]") for a, p in zip(arms, seq)]
    Ts = {len(p) for p in arrs}
    if len(Ts) != 1:
        raise ValueError(f"targets of the arms have different lengths {[len(p) for p in arrs]}")
    return np.stack(arrs, axis=1)


def check_joints(q: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    """A finite float array of exactly ``shape``."""
    a = np.asarray(q, dtype=float)
    if a.shape != shape:
        raise ValueError(f"{what} must have shape {shape}, got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{what} contains NaN or infinite values")
    return a


def check_positive(x: Any, what: str, allow_zero: bool = True) -> float:
    """A finite non-negative (or positive) float."""
    v = float(x)
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ValueError(f"{what} must be a finite {'non-negative' if allow_zero else 'positive'} number, got {x!r}")
    return v
