"""ShirtFold-v0's speed: env steps/s against the raw physics of the same model, per shirt size.

The cloth is a flexcomp shell with self-contact, so its physics costs more per step than the
rope's; the fold check (:func:`lfd_env.tasks.shirt.top_down_area` on a 1 cm grid) runs on every
env step and is timed on its own.
"""

from __future__ import annotations

import time

import gymnasium as gym
import mujoco
import numpy as np

import lfd_env  # noqa: F401
from benchmarks.speed import Section
from lfd_env.props.cloth import SHIRT_SIZES


def _time(fn, n: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


def run(quick: bool = False) -> Section:
    """Measure env.step, mj_step on the same model, the observation and the fold check, per size."""
    n_steps = 5 if quick else 20
    rows = []
    for size in SHIRT_SIZES:
        env = gym.make("ShirtFold-v0", size=size, disable_env_checker=True).unwrapped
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
        physics_per_step = env.n_substeps * t_mj
        rows.append({
            "size": size,
            "vertices": len(env.physics.rope_bodies),
            "env steps/s": 1.0 / t_step,
            "mj_step/s": 1.0 / t_mj,
            "physics-limited env steps/s": 1.0 / physics_per_step,
            "env / physics limit": physics_per_step / t_step,
            "obs ms": 1e3 * t_obs,
            "fold check ms": 1e3 * t_eval,
            "real-time factor": env.control_dt / t_step,
        })
        env.close()
    sub = env.n_substeps
    notes = [
        f"ShirtFold-v0, layout seed 0, arms holding still, 640x480 head camera; one env step = {sub} physics "
        "steps.",
        f"'physics-limited' = 1 / ({sub} x mj_step time) on the same model in the same run; 'env / physics "
        "limit' is the share of an env step spent in physics (the rest: the point cloud, the fold check, "
        f"Python). {n_steps} env steps and {sub * n_steps} mj_steps per figure.",
    ]
    return Section("Environment: ShirtFold-v0", rows, notes)
