"""A task's table over its variants (shirt sizes, plate shapes): the machinery of ``lfd-bench
shirt`` and ``lfd-bench plate``.

A :class:`VariantBench` says which task, which env argument names the variant (``size``,
``plate``), how to look at an episode and how to name what a failed one missed. A policy runs
``trials`` seeded layouts of each variant: trial ``i`` starts from ``env.reset(seed=base_seed +
i)``, the same layouts for every policy, runs until the policy is done (or the step or time
limit) and is judged at its end. Into ``out``: ``trials.jsonl`` (one record per episode, appended
as each ends, so an interrupted run resumes), ``table.md`` and ``table.json`` (successes per
variant with Wilson 95 % intervals, failure causes and missed parts) and
``frames/<variant>_<seed>.png`` (before and after each episode).
"""

from __future__ import annotations

import argparse
import json
import time
import traceback
from collections import Counter
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, Callable

import numpy as np

from benchmarks import meta, results_io
from benchmarks.perturbation import wilson

#: Pixels of each of the two views (before, after) in a trial's frame.
FRAME_SIZE = (320, 240)


@dataclass(frozen=True)
class VariantBench:
    """What one task's variant table needs (module-level functions only: jobs are pickled).

    Attributes:
        command: the ``lfd-bench`` subcommand.
        task: the Gymnasium id.
        key: the env argument naming the variant (also the records' and the table's column).
        variants: its values, in the table's order.
        camera: ``camera(env)``: the free camera of the before/after frames.
        failed_parts: ``failed_parts(info)``: what an episode's end ``info`` misses.
        metric: ``metric(name)``: the ``info`` entries (numbers) kept in each record.
        not_done: the cause of a failure that ended without an error (e.g. ``not_folded``).
        success_word: the table's column of successes (e.g. ``folded``).
        judged: a sentence saying how success is judged.
        noun: the variant in the table's title (e.g. ``shirt size``).
        env_kwargs: ``env_kwargs(variant)``: the env's arguments for a variant (default
            ``{key: variant}``).
    """

    command: str
    task: str
    key: str
    variants: tuple[str, ...]
    camera: Callable[[Any], Any]
    failed_parts: Callable[[dict[str, Any]], list[str]]
    metric: Callable[[str], bool]
    not_done: str
    success_word: str
    judged: str
    noun: str
    env_kwargs: Callable[[str], dict[str, Any]] | None = None

    def kwargs_of(self, variant: str) -> dict[str, Any]:
        """The env's arguments for ``variant``."""
        return {self.key: variant} if self.env_kwargs is None else self.env_kwargs(variant)


def save_frame(rgb: np.ndarray, path: Path) -> None:
    """Write ``rgb`` as a PNG of 128 colours (a table top, an object and grippers: a fifth of the size)."""
    from PIL import Image

    Image.fromarray(rgb).quantize(128).save(path, optimize=True)


def jobs_for(bench: VariantBench, policy: str, variants: list[str], trials: int, base_seed: int, time_limit: float,
             kwargs: dict[str, Any] | None = None, frames: Path | None = None) -> list[dict[str, Any]]:
    """One job per (variant, trial), in that order."""
    from benchmarks.episode import resolve_policy

    spec, kw = resolve_policy(policy, bench.task, kwargs)
    return [{bench.key: v, "seed": base_seed + i, "policy": policy, "spec": spec, "kwargs": kw, "time_limit": time_limit,
             "frames": None if frames is None else str(frames)} for v in variants for i in range(trials)]


def run_trial(bench: VariantBench, job: dict[str, Any]) -> dict[str, Any]:
    """One episode of ``job`` (see :func:`jobs_for`); never raises for what the policy does."""
    import gymnasium as gym

    import lfd_env  # noqa: F401
    import policies
    from benchmarks.episode import is_privileged, run_loop

    t0 = time.perf_counter()
    rec: dict[str, Any] = {"task": bench.task, bench.key: job[bench.key], "seed": job["seed"], "policy": job["policy"],
                           "spec": job["spec"], "kwargs": job["kwargs"], "time_limit": job["time_limit"]}
    try:
        privileged = is_privileged(job["spec"])
    except Exception as e:  # a spec that does not load: the episode is the policy's failure
        rec.update(success=False, steps=0, end="policy_error", cause="policy_error", missed=[],
                   error="".join(traceback.format_exception_only(type(e), e)).strip()[-500:], wall_s=0.0)
        return rec
    env = gym.make(bench.task, **bench.kwargs_of(job[bench.key]), obs_mode="state" if privileged else "pointcloud",
                   disable_env_checker=True)
    try:
        obs, info = env.reset(seed=job["seed"])
        before = env.unwrapped.render_frame(bench.camera(env.unwrapped), FRAME_SIZE) if job["frames"] else None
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
                   cause=None if success else (bench.not_done if end_cause in ("policy_done", "success") else end_cause),
                   missed=[] if success else bench.failed_parts(info),
                   **{k: round(float(v), 4) for k, v in info.items() if bench.metric(k)})
        if error is not None:
            rec["error"] = "".join(traceback.format_exception_only(type(error), error)).strip()[-500:]
        if job["frames"]:
            after = env.unwrapped.render_frame(bench.camera(env.unwrapped), FRAME_SIZE)
            path = Path(job["frames"]) / f"{job[bench.key]}_{job['seed']}.png"
            path.parent.mkdir(parents=True, exist_ok=True)
            save_frame(np.concatenate([before, after], axis=1), path)
    finally:
        env.close()
    rec["wall_s"] = round(time.perf_counter() - t0, 1)
    return rec


