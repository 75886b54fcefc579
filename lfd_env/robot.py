"""The PR2's joint layout, limits and named accessors (no policy logic).

The figures come from ``assets/pr2/pr2.xml``, which takes them from the PR2 datasheet; tests check
that the two agree.
"""

from __future__ import annotations

import numpy as np

ARMS = ("left", "right")
_PREFIX = {"left": "l", "right": "r"}
ARM_JOINTS = ("shoulder_pan", "shoulder_lift", "upper_arm_roll", "elbow_flex",
              "forearm_roll", "wrist_flex", "wrist_roll")
CONTINUOUS = ("forearm_roll", "wrist_roll")
#: Range used to map actions onto continuous joints (rad). They have no physical limit.
CONTINUOUS_RANGE = (-2 * np.pi, 2 * np.pi)
#: 60 % of the PR2 description's velocity limits (3.48, 3.47, 5.45, 5.5, 6, 5.13, 6) rad/s (docs/robot.md).
ARM_VELOCITY_LIMITS = 0.6 * np.array([3.48, 3.47, 5.45, 5.5, 6.0, 5.13, 6.0])  # rad/s
#: Gap between the finger pads (m); the model has one slide joint per pad, each moving gap/2.
GRIPPER_GAP_RANGE = (0.0, 0.09)  # m
GRIPPER_GAP_SPEED = 0.2  # m/s, our choice (the real gripper closes in about half a second)
#: A gripper commanded below this gap counts as "closed" (the paper's code: closed below 4 cm, docs/original_code.md).
GRIPPER_CLOSED_BELOW = 0.04  # m


def arm_joint_names(arm: str) -> list[str]:
    """MuJoCo joint names of one arm, shoulder to wrist (URDF names, e.g. ``r_shoulder_pan_joint``)."""
    return [f"{_PREFIX[_check_arm(arm)]}_{j}_joint" for j in ARM_JOINTS]


def finger_joint_names(arm: str) -> list[str]:
    """The two pad slide joints of one gripper."""
    p = _PREFIX[_check_arm(arm)]
    return [f"{p}_gripper_l_finger_joint", f"{p}_gripper_r_finger_joint"]


def gripper_index(arm: str) -> int:
    """Index of ``arm``'s gripper opening in an action or joint-target vector (16: per arm in
    :data:`ARMS` order, 7 joints then the gripper)."""
    return 8 * ARMS.index(_check_arm(arm)) + 7


def tool_site_name(arm: str) -> str:
    """Name of the tool-frame site of one arm (the frame trajectories are expressed in)."""
    return f"{_PREFIX[_check_arm(arm)]}_gripper_tool_frame"


def robot_joint_names() -> list[str]:
    """The 16 joints of the observation/action vector: [left arm 7, left gripper, right arm 7, right gripper].

    The gripper entry stands for the gap between its pads; its MuJoCo joint is the first pad.
    """
    out: list[str] = []
    for arm in ARMS:
        out += arm_joint_names(arm) + [finger_joint_names(arm)[0]]
    return out


def _check_arm(arm: str) -> str:
    if arm not in _PREFIX:
        raise ValueError(f"unknown arm {arm!r}; expected one of {ARMS}")
    return arm
