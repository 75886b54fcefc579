"""Control modes: actions in [-1, 1] to joint targets, and the velocity-limited servo setpoints.

The policy sends targets at the control rate (10 Hz by default). Between two actions the
servo setpoint of every joint moves toward its target no faster than the joint's velocity limit
(docs/robot.md); the position servos get the setpoint's velocity as feed-forward.
"""

from __future__ import annotations

import mujoco
import numpy as np

from lfd_env import robot
from lfd_env.physics import Physics

CONTROL_MODES = ("pd_joint_pos", "pd_joint_delta_pos", "pd_ee_delta_pose")
JOINT_DELTA_MAX = 0.1  # rad per control step in pd_joint_delta_pos
EE_DELTA_POS_MAX = 0.02  # m per control step in pd_ee_delta_pose
EE_DELTA_ROT_MAX = 0.1  # rad per control step in pd_ee_delta_pose
_DLS_DAMPING = 0.05  # damped least squares for pd_ee_delta_pose


def joint_ranges(model: mujoco.MjModel) -> np.ndarray:
    """(16, 2) ranges of the action vector's joints: arm joints (continuous: +-2 pi), gripper gaps."""
    out = []
    for arm in robot.ARMS:
        for name in robot.arm_joint_names(arm):
            j = model.joint(name)
            out.append(j.range.copy() if model.jnt_limited[j.id] else np.array(robot.CONTINUOUS_RANGE))
        out.append(np.array(robot.GRIPPER_GAP_RANGE))
    return np.array(out, dtype=float)


def velocity_limits() -> np.ndarray:
    """(16,) speed limits of the action vector's entries (rad/s; gripper gap m/s)."""
    arm = list(robot.ARM_VELOCITY_LIMITS) + [robot.GRIPPER_GAP_SPEED]
    return np.array(arm + arm)


def action_dim(mode: str) -> int:
    """Length of the action vector in a control mode."""
    return 14 if mode == "pd_ee_delta_pose" else 16


