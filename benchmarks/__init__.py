"""Experiments, leaderboard and speed measurements for lfd-env (console script ``lfd-bench``)."""

import os

# Headless machines have no display: render with EGL unless the user chose a backend
# (must happen before mujoco is first imported).
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"
