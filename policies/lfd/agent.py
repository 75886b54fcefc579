"""The paper's agent (Schulman et al. 2013, sections 3-4) as a policy.

At the start of each segment ("look") the agent takes the observed cloud, chooses a
demonstration segment (the next one of one demonstration, or the nearest by registration cost
with a "done" choice), registers the segment's cloud onto the observed one with TPS-RPM
(forward and inverse warps), pushes both arms' demonstrated tool poses through the warp
(positions by f, orientations by its Jacobian) and turns them into joint trajectories with the
trajectory optimiser, initialised from the demonstration's joints. It then replays the result at
the demonstration's timing with the demonstration's gripper commands.

It uses the point cloud, its own joint readings and the robot's kinematic model only; never the
privileged object state.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lfd_env import robot
from lfd_env.demos import DemoLibrary, Segment, load_demos
from policies.registration import RegistrationLibrary, check_min_fraction, tps_rpm_bij, voxel_downsample
from policies.registration.rpm import resolve_settings
from policies.trajopt import plan
from policies.trajopt.kinematics import default_qpos
from policies.transfer import warp_poses

MODES = ("sequential", "nearest")
PLAN_ARMS = ("both", "acting")
#: Steps over which an idle arm's offset from the demonstration's joints is blended away.
IDLE_BLEND_STEPS = 10
#: How the joints between the optimised time steps are filled in (see AgentSettings.interpolation).
INTERPOLATIONS = ("linear", "residual")
_FINGER_BODIES = tuple(f"{p}_gripper_{s}_finger_link" for p in ("l", "r") for s in ("l", "r"))


@dataclass
class AgentSettings:
    """Parameters of :class:`TrajectoryTransferAgent`.

    Attributes:
        mode: ``"sequential"`` applies one demonstration's segments in order (the paper's
            Table 1 protocol); ``"nearest"`` picks the library segment of lowest registration
            cost, or stops when the nearest is a demonstration's end ("done").
        demo: the demonstration used in sequential mode.
        voxel: voxel size (m) for downsampling clouds before registration (paper: 2.5 cm).
        voxel_min_fraction: keep only the voxels holding at least this fraction of the median
            count of points per voxel, in the observed and the demonstration's clouds alike
            (0: keep all; see :func:`policies.registration.voxel_downsample`). Thinly filled
            voxels lie at the rope's edges, and how many of them a cloud fills grows with its
            density.
        registration: TPS-RPM settings preset for the transfer ("transfer": 50 iterations).
        trajopt_steps: at most this many time steps of a segment enter the trajectory
            optimisation (the rest are interpolated in joint space, see ``interpolation``).
        interpolation: how the joints between those steps are filled in. ``"linear"``: straight
            lines in joint space between the optimised steps. ``"residual"``: the
            demonstration's own joints plus the optimised steps' correction to them, the
            correction interpolated linearly; it keeps the demonstration's motion between the
            optimised steps (a warp that is the identity then replays the demonstration exactly).
        d_safe: clearance (m) from the table, props and the other arm in the optimisation; the
            finger links keep it from props only (they touch the table to grasp, and the simulated
            arms pass through each other).
        max_segments: nearest mode stops after this many segments.
        voxel_anchor: where the voxel grid is anchored, ``"origin"`` or ``"cloud"`` (its lower
            corner; see :func:`policies.registration.voxel_downsample`).
        rot_reg: if given, the transfer registration's linear-part regulariser (x, y, z) instead
            of the preset's.
        plan_arms: ``"both"``: optimise both arms toward their warped poses in every segment.
            ``"acting"``: only the arms whose grippers close during the segment (the authors'
            code replans the arms a segment uses); an idle arm repeats the demonstration's own
            joints, offset to start where it is and blended into them over the first
            :data:`IDLE_BLEND_STEPS` steps.
    """

    mode: str = "sequential"
    demo: int = 0
    voxel: float = 0.02
    voxel_min_fraction: float = 0.0
    registration: str = "transfer"
    trajopt_steps: int = 40
    interpolation: str = "linear"
    d_safe: float = 0.01
    max_segments: int = 8
    voxel_anchor: str = "origin"
    rot_reg: tuple[float, float, float] | None = None
    plan_arms: str = "both"


@dataclass
class SegmentDecision:
    """What the agent decided at one look, for benchmarks.

    ``max_pos_error``/``max_rot_error``: the plan's largest pose errors over every optimised step;
    ``contact_pos_error``/``contact_rot_error``: over the steps where a planned arm acts on the
    object (its gripper closed, or its command changing there: see :func:`contact_steps`), the
    steps that place grasps, held parts and releases.
    """

    index: int
    demo: int
    segment: int
    segment_name: str
    cost: float | None
    n_points: int
    registration_time: float
    trajopt_time: float
    trajopt_status: str
    max_pos_error: float
    max_rot_error: float
    steps: int
    done: bool = False
    contact_pos_error: float = 0.0
    contact_rot_error: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly copy."""
        return asdict(self)


