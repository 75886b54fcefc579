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

import argparse
import json
import time
import traceback
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks import meta, results_io
from benchmarks.perturbation import wilson

TASK = "ShirtFold-v0"
SIZES = ("S", "M", "L")
BASE_SEED = 1000
#: Pixels of each of the two views (before, after) in a trial's frame.
FRAME_SIZE = (320, 240)


def top_camera(env: Any) -> Any:
    """A free camera straight above the table's reach (the robot at the image's bottom)."""
    import mujoco

    from lfd_env.tasks.shirt import REACH_X

    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [0.5 * sum(REACH_X), 0.0, env.spec_scene.table.height]
    cam.distance, cam.elevation, cam.azimuth = 0.9, -90.0, 0.0
    return cam


def save_frame(rgb: np.ndarray, path: Path) -> None:
    """Write ``rgb`` as a PNG of 128 colours (a table top, a shirt and grippers: a fifth of the size)."""
    from PIL import Image

    Image.fromarray(rgb).quantize(128).save(path, optimize=True)


def jobs_for(policy: str, sizes: list[str], trials: int, base_seed: int, time_limit: float,
             kwargs: dict[str, Any] | None = None, frames: Path | None = None) -> list[dict[str, Any]]:
    """One job per (size, trial), in that order."""
    from benchmarks.episode import resolve_policy

    spec, kw = resolve_policy(policy, TASK, kwargs)
    return [{"size": s, "seed": base_seed + i, "policy": policy, "spec": spec, "kwargs": kw, "time_limit": time_limit,
             "frames": None if frames is None else str(frames)} for s in sizes for i in range(trials)]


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


def run_trial(job: dict[str, Any]) -> dict[str, Any]:
    """One episode of ``job`` (see :func:`jobs_for`); never raises for what the policy does."""
    import gymnasium as gym

    import lfd_env  # noqa: F401
    import policies
    from benchmarks.episode import is_privileged, run_loop

    t0 = time.perf_counter()
    rec: dict[str, Any] = {"task": TASK, "size": job["size"], "seed": job["seed"], "policy": job["policy"],
                           "spec": job["spec"], "kwargs": job["kwargs"], "time_limit": job["time_limit"]}
    try:
        privileged = is_privileged(job["spec"])
    except Exception as e:  # a spec that does not load: the episode is the policy's failure
        rec.update(success=False, steps=0, end="policy_error", cause="policy_error", missed=[],
                   error="".join(traceback.format_exception_only(type(e), e)).strip()[-500:], wall_s=0.0)
        return rec
    env = gym.make(TASK, size=job["size"], obs_mode="state" if privileged else "pointcloud", disable_env_checker=True)
    try:
        obs, info = env.reset(seed=job["seed"])
        before = env.unwrapped.render_frame(top_camera(env.unwrapped), FRAME_SIZE) if job["frames"] else None
        try:
            policy = policies.make(job["spec"], env, **job["kwargs"])
            policy.reset(seed=job["seed"])
        except Exception as e:
            end_cause, error, steps = "policy_error", e, 0
        else:
            end = run_loop(env, policy, obs, info, time_limit=job["time_limit"], t0=t0, stop_on_success=False)
            end_cause, error, steps, info = end.cause, end.error, end.steps, end.info
        success = bool(info.get("is_success"))
        rec.update(success=success, steps=steps, end=end_cause,
                   cause=None if success else ("not_folded" if end_cause in ("policy_done", "success") else end_cause),
                   missed=[] if success else failed_parts(info),
                   **{k: round(float(v), 4) for k, v in info.items() if k.endswith("_gap") or k == "area_ratio"})
        if error is not None:
            rec["error"] = "".join(traceback.format_exception_only(type(error), error)).strip()[-500:]
        if job["frames"]:
            after = env.unwrapped.render_frame(top_camera(env.unwrapped), FRAME_SIZE)
            path = Path(job["frames"]) / f"{job['size']}_{job['seed']}.png"
            path.parent.mkdir(parents=True, exist_ok=True)
            save_frame(np.concatenate([before, after], axis=1), path)
    finally:
        env.close()
    rec["wall_s"] = round(time.perf_counter() - t0, 1)
    return rec