class Controller:
    """Turns actions into joint targets and drives the servos toward them."""

    def __init__(self, physics: Physics, mode: str) -> None:
        if mode not in CONTROL_MODES:
            raise ValueError(f"unknown control_mode {mode!r}; supported: {CONTROL_MODES}")
        self.physics = physics
        self.mode = mode
        m = physics.model
        self.ranges = joint_ranges(m)
        self.vmax = velocity_limits()
        names = robot.robot_joint_names()
        self.qadr = np.array([physics.joint_qadr[n] for n in names])
        self.arm_idx = {arm: np.arange(8 * k, 8 * k + 7) for k, arm in enumerate(robot.ARMS)}
        self.grip_idx = {arm: 8 * k + 7 for k, arm in enumerate(robot.ARMS)}
        act = physics.actuator
        self.arm_act = np.array([act[n] for arm in robot.ARMS for n in robot.arm_joint_names(arm)])
        self.finger_act = {arm: [act[n] for n in robot.finger_joint_names(arm)] for arm in robot.ARMS}
        self.ff_gain = m.actuator_biasprm[self.arm_act, 2] / -m.actuator_gainprm[self.arm_act, 0]  # kv/kp
        self._arm_cols = np.concatenate([self.arm_idx[a] for a in robot.ARMS])  # action entries of arm joints
        self._finger_acts = np.array([i for a in robot.ARMS for i in self.finger_act[a]])
        self._finger_gaps = np.array([self.grip_idx[a] for a in robot.ARMS for _ in self.finger_act[a]])
        self._step_dt, self._step_max = None, None
        self.target = np.zeros(16)
        self.setpoint = np.zeros(16)
        self.setpoint_vel = np.zeros(16)
        self._jac = np.zeros((6, m.nv))

    # ---- actions -> targets -----------------------------------------------------------------
    def unnormalise(self, a: np.ndarray) -> np.ndarray:
        """Map [-1, 1]^16 linearly onto the joint ranges."""
        lo, hi = self.ranges[:, 0], self.ranges[:, 1]
        return lo + 0.5 * (np.asarray(a) + 1.0) * (hi - lo)

    def normalise(self, q: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`unnormalise` (joint values to actions), clipped to [-1, 1]."""
        lo, hi = self.ranges[:, 0], self.ranges[:, 1]
        return np.clip(2.0 * (np.asarray(q) - lo) / (hi - lo) - 1.0, -1.0, 1.0)

    def set_action(self, action: np.ndarray) -> None:
        """Set the joint targets from an action of the current mode (already clipped to [-1, 1])."""
        if self.mode == "pd_joint_pos":
            target = self.unnormalise(action)
        elif self.mode == "pd_joint_delta_pos":
            target = self.target.copy()
            for arm in robot.ARMS:
                i = self.arm_idx[arm]
                target[i] += JOINT_DELTA_MAX * action[i]
                g = self.grip_idx[arm]  # gripper stays absolute: [-1, 1] -> closed..open
                target[g] = self.unnormalise(action)[g]
        else:
            target = self.target.copy()
            for k, arm in enumerate(robot.ARMS):
                a = action[7 * k:7 * k + 7]
                i = self.arm_idx[arm]
                target[i] = self._ee_step(arm, target[i], a[:3] * EE_DELTA_POS_MAX, a[3:6] * EE_DELTA_ROT_MAX)
                g = self.grip_idx[arm]
                lo, hi = self.ranges[g]
                target[g] = lo + 0.5 * (a[6] + 1.0) * (hi - lo)
        self.target = np.clip(target, self.ranges[:, 0], self.ranges[:, 1])

    def _ee_step(self, arm: str, q_arm: np.ndarray, dpos: np.ndarray, drot: np.ndarray) -> np.ndarray:
        """Damped least-squares joint step for a tool-frame twist expressed in the base frame."""
        ph = self.physics
        m, d = ph.model, ph.data
        jp, jr = self._jac[:3], self._jac[3:]
        mujoco.mj_jacSite(m, d, jp, jr, ph.tool_site[arm])
        cols = [ph.joint_vadr[n] for n in robot.arm_joint_names(arm)]
        Rb = ph.base_inv()[:3, :3]
        J = np.vstack([Rb @ jp[:, cols], Rb @ jr[:, cols]])
        twist = np.concatenate([dpos, drot])
        dq = J.T @ np.linalg.solve(J @ J.T + _DLS_DAMPING ** 2 * np.eye(6), twist)
        return q_arm + dq

    # ---- servos ---------------------------------------------------------------------------
    def sync_to_robot(self) -> None:
        """Make target and setpoint equal to the robot's current joints (after a reset)."""
        q = self.measured()
        self.target = q.copy()
        self.setpoint = q.copy()
        self.setpoint_vel[:] = 0.0
        self.apply()

    def measured(self) -> np.ndarray:
        """The robot's 16 joints as in the observation (gripper: gap between pads)."""
        ph = self.physics
        q = ph.data.qpos[self.qadr].copy()
        for arm in robot.ARMS:
            q[self.grip_idx[arm]] = ph.gripper_gap(arm)
        return q

    def advance(self, dt: float) -> None:
        """Move the setpoints toward the targets for one physics step and write the servo controls."""
        if dt != self._step_dt:
            self._step_dt, self._step_max = dt, self.vmax * dt
        lim = self._step_max
        step = np.minimum(np.maximum(self.target - self.setpoint, -lim), lim)  # np.clip, without its overhead
        self.setpoint += step
        self.setpoint_vel = step / dt
        self.apply()

    def apply(self) -> None:
        """Write setpoints (with velocity feed-forward) to the actuators; each finger gets half the gap."""
        ctrl = self.physics.data.ctrl
        arm_i = self._arm_cols
        ctrl[self.arm_act] = self.setpoint[arm_i] + self.ff_gain * self.setpoint_vel[arm_i]
        ctrl[self._finger_acts] = 0.5 * self.setpoint[self._finger_gaps]
