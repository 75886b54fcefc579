"""Moving the rope rigidly on the table in a live env (test helper)."""

import mujoco
import numpy as np


def move_rope_rigidly(env, degrees: float, shift) -> tuple[np.ndarray, np.ndarray]:
    """Turn the rope ``degrees`` about the vertical through its centroid, shift it by ``shift``
    (world, m) and let it settle; returns (R, centroid in the world frame)."""
    th = np.deg2rad(degrees)
    R = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
    r = env.physics.rope_vertices("world")
    c = r.mean(axis=0)
    env.physics.set_rope_vertices((r - c) @ R.T + c + np.asarray(shift, dtype=float))
    mujoco.mj_forward(env.model, env.data)
    env._settle(0.3)
    return R, c
