"""A task's env speed per variant: env steps/s against the raw physics of the same model.

Shared by the speed sections of tasks with variants (the shirt's sizes, the plates).
"""

from __future__ import annotations

import time
from typing import Any, Callable

import gymnasium as gym
import mujoco
import numpy as np

import lfd_env  # noqa: F401


def _time(fn: Callable[[], Any], n: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


def variant_rows(task: str, variants: dict[str, dict[str, Any]], key: str, check: str, n_steps: int,
                 extra: Callable[[Any], dict[str, Any]] = lambda env: {}) -> tuple[list[dict[str, Any]], int]:
    """Per variant (``label -> env kwargs``): env.step, mj_step on the same model, the observation
    and the task's check (``_evaluate``, reported as ``check``), layout seed 0, arms still. Rows
    start with ``{key: label, **extra(env)}``. Returns the rows and the substeps per env step."""
    rows, sub = [], 0
    for label, kwargs in variants.items():
        env = gym.make(task, **kwargs, disable_env_checker=True).unwrapped
        env.reset(seed=0)
        a = env.controller.normalise(env.controller.measured()).astype(np.float32)
        env.step(a)
        t_step = _time(lambda: env.step(a), n_steps)
        m, d = env.model, mujoco.MjData(env.model)
        d.qpos[:], d.qvel[:], d.ctrl[:] = env.data.qpos, env.data.qvel, env.data.ctrl
        mujoco.mj_forward(m, d)
        t_mj = _time(lambda: mujoco.mj_step(m, d), env.n_substeps * n_steps)
        t_obs = _time(env._observation, n_steps)
        t_eval = _time(env._evaluate, n_steps)
        sub = env.n_substeps
        physics_per_step = sub * t_mj
        rows.append({
            key: label, **extra(env),
            "env steps/s": 1.0 / t_step,
            "mj_step/s": 1.0 / t_mj,
            "physics-limited env steps/s": 1.0 / physics_per_step,
            "env / physics limit": physics_per_step / t_step,
            "obs ms": 1e3 * t_obs,
            f"{check} ms": 1e3 * t_eval,
            "real-time factor": env.control_dt / t_step,
        })
        env.close()
    return rows, sub
