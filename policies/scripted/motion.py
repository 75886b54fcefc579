"""Cartesian keyframes of both grippers to joint targets at the control rate.

A scripted segment is a list of :class:`Keyframe` s. Keyframe poses are solved with the
trajectory optimiser's collision-aware IK (:func:`policies.trajopt.solve_ik`); between two
keyframes the tool frame moves in a straight line (slerp for orientation) with smooth timing,
tracked by damped least-squares steps warm-started from the joint-space interpolation of the
two keyframe solutions, so the arm stays on the same IK branch.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from lfd_env import robot
from policies.trajopt import solve_ik

_DLS_DAMPING = 1e-3
_DLS_ITERS = 8
_IK_TOL = 0.01  # m, worst keyframe position error accepted
_IK_RETRY_RESTARTS = 12  # random restarts of a keyframe IK that missed at first
_TRACK_TOL = 0.005  # m, a guarded path-step refinement may end no farther than this off, unless no worse
_LOCAL_IK_ITERS = 60  # damped least-squares steps of a local keyframe IK (plan_segment's local_ik)
_LOCAL_IK_TOL = (0.001, 0.01)  # m, rad: a local keyframe IK solution is kept within these


@dataclass
class Keyframe:
    """Where both grippers should be at the end of a move.

    Attributes:
        poses: arm -> 4x4 tool pose in the base frame; an arm left out holds its previous pose.
        gaps: arm -> gripper gap command (m); left out: unchanged.
        duration: seconds to get there from the previous keyframe.
        d_safe: clearance from the table and props for the keyframe IK (m); 0 for grasps.
    """

    poses: dict[str, np.ndarray]
    gaps: dict[str, float]
    duration: float
    d_safe: float = 0.01


@dataclass
class SegmentPlan:
    """A planned segment at the control rate.

    Attributes:
        joints: (T, 16) joint targets in the action's order (grippers: gap command).
        poses: (T, 2, 4, 4) commanded tool poses [left, right] in the base frame.
        gaps: (T, 2) gripper gap commands [left, right] (m).
        ik_errors: per keyframe, the worst position error of its IK (m).
    """

    joints: np.ndarray
    poses: np.ndarray
    gaps: np.ndarray
    ik_errors: list[float]


class ArmKinematics:
    """FK, Jacobians and DLS IK of the arms on a private ``MjData``."""

    def __init__(self, model: mujoco.MjModel, qpos: np.ndarray) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.data.qpos[:] = qpos
        self.qadr = {a: np.array([model.joint(n).qposadr[0] for n in robot.arm_joint_names(a)]) for a in robot.ARMS}
        self.vadr = {a: np.array([model.joint(n).dofadr[0] for n in robot.arm_joint_names(a)]) for a in robot.ARMS}
        self.site = {a: model.site(robot.tool_site_name(a)).id for a in robot.ARMS}
        self.lo = {a: np.array([model.joint(n).range[0] if model.jnt_limited[model.joint(n).id] else -np.inf
                                for n in robot.arm_joint_names(a)]) for a in robot.ARMS}
        self.hi = {a: np.array([model.joint(n).range[1] if model.jnt_limited[model.joint(n).id] else np.inf
                                for n in robot.arm_joint_names(a)]) for a in robot.ARMS}
        mujoco.mj_kinematics(model, self.data)
        b = model.body("base_link").id
        self.Rb = self.data.xmat[b].reshape(3, 3).copy()
        self.pb = self.data.xpos[b].copy()
        self._jp = np.zeros((3, model.nv))
        self._jr = np.zeros((3, model.nv))

    def fk(self, arm: str, q: np.ndarray) -> np.ndarray:
        """Tool pose (4x4, base frame) of ``arm`` at joints ``q``."""
        self.data.qpos[self.qadr[arm]] = q
        mujoco.mj_kinematics(self.model, self.data)
        T = np.eye(4)
        s = self.site[arm]
        T[:3, :3] = self.Rb.T @ self.data.site_xmat[s].reshape(3, 3)
        T[:3, 3] = self.Rb.T @ (self.data.site_xpos[s] - self.pb)
        return T

    def dls(self, arm: str, q: np.ndarray, target: np.ndarray, iters: int = _DLS_ITERS) -> np.ndarray:
        """A few damped least-squares steps of ``arm`` from ``q`` toward ``target``."""
        q = q.copy()
        for _ in range(iters):
            T = self.fk(arm, q)
            ep = target[:3, 3] - T[:3, 3]
            er = Rotation.from_matrix(target[:3, :3] @ T[:3, :3].T).as_rotvec()
            if np.linalg.norm(ep) < 1e-4 and np.linalg.norm(er) < 1e-3:
                break
            mujoco.mj_comPos(self.model, self.data)
            mujoco.mj_jacSite(self.model, self.data, self._jp, self._jr, self.site[arm])
            J = np.vstack([self.Rb.T @ self._jp[:, self.vadr[arm]], self.Rb.T @ self._jr[:, self.vadr[arm]]])
            e = np.concatenate([ep, er])
            dq = J.T @ np.linalg.solve(J @ J.T + _DLS_DAMPING * np.eye(6), e)
            q = np.clip(q + np.clip(dq, -0.3, 0.3), self.lo[arm], self.hi[arm])
        return q


def _interp_pose(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (1 - s) * a[:3, 3] + s * b[:3, 3]
    T[:3, :3] = Slerp([0, 1], Rotation.from_matrix([a[:3, :3], b[:3, :3]]))(s).as_matrix()
    return T


def plan_segment(model: mujoco.MjModel, qpos: np.ndarray, q_start: np.ndarray, gaps_start: dict[str, float],
                 keyframes: list[Keyframe], dt: float, guard_refine: bool = False,
                 joint_transit: float | None = None, local_ik: bool = False, ik_at_gap: bool = False) -> SegmentPlan:
    """Joint targets that move both grippers through ``keyframes`` at the control period ``dt``.

    Args:
        model: the scene's model.
        qpos: full configuration now (torso, head, fingers; arm joints are overwritten).
        q_start: (16,) joint targets now (action order).
        gaps_start: current gripper commands.
        keyframes: the moves.
        dt: control period (s).
        guard_refine: keep a path step's joint-space interpolation when its damped least-squares
            refinement ends farther from the step's target (see :func:`_guarded_refine`). Off by
            default: the shipped demonstrators were tuned on the unguarded paths.
        joint_transit: if given (rad), an arm whose gripper is open through a keyframe and whose
            keyframe joint goal differs from its current joints by more than this in some joint
            moves there in joint space only, without the
            refinement toward the straight Cartesian path: the two ends then lie on different
            inverse-kinematics branches, and the refinement follows one branch, then jumps to the
            other within one step (measured: 2.7 rad of the overhand's left arm in 0.1 s, the
            tool 10 cm up, on the approach from the ready pose). Off by default: the shipped
            demonstrations were recorded without it.
        local_ik: solve each keyframe first by damped least squares from the arm's current joints
            (:data:`_LOCAL_IK_ITERS` steps), keeping that solution when it meets the pose within
            :data:`_LOCAL_IK_TOL`, and fall back to the collision-aware IK otherwise. The
            collision-aware IK's restarts may land on another branch even between two keyframes a
            few centimetres apart; the path between them then flips the arm (measured on the shirt:
            2.5 rad of the right forearm's roll within 0.3 s while it carried the hem, the tool
            8 cm off the path, the cloth pulled out of the pinch). Off by default: the shipped
            demonstrations were recorded without it.
        ik_at_gap: solve each keyframe's collision-aware IK with the fingers at that keyframe's
            gripper gaps instead of at their opening in ``qpos``. A gripper opened wide in ``qpos``
            reaches 4.5 cm to each side, so a keyframe that brings nearly closed pads close to the
            table, level (the plate's rim), was refused for the open pads' collision. Off by
            default: the shipped demonstrations were recorded without it.

    Raises:
        ValueError: if a keyframe pose cannot be reached within 1 cm.
    """
    kin = ArmKinematics(model, qpos)
    idx = {a: np.arange(8 * k, 8 * k + 7) for k, a in enumerate(robot.ARMS)}
    q_cur = {a: q_start[idx[a]].copy() for a in robot.ARMS}
    pose_cur = {a: kin.fk(a, q_cur[a]) for a in robot.ARMS}
    gap_cur = dict(gaps_start)
    joints, poses, gaps, ik_errors = [], [], [], []
    for kf in keyframes:
        q_goal, pose_goal = dict(q_cur), dict(pose_cur)
        worst = 0.0
        for arm, pose in kf.poses.items():
            if local_ik:
                q_local = kin.dls(arm, q_cur[arm], pose, iters=_LOCAL_IK_ITERS)
                T = kin.fk(arm, q_local)
                rot = float(np.linalg.norm(Rotation.from_matrix(pose[:3, :3] @ T[:3, :3].T).as_rotvec()))
                pos = float(np.linalg.norm(pose[:3, 3] - T[:3, 3]))
                if pos <= _LOCAL_IK_TOL[0] and rot <= _LOCAL_IK_TOL[1]:
                    q_goal[arm], pose_goal[arm] = q_local, pose
                    worst = max(worst, pos)
                    continue
            full = kin.data.qpos.copy()
            for a in robot.ARMS:
                full[kin.qadr[a]] = q_cur[a]
                if ik_at_gap:
                    gap = kf.gaps.get(a, gap_cur[a])
                    for name in robot.finger_joint_names(a):
                        full[model.joint(name).qposadr[0]] = gap / 2
            res = solve_ik(model, pose, arm, init_q=q_cur[arm], qpos=full, d_safe=kf.d_safe, restarts=3)
            err = float(np.max(res.report.pos_err))
            if err > _IK_TOL:  # a harder pose: more random restarts
                res2 = solve_ik(model, pose, arm, init_q=q_cur[arm], qpos=full, d_safe=kf.d_safe,
                                restarts=_IK_RETRY_RESTARTS, seed=1)
                if float(np.max(res2.report.pos_err)) < err:
                    res, err = res2, float(np.max(res2.report.pos_err))
            worst = max(worst, err)
            if err > _IK_TOL:
                raise ValueError(f"keyframe pose of the {arm} arm unreachable (IK error {err:.3f} m, "
                                 f"status {res.report.status}) at {pose[:3, 3].round(3)}")
            q_goal[arm] = _unwrap_near(res.q, q_cur[arm], kin, arm)
            pose_goal[arm] = pose
        ik_errors.append(worst)
        n = max(1, int(round(kf.duration / dt)))
        g0, g1 = dict(gap_cur), {**gap_cur, **kf.gaps}
        transit = {a for a in kf.poses if joint_transit is not None
                   and min(g0[a], g1[a]) >= robot.GRIPPER_CLOSED_BELOW  # open: holds nothing
                   and float(np.max(np.abs(q_goal[a] - q_cur[a]))) > joint_transit}
        for i in range(1, n + 1):
            s = i / n
            s = s * s * (3 - 2 * s)
            row = np.zeros(16)
            prow = np.zeros((2, 4, 4))
            grow = np.zeros(2)
            for k, arm in enumerate(robot.ARMS):
                qi = (1 - s) * q_cur[arm] + s * q_goal[arm]
                if arm in kf.poses and arm not in transit:
                    target = _interp_pose(pose_cur[arm], pose_goal[arm], s)
                    qi = _guarded_refine(kin, arm, qi, target) if guard_refine else kin.dls(arm, qi, target)
                row[idx[arm]] = qi
                row[8 * k + 7] = g1[arm]
                prow[k] = kin.fk(arm, qi)
                grow[k] = g1[arm]
            joints.append(row)
            poses.append(prow)
            gaps.append(grow)
        for arm in robot.ARMS:
            q_cur[arm] = joints[-1][idx[arm]].copy()
            pose_cur[arm] = poses[-1][robot.ARMS.index(arm)].copy()
        gap_cur = g1
    return SegmentPlan(np.array(joints), np.array(poses), np.array(gaps), ik_errors)


def _guarded_refine(kin: ArmKinematics, arm: str, q: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``q`` refined toward ``target`` by :meth:`ArmKinematics.dls`, unless the refinement ends
    more than :data:`_TRACK_TOL` from the target's position and farther than ``q`` was (near a
    wrist singularity the steps chase an orientation and wander off: 9 cm in one measured case)."""
    refined = kin.dls(arm, q, target)
    err = float(np.linalg.norm(kin.fk(arm, refined)[:3, 3] - target[:3, 3]))
    if err > _TRACK_TOL and err > float(np.linalg.norm(kin.fk(arm, q)[:3, 3] - target[:3, 3])):
        return q
    return refined


def _unwrap_near(q: np.ndarray, ref: np.ndarray, kin: ArmKinematics, arm: str) -> np.ndarray:
    """Shift continuous joints by 2 pi so they are within pi of ``ref`` (the short way)."""
    q = q.copy()
    cont = ~np.isfinite(kin.lo[arm])
    q[cont] = ref[cont] + (q[cont] - ref[cont] + np.pi) % (2 * np.pi) - np.pi
    return q
