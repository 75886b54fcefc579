"""Closed-loop Cartesian servoing through the env's own ``pd_ee_delta_pose`` mode (test helper)."""

import numpy as np
from scipy.spatial.transform import Rotation

from lfd_env import robot
from lfd_env.control import EE_DELTA_POS_MAX, EE_DELTA_ROT_MAX


def down_pose(p, yaw=0.0):
    """Tool pose pointing straight down with the pads opening along ``yaw`` (base frame)."""
    T = np.eye(4)
    x = np.array([0.0, 0.0, -1.0])
    y = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    T[:3, :3] = np.stack([x, y, np.cross(x, y)], axis=1)
    T[:3, 3] = p
    return T


def servo_to(env, arm, target, gap, steps=40, tol=0.003):
    """Drive ``arm``'s tool frame to ``target`` (4x4, base frame) with gripper gap ``gap`` (m).

    ``env`` must be in ``pd_ee_delta_pose``; the other arm holds still with its gripper unchanged.
    Returns the last info.
    """
    assert env.control_mode == "pd_ee_delta_pose"
    info = {}
    for _ in range(steps):
        a = np.zeros(14)
        for k, a_name in enumerate(robot.ARMS):
            g = env.controller.target[env.controller.grip_idx[a_name]]
            a[7 * k + 6] = 2 * g / robot.GRIPPER_GAP_RANGE[1] - 1
        k = robot.ARMS.index(arm)
        T = env.physics.tool_pose(arm)
        dp = target[:3, 3] - T[:3, 3]
        dr = Rotation.from_matrix(target[:3, :3] @ T[:3, :3].T).as_rotvec()
        a[7 * k:7 * k + 3] = np.clip(dp / EE_DELTA_POS_MAX, -1, 1)
        a[7 * k + 3:7 * k + 6] = np.clip(dr / EE_DELTA_ROT_MAX, -1, 1)
        a[7 * k + 6] = 2 * gap / robot.GRIPPER_GAP_RANGE[1] - 1
        info = env.step(a)[4]
        if np.linalg.norm(dp) < tol and np.linalg.norm(dr) < 0.02 and abs(env.physics.gripper_gap(arm) - gap) < 0.005:
            break
    return info
