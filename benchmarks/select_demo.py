"""``lfd-bench select-demo``: choose a task's demonstration by how well the agent transfers it.

The same scripted demonstrator, run from two layout seeds, gives demonstrations that the agent
transfers very differently (issue #29: unperturbed ties went from 5/5 to 0/5 with the seed). This
command measures that instead of guessing: it takes a file of candidate demonstrations (e.g.
``lfd-demos record --seeds 0-5``), runs the agent with each one on *validation* trials (a base seed
that is not the benchmark's: default 2000, where Table 1 uses 0) and keeps the one that ties most.

1. One unperturbed trial per candidate (the agent's input is deterministic, so one trial is all
   of them); a candidate the agent does not tie unperturbed is out.
2. ``--trials`` perturbed trials per distance for the others, the same trial seeds for every
   candidate (paired: the draws of the perturbation are the same, applied to each candidate's
   own start state).

Score: ties in stage 2; equal scores go to fewer trajectory-optimisation failures, then to the
earlier candidate. Every trial is kept in ``trials.jsonl`` (``--resume`` continues a run); the table
is ``selection.md``; ``--write PATH`` writes the chosen demonstration as a one-demonstration file.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks import args as argtypes
from benchmarks import meta, results_io, runner
from benchmarks.agent_input import agent_input, describe_input
from benchmarks.perturbation import _run_trial, trial_seed

#: Default base seed of the selection's trials (Table 1: 0; the fidelity study: 1000).
SELECTION_SEED = 2000
RUN_FILES = ("trials.jsonl", "selection.json", "selection.md")


def candidate_files(library_path: Path, task: str, folder: Path) -> list[Path]:
    """Split a file of demonstrations into one file per candidate, ``folder/c{i}/<shipped name>``
    (the name ``--demos-dir`` expects); returns their folders."""
    from benchmarks.tie import shipped_demos
    from lfd_env.demos import load_demos, save_demos

    lib = load_demos(library_path, task)
    if not lib.demos:
        raise ValueError(f"{library_path} holds no demonstrations")
    name = Path(shipped_demos(task)).name
    out = []
    for i, demo in enumerate(lib.demos):
        d = folder / f"c{i}"
        save_demos(d / name, task, [demo], {**lib.attrs, "candidate_of": str(library_path), "candidate": i})
        out.append(d)
    return out


def largest_joint_step(library_path: Path, task: str) -> list[float]:
    """Per candidate: the largest change of one arm joint between two control steps (rad); a large
    one is a jump between inverse-kinematics branches in the scripted motion."""
    from lfd_env.demos import load_demos

    lib = load_demos(library_path, task)
    out = []
    for demo in lib.demos:
        steps = [np.abs(np.diff(s.joints[:, c], axis=0)).max() for s in demo.segments
                 for c in (slice(0, 7), slice(8, 15)) if s.steps > 1]
        out.append(float(max(steps, default=0.0)))
    return out


def _score(rows: list[dict[str, Any]]) -> tuple[int, int]:
    ties = sum(bool(r["success"]) for r in rows)
    trajopt = sum(r.get("failure") == "trajopt_failure" for r in rows)
    return ties, -trajopt


def run(task: str, candidates: Path, distances: list[float], trials: int, seed: int, workers: int, out: Path,
        resume: bool = False, overwrite: bool = False, agent: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run the selection (see the module's docstring) and write its table; returns the summary.

    Raises:
        ValueError: ``out`` holds a run and neither ``resume`` nor ``overwrite``; a bad distance.
    """
    from tqdm import tqdm

    if trials < 1 or workers < 1:
        raise ValueError(f"trials and workers must be at least 1, got {trials} and {workers}")
    if any(d <= 0 for d in distances):
        raise ValueError(f"the selection's distances are perturbed ones (> 0), got {distances}; the "
                         "unperturbed trial always runs first")
    found = results_io.check_out(out, RUN_FILES[:2], resume=resume, overwrite=overwrite)
    if found and not resume:
        for n in RUN_FILES:
            (out / n).unlink(missing_ok=True)
    folders = candidate_files(candidates, task, out / "candidates")
    jumps = largest_joint_step(candidates, task)
    inputs = [agent_input(demos_dir=str(f), agent=agent) for f in folders]
    rows_path = out / "trials.jsonl"
    done: dict[tuple, dict] = {}
    if resume and rows_path.exists():
        for r in results_io.read_records(rows_path):
            done[(r["candidate"], round(r["perturb"], 4), r["trial"])] = r

    def jobs_for(cands: list[int], dists: list[float], n: int) -> list[dict[str, Any]]:
        return [{"task": task, "distance": d, "trial": i, "seed": trial_seed(seed, task, d, i),
                 "input": inputs[c], "candidate": c}
                for c in cands for d in dists for i in range(n) if (c, round(d, 4), i) not in done]

    def run_stage(jobs: list[dict[str, Any]], desc: str) -> None:
        with rows_path.open("a") as f, tqdm(total=len(jobs), desc=desc, unit="trial") as bar:
            for r in runner.run_trials(_run_candidate_trial, jobs, workers):
                done[(r["candidate"], round(r["perturb"], 4), r["trial"])] = r
                results_io.append_record(f, r)
                bar.update()

    out.mkdir(parents=True, exist_ok=True)
    run_stage(jobs_for(list(range(len(folders))), [0.0], 1), "unperturbed, every candidate")
    passed = [c for c in range(len(folders)) if done[(c, 0.0, 0)]["success"]]
    run_stage(jobs_for(passed, distances, trials), "perturbed, candidates that tied unperturbed")
    summary = summarise(task, candidates, folders, done, distances, trials, seed, jumps)
    summary["input"] = inputs[0] | {"demos_dir": str(out / "candidates" / "c*")}
    write_tables(summary, out)
    return summary


