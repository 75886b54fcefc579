"""Named accessors on a compiled scene: the rope, the robot's joints and tool frames, state I/O.

Task and environment code reads like prose through these (``physics.rope_vertices()``,
``physics.tool_pose("left")``) instead of indexing MuJoCo arrays.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

from lfd_env import robot

if TYPE_CHECKING:
    from lfd_env.props.cloth import ClothProp
    from lfd_env.props.rope import RopeProp

STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION  # includes the rods' plastic state


class Physics:
    """A MuJoCo model and data with named accessors for lfd-env scenes.

    Args:
        model: the compiled scene.
        rope: the scene's rope prop, if it has one (its elements are found by its names), or its
            cloth: the ``rope_*`` accessors then read the cloth's vertices (a scene has one
            deformable object, :attr:`lfd_env.scene.SceneSpec.deformable`).
    """

    def __init__(self, model: mujoco.MjModel, rope: RopeProp | ClothProp | None = None) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        m = model
        self.rope_flex = -1 if rope is None else mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_FLEX, rope.flex_name)
        if rope is not None and self.rope_flex < 0:
            raise ValueError(f"the model has no flex {rope.flex_name!r} (was the rope prop attached?)")
        #: The rope's perturbation handles: (constraint id, mocap id) each.
        self.rope_handles: list[tuple[int, int]] = []
        if self.rope_flex >= 0:
            self.rope_handles = [(m.equality(n).id, int(m.body(n).mocapid[0])) for n in rope.handle_names]
            adr, num = m.flex_vertadr[self.rope_flex], m.flex_vertnum[self.rope_flex]
            self.rope_bodies = m.flex_vertbodyid[adr:adr + num].copy()
            # Each vertex body has three slide joints (x, y, z) at its compile position.
            self._rope_qadr = np.array([m.jnt_qposadr[m.body_jntadr[b]] for b in self.rope_bodies])
            self._rope_vadr = np.array([m.jnt_dofadr[m.body_jntadr[b]] for b in self.rope_bodies])
            self._rope_body0 = m.body_pos[self.rope_bodies].copy()
            self.rope_radius = float(m.flex_radius[self.rope_flex])
        else:
            self.rope_bodies = np.zeros(0, dtype=int)
        self.joint_qadr = {}
        self.joint_vadr = {}
        for name in self.all_robot_joints():
            j = m.joint(name)
            self.joint_qadr[name] = int(j.qposadr[0])
            self.joint_vadr[name] = int(j.dofadr[0])
        self.actuator = {m.actuator(i).name: i for i in range(m.nu)}
        self.tool_site = {a: m.site(robot.tool_site_name(a)).id for a in robot.ARMS}
        self.base_body = m.body("base_link").id

    # ---- robot ---------------------------------------------------------------------------
    @staticmethod
    def all_robot_joints() -> list[str]:
        """Every joint the robot has, including torso and head."""
        out = ["torso_lift_joint", "head_pan_joint", "head_tilt_joint"]
        for arm in robot.ARMS:
            out += robot.arm_joint_names(arm) + robot.finger_joint_names(arm)
        return out

    def qpos_of(self, names: list[str]) -> np.ndarray:
        """Joint positions of the named joints."""
        return self.data.qpos[[self.joint_qadr[n] for n in names]].copy()

    def arm_qpos(self, arm: str) -> np.ndarray:
        """The 7 joint positions of one arm (rad)."""
        return self.qpos_of(robot.arm_joint_names(arm))

    def gripper_gap(self, arm: str) -> float:
        """Current gap between the pads of one gripper (m)."""
        return float(self.qpos_of(robot.finger_joint_names(arm)).sum())

    def tool_pose(self, arm: str) -> np.ndarray:
        """The 4x4 pose of an arm's tool frame in the robot base frame."""
        return self.base_inv() @ self._site_pose(self.tool_site[arm])

    def tool_poses_at(self, joints16: np.ndarray) -> np.ndarray:
        """Tool frames (2, 4, 4) [left, right] in the base frame if the arms were at ``joints16``.

        ``joints16`` is in the action's order; the current torso and head are used. The
        simulation is not touched (a scratch ``MjData``).
        """
        if not hasattr(self, "_scratch"):
            self._scratch = mujoco.MjData(self.model)
        d = self._scratch
        d.qpos[:] = self.data.qpos
        for k, arm in enumerate(robot.ARMS):
            for i, n in enumerate(robot.arm_joint_names(arm)):
                d.qpos[self.joint_qadr[n]] = joints16[8 * k + i]
        mujoco.mj_kinematics(self.model, d)
        out = np.empty((2, 4, 4))
        Ti = self.base_inv()
        for k, arm in enumerate(robot.ARMS):
            T = np.eye(4)
            T[:3, :3] = d.site_xmat[self.tool_site[arm]].reshape(3, 3)
            T[:3, 3] = d.site_xpos[self.tool_site[arm]]
            out[k] = Ti @ T
        return out

    def _site_pose(self, site: int) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = self.data.site_xmat[site].reshape(3, 3)
        T[:3, 3] = self.data.site_xpos[site]
        return T

    def base_pose(self) -> np.ndarray:
        """World pose of the robot's base_link."""
        T = np.eye(4)
        T[:3, :3] = self.data.xmat[self.base_body].reshape(3, 3)
        T[:3, 3] = self.data.xpos[self.base_body]
        return T

    def base_inv(self) -> np.ndarray:
        """Inverse of :meth:`base_pose` (world -> base)."""
        T = self.base_pose()
        Ti = np.eye(4)
        Ti[:3, :3] = T[:3, :3].T
        Ti[:3, 3] = -T[:3, :3].T @ T[:3, 3]
        return Ti

    def body_pose_in_base(self, body: str) -> np.ndarray:
        """A body's pose in the robot base frame: position (3) then quaternion (w, x, y, z)."""
        b = self.model.body(body).id
        Ti = self.base_inv()
        R = Ti[:3, :3] @ self.data.xmat[b].reshape(3, 3)
        q = np.empty(4)
        mujoco.mju_mat2Quat(q, R.ravel())
        return np.r_[Ti[:3, :3] @ self.data.xpos[b] + Ti[:3, 3], q]

    def world_to_base(self, points: np.ndarray) -> np.ndarray:
        """Express world points in the robot base frame."""
        Ti = self.base_inv()
        return points @ Ti[:3, :3].T + Ti[:3, 3]

    # ---- rope ------------------------------------------------------------------------------
    @property
    def has_rope(self) -> bool:
        """Whether the scene has a rope."""
        return self.rope_flex >= 0

    def rope_vertices(self, frame: str = "base") -> np.ndarray:
        """The rope's vertex positions (n, 3), end to end, in the base (default) or world frame."""
        p = self.data.xpos[self.rope_bodies].copy()
        return self.world_to_base(p) if frame == "base" else p

    def rope_vertices_in(self, state: np.ndarray) -> np.ndarray:
        """The rope's vertices (n, 3, base frame) in a stored state (an env's ``get_state`` vector,
        whose first part is ``mjSTATE_INTEGRATION``), on a scratch ``MjData``: the simulation is
        not touched."""
        if not hasattr(self, "_scratch"):
            self._scratch = mujoco.MjData(self.model)
        d = self._scratch
        k = mujoco.mj_stateSize(self.model, STATE_SPEC)
        mujoco.mj_setState(self.model, d, np.asarray(state, dtype=float)[:k], STATE_SPEC)
        mujoco.mj_kinematics(self.model, d)
        R, t = d.xmat[self.base_body].reshape(3, 3), d.xpos[self.base_body]
        return (d.xpos[self.rope_bodies] - t) @ R

    def set_rope_vertices(self, points_world: np.ndarray) -> None:
        """Place the rope's vertices (world frame) at rest; call :func:`mujoco.mj_forward` after."""
        p = np.asarray(points_world, dtype=float)
        if p.shape != (len(self.rope_bodies), 3):
            raise ValueError(f"rope points must be ({len(self.rope_bodies)}, 3), got {p.shape}")
        d = self.data
        for k in range(3):
            d.qpos[self._rope_qadr + k] = p[:, k] - self._rope_body0[:, k]
            d.qvel[self._rope_vadr + k] = 0.0

    # ---- state ------------------------------------------------------------------------------
    def get_state(self) -> np.ndarray:
        """The full integration state (``mjSTATE_INTEGRATION``), a float64 vector."""
        size = mujoco.mj_stateSize(self.model, STATE_SPEC)
        out = np.empty(size)
        mujoco.mj_getState(self.model, self.data, out, STATE_SPEC)
        return out

    def set_state(self, state: np.ndarray) -> None:
        """Restore a vector from :meth:`get_state` and recompute derived quantities."""
        size = mujoco.mj_stateSize(self.model, STATE_SPEC)
        s = np.asarray(state, dtype=float)
        if s.shape != (size,):
            raise ValueError(f"state must have shape ({size},) for this model, got {s.shape}")
        if not np.all(np.isfinite(s)):
            raise ValueError("state contains NaN or infinite values")
        mujoco.mj_setState(self.model, self.data, s, STATE_SPEC)
        mujoco.mj_forward(self.model, self.data)
