"""The warp protocol (anything that maps points and has a Jacobian) and an affine warp."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from policies.registration._checks import as_cloud


@runtime_checkable
class Warp(Protocol):
    """A smooth map R^3 -> R^3, as used by trajectory transfer.

    Implementations: :class:`policies.registration.ThinPlateSpline`, :class:`AffineWarp`.
    """

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """Map ``(n, 3)`` points to ``(n, 3)`` points."""
        ...

    def jacobian(self, points: np.ndarray) -> np.ndarray:
        """Jacobians ``(n, 3, 3)``, ``J[k, i, j] = d f_i / d x_j`` at ``points[k]``."""
        ...


class AffineWarp:
    """The affine map ``f(x) = M x + t`` (column-vector convention).

    Attributes:
        matrix: ``(3, 3)`` linear part ``M`` (also the Jacobian everywhere).
        translation: ``(3,)`` translation ``t``.
    """

    def __init__(self, matrix: np.ndarray, translation: np.ndarray) -> None:
        """Args:
            matrix: ``(3, 3)`` linear part.
            translation: ``(3,)`` translation.

        Raises:
            ValueError: on wrong shapes or non-finite values.
        """
        m = np.asarray(matrix, dtype=np.float64)
        t = np.asarray(translation, dtype=np.float64)
        if m.shape != (3, 3) or t.shape != (3,):
            raise ValueError(f"AffineWarp needs a (3, 3) matrix and a (3,) translation, got {m.shape}, {t.shape}")
        if not (np.all(np.isfinite(m)) and np.all(np.isfinite(t))):
            raise ValueError("AffineWarp matrix and translation must be finite")
        self.matrix = m
        self.translation = t

    @classmethod
    def from_homogeneous(cls, transform: np.ndarray) -> "AffineWarp":
        """Build from a ``(4, 4)`` homogeneous transform."""
        tf = np.asarray(transform, dtype=np.float64)
        if tf.shape != (4, 4):
            raise ValueError(f"expected a (4, 4) transform, got {tf.shape}")
        return cls(tf[:3, :3], tf[:3, 3])

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """Map ``(n, 3)`` points."""
        p = as_cloud(points, "points")
        return p @ self.matrix.T + self.translation

    def jacobian(self, points: np.ndarray) -> np.ndarray:
        """``(n, 3, 3)`` copies of the linear part."""
        p = as_cloud(points, "points")
        return np.broadcast_to(self.matrix, (p.shape[0], 3, 3)).copy()

    @property
    def bending_energy(self) -> float:
        """Always 0: affine maps do not bend."""
        return 0.0
