"""The base of scripted demonstrators: privileged policies that plan one segment at a time.

A segment follows the paper's pattern: look (read the rope), grasp, move, release. At the start
of each segment the demonstrator reads the privileged rope state from the observation
(``obs_mode="state"``), plans gripper keyframes relative to rope features
(:meth:`ScriptedDemonstrator.keyframes`), turns them into joint targets
(:func:`policies.scripted.motion.plan_segment`) and then emits one target per step.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd_env import robot
from policies.scripted.motion import Keyframe, SegmentPlan, plan_segment
from policies.scripted.rope_features import down_pose

#: Where the grippers wait between segments: raised beside the table, out of the camera's view.
READY = {
    "left": down_pose(np.array([0.35, 0.5, 0.9]), np.array([1.0, 0.0, 0.0])),
    "right": down_pose(np.array([0.35, -0.5, 0.9]), np.array([1.0, 0.0, 0.0])),
}


class ScriptedDemonstrator:
    """Base class. Subclasses set :attr:`SEGMENTS` and implement :meth:`keyframes`.

    Attributes:
        privileged: always True: scripted demonstrators read the object state.
        segment: index of the segment being executed (-1 before the first).
        segment_started: True on the step whose action is the first of a new segment
            (the recorder snapshots the "look" then).
        done: True once every segment has been executed (``act`` then holds still).
        plans: the executed :class:`SegmentPlan` of each segment.
    """

    privileged = True
    SEGMENTS: tuple[str, ...] = ()
    #: Passed to :func:`policies.scripted.motion.plan_segment` (``guard_refine``).
    GUARD_REFINE = False
    #: Passed to :func:`policies.scripted.motion.plan_segment` (``joint_transit``, rad; None: off).
    JOINT_TRANSIT: float | None = None
    #: Passed to :func:`policies.scripted.motion.plan_segment` (``local_ik``).
    LOCAL_IK = False
    #: Passed to :func:`policies.scripted.motion.plan_segment` (``ik_at_gap``).
    IK_AT_GAP = False
    #: Motion parameters a caller may change (``Class(env, name=value)``, ``lfd-demos record
    #: --params``): name -> (segment index, or a tuple of the segments it applies to, keyword
    #: argument of that segment's keyframe function). Unset ones keep the module's defaults, so
    #: the shipped demonstrations replay.
    PARAMS: dict[str, tuple[int | tuple[int, ...], str]] = {}
    #: The observation's key of the object's privileged state the keyframes are planned from.
    STATE_KEY = "rope"

    def __init__(self, env: Any, **params: float) -> None:
        unknown = sorted(set(params) - set(self.PARAMS))
        if unknown:
            raise ValueError(f"{type(self).__name__} has no motion parameters {unknown}; "
                             f"known: {sorted(self.PARAMS) or 'none'}")
        for name, v in params.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
                raise ValueError(f"motion parameter {name} must be a finite number, got {v!r}")
        self.params = {k: float(v) for k, v in sorted(params.items())}
        self.env = env.unwrapped if hasattr(env, "unwrapped") else env
        if self.env.obs_mode != "state":
            raise ValueError("scripted demonstrators read the object's state: make the env with obs_mode='state'")
        if self.env.control_mode != "pd_joint_pos":
            raise ValueError("scripted demonstrators emit joint targets: use control_mode='pd_joint_pos'")
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        """Start again from the first segment."""
        self.segment = -1
        self.segment_started = False
        self.done = False
        self.plans: list[SegmentPlan] = []
        self._step = 0

    def keyframes(self, k: int, rope: np.ndarray) -> list[Keyframe]:
        """Gripper keyframes of segment ``k`` given the rope's vertices (base frame)."""
        raise NotImplementedError

    def segment_kwargs(self, k: int) -> dict[str, float]:
        """The keyword arguments of segment ``k``'s keyframe function set by :attr:`params`."""
        def applies(seg: int | tuple[int, ...]) -> bool:
            return k in seg if isinstance(seg, tuple) else k == seg

        return {self.PARAMS[name][1]: v for name, v in self.params.items() if applies(self.PARAMS[name][0])}

    def act(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """The next joint-target action (pd_joint_pos)."""
        env = self.env
        self.segment_started = False
        if self.done:
            return env.hold_action()
        if self.segment < 0 or self._step >= len(self.plans[-1].joints):
            self.segment += 1
            if self.segment >= len(self.SEGMENTS):
                self.done = True
                return env.hold_action()
            rope = np.asarray(observation[self.STATE_KEY], dtype=float)
            kfs = self.keyframes(self.segment, rope)
            target = env.joint_targets
            gaps = {a: float(target[robot.gripper_index(a)]) for a in robot.ARMS}
            # privileged: the full configuration (the demonstrator also reads the rope's state)
            self.plans.append(plan_segment(env.planning_model, env.data.qpos.copy(), target, gaps, kfs,
                                           env.control_dt, guard_refine=self.GUARD_REFINE,
                                           joint_transit=self.JOINT_TRANSIT, local_ik=self.LOCAL_IK,
                                           ik_at_gap=self.IK_AT_GAP))
            self._step = 0
            self.segment_started = True
        q = self.plans[-1].joints[self._step]
        self._step += 1
        return env.action_for(q)
