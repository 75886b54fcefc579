"""A trained stable-baselines3 model as a policy of the suite's protocol (docs/policies.md)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np


class SB3Policy:
    """Acts with a model saved by ``lfd-bench rl train`` (``path``: its ``model.zip``).

    The env must be made as the model was trained (its ``run.json`` beside the model says how:
    ``eval_env_kwargs``); a mismatch in the action or observation spaces raises ``ValueError`` naming
    the settings to pass (``lfd-bench evaluate --env-kwargs``).

    Args:
        env: the environment.
        path: the model's zip file.
        deterministic: the policy's mean action (True) or a sample from it.
    """

    def __init__(self, env: Any, path: str, deterministic: bool = True) -> None:
        from stable_baselines3 import PPO, SAC

        p = Path(path)
        if not p.is_file():
            raise ValueError(f"no model at {p}")
        run_file = p.parent / "run.json"
        self.run = json.loads(run_file.read_text()) if run_file.is_file() else {}
        cls = {"ppo": PPO, "sac": SAC}.get(self.run.get("algo", "ppo"))
        if cls is None:
            raise ValueError(f"{run_file}: unknown algo {self.run.get('algo')!r}")
        self.model = cls.load(p, device="cpu")
        self.deterministic = bool(deterministic)
        self.done = False
        need = self.run.get("eval_env_kwargs", "the settings in its run.json")
        if env.action_space.shape != self.model.action_space.shape:
            raise ValueError(f"the env's actions {env.action_space.shape} are not the model's "
                             f"{self.model.action_space.shape}: make the env with {need}")
        self.keys = list(self.model.observation_space.spaces)
        for k in self.keys:
            if k not in env.observation_space.spaces or env.observation_space[k].shape != self.model.observation_space[k].shape:
                raise ValueError(f"the env's observation {k!r} does not match the model's: make the env with {need}")

    def reset(self, seed: int | None = None) -> None:
        self.done = False

    def act(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        obs = {k: observation[k] for k in self.keys}
        action, _ = self.model.predict(obs, deterministic=self.deterministic)
        return np.asarray(action, dtype=np.float32)


class SB3StatePolicy(SB3Policy):
    """:class:`SB3Policy` for a model trained on privileged state (``lfd-bench rl train --obs
    state``): ``lfd-bench evaluate`` then makes the env with ``obs_mode="state"`` and the
    leaderboard labels the entry privileged."""

    privileged = True
