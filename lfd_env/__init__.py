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

def registered_tasks() -> list[str]:
    """The task ids this package registers (the catalogue's, :mod:`lfd_env.catalogue`)."""
    from lfd_env import catalogue

    return catalogue.ids()


def _register() -> None:
    from lfd_env import catalogue

    catalogue.register_all(gym.register, gym.registry)


_register()
