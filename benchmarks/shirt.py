"""``lfd-bench shirt``: the paper's T-shirt test on ShirtFold-v0, a table per shirt size.

The paper demonstrated the fold on a large shirt and executed it, with the same code as for the
knots, on a small one. Here a policy (``agent``: the paper's agent with the shipped large-shirt
demonstration; ``oracle``: the scripted demonstrator, which reads the cloth's vertices; or any
``package.module:Class``) folds ``--trials`` seeded layouts of each size. Trial ``i`` of a size
starts from ``env.reset(seed=base_seed + i)`` (the same layouts for every policy; the default
base seed 1000 is used by no other experiment, and nothing was tuned on it). An episode runs
until the policy is done (or the step or time limit) and is judged at its end.

Writes into ``--out``: ``trials.jsonl`` (one record per episode, appended as each ends, so an
interrupted run resumes with ``--resume``), ``table.md`` and ``table.json`` (successes per size
with Wilson 95 % intervals and the failures' causes) and ``frames/<size>_<seed>.png`` (the
top view before and after each episode).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from benchmarks import variants

TASK = "ShirtFold-v0"
SIZES = ("S", "M", "L")
BASE_SEED = 1000


def top_camera(env: Any) -> Any:
    """A free camera straight above the table's reach (the robot at the image's bottom)."""
    import mujoco

    from lfd_env.tasks.shirt import REACH_X

    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [0.5 * sum(REACH_X), 0.0, env.spec_scene.table.height]
    cam.distance, cam.elevation, cam.azimuth = 0.9, -90.0, 0.0
    return cam


def failed_parts(info: dict[str, Any]) -> list[str]:
    """Which parts of the fold check an end ``info`` misses (empty for a folded shirt, or an ``info``
    without the check's values)."""
    from lfd_env.tasks.shirt import AREA_MAX, HEM_TOL, SLEEVE_TOL

    if "area_ratio" not in info:  # no fold check (a physics error's info, or no step taken)
        return []
    out = [k for k, tol in (("left_sleeve", SLEEVE_TOL), ("right_sleeve", SLEEVE_TOL),
                            ("left_hem", HEM_TOL), ("right_hem", HEM_TOL)) if info.get(f"{k}_gap", 1.0) > tol]
    if info.get("area_ratio", 1.0) > AREA_MAX:
        out.append("area")
    if any(v is not None for v in dict(info.get("holding") or {}).values()):
        out.append("held")
    return out


def fold_metric(name: str) -> bool:
    """The fold check's numbers kept in each record."""
    return name.endswith("_gap") or name == "area_ratio"


SHIRT = variants.VariantBench(
    command="shirt", task=TASK, key="size", variants=SIZES, camera=top_camera, failed_parts=failed_parts,
    metric=fold_metric, not_done="not_folded", success_word="folded",
    judged="success as the task judges it at the episode's end (sleeve tips and hem corners within 0.2 of the body's "
    "length of their targets, top-down area at most 0.55 of the flat shirt's, released).", noun="shirt size")


def jobs_for(policy: str, sizes: list[str], trials: int, base_seed: int, time_limit: float,
             kwargs: dict[str, Any] | None = None, frames: Path | None = None) -> list[dict[str, Any]]:
    """One job per (size, trial), in that order."""
    return variants.jobs_for(SHIRT, policy, sizes, trials, base_seed, time_limit, kwargs, frames)


def run_trial(job: dict[str, Any]) -> dict[str, Any]:
    """One episode of ``job`` (see :func:`jobs_for`); never raises for what the policy does."""
    return variants.run_trial(SHIRT, job)


def summarise(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Per size: trials, successes, Wilson 95 % interval, failure causes and missed parts."""
    return variants.summarise(SHIRT, records)


def table_markdown(summary: dict[str, Any], header: dict[str, Any]) -> str:
    """The table as Markdown, with how it was made."""
    return variants.table_markdown(SHIRT, summary, header)


def run(policy: str, out: Path, sizes: list[str], trials: int, base_seed: int = BASE_SEED, workers: int = 1,
        time_limit: float = 900.0, resume: bool = False, overwrite: bool = False, frames: bool = True,
        kwargs: dict[str, Any] | None = None, progress: bool = True) -> dict[str, Any]:
    """Run the table into ``out`` (:func:`benchmarks.variants.run`) and return its summary."""
    return variants.run(SHIRT, policy, out, sizes, trials, base_seed, workers, time_limit, resume, overwrite,
                        frames, kwargs, progress)


def add_parser(sub: Any) -> None:
    """Add ``shirt`` to the ``lfd-bench`` subcommands."""
    variants.add_parser(sub, SHIRT, "the paper's T-shirt test: a policy folds seeded layouts of each shirt size",
                        __doc__, BASE_SEED)
