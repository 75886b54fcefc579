"""PlatePick-v0's speed: env steps/s against the raw physics of the same model, per plate.

The plate is a rigid body of 49 convex parts; the success check (its lowest point, its contacts
with the pads and its velocity) runs on every env step and is timed on its own.
"""

from __future__ import annotations

from benchmarks.speed import Section
from benchmarks.speed.task_env import variant_rows
from lfd_env.tasks.plate import PLATES


def run(quick: bool = False) -> Section:
    """Measure env.step, mj_step on the same model, the observation and the success check, per plate."""
    n_steps = 5 if quick else 20
    rows, sub = variant_rows("PlatePick-v0", {p: {"plate": p} for p in PLATES}, "plate", "success check", n_steps)
    notes = [
        f"PlatePick-v0, layout seed 0, arms holding still, 640x480 head camera; one env step = {sub} physics steps.",
        f"'physics-limited' = 1 / ({sub} x mj_step time) on the same model in the same run; 'env / physics "
        "limit' is the share of an env step spent in physics (the rest: the point cloud, the success check, "
        f"Python). {n_steps} env steps and {sub * n_steps} mj_steps per figure.",
    ]
    return Section("Environment: PlatePick-v0", rows, notes)
