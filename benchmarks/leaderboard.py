"""``lfd-bench leaderboard``: one table of every evaluated policy from ``lfd-bench evaluate`` folders.

One row per policy (its label), one column per (task, set): success with its Wilson interval
and episode count. A cell a policy has not run reads "not run" (never 0); a run that evaluated
only part of a set, or capped its episodes' steps, is marked so. Privileged policies (the
scripted oracle reads the rope's state) are labelled. Writes ``leaderboard.md``,
``leaderboard.json`` and ``leaderboard.png``.

``--verify N`` re-runs N episodes of each folder (drawn with a fixed seed) and compares success
and step count with the stored ones: how a submitted results folder is checked.
"""

from __future__ import annotations

import argparse
import json
import random
from pathlib import Path
from typing import Any

from benchmarks import meta, results_io


def read_folder(folder: Path) -> dict[str, Any]:
    """A results folder's ``summary.json``.

    Raises:
        ValueError: no readable summary there.
    """
    path = Path(folder) / "summary.json"
    try:
        data = json.loads(path.read_text())
        data["cells"], data["policy"]["label"]
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as e:
        raise ValueError(f"{path}: not an lfd-bench evaluate summary ({type(e).__name__}: {e})") from e
    data["folder"] = str(folder)
    return data


def build(folders: list[Path]) -> dict[str, Any]:
    """Rows (policies) and columns (task, set) from the folders; two folders with the same label
    and cell are refused (which one counts would be a guess)."""
    runs = [read_folder(f) for f in folders]
    columns: list[tuple[str, str]] = []
    rows: dict[str, dict[str, Any]] = {}
    for r in runs:
        label = r["policy"]["label"]
        row = rows.setdefault(label, {"label": label, "policy": r["policy"]["policy"], "privileged": False,
                                      "cells": {}, "folders": []})
        row["privileged"] |= bool(r.get("privileged"))
        row["folders"].append(r["folder"])
        for c in r["cells"]:
            key = (c["task"], c["set"])
            if key not in columns:
                columns.append(key)
            name = f"{c['task']}|{c['set']}"
            if name in row["cells"]:
                raise ValueError(f"{label}: {c['task']} {c['set']} is in two folders ({row['cells'][name]['folder']} "
                                 f"and {r['folder']})")
            row["cells"][name] = {**c, "folder": r["folder"], "capped": r["policy"].get("max_steps")}
    columns.sort()
    return {"meta": meta.header(), "columns": [list(c) for c in columns], "rows": list(rows.values())}


def cell_text(c: dict[str, Any] | None) -> str:
    """A leaderboard cell in Markdown."""
    if c is None or not c.get("episodes"):
        return "not run"
    lo, hi = c["wilson95"]
    text = f"{c['successes']}/{c['episodes']} ({100 * lo:.0f}-{100 * hi:.0f} %)"
    if c["episodes"] < c.get("set_size", c["episodes"]):
        text += f" of {c['set_size']}"
    if c.get("capped"):
        text += f", capped at {c['capped']} steps"
    return text


