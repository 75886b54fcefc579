"""``lfd-bench perturbation``: the paper's Table 1 (one demonstration per knot, perturbed starts).

For each knot task and perturbation distance, ``--trials`` seeded trials: reset to the
demonstration's start state with the ``perturb`` option (five evenly spaced points dragged by
d_pert), run the agent in sequential mode, judge success by the task's topological check.
Results do not depend on ``--workers`` or ``--backend``: each trial's seed is a function of the
base seed, the task, the distance and the trial index only, and every trial runs under the same
thread limits (:mod:`benchmarks.runner`: here, a local pool of long-lived processes, or Ray
actors; ``--ray-address`` points the Ray backend at an existing cluster). Finished trials are
kept in a JSON-lines file (each line synced to disk as its trial ends) and not rerun
(``--resume``); a folder that holds a run is not reused without ``--resume`` or ``--overwrite``.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.util
import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from benchmarks import args as argtypes
from benchmarks import meta, results_io, runner, segments
from benchmarks.agent_input import add_input_arguments, agent_input, describe_input, input_from_args, stored_input
from lfd_env import catalogue

#: The paper's Table 1 (real PR2, five trials per cell): task -> {d_pert: successes}, from the
#: task catalogue (the tasks tagged ``table1``).
PAPER_TABLE = {s.id: dict(s.paper_table1) for s in catalogue.specs("table1")}
PAPER_TRIALS = 5
SWEEP = (0.0, 0.01, 0.03, 0.05, 0.10, 0.15)
#: In the order :func:`classify` tests them. ``object_lost``: the rope left the head camera's view
#: (dragged off the table) and the agent could not go on.
FAILURE_CAUSES = ("physics_error", "trajopt_failure", "object_lost", "missed_grasp", "wrong_or_no_knot")
_TRAJOPT_FAIL_POS = 0.02  # m: a segment whose optimised poses miss the warped ones by more failed


def trial_seed(base: int, task: str, distance: float, trial: int) -> int:
    """Seed of one trial (independent of the worker count and of the other trials)."""
    h = hashlib.sha256(f"{base}|{task}|{distance:.4f}|{trial}".encode()).hexdigest()
    return int(h[:8], 16)


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    c = (p + z * z / (2 * n)) / den
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, c - h), min(1.0, c + h))


def classify(result: dict[str, Any]) -> str | None:
    """Failure cause of a trial result (None if it succeeded)."""
    if result["success"]:
        return None
    if result.get("physics_error"):
        return "physics_error"
    for d in result.get("decisions", []):
        if not d["done"] and (d["trajopt_status"] == "collision" or d["max_pos_error"] > _TRAJOPT_FAIL_POS):
            return "trajopt_failure"
    if result.get("object_lost"):
        return "object_lost"
    if result.get("missed_grasps", 0) > 0:
        return "missed_grasp"
    return "wrong_or_no_knot"


def _run_trial(job: dict[str, Any]) -> dict[str, Any]:
    from benchmarks.tie import run_episode, shipped_demos

    try:
        res = run_episode(job["task"], shipped_demos(job["task"]), seed=job["seed"], perturb=job["distance"],
                          **job["input"])
        res.pop("frames", None)
        res.pop("video_fps", None)
        res["failure"] = classify(res)
    except Exception as e:  # a crashed trial is a failure with its cause, not a lost row
        res = {"task": job["task"], "seed": job["seed"], "perturb": job["distance"], "success": False,
               "failure": "error", "error": f"{type(e).__name__}: {e}"}
    res["trial"] = job["trial"]
    res["input"] = job["input"]
    return res


#: The files of a run in its folder (a folder holding any of them is not reused by accident).
RUN_FILES = ("trials.jsonl", "perturbation.json", "perturbation.md", "perturbation.png")


def run(tasks: list[str], distances: list[float], trials: int, seed: int, workers: int, out: Path,
        resume: bool, inp: dict[str, Any] | None = None, overwrite: bool = False, backend: str = "local",
        ray_address: str | None = None) -> list[dict[str, Any]]:
    """Run (or resume) the trials and write the tables; returns every trial's result.

    ``workers``, ``backend`` (``"local"`` or ``"ray"``) and ``ray_address``: where the trials run
    (:func:`benchmarks.runner.run_trials`); the results are the same for any of them.

    ``inp``: :func:`agent_input` (default: the defaults). ``out`` must not hold a run already
    (``trials.jsonl`` or ``perturbation.json``) unless ``resume`` (keep its trials) or
    ``overwrite`` (delete its files first). On resume, a last trial line cut off mid-write is
    dropped with a warning and run again.

    Raises:
        ValueError: ``out`` holds a run and neither flag is given; resuming a run made with
            another input (its trials would not be comparable); a damaged line in ``trials.jsonl``;
            an unknown backend, a Ray address without the Ray backend, the Ray backend without Ray.
    """
    from tqdm import tqdm

    inp = inp or agent_input()
    if trials < 1 or workers < 1:
        raise ValueError(f"trials and workers must be at least 1, got {trials} and {workers}")
    if backend not in runner.BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; known: {', '.join(runner.BACKENDS)}")
    if ray_address is not None and backend != "ray":
        raise ValueError("--ray-address needs --backend ray")
    if backend == "ray" and importlib.util.find_spec("ray") is None:
        raise ValueError("--backend ray needs Ray: pip install -e '.[ray]' (or pip install ray)")
    bad = [d for d in distances if not (math.isfinite(d) and 0.0 <= d <= argtypes.MAX_DISTANCE)]
    if bad:
        raise ValueError(f"perturbation distances must lie in [0, {argtypes.MAX_DISTANCE:g}] m, got {bad}")

    rows_path = out / "trials.jsonl"
    found = results_io.check_out(out, RUN_FILES[:2], resume=resume, overwrite=overwrite)
    done: dict[tuple, dict] = {}
    if resume:
        for r in results_io.read_records(rows_path):
            r["input"] = stored_input(r.get("input"))  # rows written before an option existed
            if r["input"] != inp:
                raise ValueError(f"{rows_path} holds trials run with {describe_input(r['input'])}, not "
                                 f"{describe_input(inp)}: resume into another --out")
            done[(r["task"], round(r["perturb"], 4), r["trial"])] = r
    elif found:  # --overwrite: the old run's trials and tables go, not only some of them
        for name in RUN_FILES:
            (out / name).unlink(missing_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [{"task": t, "distance": d, "trial": i, "seed": trial_seed(seed, t, d, i), "input": inp}
            for t in tasks for d in distances for i in range(trials)
            if (t, round(d, 4), i) not in done]
    results = list(done.values())
    with rows_path.open("a") as f, tqdm(total=len(jobs), desc="perturbation trials", unit="trial") as bar:
        for r in runner.run_trials(_run_trial, jobs, workers, backend, ray_address):
            results.append(r)
            results_io.append_record(f, r)
            bar.update()
    write_tables(results, tasks, distances, trials, seed, out, inp=inp)
    return results


def summarise(results: list[dict[str, Any]], tasks: list[str], distances: list[float]) -> list[dict[str, Any]]:
    """One row per (task, distance): successes, trials, Wilson interval, failures, paper."""
    rows = []
    for t in tasks:
        for d in distances:
            cell = [r for r in results if r["task"] == t and abs(r["perturb"] - d) < 1e-9]
            k, n = sum(bool(r["success"]) for r in cell), len(cell)
            lo, hi = wilson(k, n)
            causes = {c: sum(r.get("failure") == c for r in cell) for c in (*FAILURE_CAUSES, "error")}
            paper = PAPER_TABLE.get(t, {}).get(round(d, 2))
            rows.append({"task": t, "d_pert": d, "successes": k, "trials": n, "rate": k / n if n else None,
                         "wilson95": [lo, hi], "failures": {c: v for c, v in causes.items() if v},
                         "paper": None if paper is None else f"{paper}/{PAPER_TRIALS}"})
    return rows


def _agent_class(inp: dict[str, Any]) -> str:
    """Which agent acted, for the tables' header."""
    if stored_input(inp)["policy"] == "true_correspondence":
        return ("policies.lfd.true_correspondence.TrueCorrespondenceAgent (privileged diagnostic: registration "
                "from the rope's true vertex correspondences, not the paper's agent)")
    return "policies.lfd.TrajectoryTransferAgent"


