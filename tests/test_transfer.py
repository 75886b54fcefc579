"""Tests of policies.transfer: warping gripper pose trajectories (equations 3-6)."""

from __future__ import annotations

import numpy as np
import pytest

from policies.registration import AffineWarp, tps_fit
from policies.transfer import nearest_rotation, warp_points, warp_poses


def _random_rotations(rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )


def _poses(rng: np.random.Generator, n: int) -> np.ndarray:
    t = np.tile(np.eye(4), (n, 1, 1))
    t[:, :3, :3] = _random_rotations(rng, n)
    t[:, :3, 3] = rng.uniform(-0.5, 0.5, (n, 3)) + [0.6, 0.0, 0.9]
    return t


def test_rigid_warp_left_multiplies_poses() -> None:
    rng = np.random.default_rng(0)
    tf = np.eye(4)
    tf[:3, :3] = _random_rotations(rng, 1)[0]
    tf[:3, 3] = [0.1, -0.2, 0.05]
    poses = _poses(rng, 30)
    expected = tf @ poses
    assert np.allclose(warp_poses(AffineWarp.from_homogeneous(tf), poses), expected, atol=1e-12)
    # a thin-plate spline fitted to a rigid motion is that motion: same result (equation 6)
    x = rng.uniform(-1, 1, (40, 3))
    f = tps_fit(x, x @ tf[:3, :3].T + tf[:3, 3], 0.1, 0.0)
    assert np.allclose(warp_poses(f, poses), expected, atol=1e-9)


def test_nonrigid_warp_gives_rotations_and_follows_f() -> None:
    rng = np.random.default_rng(1)
    x = rng.uniform(-1, 1, (40, 3))
    f = tps_fit(x, x + 0.2 * np.sin(2 * x[:, [1, 2, 0]]) * [1.0, 1.5, 0.5], 0.01, 1e-3)
    poses = _poses(rng, 25)
    out = warp_poses(f, poses)
    r = out[:, :3, :3]
    assert np.allclose(r @ r.transpose(0, 2, 1), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(r), 1.0, atol=1e-12)
    assert np.allclose(out[:, :3, 3], f(poses[:, :3, 3]))
    assert np.allclose(out[:, 3], [0, 0, 0, 1])
    # orth(J R) is the rotation nearest to J R
    jr = f.jacobian(poses[:, :3, 3]) @ poses[:, :3, :3]
    for k in range(5):
        other = _random_rotations(rng, 200)
        assert np.linalg.norm(r[k] - jr[k]) <= np.min(np.linalg.norm(other - jr[k], axis=(1, 2))) + 1e-12


def test_both_arms_and_any_leading_shape() -> None:
    rng = np.random.default_rng(2)
    f = AffineWarp(np.diag([1.2, 0.9, 1.0]), np.array([0.0, 0.1, 0.0]))
    poses = _poses(rng, 20).reshape(10, 2, 4, 4)
    out = warp_poses(f, poses)
    assert out.shape == (10, 2, 4, 4)
    assert np.allclose(out.reshape(20, 4, 4), warp_poses(f, poses.reshape(20, 4, 4)))
    assert np.allclose(warp_points(f, poses[..., :3, 3]), out[..., :3, 3])


def test_nearest_rotation_fixes_reflections() -> None:
    rng = np.random.default_rng(3)
    rots = _random_rotations(rng, 10)
    assert np.allclose(nearest_rotation(rots), rots, atol=1e-12)
    flipped = rots @ np.diag([1.0, 1.0, -1.0])
    out = nearest_rotation(flipped)
    assert np.allclose(np.linalg.det(out), 1.0)
    assert np.allclose(nearest_rotation(3.0 * rots), rots, atol=1e-12)


@pytest.mark.parametrize(
    ("poses", "match"),
    [
        (np.zeros((5, 3, 4)), "shape"),
        (np.zeros((0, 4, 4)), "empty"),
        (np.full((2, 4, 4), np.nan), "NaN"),
        (np.zeros((2, 4, 4)), "last row"),
    ],
)
def test_bad_poses_raise(poses: np.ndarray, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        warp_poses(AffineWarp(np.eye(3), np.zeros(3)), poses)


def test_bad_matrices_raise() -> None:
    with pytest.raises(ValueError, match="3, 3"):
        nearest_rotation(np.eye(4))
