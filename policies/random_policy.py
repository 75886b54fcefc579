"""A lower bound: uniformly random actions, seeded per episode."""

from __future__ import annotations

from typing import Any

import numpy as np


class RandomPolicy:
    """Actions drawn uniformly from the env's action space; ``reset(seed)`` reseeds the draws, so
    an episode's actions are a function of its seed. Never done: it acts until the episode ends."""

    privileged = False

    def __init__(self, env: Any) -> None:
        self.space = env.action_space
        self.done = False
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        """Reseed the draws."""
        self._rng = np.random.default_rng(seed)

    def act(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """A uniform draw in [low, high]."""
        lo, hi = self.space.low, self.space.high
        return self._rng.uniform(lo, hi).astype(self.space.dtype)