def write_tables(results: list[dict[str, Any]], tasks: list[str], distances: list[float], trials: int,
                 seed: int, out: Path, header: dict[str, Any] | None = None, notes: Sequence[str] = (),
                 inp: dict[str, Any] | None = None) -> None:
    """Write perturbation.json, perturbation.md and perturbation.png under ``out``.

    ``header``: the run's metadata (default: this process's, :func:`benchmarks.meta.header`);
    ``notes``: paragraphs stating what was changed since, for tables rebuilt from stored trials;
    ``inp``: the agent's input (:func:`agent_input`; default: the defaults).
    """
    header = header or meta.header()
    inp = inp or agent_input()
    rows = summarise(results, tasks, distances)
    out.mkdir(parents=True, exist_ok=True)
    meta.write_json(out / "perturbation.json", {"meta": header, "notes": list(notes), "trials_per_cell": trials,
                                               "base_seed": seed, "input": inp, "cells": rows,
                                               "failure_analysis": segments.failure_summary(results, tasks, distances),
                                               "trajopt": segments.trajopt_summary(results, tasks, distances),
                                               "trials": sorted(
                                                   results, key=lambda r: (r["task"], r["perturb"], r["trial"]))})
    lines = ["# Perturbation benchmark (the paper's Table 1)", "", meta.header_markdown(header), "",
             *[line for n in notes for line in (n, "")],
             f"Trials per cell: {trials} (the paper: {PAPER_TRIALS}); base seed {seed}; "
             + ("policy: policies.replay.OpenLoopReplay, the task's shipped demonstration's actions replayed "
                "blind (a baseline, not the agent)." if stored_input(inp)["policy"] == "replay" else
                f"agent: {_agent_class(inp)}, sequential mode, the task's shipped "
                f"demonstration; {describe_input(inp)}."), "",
             "| task | d_pert | success | rate | 95 % interval (Wilson) | paper (real PR2) | failures |",
             "|---|---|---|---|---|---|---|"]
    lines += [_markdown_row(r) for r in rows]
    lines += ["", *segments.where_tables(results, tasks, distances), *segments.trajopt_tables(results, tasks, distances)]
    results_io.write_text(out / "perturbation.md", "\n".join(lines).rstrip("\n") + "\n")
    _plot(rows, tasks, out / "perturbation.png")


