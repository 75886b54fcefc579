"""ShirtFold-v0's speed: env steps/s against the raw physics of the same model, per shirt size.

The cloth is a flexcomp shell with self-contact, so its physics costs more per step than the
rope's; the fold check (:func:`lfd_env.tasks.shirt.top_down_area` on a 1 cm grid) runs on every
env step and is timed on its own.
"""

from __future__ import annotations

from benchmarks.speed import Section
from benchmarks.speed.task_env import variant_rows
from lfd_env.props.cloth import SHIRT_SIZES


def run(quick: bool = False) -> Section:
    """Measure env.step, mj_step on the same model, the observation and the fold check, per size."""
    n_steps = 5 if quick else 20
    rows, sub = variant_rows("ShirtFold-v0", {s: {"size": s} for s in SHIRT_SIZES}, "size", "fold check", n_steps,
                             lambda env: {"vertices": len(env.physics.rope_bodies)})
    notes = [
        f"ShirtFold-v0, layout seed 0, arms holding still, 640x480 head camera; one env step = {sub} physics "
        "steps.",
        f"'physics-limited' = 1 / ({sub} x mj_step time) on the same model in the same run; 'env / physics "
        "limit' is the share of an env step spent in physics (the rest: the point cloud, the fold check, "
        f"Python). {n_steps} env steps and {sub * n_steps} mj_steps per figure.",
    ]
    return Section("Environment: ShirtFold-v0", rows, notes)