def write(board: dict[str, Any], out: Path) -> None:
    """``leaderboard.md``, ``.json`` and ``.png`` under ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    meta.write_json(out / "leaderboard.json", board)
    cols = [tuple(c) for c in board["columns"]]
    lines = ["# Leaderboard", "", meta.header_markdown(board["meta"]), "",
             "Success per task and evaluation set (episodes, 95 % Wilson interval); mean wall time per "
             "episode. \"not run\": the policy has no result there (not a 0). Privileged policies read "
             "the object's state and are an upper bound, not a competitor.", "",
             "| policy | " + " | ".join(f"{t} {s}" for t, s in cols) + " | mean wall time per episode |",
             "|---|" + "---|" * len(cols) + "---|"]
    for r in board["rows"]:
        cells = [r["cells"].get(f"{t}|{s}") for t, s in cols]
        times = [c["mean_seconds"] * c["episodes"] for c in cells if c and c.get("episodes")]
        n = sum(c["episodes"] for c in cells if c and c.get("episodes"))
        label = r["label"] + (" (privileged)" if r["privileged"] else "")
        wall = f"{sum(times) / n:.1f} s" if n else "-"
        lines.append(f"| {label} | " + " | ".join(cell_text(c) for c in cells) + f" | {wall} |")
    lines += ["", "Results folders: " + "; ".join(f"{r['label']}: " + ", ".join(f"`{f}`" for f in r["folders"])
                                                  for r in board["rows"])]
    results_io.write_text(out / "leaderboard.md", "\n".join(lines) + "\n")
    _plot(board, out / "leaderboard.png")


def _plot(board: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    cols = [tuple(c) for c in board["columns"]]
    rows = board["rows"]
    fig, ax = plt.subplots(figsize=(max(6, 1.2 * len(cols) + 2), 4))
    w = 0.8 / max(1, len(rows))
    for k, r in enumerate(rows):
        x, y, err = [], [], [[], []]
        for j, (t, s) in enumerate(cols):
            c = r["cells"].get(f"{t}|{s}")
            if not c or not c.get("episodes"):
                continue
            x.append(j + (k - (len(rows) - 1) / 2) * w)
            y.append(c["rate"])
            err[0].append(c["rate"] - c["wilson95"][0])
            err[1].append(c["wilson95"][1] - c["rate"])
        ax.bar(x, y, w, yerr=err, capsize=2, label=r["label"] + (" (privileged)" if r["privileged"] else ""))
    ax.set_xticks(np.arange(len(cols)))
    ax.set_xticklabels([f"{t.replace('-v0', '')}\n{s}" for t, s in cols], fontsize=7)
    ax.set_ylabel("success rate")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=7)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    results_io.save_figure(fig, path, dpi=120)
    plt.close(fig)


def verify(folder: Path, n: int, seed: int = 0, workers: int = 1) -> list[dict[str, Any]]:
    """Re-run ``n`` stored episodes of ``folder`` (drawn with ``seed``) and compare each one's
    success and step count; returns one row per episode with ``match``."""
    from benchmarks import runner
    from benchmarks.evaluate import jobs_for, load_sets
    from benchmarks.episode import run_policy_episode

    data = read_folder(folder)
    stored = {(r["task"], r["set"], r["index"]): r for r in results_io.read_records(Path(folder) / "episodes.jsonl")}
    keys = sorted(stored)
    picked = random.Random(seed).sample(keys, min(n, len(keys)))
    tasks = sorted({k[0] for k in picked})
    sets = sorted({k[1] for k in picked})
    run = data["policy"]
    loaded = load_sets(tasks, sets, run.get("evalsets"))
    specs = {t: (v["spec"], v["kwargs"]) for t, v in data["specs"].items()}
    jobs = [j for j in jobs_for(loaded, specs, None, run.get("max_steps"), float("inf"), run.get("env_kwargs") or {})
            if (j["task"], j["set"], j["index"]) in set(picked)]
    out = []
    for r in runner.run_trials(run_policy_episode, jobs, workers):
        s = stored[(r["task"], r["set"], r["index"])]
        out.append({"task": r["task"], "set": r["set"], "index": r["index"], "stored": [s["success"], s["steps"]],
                    "rerun": [r["success"], r["steps"]],
                    "match": (s["success"], s["steps"]) == (r["success"], r["steps"])})
    return sorted(out, key=lambda x: (x["task"], x["set"], x["index"]))


def main(args: argparse.Namespace) -> int:
    """Entry point of ``lfd-bench leaderboard``."""
    try:
        folders = [Path(f) for f in args.folders]
        if args.verify:
            bad = 0
            for f in folders:
                for r in verify(f, args.verify, workers=args.workers):
                    bad += not r["match"]
                    print(f"{f}: {r['task']} {r['set']} #{r['index']}: stored {r['stored']}, rerun {r['rerun']}"
                          + ("" if r["match"] else "  MISMATCH"))
            if bad:
                print(f"{bad} episode(s) did not reproduce")
                return 1
        board = build(folders)
    except ValueError as e:
        raise SystemExit(str(e)) from e
    out = Path(args.out) if args.out else meta.results_dir()
    write(board, out)
    for r in board["rows"]:
        print(f"{r['label']}: " + ", ".join(f"{k.replace('|', ' ')} {c['successes']}/{c['episodes']}"
                                            for k, c in r["cells"].items()))
    print(f"leaderboard: {out / 'leaderboard.md'}")
    return 0


def add_parser(sub: Any) -> None:
    """Register ``lfd-bench leaderboard``."""
    from benchmarks import args as argtypes

    p = sub.add_parser("leaderboard", help="one table of evaluated policies from lfd-bench evaluate folders")
    p.add_argument("folders", nargs="+", help="results folders of lfd-bench evaluate")
    p.add_argument("--out", help="where to write leaderboard.md/.json/.png (default benchmarks/results)")
    p.add_argument("--verify", type=argtypes.positive_int, metavar="N",
                   help="first re-run N stored episodes of each folder and compare (exit 1 on a mismatch)")
    p.add_argument("--workers", type=argtypes.positive_int, default=1, help="parallel processes for --verify")
    p.set_defaults(func=main)