def _markdown_row(r: dict[str, Any], *extra: str) -> str:
    """A cell of :func:`summarise` as a Markdown table row (``extra`` columns appended)."""
    if r["trials"]:
        result = [f"{r['successes']}/{r['trials']}", f"{100 * r['rate']:.0f} %",
                  f"{100 * r['wilson95'][0]:.0f}-{100 * r['wilson95'][1]:.0f} %"]
    else:
        result = ["no trials", "", ""]
    fails = ", ".join(f"{c} {v}" for c, v in r["failures"].items()) or "-"
    cols = [r["task"], f"{100 * r['d_pert']:.0f} cm", *result, r["paper"] or "-", fails, *extra]
    return "| " + " | ".join(cols) + " |"


def read_run(folder: Path, *required: str) -> dict[str, Any]:
    """A run's ``perturbation.json``, its ``input`` filled in with the defaults for runs stored
    before the option existed.

    Raises:
        ValueError: the file is missing, unreadable or lacks one of the ``required`` keys.
    """
    path = Path(folder) / "perturbation.json"
    try:
        data = json.loads(path.read_text())
        for key in required:
            data[key]
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as e:
        raise ValueError(f"{path}: not a perturbation table ({type(e).__name__}: {e})") from e
    data["input"] = stored_input(data.get("input"))
    return data