def summarise(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Per size: trials, successes, Wilson 95 % interval, failure causes and missed parts."""
    out = {}
    for s in SIZES:
        rows = [r for r in records if r["size"] == s]
        if not rows:
            continue
        k = sum(r["success"] for r in rows)
        lo, hi = wilson(k, len(rows))
        causes = Counter(r["cause"] for r in rows if not r["success"])
        missed = Counter(m for r in rows if not r["success"] for m in r.get("missed", []))
        out[s] = {"trials": len(rows), "successes": k, "wilson95": [round(lo, 3), round(hi, 3)],
                  "causes": dict(sorted(causes.items())), "missed": dict(sorted(missed.items())),
                  "failed_seeds": sorted(r["seed"] for r in rows if not r["success"])}
    return out


def table_markdown(summary: dict[str, Any], header: dict[str, Any]) -> str:
    """The table as Markdown, with how it was made."""
    lines = [f"# {TASK}: {header['policy']}, by shirt size", "", meta.header_markdown(header), "",
             f"Layout seeds {header['base_seed']}..{header['base_seed'] + header['trials'] - 1} of each size; "
             "success as the task judges it at the episode's end (sleeve tips and hem corners within 0.2 of "
             "the body's length of their targets, top-down area at most 0.55 of the flat shirt's, released).",
             "", "| size | folded | Wilson 95 % | failures: cause | parts missed | failed seeds |",
             "|---|---|---|---|---|---|"]
    for s, r in summary.items():
        causes = ", ".join(f"{c} {n}" for c, n in r["causes"].items()) or "-"
        missed = ", ".join(f"{c} {n}" for c, n in r["missed"].items()) or "-"
        seeds = ", ".join(str(x) for x in r["failed_seeds"]) or "-"
        lines.append(f"| {s} | {r['successes']}/{r['trials']} | {r['wilson95'][0]:.2f}-{r['wilson95'][1]:.2f} | "
                     f"{causes} | {missed} | {seeds} |")
    return "\n".join(lines) + "\n"


def _portable(kwargs: dict[str, Any]) -> dict[str, Any]:
    """``kwargs`` with a demonstration file named by its file name (the shipped one's path differs
    between installs)."""
    return {k: Path(v).name if k == "library" and isinstance(v, str) else v for k, v in kwargs.items()}


def _stored(path: Path, spec: str, kwargs: dict[str, Any], time_limit: float) -> list[dict[str, Any]]:
    """The records of a run in ``path`` to resume (refusing another kind of run or another policy)."""
    done = results_io.read_records(path) if path.exists() else []
    for r in done:
        if r.get("task") != TASK or "size" not in r or "seed" not in r:
            raise ValueError(f"{path} is not a run of lfd-bench shirt (a record without task {TASK}, size and seed)")
        same = ((r.get("spec"), _portable(r.get("kwargs", kwargs)), r.get("time_limit", time_limit))
                == (spec, _portable(kwargs), time_limit))
        if not same:
            raise ValueError(f"{path} holds another policy's run ({r.get('spec')}, {r.get('kwargs')}, time limit "
                             f"{r.get('time_limit')} s): resume it with the same --policy, --kwargs and --time-limit")
    return done


def run(policy: str, out: Path, sizes: list[str], trials: int, base_seed: int = BASE_SEED, workers: int = 1,
        time_limit: float = 900.0, resume: bool = False, overwrite: bool = False, frames: bool = True,
        kwargs: dict[str, Any] | None = None, progress: bool = True) -> dict[str, Any]:
    """Run the table into ``out`` and return its summary (see the module). The table counts the
    requested layouts only, whatever else a resumed run holds.

    Raises:
        ValueError: an unknown policy; ``out`` holding a run without ``resume`` or ``overwrite``, or
            (to resume) another kind of run or another policy's.
    """
    from benchmarks.episode import resolve_policy
    from benchmarks.runner import run_trials

    out = Path(out)
    spec, kw = resolve_policy(policy, TASK, kwargs)  # a bad policy is refused before anything is touched
    jobs = jobs_for(policy, sizes, trials, base_seed, time_limit, kwargs, out / "frames" if frames else None)
    results_io.check_out(out, ["trials.jsonl"], resume=resume, overwrite=overwrite)
    path = out / "trials.jsonl"
    done = _stored(path, spec, kw, time_limit) if resume else []
    if overwrite and not resume:
        for old in [path, out / "table.md", out / "table.json", *sorted((out / "frames").glob("*.png"))]:
            old.unlink(missing_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    have = {(r["size"], r["seed"]) for r in done}
    todo = [j for j in jobs if (j["size"], j["seed"]) not in have]
    header = {**meta.header(), "policy": policy, "spec": spec, "kwargs": kw, "sizes": sizes, "trials": trials,
              "base_seed": base_seed, "time_limit_s": time_limit, "workers": workers,
              "resumed_with": len(done) if resume else None}
    records = list(done)
    with open(path, "a") as f:
        for k, rec in enumerate(run_trials(run_trial, todo, workers=workers), 1):
            results_io.append_record(f, rec)
            records.append(rec)
            if progress:
                print(f"[{k}/{len(todo)}] {rec['size']} seed {rec['seed']}: "
                      f"{'folded' if rec['success'] else 'FAILED ' + str(rec['cause']) + ' ' + ','.join(rec['missed'])}"
                      f" ({rec['wall_s']:.0f} s)", flush=True)
    wanted = {(j["size"], j["seed"]) for j in jobs}
    summary = summarise([r for r in records if (r["size"], r["seed"]) in wanted])
    results_io.write_json(out / "table.json", {"header": header, "summary": summary})
    results_io.write_text(out / "table.md", table_markdown(summary, header))
    return summary


def _sizes(text: str) -> list[str]:
    sizes = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in sizes if s not in SIZES]
    if bad or not sizes:
        raise argparse.ArgumentTypeError(f"unknown sizes {bad or text!r}; sizes: {','.join(SIZES)}")
    return sizes


def add_parser(sub: Any) -> None:
    """Add ``shirt`` to the ``lfd-bench`` subcommands."""
    from benchmarks import args as argtypes
    from policies.cli_types import json_object

    p = sub.add_parser("shirt", help="the paper's T-shirt test: a policy folds seeded layouts of each shirt size",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", default="agent", help="agent, oracle, replay, random or package.module:Class")
    p.add_argument("--kwargs", type=json_object, default=None, metavar="JSON", help="the policy's arguments")
    p.add_argument("--sizes", type=_sizes, default=list(SIZES), help="e.g. S,M,L (default)")
    p.add_argument("--trials", type=argtypes.integer(1), default=20, help="layouts per size (default 20)")
    p.add_argument("--base-seed", type=argtypes.integer(0), default=BASE_SEED)
    p.add_argument("--workers", type=argtypes.integer(1), default=1)
    p.add_argument("--time-limit", type=argtypes.positive_float, default=900.0, help="s per episode")
    p.add_argument("--no-frames", action="store_true", help="do not write the before/after pictures")
    p.add_argument("--out", type=Path, required=True)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="continue a run in --out")
    g.add_argument("--overwrite", action="store_true", help="replace a run in --out")
    p.set_defaults(func=_main)


def _main(args: argparse.Namespace) -> int:
    from benchmarks.args import InputError

    try:
        summary = run(args.policy, args.out, args.sizes, args.trials, args.base_seed, args.workers, args.time_limit,
                      args.resume, args.overwrite, not args.no_frames, args.kwargs)
    except ValueError as e:  # a used --out, an unknown policy
        raise InputError(str(e)) from None
    print(json.dumps(summary, indent=1))
    print(f"wrote {args.out / 'table.md'}")
    return 0
