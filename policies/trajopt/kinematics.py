"""Forward kinematics and Jacobians of the PR2's arms on a private ``MjData``.

The planner never touches the caller's simulation: it copies the full joint configuration
(torso height, head, grippers, the arm it does not plan for) into its own ``MjData`` and only
writes the joints of the arms it plans for.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from lfd_env import robot
from lfd_env.scene import RobotPose

BASE_BODY = "base_link"


def default_qpos(model: mujoco.MjModel) -> np.ndarray:
    """A full ``qpos`` for planning when the caller gives none.

    The model's ``home`` keyframe if it has one, else ``qpos0`` with the scene's default robot
    pose (:class:`lfd_env.scene.RobotPose`: torso, head, both arms, open grippers).
    """
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    if key >= 0:
        return model.key_qpos[key].copy()
    q = model.qpos0.copy()
    pose = RobotPose()
    fixed = {"torso_lift_joint": pose.torso, "head_pan_joint": pose.head_pan,
             "head_tilt_joint": pose.head_tilt}
    for arm, values in (("left", pose.left_arm), ("right", pose.right_arm)):
        fixed.update(zip(robot.arm_joint_names(arm), values))
        for name in robot.finger_joint_names(arm):
            fixed[name] = pose.gripper_gap / 2
    for name, value in fixed.items():
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j >= 0:
            q[model.jnt_qposadr[j]] = value
    return q


class Kinematics:
    """Tool-frame poses and Jacobians of the planned arms, in the robot base frame.

    Args:
        model: the scene's compiled model.
        arms: the arms whose joints are planned, in the order of the joint vector.
        qpos: full configuration for everything else (``model.nq``); default :func:`default_qpos`.
    """

    def __init__(self, model: mujoco.MjModel, arms: Sequence[str], qpos: np.ndarray | None = None) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.arms = tuple(arms)
        self.data.qpos[:] = default_qpos(model) if qpos is None else qpos
        names = [n for a in self.arms for n in robot.arm_joint_names(a)]
        jids = [model.joint(n).id for n in names]
        self.joint_names = names
        self.qadr = np.array([model.jnt_qposadr[j] for j in jids])
        self.vadr = np.array([model.jnt_dofadr[j] for j in jids])
        limited = np.array([bool(model.jnt_limited[j]) for j in jids])
        rng = np.array([model.jnt_range[j] for j in jids])
        self.continuous = ~limited
        self.lower = np.where(limited, rng[:, 0], -np.inf)
        self.upper = np.where(limited, rng[:, 1], np.inf)
        self.site_ids = [model.site(robot.tool_site_name(a)).id for a in self.arms]
        self.n = len(names)
        self._q0 = self.data.qpos[self.qadr].copy()
        mujoco.mj_kinematics(model, self.data)
        b = model.body(BASE_BODY).id
        self.base_rot = self.data.xmat[b].reshape(3, 3).copy()
        self.base_pos = self.data.xpos[b].copy()
        self._jp = np.zeros((3, model.nv))
        self._jr = np.zeros((3, model.nv))

    @property
    def nominal_q(self) -> np.ndarray:
        """The planned joints' values in the configuration given at construction."""
        return self._q0.copy()

    def set_q(self, q: np.ndarray, jacobians: bool = False) -> None:
        """Set the planned joints and update positions (and what Jacobians need if asked)."""
        self.data.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, self.data)
        if jacobians:
            mujoco.mj_comPos(self.model, self.data)

    def tool_pose(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) and rotation (3, 3) of the ``k``-th planned arm's tool frame, base frame."""
        s = self.site_ids[k]
        p = self.base_rot.T @ (self.data.site_xpos[s] - self.base_pos)
        R = self.base_rot.T @ self.data.site_xmat[s].reshape(3, 3)
        return p, R

    def tool_jacobian(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Translational and angular Jacobians (3, n) of the ``k``-th tool frame, base frame.

        Requires :meth:`set_q` with ``jacobians=True``.
        """
        mujoco.mj_jacSite(self.model, self.data, self._jp, self._jr, self.site_ids[k])
        return self.base_rot.T @ self._jp[:, self.vadr], self.base_rot.T @ self._jr[:, self.vadr]

    def point_jacobian(self, point: np.ndarray, body: int) -> np.ndarray:
        """Translational Jacobian (3, n), world frame, of a world point fixed to ``body``."""
        mujoco.mj_jac(self.model, self.data, self._jp, None, point, body)
        return self._jp[:, self.vadr].copy()

    def fk(self, q: np.ndarray, k: int) -> np.ndarray:
        """4x4 base-frame tool pose of the ``k``-th planned arm at joint values ``q`` (n,)."""
        self.set_q(q)
        p, R = self.tool_pose(k)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, p
        return T