def combine(sources: Sequence[Path], out: Path, overwrite: bool = False) -> list[dict[str, Any]]:
    """One Table 1 from several runs (each a folder with ``perturbation.json``), written under ``out``.

    A row per (task, d_pert) of every run, in the paper's task order, each naming its run; a knot of
    the paper's table that no run covers gets a row with the paper's figure and no result. Returns
    the rows. Raises ``ValueError`` for a folder without a readable table or a cell found twice,
    and for an ``out`` holding a run (its ``trials.jsonl``, or a ``perturbation.json`` that is not
    a combined table) unless ``overwrite``; a combined table is replaced.
    """
    runs, rows, seen = [], [], {}
    for k, src in enumerate(sources, 1):
        if Path(src).resolve() == Path(out).resolve():
            raise ValueError(f"--out {out} is one of the runs combined: its table would be overwritten")
    if not overwrite:
        results_io.check_out(out, ["trials.jsonl"], what="a run's trials", resumable=False)
        try:
            old = json.loads((Path(out) / "perturbation.json").read_text())
        except (OSError, ValueError):
            old = {"runs": []}  # nothing there, or nothing readable: no run's table is lost
        if not isinstance(old, dict) or "runs" not in old:
            raise ValueError(f"{out} already holds a run's table (perturbation.json, not a combined one): "
                             "pass --overwrite to replace it, or choose another --out")
    for k, src in enumerate(sources, 1):
        data = read_run(src, "cells", "meta")
        cells, header = data["cells"], data["meta"]
        runs.append({"run": k, "source": str(src), "meta": header, "trials_per_cell": data.get("trials_per_cell"),
                     "base_seed": data.get("base_seed"), "notes": data.get("notes", []), "input": data["input"]})
        for c in cells:
            key = (c["task"], round(c["d_pert"], 4))
            if key in seen:
                raise ValueError(f"{c['task']} at {100 * c['d_pert']:.0f} cm is in run {seen[key]} and in {src}")
            seen[key] = str(src)
            rows.append({**c, "run": k})
    order = {t: i for i, t in enumerate(PAPER_TABLE)}
    covered = {r["task"] for r in rows}
    for t, paper in PAPER_TABLE.items():
        for d in paper:
            if t not in covered:
                rows.append({"task": t, "d_pert": d, "successes": None, "trials": 0, "rate": None,
                             "wilson95": None, "failures": {}, "paper": f"{paper[d]}/{PAPER_TRIALS}", "run": None})
    rows.sort(key=lambda r: (order.get(r["task"], len(order)), r["task"], r["d_pert"]))
    out.mkdir(parents=True, exist_ok=True)
    now = meta.header()
    meta.write_json(out / "perturbation.json", {"meta": now, "runs": runs, "cells": rows})
    lines = ["# The paper's Table 1 in simulation: every knot", "", f"Command: `{now['command']}`  ",
             f"Combined on {now['date']} from the runs listed below (their own tables hold every "
             "trial). Agent: policies.lfd.TrajectoryTransferAgent, sequential mode, the task's shipped "
             "demonstration; the paper: a real PR2, 5 trials per cell. A knot without a result has no "
             "run yet.", "",
             "| task | d_pert | success | rate | 95 % interval (Wilson) | paper (real PR2) | failures | run |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["run"] is None:
            lines.append(f"| {r['task']} | {100 * r['d_pert']:.0f} cm | not run yet | | | {r['paper']} | |  |")
        else:
            lines.append(_markdown_row(r, str(r["run"])))
    lines += ["", "Runs:", ""]
    for run_ in runs:
        h = run_["meta"]
        lines.append(f"{run_['run']}. [{run_['source']}]({_rel(Path(run_['source']) / 'perturbation.md', out)}): "
                     f"`{h.get('command', '?')}`, {h.get('date', '?')}, {h.get('machine', {}).get('cpu', '?')}, "
                     f"{run_['trials_per_cell']} trials per cell, base seed {run_['base_seed']}, "
                     f"{describe_input(run_['input'])}"
                     + (" (rebuilt from stored trials: see its notes)" if run_["notes"] else ""))
    versions = {json.dumps(r["meta"].get("versions", {}), sort_keys=True) for r in runs}
    if len(versions) == 1:
        lines += ["", "Versions (every run): " + ", ".join(f"{k} {v}" for k, v in runs[0]["meta"]["versions"].items())]
    else:
        lines += ["", "Versions differ between runs: see each run's table."]
    results_io.write_text(out / "perturbation.md", "\n".join(lines) + "\n")
    done = [r for r in rows if r["run"] is not None]
    _plot(done, list(dict.fromkeys(r["task"] for r in done)), out / "perturbation.png")
    return rows


def _rel(target: Path, start: Path) -> str:
    """``target`` relative to the folder ``start`` (for Markdown links)."""
    return os.path.relpath(target.resolve(), start.resolve())


def _plot(rows: list[dict[str, Any]], tasks: list[str], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4))
    for j, t in enumerate(tasks):
        rs = [r for r in rows if r["task"] == t and r["trials"]]
        if not rs:
            continue
        dx = 0.12 * (j - (len(tasks) - 1) / 2)  # tasks side by side, so equal figures do not hide each other
        x = [100 * r["d_pert"] + dx for r in rs]
        y = [r["rate"] for r in rs]
        err = [[r["rate"] - r["wilson95"][0] for r in rs], [r["wilson95"][1] - r["rate"] for r in rs]]
        line = ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label=f"{t} (sim)")
        px = [100 * d + dx for d in PAPER_TABLE.get(t, {})]
        py = [v / PAPER_TRIALS for v in PAPER_TABLE.get(t, {}).values()]
        if px:
            ax.plot(px, py, "s", mfc="none", color=line[0].get_color(), label=f"{t} (paper)")
    ax.set_xlabel("perturbation d_pert (cm)")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.05, 1.05)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.tight_layout()
    results_io.save_figure(fig, path, dpi=120)
    plt.close(fig)