def _run_candidate_trial(job: dict[str, Any]) -> dict[str, Any]:
    r = _run_trial(job)
    r["candidate"] = job["candidate"]
    return r


def summarise(task: str, candidates: Path, folders: list[Path], done: dict[tuple, dict], distances: list[float],
              trials: int, seed: int, jumps: list[float]) -> dict[str, Any]:
    """Per candidate: its layout seed, the unperturbed result, ties per distance, the score; and
    the chosen one (None if no candidate tied unperturbed)."""
    from lfd_env.demos import load_demos

    lib = load_demos(candidates, task)
    rows = []
    for c in range(len(folders)):
        base = done[(c, 0.0, 0)]
        pert = [done[k] for k in sorted(done) if k[0] == c and k[1] > 0]
        cells = {f"{d:g}": [sum(bool(r["success"]) for r in pert if abs(r["perturb"] - d) < 1e-9),
                            sum(abs(r["perturb"] - d) < 1e-9 for r in pert)] for d in distances}
        rows.append({"candidate": c, "layout_seed": lib.demos[c].attrs.get("seed"),
                     "unperturbed": bool(base["success"]), "unperturbed_failure": base.get("failure"),
                     "cells": cells, "score": list(_score(pert)) if base["success"] else None,
                     "largest_joint_step": jumps[c], "folder": str(folders[c])})
    eligible = [r for r in rows if r["score"] is not None]
    chosen = max(eligible, key=lambda r: (tuple(r["score"]), -r["candidate"]))["candidate"] if eligible else None
    return {"meta": meta.header(), "task": task, "candidates_file": str(candidates), "base_seed": seed,
            "distances": distances, "trials_per_distance": trials, "rows": rows, "chosen": chosen}


def write_tables(summary: dict[str, Any], out: Path) -> None:
    """``selection.json`` and ``selection.md`` under ``out``."""
    meta.write_json(out / "selection.json", summary)
    ds = summary["distances"]
    lines = [f"# Choosing the demonstration of {summary['task']} by transfer (validation trials)", "",
             meta.header_markdown(summary["meta"]), "",
             f"Candidates: `{summary['candidates_file']}`; base seed {summary['base_seed']} (validation: "
             f"Table 1 uses 0); one unperturbed trial per candidate, then {summary['trials_per_distance']} "
             "trials per distance for the candidates the agent tied unperturbed, the same perturbation "
             f"draws for each. Agent: {describe_input(summary['input'])}.", "",
             "| candidate | layout seed | unperturbed | " + " | ".join(f"{100 * d:g} cm" for d in ds)
             + " | score (ties, -trajopt failures) | largest joint step (rad) | chosen |",
             "|---|---|---|" + "---|" * len(ds) + "---|---|---|"]
    for r in summary["rows"]:
        base = "tied" if r["unperturbed"] else f"failed ({r['unperturbed_failure']})"
        cells = [f"{k}/{n}" if n else "-" for k, n in (r["cells"][f"{d:g}"] for d in ds)]
        score = "-" if r["score"] is None else f"{r['score'][0]}, {r['score'][1]}"
        lines.append(f"| {r['candidate']} | {r['layout_seed']} | {base} | " + " | ".join(cells)
                     + f" | {score} | {r['largest_joint_step']:.2f} | {'**yes**' if r['candidate'] == summary['chosen'] else ''} |")
    lines += ["", f"Chosen: candidate {summary['chosen']}." if summary["chosen"] is not None
              else "No candidate tied unperturbed: nothing chosen."]
    results_io.write_text(out / "selection.md", "\n".join(lines) + "\n")