#: Fewest occupied voxels in an observed cloud the agent will register onto.
MIN_VOXELS = 10


class ObjectOutOfView(ValueError):
    """The head camera sees too little of the object to register it (it left the camera's view:
    dragged off the table, say). The episode cannot go on; benchmarks count it as a failure."""


class TrajectoryTransferAgent:
    """The paper's trajectory-transfer agent.

    Args:
        env: the environment (point-cloud observations, ``pd_joint_pos`` control).
        library: a :class:`lfd_env.demos.DemoLibrary` or the path of a demonstration file;
            it must hold demonstrations of the env's task.
        **settings: fields of :class:`AgentSettings`.

    Raises:
        ValueError: a library of another task, an empty library, unknown mode or settings.
    """

    privileged = False

    def __init__(self, env: Any, library: DemoLibrary | str | Path, **settings: Any) -> None:
        self.env = env.unwrapped if hasattr(env, "unwrapped") else env
        unknown = sorted(set(settings) - set(AgentSettings.__dataclass_fields__))
        if unknown:
            raise ValueError(f"unknown agent settings {unknown}; known: {sorted(AgentSettings.__dataclass_fields__)}")
        self.settings = AgentSettings(**settings)
        if self.settings.mode not in MODES:
            raise ValueError(f"unknown mode {self.settings.mode!r}; supported: {MODES}")
        if self.settings.interpolation not in INTERPOLATIONS:
            raise ValueError(f"unknown interpolation {self.settings.interpolation!r}; supported: {INTERPOLATIONS}")
        check_min_fraction(self.settings.voxel_min_fraction, "voxel_min_fraction")
        if self.settings.plan_arms not in PLAN_ARMS:
            raise ValueError(f"unknown plan_arms {self.settings.plan_arms!r}; supported: {PLAN_ARMS}")
        overrides = {} if self.settings.rot_reg is None else {"rot_reg": tuple(self.settings.rot_reg)}
        self._transfer_settings = resolve_settings(self.settings.registration, **overrides)
        voxel_downsample(np.zeros((1, 3)), self.settings.voxel, 0.0, self.settings.voxel_anchor)  # checks the anchor
        if self.env.control_mode != "pd_joint_pos":
            raise ValueError("the agent sends joint targets: make the env with control_mode='pd_joint_pos'")
        task = self.env.spec.id if getattr(self.env, "spec", None) is not None else None
        lib = library if isinstance(library, DemoLibrary) else load_demos(library)
        if not lib.demos:
            raise ValueError("the demonstration library is empty")
        if task is not None and lib.task_id != task:
            raise ValueError(f"the library holds demonstrations of {lib.task_id!r}, but the env is {task!r}")
        if not 0 <= self.settings.demo < len(lib.demos):
            raise ValueError(f"demo {self.settings.demo} not in the library (it has {len(lib.demos)})")
        self.library = lib
        self._entries = self._library_entries()
        self._lookup: RegistrationLibrary | None = None
        self.reset()

    # ---- policy API -------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> None:
        """Start a new episode (the agent is deterministic; ``seed`` is accepted for the API)."""
        self.log: list[SegmentDecision] = []
        self.plans: list[np.ndarray] = []  # each segment's joint targets (T, 16)
        self.warped: list[np.ndarray] = []  # each segment's warped tool poses (T, 2, 4, 4)
        self.reports: list[Any] = []  # each segment's trajopt report
        self.done = False
        self._plan: np.ndarray | None = None
        self._step = 0
        self._next_segment = 0

    def act(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """The next action; plans a new segment whenever the previous one is finished."""
        if not self.done and (self._plan is None or self._step >= len(self._plan)):
            self._look(observation)
        if self.done or self._plan is None:
            return self.env.hold_action()
        q = self._plan[self._step]
        self._step += 1
        return self.env.action_for(q)

    # ---- one look ---------------------------------------------------------------------------
    def _library_entries(self) -> list[tuple[int, int, Segment | None]]:
        """(demo, segment, Segment) for every segment; nearest mode adds (demo, -1, None) "done"."""
        out: list[tuple[int, int, Segment | None]] = [(i, k, s) for i, k, s in self.library.segments()]
        if self.settings.mode == "nearest":
            out += [(i, -1, None) for i, d in enumerate(self.library.demos) if d.final_points is not None]
        return out

    def _clouds(self) -> list[np.ndarray]:
        out = []
        for i, k, seg in self._entries:
            pts = seg.look_points if seg is not None else self.library.demos[i].final_points
            out.append(np.asarray(pts, dtype=float))
        return out

    def _choose(self, cloud: np.ndarray) -> tuple[int, int, float | None]:
        s = self.settings
        if s.mode == "sequential":
            demo = self.library.demos[s.demo]
            if self._next_segment >= len(demo.segments):
                return s.demo, -1, None
            k = self._next_segment
            self._next_segment += 1
            return s.demo, k, None
        if self._lookup is None:
            self._lookup = RegistrationLibrary(self._clouds(), "lookup", voxel=s.voxel,
                                               voxel_min_fraction=s.voxel_min_fraction, voxel_anchor=s.voxel_anchor)
        costs = self._lookup.costs(cloud)
        j = int(np.argmin(costs))
        i, k, _ = self._entries[j]
        return i, k, float(costs[j])

    def _look(self, observation: dict[str, np.ndarray]) -> None:
        s = self.settings
        cloud = np.asarray(observation["points"], dtype=float)
        y = voxel_downsample(cloud, s.voxel, s.voxel_min_fraction, s.voxel_anchor)
        if len(y) < MIN_VOXELS:
            raise ObjectOutOfView(f"the observed point cloud fills only {len(y)} voxels of {s.voxel} m (at "
                                  f"least {MIN_VOXELS} needed to register): the object is out of the head "
                                  "camera's view (off the table?)")
        if len(self.log) >= (s.max_segments if s.mode == "nearest" else len(self.library.demos[s.demo].segments)):
            self._finish()
            return
        demo, k, cost = self._choose(cloud)
        if k < 0:
            self._finish(demo, cost, len(y))
            return
        seg = self.library.demos[demo].segments[k]
        t0 = time.perf_counter()
        poses = warp_poses(self._register(seg, y), seg.tool_poses)
        t1 = time.perf_counter()
        joints, report, contact = self._optimise(seg, poses, observation)
        t2 = time.perf_counter()
        self.log.append(SegmentDecision(
            index=len(self.log), demo=demo, segment=k, segment_name=seg.name, cost=cost, n_points=len(y),
            registration_time=t1 - t0, trajopt_time=t2 - t1, trajopt_status=report.status,
            max_pos_error=float(np.max(report.pos_err)), max_rot_error=float(np.max(report.rot_err)),
            steps=len(joints), contact_pos_error=contact[0], contact_rot_error=contact[1]))
        self._plan = joints
        self.plans.append(joints)
        self.warped.append(poses)
        self.reports.append(report)
        self._step = 0

    def _register(self, seg: Segment, y: np.ndarray) -> Any:
        """The warp f from the segment's demonstration scene onto the observed one (``y``: the
        observed cloud, downsampled): TPS-RPM of the segment's look onto it."""
        s = self.settings
        x = voxel_downsample(np.asarray(seg.look_points, dtype=float), s.voxel, s.voxel_min_fraction, s.voxel_anchor)
        return tps_rpm_bij(x, y, self._transfer_settings).f

    def _finish(self, demo: int = -1, cost: float | None = None, n_points: int = 0) -> None:
        self.done = True
        self._plan = None
        self.log.append(SegmentDecision(len(self.log), demo, -1, "done", cost, n_points, 0.0, 0.0, "done",
                                        0.0, 0.0, 0, done=True))

    def _optimise(self, seg: Segment, poses: np.ndarray, observation: dict[str, np.ndarray]):
        """Joint targets (T, 16) following the warped poses, the trajopt report, and its largest
        (position, rotation) errors at the steps where a planned arm acts."""
        s = self.settings
        T = seg.steps
        knots = _knot_steps(seg.gripper, T, s.trajopt_steps)
        arms = acting_arms(seg.gripper) if s.plan_arms == "acting" else robot.ARMS
        cols = {arm: slice(8 * k, 8 * k + 7) for k, arm in enumerate(robot.ARMS)}
        demo = np.concatenate([seg.joints[:, cols[a]] for a in arms], axis=1)
        res = plan(self.env.planning_model, {a: poses[knots, robot.ARMS.index(a)] for a in arms}, demo[knots],
                   arms=arms, qpos=self._robot_qpos(observation), d_safe=s.d_safe,
                   props_only=_FINGER_BODIES)
        q = interpolate_joints(res.q, knots, T, demo if s.interpolation == "residual" else None)
        joints = np.empty((T, 16))
        for k, arm in enumerate(arms):
            joints[:, cols[arm]] = q[:, 7 * k:7 * k + 7]
        r = np.asarray(observation["robot"], dtype=float)
        for arm in robot.ARMS:
            if arm not in arms:  # idle: the demonstration's joints, from where the arm is
                offset = r[cols[arm]] - seg.joints[0, cols[arm]]
                fade = np.clip(1.0 - np.arange(T) / IDLE_BLEND_STEPS, 0.0, 1.0)[:, None]
                joints[:, cols[arm]] = seg.joints[:, cols[arm]] + fade * offset
        joints[:, 7], joints[:, 15] = seg.gripper[:, 0], seg.gripper[:, 1]
        acts = contact_steps(seg.gripper)[knots][:, [robot.ARMS.index(a) for a in arms]]
        contact = (float(np.max(res.report.pos_err[acts], initial=0.0)),
                   float(np.max(res.report.rot_err[acts], initial=0.0)))
        return joints, res.report, contact

    def _robot_qpos(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """A full configuration from the robot's own readings (no object state)."""
        m = self.env.planning_model
        q = default_qpos(m)
        pose = self.env.robot_pose
        fixed = {"torso_lift_joint": pose.torso, "head_pan_joint": pose.head_pan, "head_tilt_joint": pose.head_tilt}
        r = np.asarray(observation["robot"], dtype=float)
        for k, arm in enumerate(robot.ARMS):
            fixed.update(zip(robot.arm_joint_names(arm), r[8 * k:8 * k + 7]))
            for n in robot.finger_joint_names(arm):
                fixed[n] = 0.5 * r[8 * k + 7]
        for name, v in fixed.items():
            q[m.joint(name).qposadr[0]] = v
        return q

    def decisions(self) -> list[dict[str, Any]]:
        """The log of every look as JSON-friendly dicts."""
        return [d.as_dict() for d in self.log]


def acting_arms(gripper: np.ndarray) -> tuple[str, ...]:
    """The arms whose gripper command (T, 2) [left, right] is closed at some step of a segment
    (holding or grasping); both arms if neither is."""
    closed = np.asarray(gripper) < robot.GRIPPER_CLOSED_BELOW
    arms = tuple(a for k, a in enumerate(robot.ARMS) if closed[:, k].any())
    return arms or tuple(robot.ARMS)


def contact_steps(gripper: np.ndarray) -> np.ndarray:
    """(T, 2) [left, right]: the steps where an arm acts on the object: its gripper command (T, 2)
    is closed, or changes between this step and the next or the previous (grasp and release)."""
    g = np.asarray(gripper)
    out = g < robot.GRIPPER_CLOSED_BELOW
    change = np.diff(g, axis=0) != 0
    out[:-1] |= change
    out[1:] |= change
    return out


def interpolate_joints(q_knots: np.ndarray, knots: np.ndarray, T: int, demo: np.ndarray | None = None) -> np.ndarray:
    """Joints (T, k) at every step from the optimised ones at the steps ``knots``: linear in
    between, or, given the demonstration's joints ``demo`` (T, k), those plus the optimised
    steps' correction to them, the correction linear in between."""
    t = np.arange(T)
    base = np.zeros((T, q_knots.shape[1])) if demo is None else demo
    corr = q_knots - base[knots]
    return base + np.stack([np.interp(t, knots, corr[:, j]) for j in range(q_knots.shape[1])], axis=1)


def _knot_steps(gripper: np.ndarray, T: int, n: int) -> np.ndarray:
    """Time steps entering the optimisation: evenly spaced, plus every gripper change."""
    base = np.round(np.linspace(0, T - 1, max(2, min(T, n)))).astype(int)
    change = np.flatnonzero(np.any(np.diff(gripper, axis=0) != 0, axis=1))
    ev = np.concatenate([change, change + 1])
    return np.unique(np.clip(np.concatenate([base, ev]), 0, T - 1))


__all__ = ["INTERPOLATIONS", "AgentSettings", "ObjectOutOfView", "SegmentDecision", "TrajectoryTransferAgent", "MODES"]