def main(args: argparse.Namespace) -> int:
    """Entry point of ``lfd-bench perturbation``."""
    import lfd_env

    tasks = args.tasks or [t for t in PAPER_TABLE if t in lfd_env.registered_tasks()]
    if args.sweep and args.distances is not None:
        raise SystemExit("--sweep and --distances exclude each other")
    distances = list(SWEEP) if args.sweep else (args.distances or [0.03, 0.10])
    out = Path(args.out) if args.out else meta.results_dir() / ("perturbation_sweep" if args.sweep else "perturbation")
    if args.compare or args.against:
        from benchmarks.paired import write_comparison

        if not (args.compare and args.against):
            raise SystemExit("--compare and --against go together (two sets of run folders)")
        try:
            rows = write_comparison([Path(x) for x in args.compare.split(",")],
                                    [Path(x) for x in args.against.split(",")], out)
        except ValueError as e:
            raise SystemExit(str(e)) from e
        for r in rows:
            d = "all" if r["d_pert"] is None else f"d_pert {100 * r['d_pert']:4.0f} cm"
            print(f"{r['task']:24s} {d}: A {r['a']}/{r['trials']}, B {r['b']}/{r['trials']} "
                  f"(A only {r['only_a']}, B only {r['only_b']})")
        print(f"sign test p = {rows[-1]['sign_test_p']:.3f}; table: {out / 'comparison.md'}")
        return 0
    if args.combine:
        try:
            rows = combine([Path(s) for s in args.combine.split(",")], out, overwrite=args.overwrite)
        except ValueError as e:
            raise SystemExit(str(e)) from e
        for r in rows:
            got = "not run yet" if r["run"] is None else f"{r['successes']}/{r['trials']}"
            print(f"{r['task']:24s} d_pert {100 * r['d_pert']:4.0f} cm: {got} (paper {r['paper'] or '-'})")
        print(f"table: {out / 'perturbation.md'}")
        return 0
    try:
        inp = input_from_args(args)
        if args.resume and args.overwrite:
            raise ValueError("--resume keeps a run's trials and --overwrite deletes them: give one")
        results = run(tasks, distances, args.trials, args.seed, args.workers, out, args.resume, inp,
                      overwrite=args.overwrite, backend=args.backend, ray_address=args.ray_address)
    except ValueError as e:
        raise SystemExit(str(e)) from e
    if args.pictures:
        paths = segments.make_pictures(results, args.pictures, out, workers=args.workers)
        print(f"pictures: {len(paths)} in {out / 'pictures'}" if paths else "pictures: no failed trial to show")
    for r in summarise(results, tasks, distances):
        print(f"{r['task']:24s} d_pert {100 * r['d_pert']:4.0f} cm: {r['successes']}/{r['trials']} "
              f"(paper {r['paper'] or '-'}) failures {r['failures'] or '-'}")
    print(f"tables: {out / 'perturbation.md'}, {out / 'perturbation.json'}, plot {out / 'perturbation.png'}")
    return 0


