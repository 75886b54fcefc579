"""One seeded training run of a stable-baselines3 algorithm on a task (``lfd-bench rl train``).

The run's folder holds ``monitor.csv`` (every finished episode: return, length, wall time,
success), ``progress.csv`` (SB3's training log), ``checkpoints/``, ``model.zip`` and ``run.json``
(what was run: algorithm, task, observation, reward, steps, seed, every setting, versions).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym

from benchmarks.rl import config

ALGOS = ("ppo", "sac")
OBS = ("pointcloud", "state")
REWARDS = ("sparse", "dense")


def env_kwargs(obs: str, reward: str) -> dict[str, Any]:
    """The env's keyword arguments for a run (:data:`benchmarks.rl.config.ENV`, JSON-friendly)."""
    if obs not in OBS or reward not in REWARDS:
        raise ValueError(f"obs must be one of {OBS} and reward one of {REWARDS}, got {obs!r}, {reward!r}")
    return {**config.ENV, "obs_mode": "state" if obs == "state" else "pointcloud", "reward_mode": reward}


def eval_env_kwargs() -> dict[str, Any]:
    """What ``lfd-bench evaluate --env-kwargs`` needs for a trained model (its actions and observations)."""
    return {k: config.ENV[k] for k in ("control_mode", "obs_points", "camera")}


def make_env(task: str, obs: str, reward: str, monitor: Path | None = None,
             episode_steps: int = config.EPISODE_STEPS) -> gym.Env:
    """The training env: the task with :func:`env_kwargs`, episodes of
    :data:`~benchmarks.rl.config.EPISODE_STEPS`, only the object's state and the robot as
    observation in ``obs="state"`` (no point cloud), and SB3's ``Monitor``."""
    import lfd_env  # noqa: F401  (registers the tasks)
    from stable_baselines3.common.monitor import Monitor

    env = gym.make(task, max_episode_steps=episode_steps, disable_env_checker=True, **env_kwargs(obs, reward))
    if obs == "state":
        env = gym.wrappers.FilterObservation(env, [k for k in env.observation_space.spaces if k != "points"])
    return Monitor(env, filename=None if monitor is None else str(monitor), info_keywords=("is_success",))


def train(algo: str, task: str, obs: str, reward: str, steps: int, seed: int, out: Path,
          overrides: dict[str, Any] | None = None, episode_steps: int = config.EPISODE_STEPS) -> dict[str, Any]:
    """Train, save and describe one run in ``out`` (created; must not hold a run). Returns run.json's
    content. ``overrides``: hyperparameters replacing :data:`~benchmarks.rl.config.ALGOS`'s (smoke tests)."""
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import CheckpointCallback
    from stable_baselines3.common.logger import configure

    from benchmarks.meta import versions
    from policies.rl.features import PointNetExtractor

    if algo not in ALGOS:
        raise ValueError(f"unknown algo {algo!r}; supported: {ALGOS}")
    out = Path(out)
    if (out / "run.json").exists():
        raise ValueError(f"{out} already holds a run")
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)  # one core per run: two runs side by side on this machine
    hyper = {**config.ALGOS[algo], **(overrides or {})}
    env = make_env(task, obs, reward, monitor=out / "monitor.csv", episode_steps=episode_steps)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    policy_kwargs = {"features_extractor_class": PointNetExtractor, "features_extractor_kwargs": dict(config.FEATURES),
                     "net_arch": list(config.NET_ARCH)}
    cls = {"ppo": PPO, "sac": SAC}[algo]
    model = cls("MultiInputPolicy", env, seed=seed, policy_kwargs=policy_kwargs, verbose=0, **hyper)
    model.set_logger(configure(str(out), ["csv"]))
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps, progress_bar=False,
                callback=CheckpointCallback(save_freq=max(steps // 5, 1), save_path=str(out / "checkpoints")))
    model.save(out / "model.zip")
    env.close()
    run = {"algo": algo, "task": task, "obs": obs, "reward": reward, "steps": steps, "seed": seed,
           "hyperparameters": hyper, "features": config.FEATURES, "net_arch": config.NET_ARCH,
           "env_kwargs": env_kwargs(obs, reward), "eval_env_kwargs": eval_env_kwargs(),
           "episode_steps": episode_steps,
           "seconds": time.perf_counter() - t0, "versions": versions()}
    (out / "run.json").write_text(json.dumps(run, indent=2, default=list) + "\n")
    return run
