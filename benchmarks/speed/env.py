"""Environment speed: env steps/s against the raw physics of the same model, observation cost."""

from __future__ import annotations

import time

import gymnasium as gym
import mujoco
import numpy as np

import lfd_env
from benchmarks.speed import Section
from lfd_env.camera import CameraParams
from lfd_env.topology import knot_type


def _time(fn, n: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


def run(quick: bool = False) -> Section:
    """Measure env.step, mj_step on the same model, and the observation's parts."""
    n_steps = 10 if quick else 40
    rows = []
    for cam in (CameraParams(), CameraParams(width=320, height=240)):
        env = gym.make("OverhandKnot-v0", camera=cam, disable_env_checker=True).unwrapped
        env.reset(seed=0)
        a = env.controller.normalise(env.controller.measured()).astype(np.float32)
        env.step(a)
        t_step = _time(lambda: env.step(a), n_steps)
        m, d = env.model, mujoco.MjData(env.model)
        d.qpos[:], d.qvel[:], d.ctrl[:] = env.data.qpos, env.data.qvel, env.data.ctrl
        t_mj = _time(lambda: mujoco.mj_step(m, d), 50 * n_steps)
        t_obs = _time(env._observation, n_steps)
        t_render = _time(lambda: env.camera.render_depth_and_segmentation(env.data), n_steps)
        rope = env.physics.rope_vertices()
        t_knot = _time(lambda: knot_type(rope, lift=(0, 0, 1)), n_steps)
        physics_per_step = env.n_substeps * t_mj
        rows.append({
            "camera": f"{cam.width}x{cam.height}",
            "env steps/s": 1.0 / t_step,
            "mj_step/s": 1.0 / t_mj,
            "physics-limited env steps/s": 1.0 / physics_per_step,
            "env / physics limit": physics_per_step / t_step,
            "obs ms": 1e3 * t_obs,
            "render depth+seg ms": 1e3 * t_render,
            "knot_type ms": 1e3 * t_knot,
            "real-time factor": env.control_dt / t_step,
        })
        env.close()
    notes = [
        "OverhandKnot-v0, seed 0, arms holding still; one env step = 0.1 s = 50 physics steps of 2 ms.",
        "'physics-limited' = 1 / (50 x mj_step time) on the same model in the same run; the ratio is the "
        "share of an env step spent in physics (the rest: rendering, point cloud, knot check, Python).",
        f"{n_steps} env steps and {50 * n_steps} mj_steps per figure; MUJOCO_GL as set "
        "(EGL by default on a headless machine).",
    ]
    return Section("Environment: OverhandKnot-v0", rows, notes)
