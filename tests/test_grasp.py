"""Grasp, lift and release the rope; a close over empty table is a miss."""

import gymnasium as gym
import numpy as np

from servo import down_pose, servo_to


def _rope_length(p):
    return np.linalg.norm(np.diff(p, axis=0), axis=1).sum()


def test_grasp_lift_release():
    env = gym.make("OverhandKnot-v0", control_mode="pd_ee_delta_pose", obs_points=64,
                   disable_env_checker=True).unwrapped
    env.reset(seed=0)
    rope = env.physics.rope_vertices()
    L0 = _rope_length(rope)
    end, nxt = rope[-1], rope[-3]  # the left end
    t = (end - nxt) / np.linalg.norm(end - nxt)
    p = end - 0.04 * t
    yaw = np.arctan2(t[1], t[0]) + np.pi / 2  # pads open across the rope
    servo_to(env, "left", down_pose(p + [0, 0, 0.12], yaw), gap=0.08, steps=80)
    servo_to(env, "left", down_pose(p + [0, 0, 0.005], yaw), gap=0.08, steps=30)
    servo_to(env, "left", down_pose(p + [0, 0, 0.005], yaw), gap=0.0, steps=1)
    held = env.grasper.held["left"]
    assert held is not None and held >= len(rope) - 6, held
    info = servo_to(env, "left", down_pose(p + [0, 0, 0.30], yaw), gap=0.0, steps=40)
    lifted = env.physics.rope_vertices()
    assert info["holding"]["left"] == held
    assert lifted[held, 2] > rope[held, 2] + 0.25
    assert _rope_length(lifted) / L0 - 1 < 0.03  # stretches less than 3 %
    servo_to(env, "left", down_pose(p + [0, 0, 0.30], yaw), gap=0.08, steps=1)
    assert env.grasper.held["left"] is None
    for _ in range(15):
        env.step(_hold(env))
    fallen = env.physics.rope_vertices()
    assert fallen[held, 2] < rope[held, 2] + 0.02  # back on the table
    env.close()


def _hold(env):
    """A pd_ee_delta_pose action that holds both arms and keeps the grippers as they are."""
    a = np.zeros(14)
    for k, arm in enumerate(("left", "right")):
        a[7 * k + 6] = 2 * env.controller.target[env.controller.grip_idx[arm]] / 0.09 - 1
    return a


def test_close_over_empty_table_is_a_miss():
    env = gym.make("OverhandKnot-v0", control_mode="pd_ee_delta_pose", obs_points=64,
                   disable_env_checker=True).unwrapped
    env.reset(seed=0)
    rope = env.physics.rope_vertices()
    grid = np.array([[x, y] for x in np.arange(0.45, 0.66, 0.02) for y in np.arange(-0.3, 0.31, 0.02)])
    clearance = np.linalg.norm(grid[:, None] - rope[None, :, :2], axis=2).min(axis=1)
    p = np.array([*grid[np.argmax(clearance)], rope[0, 2] + 0.005])
    assert clearance.max() > 0.08  # nothing there
    servo_to(env, "right", down_pose(p + [0, 0, 0.1]), gap=0.08, steps=80)
    servo_to(env, "right", down_pose(p), gap=0.08, steps=30)
    info = servo_to(env, "right", down_pose(p), gap=0.0, steps=1)
    assert info["grasp_events"]["right"] == "miss"
    assert info["holding"]["right"] is None
    env.close()