def summarise(bench: VariantBench, records: list[dict[str, Any]]) -> dict[str, Any]:
    """Per variant: trials, successes, Wilson 95 % interval, failure causes and missed parts."""
    out = {}
    for v in bench.variants:
        rows = [r for r in records if r[bench.key] == v]
        if not rows:
            continue
        k = sum(r["success"] for r in rows)
        lo, hi = wilson(k, len(rows))
        causes = Counter(r["cause"] for r in rows if not r["success"])
        missed = Counter(m for r in rows if not r["success"] for m in r.get("missed", []))
        out[v] = {"trials": len(rows), "successes": k, "wilson95": [round(lo, 3), round(hi, 3)],
                  "causes": dict(sorted(causes.items())), "missed": dict(sorted(missed.items())),
                  "failed_seeds": sorted(r["seed"] for r in rows if not r["success"])}
    return out


def table_markdown(bench: VariantBench, summary: dict[str, Any], header: dict[str, Any]) -> str:
    """The table as Markdown, with how it was made."""
    lines = [f"# {bench.task}: {header['policy']}, by {bench.noun}", "", meta.header_markdown(header), "",
             f"Layout seeds {header['base_seed']}..{header['base_seed'] + header['trials'] - 1} of each {bench.key}; "
             f"{bench.judged}", "",
             f"| {bench.key} | {bench.success_word} | Wilson 95 % | failures: cause | parts missed | failed seeds |",
             "|---|---|---|---|---|---|"]
    for v, r in summary.items():
        causes = ", ".join(f"{c} {n}" for c, n in r["causes"].items()) or "-"
        missed = ", ".join(f"{c} {n}" for c, n in r["missed"].items()) or "-"
        seeds = ", ".join(str(x) for x in r["failed_seeds"]) or "-"
        lines.append(f"| {v} | {r['successes']}/{r['trials']} | {r['wilson95'][0]:.2f}-{r['wilson95'][1]:.2f} | "
                     f"{causes} | {missed} | {seeds} |")
    return "\n".join(lines) + "\n"


def _portable(kwargs: dict[str, Any]) -> dict[str, Any]:
    """``kwargs`` with a demonstration file named by its file name (the shipped one's path differs
    between installs)."""
    return {k: Path(v).name if k == "library" and isinstance(v, str) else v for k, v in kwargs.items()}


def _stored(bench: VariantBench, path: Path, spec: str, kwargs: dict[str, Any], time_limit: float) -> list[dict[str, Any]]:
    """The records of a run in ``path`` to resume (refusing another kind of run or another policy)."""
    done = results_io.read_records(path) if path.exists() else []
    for r in done:
        if r.get("task") != bench.task or bench.key not in r or "seed" not in r:
            raise ValueError(f"{path} is not a run of lfd-bench {bench.command} (a record without task {bench.task}, "
                             f"{bench.key} and seed)")
        same = ((r.get("spec"), _portable(r.get("kwargs", kwargs)), r.get("time_limit", time_limit))
                == (spec, _portable(kwargs), time_limit))
        if not same:
            raise ValueError(f"{path} holds another policy's run ({r.get('spec')}, {r.get('kwargs')}, time limit "
                             f"{r.get('time_limit')} s): resume it with the same --policy, --kwargs and --time-limit")
    return done


