"""lfd-env: a simulated PR2 learning manipulation from demonstrations by non-rigid registration.

``import lfd_env`` registers every task id that works end to end with Gymnasium::

    import gymnasium as gym
    import lfd_env

    env = gym.make("OverhandKnot-v0")
"""

from __future__ import annotations

import os

# Headless machines have no display: render with EGL unless the user chose a backend.
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

import gymnasium as gym  # noqa: E402

__version__ = "0.1.0"

#: Task id -> (entry point, max_episode_steps at 10 Hz). Only tasks that work end to end.
TASKS: dict[str, tuple[str, int]] = {
    "OverhandKnot-v0": ("lfd_env.tasks.knots:OverhandKnotEnv", 600),
    "FigureEightKnot-v0": ("lfd_env.tasks.knots:FigureEightKnotEnv", 700),
    "DoubleOverhandKnot-v0": ("lfd_env.tasks.knots:DoubleOverhandKnotEnv", 700),
    "SquareKnot-v0": ("lfd_env.tasks.knots:SquareKnotEnv", 800),
    "CloveHitch-v0": ("lfd_env.tasks.clove:CloveHitchEnv", 700),
}


def registered_tasks() -> list[str]:
    """The task ids this package registers."""
    return list(TASKS)


def _register() -> None:
    for task_id, (entry, steps) in TASKS.items():
        if task_id not in gym.registry:
            gym.register(id=task_id, entry_point=entry, max_episode_steps=steps)


_register()
