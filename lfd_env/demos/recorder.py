"""Record what a segment-marking policy does, and replay recorded demonstrations.

A policy marks its segments by setting ``segment_started`` (True on the step whose action is
the first of a new segment) and ``done``; scripted demonstrators
(:class:`policies.scripted.base.ScriptedDemonstrator`) do. Recording is generic: any policy
with those attributes can be recorded.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any, Callable

import mujoco
import numpy as np

from lfd_env.demos.format import Demonstration, DemoLibrary, Segment, check_library
from lfd_env.env import task_metrics


@dataclass
class ReplayResult:
    """Outcome of replaying one demonstration."""

    demo: int
    success: bool
    info: dict[str, Any]  # the task's own metrics at the end (lfd_env.env.task_metrics), e.g. knot_type
    steps: int
    physics_error: str | None

    @property
    def knot_type(self) -> str | None:
        """The knot tasks' ``knot_type`` at the end (None for a task that reports none)."""
        return self.info.get("knot_type")


def record_episode(env: Any, policy: Any, seed: int, *, segment_names: tuple[str, ...] = (),
                   max_steps: int | None = None, on_step: Callable[[Any], None] | None = None,
                   ) -> tuple[Demonstration, dict[str, Any]]:
    """Run ``policy`` in ``env`` from ``reset(seed=seed)`` and record its segments.

    Args:
        env: an lfd-env environment (unwrapped) with ``obs_mode="state"``.
        policy: marks segments (``segment_started``, ``done``), has ``reset`` and ``act``.
        seed: reset seed.
        segment_names: names of the segments, in order (default ``seg_k``).
        max_steps: give up after this many steps (default: the env's time limit, or 1000).
        on_step: called after every step with the env (e.g. to grab video frames).

    Returns:
        The demonstration and the last step's info.
    """
    env = env.unwrapped if hasattr(env, "unwrapped") else env
    obs, info = env.reset(seed=seed)
    policy.reset(seed)
    limit = max_steps or getattr(getattr(env, "spec", None), "max_episode_steps", None) or 1000
    segments: list[dict[str, Any]] = []
    for _ in range(limit):
        action = np.asarray(policy.act(obs), dtype=np.float32)
        if policy.done:
            break
        if policy.segment_started or not segments:
            k = len(segments)
            segments.append({"name": segment_names[k] if k < len(segment_names) else f"seg_{k}",
                             "look_points": obs["points"].copy(), "state": env.get_state(),
                             "actions": [], "joints": [], "tool_poses": [], "gripper": []})
        seg = segments[-1]
        q = env.joint_targets_of(action)
        seg["actions"].append(action)
        seg["joints"].append(q)
        seg["tool_poses"].append(env.physics.tool_poses_at(q))
        seg["gripper"].append(q[[7, 15]])
        obs, _, terminated, truncated, info = env.step(action)
        if on_step is not None:
            on_step(env)
        if truncated:
            break
    demo = Demonstration([Segment(**{k: np.array(v) if isinstance(v, list) else v for k, v in s.items()})
                          for s in segments],
                         {"seed": int(seed), "success": bool(info.get("is_success", False)),
                          "final_info": task_metrics(info)},
                         final_points=obs["points"].copy(), final_state=env.get_state())
    return demo, info


def simulator_mismatch(library: DemoLibrary) -> str | None:
    """Why replaying ``library`` here may not reproduce what was recorded: it was recorded with
    another MuJoCo version (recorded actions are open loop, and the rope's dynamics change between
    releases). None when the versions agree or the file does not say."""
    recorded = (library.attrs.get("versions") or {}).get("mujoco")
    if recorded and recorded != mujoco.__version__:
        where = f"{library.path}: " if library.path else ""
        return (f"{where}recorded with MuJoCo {recorded}, replayed with {mujoco.__version__}: the open-loop "
                f"actions may not reproduce the recorded outcome (lfd-env pins the version it was recorded with)")
    return None


def replay(env: Any, library: DemoLibrary, demo: int,
           on_step: Callable[[Any], None] | None = None) -> ReplayResult:
    """Re-execute demonstration ``demo`` from its saved start state with its recorded actions.

    Warns (RuntimeWarning) when the file was recorded with another MuJoCo version.

    Raises:
        IndexError: ``library`` has no demonstration ``demo``.
        DemoFileError: the file does not fit ``env`` (another task, states of another length,
            actions outside the action space: :func:`lfd_env.demos.format.check_library`).
    """
    env = env.unwrapped if hasattr(env, "unwrapped") else env
    n = len(library.demos)
    if not (isinstance(demo, (int, np.integer)) and 0 <= demo < n):
        where = f"{library.path}: " if library.path else ""
        raise IndexError(f"{where}no demonstration {demo!r}: the file holds {n} (0-{n - 1})")
    check_library(library, env)
    why = simulator_mismatch(library)
    if why:
        warnings.warn(why, RuntimeWarning, stacklevel=2)
    d = library.demos[demo]
    obs, info = env.reset(seed=int(d.attrs.get("seed", 0)), options={"state": d.segments[0].state})
    steps = 0
    for seg in d.segments:
        for a in seg.actions:
            obs, _, _, truncated, info = env.step(a)
            steps += 1
            if on_step is not None:
                on_step(env)
            if truncated:
                return ReplayResult(demo, False, task_metrics(info), steps, info.get("physics_error"))
    return ReplayResult(demo, bool(info.get("is_success")), task_metrics(info), steps, info.get("physics_error"))


def relook(env: Any, library: DemoLibrary) -> DemoLibrary:
    """The same demonstrations with their looks taken again by ``env``'s camera: each segment's
    ``look_points`` and the final ``final_points`` become what ``env`` observes when the recorded
    actions are replayed from the recorded start (states and actions are kept as they are).

    For a change of observation (e.g. the env's ``obs_sampling``) that leaves the dynamics alone.
    Raises ValueError if a replay does not pass through the recorded segment states' robot joints
    (a sign the dynamics differ from the recording's).
    """
    env = env.unwrapped if hasattr(env, "unwrapped") else env
    out = []
    for d in library.demos:
        obs, _ = env.reset(seed=int(d.attrs.get("seed", 0)), options={"state": d.segments[0].state})
        segments = []
        for seg in d.segments:
            state = env.get_state()
            if not np.allclose(state, seg.state, rtol=0, atol=1e-6):
                raise ValueError(f"demonstration seed {d.attrs.get('seed')}: the replay reaches segment {seg.name!r} "
                                 f"{np.abs(state - seg.state).max():.2e} from its recorded state")
            segments.append(Segment(seg.name, obs["points"].copy(), seg.state, seg.actions, seg.joints,
                                    seg.tool_poses, seg.gripper))
            for a in seg.actions:
                obs, *_ = env.step(a)
        out.append(Demonstration(segments, dict(d.attrs), final_points=obs["points"].copy(), final_state=d.final_state))
    return DemoLibrary(library.task_id, out, dict(library.attrs), library.path)