def run(bench: VariantBench, policy: str, out: Path, variants: list[str], trials: int, base_seed: int,
        workers: int = 1, time_limit: float = 900.0, resume: bool = False, overwrite: bool = False,
        frames: bool = True, kwargs: dict[str, Any] | None = None, progress: bool = True) -> dict[str, Any]:
    """Run the table into ``out`` and return its summary (see the module). The table counts the
    requested layouts only, whatever else a resumed run holds.

    Raises:
        ValueError: an unknown policy; ``out`` holding a run without ``resume`` or ``overwrite``, or
            (to resume) another kind of run or another policy's.
    """
    from benchmarks import runner
    from benchmarks.episode import resolve_policy

    out = Path(out)
    spec, kw = resolve_policy(policy, bench.task, kwargs)  # a bad policy is refused before anything is touched
    jobs = jobs_for(bench, policy, variants, trials, base_seed, time_limit, kwargs, out / "frames" if frames else None)
    results_io.check_out(out, ["trials.jsonl"], resume=resume, overwrite=overwrite)
    path = out / "trials.jsonl"
    done = _stored(bench, path, spec, kw, time_limit) if resume else []
    if overwrite and not resume:
        for old in [path, out / "table.md", out / "table.json", *sorted((out / "frames").glob("*.png"))]:
            old.unlink(missing_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    have = {(r[bench.key], r["seed"]) for r in done}
    todo = [j for j in jobs if (j[bench.key], j["seed"]) not in have]
    header = {**meta.header(), "policy": policy, "spec": spec, "kwargs": kw, f"{bench.key}s": variants,
              "trials": trials, "base_seed": base_seed, "time_limit_s": time_limit, "workers": workers,
              "resumed_with": len(done) if resume else None}
    records = list(done)
    with open(path, "a") as f:
        for k, rec in enumerate(runner.run_trials(partial(run_trial, bench), todo, workers=workers), 1):
            results_io.append_record(f, rec)
            records.append(rec)
            if progress:
                print(f"[{k}/{len(todo)}] {rec[bench.key]} seed {rec['seed']}: "
                      f"{bench.success_word if rec['success'] else 'FAILED ' + str(rec['cause']) + ' ' + ','.join(rec['missed'])}"
                      f" ({rec['wall_s']:.0f} s)", flush=True)
    wanted = {(j[bench.key], j["seed"]) for j in jobs}
    summary = summarise(bench, [r for r in records if (r[bench.key], r["seed"]) in wanted])
    results_io.write_json(out / "table.json", {"header": header, "summary": summary})
    results_io.write_text(out / "table.md", table_markdown(bench, summary, header))
    return summary


def add_parser(sub: Any, bench: VariantBench, help_text: str, description: str, base_seed: int) -> None:
    """Add ``bench.command`` to the ``lfd-bench`` subcommands."""
    from benchmarks import args as argtypes
    from policies.cli_types import json_object

    def variant_list(text: str) -> list[str]:
        names = [s.strip() for s in text.split(",") if s.strip()]
        bad = [s for s in names if s not in bench.variants]
        if bad or not names:
            raise argparse.ArgumentTypeError(f"unknown {bench.key}s {bad or text!r}; {bench.key}s: {','.join(bench.variants)}")
        return names

    p = sub.add_parser(bench.command, help=help_text, description=description,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policy", default="agent", help="agent, oracle, replay, random or package.module:Class")
    p.add_argument("--kwargs", type=json_object, default=None, metavar="JSON", help="the policy's arguments")
    p.add_argument(f"--{bench.key}s", dest="variants", type=variant_list, default=list(bench.variants),
                   help=f"e.g. {','.join(bench.variants)} (default)")
    p.add_argument("--trials", type=argtypes.integer(1), default=20, help=f"layouts per {bench.key} (default 20)")
    p.add_argument("--base-seed", type=argtypes.integer(0), default=base_seed)
    p.add_argument("--workers", type=argtypes.integer(1), default=1)
    p.add_argument("--time-limit", type=argtypes.positive_float, default=900.0, help="s per episode")
    p.add_argument("--no-frames", action="store_true", help="do not write the before/after pictures")
    p.add_argument("--out", type=Path, required=True)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="continue a run in --out")
    g.add_argument("--overwrite", action="store_true", help="replace a run in --out")
    p.set_defaults(func=partial(_main, bench))


def _main(bench: VariantBench, args: argparse.Namespace) -> int:
    from benchmarks.args import InputError

    try:
        summary = run(bench, args.policy, args.out, args.variants, args.trials, args.base_seed, args.workers,
                      args.time_limit, args.resume, args.overwrite, not args.no_frames, args.kwargs)
    except ValueError as e:  # a used --out, an unknown policy
        raise InputError(str(e)) from None
    print(json.dumps(summary, indent=1))
    print(f"wrote {args.out / 'table.md'}")
    return 0
