"""The base environment: the PR2 at its table, a head-camera point cloud, grasping, and state I/O.

Tasks subclass :class:`LfdEnv` and supply the scene (:meth:`LfdEnv._scene_spec`), the start
layout (:meth:`LfdEnv._layout`) and the success check (:meth:`LfdEnv._evaluate`).
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from lfd_env import control, integrity, perturb, rewards, robot
from lfd_env.camera import (KINECT_RANGE, SAMPLING_MODES, CameraParams, HeadCamera, ObjectSelector, make_renderer,
                            resample)
from lfd_env.grasp import HOLD_FORCE
from lfd_env.physics import Physics
from lfd_env.props.base import merge_selectors
from lfd_env.scene import SceneSpec, build_model

_BAD_WARNINGS = {
    mujoco.mjtWarning.mjWARN_BADQACC: "bad_qacc",
    mujoco.mjtWarning.mjWARN_BADQPOS: "bad_qpos",
    mujoco.mjtWarning.mjWARN_BADQVEL: "bad_qvel",
    mujoco.mjtWarning.mjWARN_BADCTRL: "bad_ctrl",
}
_BAD_WARNING_IDS = np.array([int(w) for w in _BAD_WARNINGS])
_BAD_WARNING_NAMES = list(_BAD_WARNINGS.values())
RESET_OPTIONS = ("state", "perturb")
#: The robot observation's bounds are the joint ranges widened by this (rad; m for gaps), since
#: servos overshoot slightly; measured values beyond them are clipped.
OBS_JOINT_MARGIN = 0.1
PERTURB_KEYS = ("distance", "points")
#: The perturbation's distance range (m): the paper's are 3 and 10 cm, the sweep's up to 15 cm.
PERTURB_DISTANCE_RANGE = (0.0, 0.2)
#: Action entries beyond [-1, 1] are clipped; beyond this magnitude they are refused as a bug.
ACTION_CLIP_LIMIT = 10.0
#: Largest ``render()`` image (the scene's offscreen buffer, ``<global offwidth offheight>``).
MAX_RENDER_SIZE = (1280, 960)


def has_display() -> bool:
    """Whether a window can be opened (an X11 or Wayland display on Linux; always on macOS/Windows)."""
    import sys

    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _positive_int(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def _render_modes() -> list[str]:
    return ["rgb_array", "human"] if has_display() else ["rgb_array"]


def task_metrics(info: dict[str, Any]) -> dict[str, Any]:
    """The task's own metrics in a step's ``info`` (e.g. ``knot_type``, ``clove_hitch``): every
    entry but the ones all tasks share (:attr:`LfdEnv.GENERIC_INFO`), as JSON-friendly scalars."""
    out: dict[str, Any] = {}
    for k, v in info.items():
        if k in LfdEnv.GENERIC_INFO:
            continue
        out[k] = v.item() if isinstance(v, np.generic) else v
    return out


def rope_params(env: Any, overrides: dict[str, Any]) -> Any:
    """The task's (``env``: an env or its class) :class:`lfd_env.props.RopeParams` with the fields in ``overrides`` replaced.

    Raises:
        ValueError: the task has no rope, ``overrides`` is not a mapping, names an unknown field,
            or gives a value that is not a finite non-negative number.
    """
    from dataclasses import fields, replace

    cls = env if isinstance(env, type) else type(env)
    base = getattr(cls, "ROPE", None)
    if base is None:
        raise ValueError(f"{cls.__name__} has no rope: the rope option does not apply")
    if not isinstance(overrides, dict):
        raise ValueError(f"rope must be a dict of RopeParams fields, got {overrides!r}")
    known = {f.name for f in fields(base)} - {"rgba"}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise ValueError(f"unknown rope parameter(s) {unknown}; known: {sorted(known)}")
    for k, v in overrides.items():
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not np.isfinite(v) or v < 0:
            raise ValueError(f"rope parameter {k} must be a finite number >= 0, got {v!r}")
    out = replace(base, **{k: (int(v) if k == "vertices" else float(v)) for k, v in overrides.items()})
    if out.vertices < 2 or out.length <= 0 or out.radius <= 0 or out.mass <= 0:
        raise ValueError(f"rope needs at least 2 vertices and a positive length, radius and mass, got {out}")
    return out


class LfdEnv(gym.Env):
    """Base class of lfd-env tasks (see a task's docstring for its specifics).

    Args:
        obs_mode: ``"pointcloud"`` (default) or ``"state"`` (adds privileged object state).
        control_mode: ``"pd_joint_pos"`` (default), ``"pd_joint_delta_pos"`` or ``"pd_ee_delta_pose"``.
        render_mode: ``"rgb_array"``, ``"human"`` (needs a display) or None.
        obs_points: number of points in ``observation["points"]``.
        obs_sampling: how the camera's visible points are reduced to ``obs_points``: ``"stride"``
            (default: evenly spaced in pixel order, so the same scene gives the same cloud) or
            ``"random"`` (a random subset from the env's generator, as before version 0.2).
        control_hz: rate at which actions are applied (Hz).
        reward_mode: ``"sparse"`` (default: 1 on the step the task succeeds) or ``"dense"`` (shaped
            from privileged state, for learning: :mod:`lfd_env.rewards`; rope tasks with a shipped
            demonstration).
        camera: head camera resolution and depth noise (a :class:`~lfd_env.camera.CameraParams` or
            a dict of its fields).
        render_size: (width, height) of ``render()`` images.
    """

    #: ``"human"`` is offered only where a window can be opened (see :func:`has_display`).
    metadata = {"render_modes": _render_modes(), "render_fps": 10}
    SUPPORTED_OBS_MODES = ("pointcloud", "state")
    SUPPORTED_CONTROL_MODES = control.CONTROL_MODES
    SUPPORTED_REWARD_MODES = ("sparse", "dense")
    SETTLE_TIME = 0.6  # s of simulation after laying out or perturbing objects
    PERTURB_ATTEMPTS = 10  # perturbations drawn before giving up (one leaving rope below the table top is redrawn)
    GRASP_STRANDS = 1  # strands of rope one gripper holds at most (:mod:`lfd_env.grasp`)
    HOLD_FORCE = HOLD_FORCE  # N a grasp carries before the rope slips out (:mod:`lfd_env.grasp`)

    def __init__(self, *, obs_mode: str = "pointcloud", control_mode: str = "pd_joint_pos",
                 render_mode: str | None = None, obs_points: int = 1024, control_hz: float = 10.0,
                 camera: CameraParams | None = None, render_size: tuple[int, int] = (640, 480),
                 obs_sampling: str = "stride", rope: dict[str, Any] | None = None,
                 reward_mode: str = "sparse") -> None:
        if obs_mode not in self.SUPPORTED_OBS_MODES:
            raise ValueError(f"unknown obs_mode {obs_mode!r}; supported: {self.SUPPORTED_OBS_MODES}")
        if control_mode not in self.SUPPORTED_CONTROL_MODES:
            raise ValueError(f"unknown control_mode {control_mode!r}; supported: {self.SUPPORTED_CONTROL_MODES}")
        if render_mode == "human" and not has_display():
            raise RuntimeError("render_mode='human' opens a window and needs a display (neither DISPLAY nor "
                               "WAYLAND_DISPLAY is set); on a headless machine use render_mode='rgb_array'")
        if render_mode is not None and render_mode not in ("rgb_array", "human"):
            raise ValueError(f"unknown render_mode {render_mode!r}; supported: {self.metadata['render_modes']}")
        self._init_kwargs = dict(obs_mode=obs_mode, control_mode=control_mode, render_mode=render_mode,
                                 obs_points=obs_points, control_hz=control_hz, camera=camera, render_size=render_size,
                                 obs_sampling=obs_sampling, rope=rope, reward_mode=reward_mode)
        if reward_mode not in self.SUPPORTED_REWARD_MODES:
            raise ValueError(f"unknown reward_mode {reward_mode!r}; supported: {self.SUPPORTED_REWARD_MODES}")
        self.reward_mode = reward_mode
        if rope is not None:
            self.ROPE = rope_params(self, rope)
        if obs_sampling not in SAMPLING_MODES:
            raise ValueError(f"unknown obs_sampling {obs_sampling!r}; supported: {SAMPLING_MODES}")
        self.obs_sampling = obs_sampling
        self.obs_points = _positive_int("obs_points", obs_points)
        if isinstance(control_hz, bool) or not isinstance(control_hz, (int, float, np.integer, np.floating)) \
                or not np.isfinite(control_hz) or control_hz <= 0:
            raise ValueError(f"control_hz must be a positive finite number (Hz), got {control_hz!r}")
        if isinstance(camera, dict):  # e.g. from JSON (lfd-bench --env-kwargs)
            unknown = sorted(set(camera) - set(CameraParams.__dataclass_fields__))
            if unknown:
                raise ValueError(f"unknown camera parameter(s) {unknown}; known: {sorted(CameraParams.__dataclass_fields__)}")
            camera = CameraParams(**camera)
        if camera is not None and not isinstance(camera, CameraParams):
            raise ValueError(f"camera must be a lfd_env.camera.CameraParams (or None for the Kinect's "
                             f"defaults), got {camera!r}")
        if camera is not None:
            _positive_int("camera width", camera.width)
            _positive_int("camera height", camera.height)
            if not (np.isfinite(camera.depth_noise) and camera.depth_noise >= 0):
                raise ValueError(f"camera depth_noise must be a finite non-negative number (m), got {camera.depth_noise!r}")
        try:
            w, h = (_positive_int("render_size width", render_size[0]), _positive_int("render_size height", render_size[1]))
            if len(render_size) != 2:
                raise IndexError
        except (TypeError, IndexError):
            raise ValueError(f"render_size must be (width, height), got {render_size!r}") from None
        if w > MAX_RENDER_SIZE[0] or h > MAX_RENDER_SIZE[1]:
            raise ValueError(f"render_size {render_size} exceeds the offscreen buffer {MAX_RENDER_SIZE}")
        render_size = (w, h)
        self.obs_mode, self.control_mode, self.render_mode = obs_mode, control_mode, render_mode
        self.spec_scene = self._scene_spec()
        self.model = build_model(self.spec_scene)
        self.physics = Physics(self.model, self.spec_scene.deformable)
        soft = self.spec_scene.deformable  # the rope or cloth the grippers grasp
        self.grasper = soft.grasper(self.physics) if soft is not None else None
        self.controller = control.Controller(self.physics, control_mode)
        self.n_substeps = int(round(1.0 / (float(control_hz) * self.model.opt.timestep)))
        if self.n_substeps < 1:
            raise ValueError(f"control_hz {control_hz} is faster than the physics ({1 / self.model.opt.timestep} Hz)")
        self.control_dt = self.n_substeps * self.model.opt.timestep
        self.camera = HeadCamera(self.model, camera or CameraParams())
        self._slab = self._table_slab()
        self._rope_monitor = soft.monitor(self.physics, self._slab) if soft is not None else None
        self.selector = self._object_selector()
        self._progress = self._demo_progress() if reward_mode == "dense" else None
        self._potentials = (0.0, 0.0)
        self.render_size = render_size
        self._render_cam: mujoco.Renderer | None = None
        self._viewer = None
        self._eq_defaults = (self.model.eq_obj1id.copy(), self.model.eq_obj2id.copy(), self.model.eq_data.copy())
        self._last_obs: dict[str, np.ndarray] | None = None
        self._prev_closed = {arm: False for arm in robot.ARMS}
        self._events: dict[str, str | None] = {arm: None for arm in robot.ARMS}

        n_act = control.action_dim(control_mode)
        self.action_space = spaces.Box(-1.0, 1.0, (n_act,), dtype=np.float32)
        lim = self.controller.ranges + np.array([-OBS_JOINT_MARGIN, OBS_JOINT_MARGIN])
        self._robot_obs_low, self._robot_obs_high = lim[:, 0].astype(np.float32), lim[:, 1].astype(np.float32)
        obs = {
            "points": spaces.Box(-KINECT_RANGE[1], KINECT_RANGE[1], (self.obs_points, 3), dtype=np.float32),
            "robot": spaces.Box(self._robot_obs_low, self._robot_obs_high, dtype=np.float32),
        }
        if obs_mode == "state":
            obs.update(self._state_obs_space())
        self.observation_space = spaces.Dict(obs)

    # ---- what tasks supply -----------------------------------------------------------------
    def _scene_spec(self) -> SceneSpec:
        raise NotImplementedError

    def _layout(self, rng: np.random.Generator) -> None:
        """Lay the task's objects out for a new episode (qpos of the objects)."""
        raise NotImplementedError

    def _evaluate(self) -> dict[str, Any]:
        """Task metrics; must contain ``"success"`` (bool)."""
        raise NotImplementedError

    def _object_selector(self) -> ObjectSelector:
        """What the observation's cloud shows: every prop's observed elements."""
        return merge_selectors([p.observed(self.model) for p in self.spec_scene.props])

    def _state_obs_space(self) -> dict[str, spaces.Space]:
        return {k: spaces.Box(-KINECT_RANGE[1], KINECT_RANGE[1], shape, dtype=np.float32)
                for p in self.spec_scene.props for k, shape in p.state_shapes(self.model).items()}

    def _state_obs(self) -> dict[str, np.ndarray]:
        return {k: v for p in self.spec_scene.props for k, v in p.state_obs(self.physics).items()}

    # ---- Gymnasium API ---------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"reset options must be a dict (keys {list(RESET_OPTIONS)}), got {type(options).__name__}")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
            raise ValueError(f"seed must be a non-negative integer or None, got {seed!r}")
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - set(RESET_OPTIONS))
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; known options: {list(RESET_OPTIONS)}")
        if options.get("state") is not None:  # bad values fail before the state is touched
            self._checked_state(options["state"])
        if options.get("perturb") is not None:
            self._perturb_spec(options["perturb"])
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        m.eq_obj1id[:], m.eq_obj2id[:], m.eq_data[:] = self._eq_defaults
        if self.grasper:
            self.grasper.reset()
        self._set_home()
        if options.get("state") is not None:
            self.set_state(options["state"])
        else:
            self._layout(self.np_random)
            mujoco.mj_forward(m, d)
            self.controller.sync_to_robot()
            self._settle()
        if options.get("perturb") is not None:
            self._perturb(options["perturb"])
        self._prev_closed = {arm: self._gap_target(arm) < robot.GRIPPER_CLOSED_BELOW for arm in robot.ARMS}
        self._events = {arm: None for arm in robot.ARMS}
        self._clear_warnings()
        obs = self._observation()
        self._last_obs = obs
        info = self._info(self._evaluate(), physics_error=None)
        if self._progress is not None:
            self._potentials = self._dense_potentials()
        return obs, info

    def step(self, action):
        a = self._check_action(action)
        self.controller.set_action(a)
        self._events = {arm: None for arm in robot.ARMS}
        self._handle_grippers()
        error = None
        for _ in range(self.n_substeps):
            self.controller.advance(self.model.opt.timestep)
            mujoco.mj_step(self.model, self.data)
            if self.grasper is not None:
                for arm in self.grasper.enforce_hold(self.HOLD_FORCE):
                    self._events[arm] = "slip"
            error = self._rope_error()
            if error:
                break
        error = self._solver_error() or error or self._stretch_error() or self._state_error()
        if error:
            obs = self._last_obs
            info = self._info({"success": False}, physics_error=error)
            return obs, 0.0, False, True, info
        obs = self._observation()
        self._last_obs = obs
        ev = self._evaluate()
        reward = float(ev["success"])
        if self._progress is not None:
            before, self._potentials = self._potentials, self._dense_potentials()
            grasps = sum(e == "grasp" for e in self._events.values())
            reward = rewards.dense_reward(bool(ev["success"]), (before[0], self._potentials[0]),
                                          (before[1], self._potentials[1]), grasps)
        info = self._info(ev, physics_error=None)
        return obs, reward, bool(ev["success"]), False, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        if self.render_mode == "human":
            return self._render_human()
        return self.render_frame()

    def render_frame(self, camera: str | mujoco.MjvCamera = "overview", size: tuple[int, int] | None = None) -> np.ndarray:
        """An RGB image (H, W, 3) of the scene from a named camera (or a free ``mujoco.MjvCamera``)."""
        w, h = size or self.render_size
        if self._render_cam is None or (self._render_cam.width, self._render_cam.height) != (w, h):
            if self._render_cam is not None:
                self._render_cam.close()
            self._render_cam = make_renderer(self.model, h, w)
        self._render_cam.update_scene(self.data, camera=camera)
        return self._render_cam.render().copy()

    def _render_human(self):
        if self._viewer is None:
            import mujoco.viewer  # needs a display

            self._viewer = mujoco.viewer.launch_passive(self.model, self.data)
        self._viewer.sync()
        return None

    def close(self) -> None:
        if self._render_cam is not None:
            self._render_cam.close()
            self._render_cam = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
        if getattr(self, "camera", None) is not None:
            self.camera.close()
            self.camera = None

    # ---- pickling and copying --------------------------------------------------------------------
    def __getstate__(self) -> dict[str, Any]:
        """What a pickle or deep copy carries: the constructor's arguments, the simulator state
        (:meth:`get_state`), the random generator and the episode's bookkeeping. GL contexts and
        viewers are not carried; the copy makes its own when it first renders."""
        return {"init_kwargs": self._init_kwargs, "state": self.get_state(), "np_random": self._np_random,
                "np_random_seed": getattr(self, "_np_random_seed", None), "spec": getattr(self, "spec", None),
                "last_obs": self._last_obs, "prev_closed": dict(self._prev_closed), "events": dict(self._events),
                "visible_points": getattr(self, "_visible_points", 0), "potentials": self._potentials}

    def __setstate__(self, st: dict[str, Any]) -> None:
        self.__init__(**st["init_kwargs"])
        self.set_state(st["state"])
        self._np_random, self._np_random_seed = st["np_random"], st["np_random_seed"]
        self.spec = st["spec"]
        self._last_obs = st["last_obs"]
        self._prev_closed, self._events = st["prev_closed"], st["events"]
        self._visible_points = st["visible_points"]
        self._potentials = st.get("potentials", (0.0, 0.0))

    # ---- the robot, for policies (docs/policies.md) ----------------------------------------------
    @property
    def joint_targets(self) -> np.ndarray:
        """The servos' current joint targets (16: each arm's 7 joints then its gripper opening, in
        :data:`lfd_env.robot.ARMS` order), a copy."""
        return self.controller.target.copy()

    def action_for(self, joint_targets: np.ndarray) -> np.ndarray:
        """The ``pd_joint_pos`` action that sets these joint targets (16,), clipped to the ranges.

        Raises:
            ValueError: a wrong shape or non-finite values.
        """
        q = np.asarray(joint_targets, dtype=np.float64)
        if q.shape != (16,) or not np.all(np.isfinite(q)):
            raise ValueError(f"joint targets must be 16 finite values, got shape {q.shape}")
        return self.controller.normalise(q).astype(np.float32)

    def hold_action(self) -> np.ndarray:
        """The ``pd_joint_pos`` action that keeps the current targets (hold still)."""
        return self.controller.normalise(self.controller.target).astype(np.float32)

    def joint_targets_of(self, action: np.ndarray) -> np.ndarray:
        """The joint targets (16,) a ``pd_joint_pos`` action in [-1, 1] sets."""
        return self.controller.unnormalise(np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0))

    @property
    def planning_model(self) -> mujoco.MjModel:
        """The scene's compiled model, for planning with one's own ``MjData`` (never modify it)."""
        return self.model

    @property
    def robot_pose(self) -> Any:
        """The fixed part of the robot's configuration: torso lift and head pan/tilt
        (:class:`lfd_env.scene.RobotPose`)."""
        return self.spec_scene.robot

    # ---- state ----------------------------------------------------------------------------------
    @property
    def data(self) -> mujoco.MjData:
        """The simulator data."""
        return self.physics.data

    def state_size(self) -> int:
        """Length of the vector :meth:`get_state` returns."""
        return mujoco.mj_stateSize(self.model, mujoco.mjtState.mjSTATE_INTEGRATION) + self._grasp_state_size() + 48

    def _grasp_state_size(self) -> int:
        return self.grasper.state_size if self.grasper else 8

    def get_state(self) -> np.ndarray:
        """The full state: MuJoCo's ``mjSTATE_INTEGRATION`` (with the rods' plastic state), then
        what each gripper holds (8 numbers per strand it can hold), then the servo targets, setpoints and setpoint velocities
        (16 each). Feeding it to :meth:`set_state` or ``reset(options={"state": ...})`` continues
        the episode exactly."""
        c = self.controller
        grasp = self.grasper.get_state() if self.grasper else np.full(self._grasp_state_size(), -1.0)
        return np.concatenate([self.physics.get_state(), grasp, c.target, c.setpoint, c.setpoint_vel])

    def set_state(self, state: np.ndarray) -> None:
        """Restore a vector from :meth:`get_state` (of an env of the same task and model)."""
        s = self._checked_state(state)
        g = self._grasp_state_size()
        k = s.shape[0] - g - 48
        self.physics.set_state(s[:k])
        if self.grasper:
            self.grasper.set_state(s[k:k + g])
        k += g
        c = self.controller
        c.target, c.setpoint, c.setpoint_vel = s[k:k + 16].copy(), s[k + 16:k + 32].copy(), s[k + 32:k + 48].copy()
        c.apply()
        mujoco.mj_forward(self.model, self.data)

    def _checked_state(self, state: Any) -> np.ndarray:
        """``state`` as a float vector, refused unless it is one of this task's (:meth:`get_state`)."""
        try:
            s = np.asarray(state, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"state must be a vector of numbers from get_state(), got {type(state).__name__}") from None
        if s.ndim != 1 or s.shape[0] != self.state_size():
            raise ValueError(f"state must be a vector of length {self.state_size()} for {type(self).__name__}, "
                             f"got shape {s.shape} (a state from another task or rope?)")
        if not np.all(np.isfinite(s)):
            raise ValueError("state contains NaN or infinite values")
        g = self._grasp_state_size()
        held = s[s.shape[0] - g - 48:s.shape[0] - 48].reshape(-1, 4)[:, 0]
        n = len(self.physics.rope_bodies)
        if np.any(held != np.round(held)) or np.any(held < -1) or (self.grasper and np.any(held >= n)):
            raise ValueError(f"state's grasp part names rope vertices {held.tolist()}, not in -1..{n - 1} "
                             "(a state from another task or rope?)")
        return s

    # ---- the dense reward (lfd_env.rewards) --------------------------------------------------------
    def _demo_progress(self) -> rewards.DemoProgress:
        """The progress potential from the task's shipped demonstration's segment-end ropes."""
        task = getattr(type(self), "TASK", None)
        if self.spec_scene.rope is None or task is None or not task.demos:
            raise ValueError(f"reward_mode='dense' needs a rope task with a shipped demonstration; "
                             f"{type(self).__name__} has {'none' if task is None or not task.demos else 'no rope'}")
        from lfd_env.demos import load_demos
        from lfd_env.paths import asset_path

        demo = load_demos(asset_path("demos", task.demos)).demos[0]
        ends = [s.state for s in demo.segments[1:]] + ([demo.final_state] if demo.final_state is not None else [])
        return rewards.DemoProgress(np.array([self.physics.rope_vertices_in(st) for st in ends]))

    def _dense_potentials(self) -> tuple[float, float]:
        """(progress, approach) potentials of the current state."""
        rope = self.physics.rope_vertices()
        tools = np.array([self.physics.tool_pose(a)[:3, 3] for a in robot.ARMS])
        holding = self.grasper is not None and any(v is not None for v in self.grasper.held.values())
        return self._progress.potential(rope), rewards.approach_potential(tools, rope, holding)

    # ---- internals -----------------------------------------------------------------------------
    def _set_home(self) -> None:
        rp = self.spec_scene.robot
        ph, d = self.physics, self.data
        fixed = {"torso_lift_joint": rp.torso, "head_pan_joint": rp.head_pan, "head_tilt_joint": rp.head_tilt}
        for name, v in fixed.items():
            d.qpos[ph.joint_qadr[name]] = v
            d.ctrl[ph.actuator[name]] = v
        for arm, q in (("left", rp.left_arm), ("right", rp.right_arm)):
            for name, v in zip(robot.arm_joint_names(arm), q):
                d.qpos[ph.joint_qadr[name]] = v
            for name in robot.finger_joint_names(arm):
                d.qpos[ph.joint_qadr[name]] = rp.gripper_gap / 2
        mujoco.mj_forward(self.model, d)
        self.controller.sync_to_robot()

    def _physics_step_held(self) -> None:
        self.controller.advance(self.model.opt.timestep)
        mujoco.mj_step(self.model, self.data)

    def _settle(self, seconds: float | None = None) -> None:
        n = int(round((self.SETTLE_TIME if seconds is None else seconds) / self.model.opt.timestep))
        for _ in range(n):
            self._physics_step_held()

    def _perturb_spec(self, spec: Any) -> tuple[float, int]:
        """The perturbation's (distance, points), checked: a dict, known keys, distance in
        :data:`PERTURB_DISTANCE_RANGE` (m), an integer number of points in 1..MAX_POINTS."""
        if not isinstance(spec, dict):
            raise ValueError(f"perturb option must be a dict with keys {list(PERTURB_KEYS)}, got {spec!r}")
        unknown = sorted(set(spec) - set(PERTURB_KEYS))
        if unknown:
            raise ValueError(f"unknown perturb key(s) {unknown}; known: {list(PERTURB_KEYS)}")
        if self.spec_scene.rope is None:
            raise ValueError(f"{type(self).__name__} has no rope to perturb")
        distance, points = spec.get("distance", 0.03), spec.get("points", 5)
        lo, hi = PERTURB_DISTANCE_RANGE
        if isinstance(distance, bool) or not isinstance(distance, (int, float, np.integer, np.floating)) \
                or not (np.isfinite(distance) and lo <= distance <= hi):
            raise ValueError(f"perturb distance must be a number of metres in [{lo}, {hi}], got {distance!r}")
        if isinstance(points, bool) or not isinstance(points, (int, np.integer)) \
                or not 1 <= points <= perturb.MAX_POINTS:
            raise ValueError(f"perturb points must be an integer in 1..{perturb.MAX_POINTS}, got {points!r}")
        return float(distance), int(points)

    def _perturb(self, spec: Any) -> None:
        distance, points = self._perturb_spec(spec)
        start = self.get_state()
        floor = self.spec_scene.table.height  # a vertex centre below the table top is inside it
        for _ in range(self.PERTURB_ATTEMPTS):
            try:
                perturb.drag(self.physics, distance, points, self.np_random, self._physics_step_held, floor=floor)
                self._settle()
                if self.physics.rope_vertices("world")[:, 2].min() >= floor:
                    return
            except perturb.ThroughTheTable:
                pass
            self.set_state(start)  # new directions from the same generator: still seeded
        raise RuntimeError(f"every one of {self.PERTURB_ATTEMPTS} perturbations by {distance} m left rope below "
                           "the table top (pushed through it or off its edge)")

    def _check_action(self, action) -> np.ndarray:
        raw = np.asarray(action)
        if raw.dtype.kind not in "biuf":
            raise ValueError(f"action must be real numbers, got an array of dtype {raw.dtype}")
        a = raw.astype(np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape} in control_mode "
                             f"{self.control_mode!r}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            bad = np.flatnonzero(~np.isfinite(a)).tolist()
            raise ValueError(f"action contains NaN or infinite values at indices {bad}")
        if np.any(np.abs(a) > ACTION_CLIP_LIMIT):
            bad = np.flatnonzero(np.abs(a) > ACTION_CLIP_LIMIT).tolist()
            raise ValueError(f"action entries must lie in [-1, 1] (up to +-{ACTION_CLIP_LIMIT} is clipped); "
                             f"got {a[bad].tolist()} at indices {bad}")
        return np.clip(a, -1.0, 1.0)  # out-of-range values are clipped (documented)

    def _gap_target(self, arm: str) -> float:
        return float(self.controller.target[self.controller.grip_idx[arm]])

    def _handle_grippers(self) -> None:
        if self.grasper is None:
            return
        for arm in robot.ARMS:
            closed = self._gap_target(arm) < robot.GRIPPER_CLOSED_BELOW
            if closed and not self._prev_closed[arm]:
                v = self.grasper.close(arm, self.physics.gripper_gap(arm))
                self._events[arm] = "miss" if v is None else "grasp"
            elif not closed and self._prev_closed[arm]:
                if self.grasper.held[arm] is not None:
                    self._events[arm] = "release"
                self.grasper.open(arm)
            self._prev_closed[arm] = closed

    def _clear_warnings(self) -> None:
        for w in _BAD_WARNINGS:
            self.data.warning[w].number = 0

    def _rope_error(self) -> str | None:
        """After every physics step: the rope through the table (:mod:`lfd_env.integrity`)."""
        return self._rope_monitor.penetration_error(self.data.xpos) if self._rope_monitor is not None else None

    def _stretch_error(self) -> str | None:
        """After an env step: the rope stretched (:mod:`lfd_env.integrity`)."""
        return self._rope_monitor.stretch_error(self.data.xpos) if self._rope_monitor is not None else None

    def _solver_error(self) -> str | None:
        """After an env step: a solver warning MuJoCo raised during it. MuJoCo also catches NaN and
        huge values in the state this way, and resets the data, so the counts since the last reset
        tell what any physics step would have; the first bad warning names the error."""
        bad = self.data.warning.number[_BAD_WARNING_IDS]
        hit = np.flatnonzero(bad)
        return _BAD_WARNING_NAMES[int(hit[0])] if hit.size else None

    def _physics_error(self) -> str | None:
        """Any physics error in the current state (solver warnings, the rope, a non-finite state)."""
        return self._solver_error() or self._rope_error() or self._stretch_error() or self._state_error()

    def _state_error(self) -> str | None:
        """After an env step: a state that is not finite (MuJoCo's own checks should have caught it)."""
        d = self.data
        if not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
            return "non_finite_state"
        return None

    def _table_slab(self) -> integrity.TableSlab | None:
        """The table top's box in the world frame (its geom ``table_top``, axis-aligned)."""
        gid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, "table_top")
        if gid < 0:
            return None
        d = mujoco.MjData(self.model)
        mujoco.mj_kinematics(self.model, d)
        c, half = d.geom_xpos[gid], self.model.geom_size[gid]
        return integrity.TableSlab((c[0] - half[0], c[0] + half[0]), (c[1] - half[1], c[1] + half[1]),
                                   top=float(c[2] + half[2]), thickness=float(2 * half[2]))

    def _observation(self) -> dict[str, np.ndarray]:
        pts = self.camera.object_points(self.data, self.selector, self.physics.base_inv(), self.np_random)
        self._visible_points = len(pts)
        robot_q = np.clip(self.controller.measured().astype(np.float32), self._robot_obs_low, self._robot_obs_high)
        obs = {"points": resample(pts, self.obs_points, self.np_random, self.obs_sampling), "robot": robot_q}
        if self.obs_mode == "state":
            obs.update(self._state_obs())
        return obs

    #: Keys of ``info`` that every task has; the rest are the task's own metrics (:func:`task_metrics`).
    GENERIC_INFO = ("is_success", "physics_error", "visible_points", "holding", "grasp_events")

    def _info(self, ev: dict[str, Any], physics_error: str | None) -> dict[str, Any]:
        info = {k: v for k, v in ev.items() if k != "success"}
        info["is_success"] = bool(ev["success"])
        info["physics_error"] = physics_error
        info["visible_points"] = int(getattr(self, "_visible_points", 0))
        if self.grasper:
            info["holding"] = dict(self.grasper.held)
            info["grasp_events"] = dict(self._events)
        return info
