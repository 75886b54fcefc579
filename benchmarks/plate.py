"""``lfd-bench plate``: the paper's plate test on PlatePick-v0, a table per plate.

The paper picked up a plate with a two-arm motion, demonstrated on a round plate and executed,
with the same code as for the knots, on a rectangular one. Here a policy (``agent``: the paper's
agent with the shipped round-plate demonstration; ``oracle``: the scripted demonstrator, which
reads the plate's pose and knows its shape; or any ``package.module:Class``) picks up
``--trials`` seeded placements of each plate: the demonstration's 27 cm round plate, round ones
of 24 and 30 cm, an oval and a rectangle (:data:`lfd_env.tasks.plate.PLATES`), and the round
plate placed over twice the demonstration's range (``round_wide``). Trial ``i`` starts from
``env.reset(seed=base_seed + i)`` (the same placements for every policy; the default base seed
1000 is used by no other experiment, and nothing was tuned on it). An episode runs until the
policy is done (or the step or time limit) and is judged at its end.

Writes into ``--out``: ``trials.jsonl``, ``table.md``, ``table.json`` and
``frames/<plate>_<seed>.png`` (a side view before and after), as :mod:`benchmarks.variants`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from benchmarks import variants

TASK = "PlatePick-v0"
PLATES = ("round", "round_24", "round_30", "oval", "rect", "round_wide")
BASE_SEED = 1000


def side_camera(env: Any) -> Any:
    """A free camera looking at the plate's placements from the front left, above the table."""
    import mujoco

    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [0.5, 0.0, env.spec_scene.table.height + 0.08]
    cam.distance, cam.elevation, cam.azimuth = 0.9, -20.0, 160.0
    return cam


def env_kwargs(variant: str) -> dict[str, Any]:
    """The env's arguments for a row of the table."""
    if variant == "round_wide":
        return {"plate": "round", "placement": "wide"}
    return {"plate": variant}


def failed_parts(info: dict[str, Any]) -> list[str]:
    """Which parts of the success check an end ``info`` misses (``lift``, ``held``, ``steady``;
    empty for an ``info`` without the check's values)."""
    from lfd_env.tasks.plate import LIFT_MIN, STEADY_TIME

    if "lift" not in info:  # no check (a physics error's info, or no step taken)
        return []
    out = []
    if info["lift"] < LIFT_MIN:
        out.append("lift")
    if not (info.get("held_left") or info.get("held_right")):
        out.append("held")
    if info.get("steady_s", 0.0) < STEADY_TIME - 1e-9:
        out.append("steady")
    return out


def pick_metric(name: str) -> bool:
    """The success check's numbers kept in each record."""
    return name in ("lift", "steady_s", "plate_speed")


PLATE = variants.VariantBench(
    command="plate", task=TASK, key="plate", variants=PLATES, camera=side_camera, failed_parts=failed_parts,
    metric=pick_metric, not_done="not_lifted", success_word="lifted",
    judged="success as the task judges it at the episode's end (the plate's lowest point at least 10 cm above "
    "the table, held by both pads of a gripper, steady for 1 s).", noun="plate", env_kwargs=env_kwargs)


def run(policy: str, out: Path, plates: list[str], trials: int, base_seed: int = BASE_SEED, workers: int = 1,
        time_limit: float = 900.0, resume: bool = False, overwrite: bool = False, frames: bool = True,
        kwargs: dict[str, Any] | None = None, progress: bool = True) -> dict[str, Any]:
    """Run the table into ``out`` (:func:`benchmarks.variants.run`) and return its summary."""
    return variants.run(PLATE, policy, out, plates, trials, base_seed, workers, time_limit, resume, overwrite,
                        frames, kwargs, progress)


def add_parser(sub: Any) -> None:
    """Add ``plate`` to the ``lfd-bench`` subcommands."""
    variants.add_parser(sub, PLATE, "the paper's plate test: a policy picks up seeded placements of each plate",
                        __doc__, BASE_SEED)
