"""One evaluation episode: any policy, from a stored start state (the loop ``lfd-bench evaluate`` runs).

The policy protocol (``docs/policies.md``): a class constructed as ``Class(env, **kwargs)`` with
``reset(seed=None)`` and ``act(observation) -> action``; optional ``done`` (True: it has finished
and the episode ends), ``privileged`` (True: it reads the object state, so the env is made with
``obs_mode="state"``) and ``decisions()`` (a JSON-friendly list kept with the episode's result).

Built-in names stand for the suite's own entries: ``agent`` (the paper's agent with the task's
shipped demonstration), ``replay`` (that demonstration's actions sent blind), ``random`` and
``oracle`` (the task's scripted demonstrator, which reads the privileged rope state).
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

#: Built-in policies: name -> (spec, whether it takes the task's shipped demonstrations as ``library``).
BUILTIN_POLICIES = {
    "agent": ("policies.lfd:TrajectoryTransferAgent", True),
    "replay": ("policies.replay:OpenLoopReplay", True),
    "random": ("policies.random_policy:RandomPolicy", False),
    "oracle": (None, False),  # the task's scripted demonstrator
}

#: Why an episode ended without success (``None``: it succeeded).
FAILURE_CAUSES = ("physics_error", "step_limit", "time_limit", "policy_done", "policy_error", "bad_action")


@dataclass
class LoopEnd:
    """How :func:`run_loop` ended: env steps taken, the last observation and ``info`` (the
    reset's if no step was taken), why it stopped, and the exception behind a ``policy_error``
    or ``bad_action``."""

    steps: int
    obs: Any
    info: dict[str, Any]
    cause: str
    error: BaseException | None = None


#: Why :func:`run_loop` stops: the env's success (``terminated``), its truncation (a physics
#: error, or the TimeLimit wrapper: ``step_limit``), a limit of the loop, or the policy.
LOOP_ENDS = ("success", "physics_error", "step_limit", "time_limit", "policy_done", "policy_error", "bad_action")


def run_loop(env: Any, policy: Any, obs: Any, info: dict[str, Any], *, max_steps: int | None = None,
             time_limit: float | None = None, t0: float | None = None, stop_on_success: bool = True,
             after_act: Callable[[int], None] | None = None,
             after_step: Callable[[dict[str, Any], int], None] | None = None) -> LoopEnd:
    """The project's one episode loop: ask ``policy`` for an action, step ``env``, until a stop.

    Stops, in this order of checks: the wall time since ``t0`` passed ``time_limit`` s; ``max_steps``
    env steps taken; ``policy.act`` raised (``policy_error``); the policy says it is ``done``
    (checked after ``act``, which may finish it); ``env.step`` refused the action (a
    ``ValueError``: ``bad_action``); the env truncated the episode (``physics_error`` if its info
    names one, else ``step_limit``); the env reported success (``terminated``), unless
    ``stop_on_success`` is False (Table 1's protocol: the agent runs to its end and the knot is
    judged there). ``after_act(steps)`` runs after every successful ``act`` and ``after_step(info,
    steps)`` after every env step, ``steps`` counting the env steps taken so far. Exceptions are
    returned in :attr:`LoopEnd.error`, never raised.
    """
    t0 = time.perf_counter() if t0 is None else t0
    steps = 0
    while True:
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            return LoopEnd(steps, obs, info, "time_limit")
        if max_steps is not None and steps >= max_steps:
            return LoopEnd(steps, obs, info, "step_limit")
        try:
            action = policy.act(obs)
        except Exception as e:  # the policy's own failure ends its episode
            return LoopEnd(steps, obs, info, "policy_error", e)
        if after_act is not None:
            after_act(steps)
        if getattr(policy, "done", False):
            return LoopEnd(steps, obs, info, "policy_done")
        try:
            obs, _, terminated, truncated, info = env.step(action)
        except ValueError as e:  # a malformed or non-finite action
            return LoopEnd(steps, obs, info, "bad_action", e)
        steps += 1
        if after_step is not None:
            after_step(info, steps)
        if truncated:
            return LoopEnd(steps, obs, info, "physics_error" if info.get("physics_error") else "step_limit")
        if terminated and stop_on_success:
            return LoopEnd(steps, obs, info, "success")


def resolve_policy(policy: str, task: str, kwargs: dict[str, Any] | None = None) -> tuple[str, dict[str, Any]]:
    """The ``"package.module:Class"`` spec and constructor kwargs of a built-in name or a spec.

    Raises:
        ValueError: an unknown built-in name (a name without ``:``), or ``oracle`` for a task
            without a scripted demonstrator.
    """
    kwargs = dict(kwargs or {})
    if ":" in policy:
        return policy, kwargs
    if policy not in BUILTIN_POLICIES:
        raise ValueError(f"unknown policy {policy!r}: a built-in name ({', '.join(BUILTIN_POLICIES)}) "
                         "or a spec package.module:Class")
    spec, takes_library = BUILTIN_POLICIES[policy]
    if policy == "oracle":
        from policies.scripted import demonstrators

        found = demonstrators()
        if task not in found:
            raise ValueError(f"no scripted demonstrator (oracle) for {task}")
        spec = found[task]
    if takes_library and "library" not in kwargs:
        from benchmarks.tie import shipped_demos

        kwargs["library"] = str(shipped_demos(task))
    return spec, kwargs


def is_privileged(spec: str) -> bool:
    """Whether the policy class reads privileged state (its ``privileged`` attribute)."""
    import policies

    return bool(getattr(policies.load_class(spec), "privileged", False))


def run_policy_episode(job: dict[str, Any]) -> dict[str, Any]:
    """Run one episode; ``job``: ``task``, ``set``, ``index``, ``state``, ``seed``, ``spec``,
    ``kwargs``, ``env_kwargs``, ``max_steps`` (None: the task's limit) and ``time_limit`` (s).

    Never raises for what the policy does: an exception in the policy, a refused action or the
    time limit end the episode as a failure with its cause and message.
    """
    import gymnasium as gym

    import lfd_env  # noqa: F401  (registers the tasks)
    import policies

    t0 = time.perf_counter()
    out: dict[str, Any] = {"task": job["task"], "set": job["set"], "index": job["index"], "seed": job["seed"],
                           "success": False, "steps": 0, "failure": None, "error": None}
    obs_mode = "state" if is_privileged(job["spec"]) else "pointcloud"
    env = gym.make(job["task"], obs_mode=obs_mode, **(job.get("env_kwargs") or {}))
    policy = None
    try:
        obs, info = env.reset(seed=int(job["seed"]), options={"state": np.asarray(job["state"])})
        steps, cause = 0, None
        try:
            policy = policies.make(job["spec"], env, **(job.get("kwargs") or {}))
            policy.reset(seed=int(job["seed"]))
        except Exception as e:  # checked before the run by `lfd-bench evaluate`; a late failure is the episode's
            cause, out["error"] = "policy_error", f"{type(e).__name__}: {e}"
        if cause is None:
            end = run_loop(env, policy, obs, info, max_steps=job.get("max_steps"), time_limit=job["time_limit"], t0=t0)
            steps, info, cause = end.steps, end.info, end.cause
            if end.cause == "policy_error":
                out["error"] = f"{type(end.error).__name__}: {end.error}"
                out["traceback"] = "".join(traceback.format_exception(end.error, limit=-3))
            elif end.cause == "bad_action":
                out["error"] = str(end.error)
        out["success"] = bool(info.get("is_success", False))
        out["failure"] = None if out["success"] else cause
        out["steps"] = steps
        out["physics_error"] = info.get("physics_error")
        out["knot_type"] = info.get("knot_type")
        decisions = getattr(policy, "decisions", None)
        out["policy_info"] = decisions() if callable(decisions) else None
    finally:
        env.close()
    out["seconds"] = time.perf_counter() - t0
    return out
