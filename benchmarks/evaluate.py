"""``lfd-bench evaluate``: any policy, every episode from a shipped evaluation set's start states.

``--policy`` is a built-in name (``agent``, ``replay``, ``random``, ``oracle``: see
:mod:`benchmarks.episode`) or any ``package.module:Class`` following the policy protocol of
``docs/policies.md``. Each episode starts from a stored state (:mod:`lfd_env.evalsets`) with its
stored seed, so its result depends on the policy alone, not on ``--workers``. The results folder
holds ``episodes.jsonl`` (one line per episode, synced as it ends; ``--resume`` keeps them) and
``summary.json`` / ``summary.md`` (success with Wilson intervals per task and set, failures by
cause, wall time, versions, machine, the policy's spec), which ``lfd-bench leaderboard`` reads.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path
from typing import Any

from benchmarks import args as argtypes
from benchmarks import meta, results_io, runner
from benchmarks.episode import FAILURE_CAUSES, is_privileged, resolve_policy, run_policy_episode
from benchmarks.perturbation import wilson

RUN_FILES = ("episodes.jsonl", "summary.json", "summary.md")
#: Wall-time limit of one episode (s) unless ``--time-limit`` says otherwise.
DEFAULT_TIME_LIMIT = 900.0


def load_sets(tasks: list[str], sets: list[str], evalsets_dir: Path | None = None) -> dict[tuple[str, str], Any]:
    """The evaluation sets, by (task, set name); ``evalsets_dir``: a folder of ``<task>.h5`` files
    instead of the shipped ones."""
    from lfd_env import evalsets

    out = {}
    for t in tasks:
        for s in sets:
            path = None if evalsets_dir is None else Path(evalsets_dir) / f"{t}.h5"
            out[(t, s)] = evalsets.load(t, s, path)
    return out


def jobs_for(loaded: dict[tuple[str, str], Any], spec_by_task: dict[str, tuple[str, dict]], episodes: int | None,
             max_steps: int | None, time_limit: float, env_kwargs: dict[str, Any]) -> list[dict[str, Any]]:
    """One job per (task, set, state index), the first ``episodes`` states of each set (all if None)."""
    jobs = []
    for (t, s), es in loaded.items():
        spec, kwargs = spec_by_task[t]
        n = len(es) if episodes is None else min(episodes, len(es))
        for i in range(n):
            jobs.append({"task": t, "set": s, "index": i, "state": es.states[i], "seed": int(es.seeds[i]),
                         "spec": spec, "kwargs": kwargs, "env_kwargs": env_kwargs, "max_steps": max_steps,
                         "time_limit": time_limit})
    return jobs


def run(policy: str, tasks: list[str], sets: list[str], out: Path, *, policy_kwargs: dict[str, Any] | None = None,
        label: str | None = None, workers: int = 1, resume: bool = False, overwrite: bool = False,
        episodes: int | None = None, max_steps: int | None = None, time_limit: float = DEFAULT_TIME_LIMIT,
        evalsets_dir: Path | None = None, env_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """Evaluate ``policy`` on the sets; write the results folder; return the summary.

    Raises:
        ValueError: an unknown policy or set, a policy that cannot be constructed for a task, a
            used ``out`` without ``resume``/``overwrite``, or resuming another policy's run.
    """
    from tqdm import tqdm

    env_kwargs = dict(env_kwargs or {})
    specs = {t: resolve_policy(policy, t, policy_kwargs) for t in tasks}
    for t, (spec, kwargs) in specs.items():
        _check_constructs(t, spec, kwargs, env_kwargs)
    loaded = load_sets(tasks, sets, evalsets_dir)
    ident = {"policy": policy, "label": label or policy, "kwargs": policy_kwargs or {}, "max_steps": max_steps,
             "env_kwargs": env_kwargs, "evalsets": None if evalsets_dir is None else str(evalsets_dir)}
    rows_path = out / "episodes.jsonl"
    found = results_io.check_out(out, RUN_FILES[:2], resume=resume, overwrite=overwrite)
    done: dict[tuple, dict] = {}
    if resume and rows_path.exists():
        old = _read_json(out / "run.json")
        if old is not None and old != ident:
            raise ValueError(f"{out} holds a run of {old}, not {ident}: resume into another --out")
        for r in results_io.read_records(rows_path):
            done[(r["task"], r["set"], r["index"])] = r
    elif found:
        for n in (*RUN_FILES, "run.json"):
            (out / n).unlink(missing_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    results_io.write_json(out / "run.json", ident)
    jobs = [j for j in jobs_for(loaded, specs, episodes, max_steps, time_limit, env_kwargs)
            if (j["task"], j["set"], j["index"]) not in done]
    with rows_path.open("a") as f, tqdm(total=len(jobs), desc=f"evaluate {ident['label']}", unit="episode") as bar:
        for r in runner.run_trials(run_policy_episode, jobs, workers):
            done[(r["task"], r["set"], r["index"])] = r
            results_io.append_record(f, r)
            bar.update()
    summary = summarise(list(done.values()), ident, specs, loaded, episodes)
    write_summary(summary, out)
    return summary


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None


def _check_constructs(task: str, spec: str, kwargs: dict[str, Any], env_kwargs: dict[str, Any]) -> None:
    """Construct the policy once for ``task`` (a wrong spec or kwargs fail here, not in every episode)."""
    import gymnasium as gym

    import policies

    try:
        privileged = is_privileged(spec)
        env = gym.make(task, obs_mode="state" if privileged else "pointcloud", **env_kwargs)
        try:
            policies.make(spec, env, **kwargs)
        finally:
            env.close()
    except (ImportError, TypeError, ValueError, AttributeError) as e:
        raise ValueError(f"policy {spec} cannot be made for {task}: {type(e).__name__}: {e}") from e


def summarise(results: list[dict[str, Any]], ident: dict[str, Any], specs: dict[str, tuple[str, dict]],
              loaded: dict[tuple[str, str], Any], episodes: int | None) -> dict[str, Any]:
    """Per (task, set): successes, episodes, Wilson interval, failures by cause, mean wall time."""
    cells = []
    for (t, s), es in loaded.items():
        rows = [r for r in results if r["task"] == t and r["set"] == s]
        k, n = sum(bool(r["success"]) for r in rows), len(rows)
        causes = Counter(r["failure"] for r in rows if not r["success"])
        cells.append({"task": t, "set": s, "successes": k, "episodes": n, "set_size": len(es),
                      "rate": k / n if n else None, "wilson95": list(wilson(k, n)),
                      "failures": {c: causes[c] for c in (*FAILURE_CAUSES, None) if causes.get(c)},
                      "mean_seconds": sum(r["seconds"] for r in rows) / n if n else None,
                      "set_made": es.attrs.get("created"), "set_command": es.attrs.get("command")})
    privileged = {t: is_privileged(spec) for t, (spec, _) in specs.items()}
    return {"meta": meta.header(), "policy": ident, "specs": {t: {"spec": s, "kwargs": k} for t, (s, k) in specs.items()},
            "privileged": any(privileged.values()), "episodes_per_set": episodes, "cells": cells}


def write_summary(summary: dict[str, Any], out: Path) -> None:
    """``summary.json`` and ``summary.md`` under ``out``."""
    meta.write_json(out / "summary.json", summary)
    p = summary["policy"]
    specs = "; ".join(f"{t}: `{v['spec']}`" for t, v in summary["specs"].items())
    lines = [f"# Evaluation: {p['label']}", "", meta.header_markdown(summary["meta"]), "",
             f"Policy `{p['policy']}` ({specs}), kwargs `{json.dumps(p['kwargs'])}`"
             + (" **(privileged: reads the object state)**" if summary["privileged"] else "")
             + (f"; episodes capped at {p['max_steps']} steps" if p["max_steps"] else "") + ".", "",
             "| task | set | success | rate | 95 % interval (Wilson) | failures | mean wall time per episode |",
             "|---|---|---|---|---|---|---|"]
    for c in summary["cells"]:
        n = c["episodes"]
        rate = f"{100 * c['rate']:.0f} %" if n else ""
        lo, hi = c["wilson95"]
        fails = ", ".join(f"{k} {v}" for k, v in c["failures"].items()) or "-"
        wall = f"{c['mean_seconds']:.1f} s" if n else ""
        part = f" (of {c['set_size']})" if n < c["set_size"] else ""
        lines.append(f"| {c['task']} | {c['set']} | {c['successes']}/{n}{part} | {rate} | "
                     f"{100 * lo:.0f}-{100 * hi:.0f} % | {fails} | {wall} |")
    results_io.write_text(out / "summary.md", "\n".join(lines) + "\n")


def main(args: argparse.Namespace) -> int:
    """Entry point of ``lfd-bench evaluate``."""
    out = Path(args.out) if args.out else meta.results_dir() / "evaluate" / (args.label or args.policy.replace(":", "."))
    try:
        s = run(args.policy, args.tasks, args.sets, out, policy_kwargs=args.policy_kwargs, label=args.label,
                workers=args.workers, resume=args.resume, overwrite=args.overwrite, episodes=args.episodes,
                max_steps=args.max_steps, time_limit=args.time_limit, evalsets_dir=args.evalsets,
                env_kwargs=args.env_kwargs)
    except ValueError as e:
        raise SystemExit(str(e)) from e
    for c in s["cells"]:
        print(f"{c['task']:24s} {c['set']:12s} {c['successes']}/{c['episodes']} failures {c['failures'] or '-'}")
    print(f"results: {out / 'summary.md'}")
    return 0


def add_parser(sub: Any) -> None:
    """Register ``lfd-bench evaluate``."""
    from policies.cli_types import json_object

    p = sub.add_parser("evaluate", help="evaluate any policy on shipped evaluation sets")
    p.add_argument("--policy", required=True,
                   help="agent, replay, random, oracle, or package.module:Class (docs/policies.md)")
    p.add_argument("--policy-kwargs", type=json_object, default=None, metavar="JSON",
                   help="keyword arguments of the policy's constructor")
    p.add_argument("--label", help="the policy's name in the results and the leaderboard (default: --policy)")
    p.add_argument("--tasks", required=True, type=argtypes.choice_list(argtypes.registered_tasks, "tasks"))
    p.add_argument("--sets", required=True, type=argtypes.name_list,
                   help="comma-separated evaluation sets, e.g. table1-3cm,table1-10cm")
    p.add_argument("--episodes", type=argtypes.positive_int, help="only the first N states of each set")
    p.add_argument("--max-steps", type=argtypes.positive_int,
                   help="cap each episode at N steps (smoke tests; the leaderboard marks capped runs)")
    p.add_argument("--time-limit", type=argtypes.positive_float, default=DEFAULT_TIME_LIMIT,
                   help=f"wall-time limit per episode, s (default {DEFAULT_TIME_LIMIT:g})")
    p.add_argument("--workers", type=argtypes.positive_int, default=1, help="parallel processes")
    p.add_argument("--out", help="results folder (default benchmarks/results/evaluate/<label>)")
    p.add_argument("--resume", action="store_true", help="keep the finished episodes in --out")
    p.add_argument("--overwrite", action="store_true", help="replace a run in --out")
    p.add_argument("--evalsets", type=Path, help="a folder of <task>.h5 evaluation set files (default: the shipped)")
    p.add_argument("--env-kwargs", type=json_object, default=None, metavar="JSON",
                   help="keyword arguments of the env (e.g. '{\"rope\": {\"rolling_friction\": 0.006}}')")
    p.set_defaults(func=main)

