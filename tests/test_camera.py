"""The head camera's point cloud lies on the rope and covers its visible part."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from lfd_env.camera import CameraParams


def _segment_distance(points, verts):
    """Distance of each point to the rope's centreline polyline."""
    a, b = verts[:-1], verts[1:]
    ab = b - a
    t = np.einsum("pnk,nk->pn", points[:, None] - a[None], ab) / np.einsum("nk,nk->n", ab, ab)
    t = np.clip(t, 0, 1)
    closest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None] - closest, axis=2).min(axis=1)


@pytest.fixture(scope="module")
def env():
    e = gym.make("OverhandKnot-v0", obs_points=2048, obs_mode="state", disable_env_checker=True).unwrapped
    yield e
    e.close()


def test_points_lie_on_the_rope(env):
    obs, _ = env.reset(seed=3)
    verts = env.physics.rope_vertices()
    d = _segment_distance(obs["points"].astype(float), verts)
    assert d.max() < 1.5 * env.physics.rope_radius, d.max()


def test_points_cover_the_visible_rope(env):
    obs, info = env.reset(seed=4)
    assert info["visible_points"] > 2048
    verts = env.physics.rope_vertices()
    pts = env.camera.object_points(env.data, env.selector, env.physics.base_inv())
    # A vertex is visible if the camera's ray to its top is not blocked (the rope lies on the table).
    visible = _visible_vertices(env)
    assert visible.sum() > 0.9 * len(verts)
    for v in verts[visible]:
        assert np.linalg.norm(pts - v, axis=1).min() < 0.02


def _visible_vertices(env):
    m, d = env.model, env.data
    cam = env.camera.cam_id
    depth, _ = env.camera.render_depth_and_segmentation(d)
    W, H = env.camera.params.width, env.camera.params.height
    R = d.cam_xmat[cam].reshape(3, 3)
    out = []
    for v in env.physics.rope_vertices("world"):
        top = v + np.array([0, 0, env.physics.rope_radius])
        c = R.T @ (top - d.cam_xpos[cam])
        z = -c[2]
        f = env.camera._f
        u, w = int(c[0] / z * f + W / 2), int(-c[1] / z * f + H / 2)
        out.append(0 <= u < W and 0 <= w < H and depth[w, u] > z - 0.02)
    return np.array(out)


def test_depth_noise_is_seeded_and_off_by_default():
    e1 = gym.make("OverhandKnot-v0", obs_points=256, camera=CameraParams(depth_noise=0.002),
                  disable_env_checker=True).unwrapped
    a = e1.reset(seed=0)[0]["points"]
    b = e1.reset(seed=0)[0]["points"]
    assert np.array_equal(a, b)
    e2 = gym.make("OverhandKnot-v0", obs_points=256, disable_env_checker=True).unwrapped
    assert e2.camera.params.depth_noise == 0.0
    c = e2.reset(seed=0)[0]["points"]
    assert not np.array_equal(a, c)
    e1.close(), e2.close()