def write_chosen(summary: dict[str, Any], path: Path) -> Path:
    """Write the chosen candidate as a one-demonstration file at ``path``, the selection in its attrs."""
    from lfd_env.demos import load_demos, save_demos

    if summary["chosen"] is None:
        raise ValueError("no candidate was chosen (none tied unperturbed): nothing to write")
    folder = Path(summary["rows"][summary["chosen"]]["folder"])
    src = next(folder.glob("*.h5"))
    lib = load_demos(src, summary["task"])
    sel = {k: summary[k] for k in ("candidates_file", "base_seed", "distances", "trials_per_distance", "chosen")}
    sel["command"] = summary["meta"].get("command")
    sel["scores"] = {r["candidate"]: r["score"] for r in summary["rows"]}
    attrs = {k: v for k, v in lib.attrs.items() if k not in ("candidate_of", "candidate")}
    return save_demos(path, summary["task"], lib.demos, {**attrs, "selection": sel})


def main(args: argparse.Namespace) -> int:
    """Entry point of ``lfd-bench select-demo``."""
    if args.seed == 0:
        raise SystemExit("--seed 0 is Table 1's base seed: choose the demonstration on validation seeds")
    try:
        summary = run(args.task, args.candidates, args.distances, args.trials, args.seed, args.workers,
                      Path(args.out), resume=args.resume, overwrite=args.overwrite, agent=args.agent_kwargs)
    except ValueError as e:
        raise SystemExit(str(e)) from e
    for r in summary["rows"]:
        cells = ", ".join(f"{100 * float(d):g} cm {k}/{n}" for d, (k, n) in r["cells"].items() if n)
        print(f"candidate {r['candidate']} (layout seed {r['layout_seed']}): unperturbed "
              f"{'tied' if r['unperturbed'] else 'failed'}" + (f"; {cells}" if cells else ""))
    print(f"chosen: {summary['chosen']}; table: {Path(args.out) / 'selection.md'}")
    if args.write:
        try:
            print(f"wrote {write_chosen(summary, args.write)}")
        except ValueError as e:
            raise SystemExit(str(e)) from e
    return 0 if summary["chosen"] is not None else 1


def add_parser(sub: Any) -> None:
    """Register ``lfd-bench select-demo``."""
    import lfd_env
    from policies.cli_types import json_object

    p = sub.add_parser("select-demo", help="choose a task's demonstration among candidates by transfer "
                                           "success on validation trials")
    p.add_argument("--task", required=True, choices=lfd_env.catalogue.ids("rope"))
    p.add_argument("--candidates", required=True, type=Path, help="a demonstration file (lfd-demos record)")
    p.add_argument("--distances", type=argtypes.distances, default=[0.03],
                   help="perturbed distances of stage 2, m (default 0.03)")
    p.add_argument("--trials", type=argtypes.positive_int, default=5, help="stage-2 trials per distance")
    p.add_argument("--seed", type=argtypes.non_negative_int, default=SELECTION_SEED,
                   help=f"base seed of the trials (default {SELECTION_SEED}; 0, Table 1's, is refused)")
    p.add_argument("--workers", type=argtypes.positive_int, default=1, help="parallel processes")
    p.add_argument("--out", required=True, help="results folder")
    p.add_argument("--resume", action="store_true", help="keep the finished trials in --out")
    p.add_argument("--overwrite", action="store_true", help="replace a run in --out")
    p.add_argument("--write", type=Path, help="write the chosen demonstration to this file")
    p.add_argument("--agent-kwargs", type=json_object, default=None, metavar="JSON",
                   help="agent settings (as for lfd-bench perturbation)")
    p.set_defaults(func=main)