def add_parser(sub: Any) -> None:
    """Register ``lfd-bench perturbation``."""
    p = sub.add_parser("perturbation", help="the paper's Table 1: success against perturbation distance")
    p.add_argument("--tasks", type=argtypes.choice_list(argtypes.rope_tasks, "rope tasks"),
                   help="comma-separated task ids (default: every registered knot task)")
    p.add_argument("--distances", type=argtypes.distances,
                   help=f"comma-separated d_pert values in [0, {argtypes.MAX_DISTANCE:g}] m (default 0.03,0.10)")
    p.add_argument("--sweep", action="store_true", help=f"d_pert over {SWEEP} m instead")
    p.add_argument("--trials", type=argtypes.positive_int, default=5, help="trials per cell (at least 1)")
    p.add_argument("--seed", type=argtypes.non_negative_int, default=0, help="base seed (non-negative)")
    p.add_argument("--workers", type=argtypes.positive_int, default=1,
                   help="parallel processes, or Ray actors (results identical for any number)")
    p.add_argument("--backend", choices=runner.BACKENDS, default="local",
                   help="local: this process or a pool of --workers processes; ray: --workers Ray actors "
                        "(pip install -e '.[ray]'; results identical to local)")
    p.add_argument("--ray-address", metavar="ADDRESS",
                   help="with --backend ray: an existing Ray cluster, as ray.init(address=...) takes it "
                        "('auto', or ray://HEAD:10001; default: start a local Ray with --workers CPUs)")
    p.add_argument("--resume", action="store_true", help="keep finished trials of a previous run in --out")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the run (or, with --combine, the run's table) already in --out; without "
                        "--resume or --overwrite a used --out is refused")
    add_input_arguments(p)
    p.add_argument("--out", help="output folder (default benchmarks/results/perturbation)")
    p.add_argument("--pictures", type=argtypes.non_negative_int, default=0, metavar="N",
                   help="after the run, re-run up to N failed trials of each task and kind of first failure "
                        "(same seed and input) and save the failing segment's start, middle and end from the "
                        "top and overview cameras under OUT/pictures (default 0: none)")
    p.add_argument("--compare", metavar="DIR[,DIR...]",
                   help="run nothing: pair these runs' trials with those of --against (same seeds), into --out")
    p.add_argument("--against", metavar="DIR[,DIR...]", help="the runs --compare is paired with")
    p.add_argument("--combine", metavar="DIR[,DIR...]",
                   help="run nothing: combine these runs' tables into one Table 1 in --out")
    p.set_defaults(func=main)
