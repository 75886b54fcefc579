"""Learning curves of ``lfd-bench rl train`` runs: success rate and episode return against env steps.

Runs are grouped by (algorithm, observation, reward, task) from their ``run.json``; each group's
curve is the mean over its runs (seeds) of each run's episodes binned by env step, with the
spread (min to max over the runs) shaded. Episodes come from each run's ``monitor.csv``.
"""

from __future__ import annotations

import csv
import json
import warnings
from collections import defaultdict
from pathlib import Path

import numpy as np

BINS = 20


def episodes(run: Path) -> dict[str, np.ndarray]:
    """A run's finished episodes: env steps at their end, return, success (from ``monitor.csv``)."""
    path = Path(run) / "monitor.csv"
    if not path.is_file():
        raise ValueError(f"{run}: no monitor.csv (not a run of lfd-bench rl train?)")
    with path.open() as f:
        next(f)  # the JSON header line SB3's Monitor writes
        rows = list(csv.DictReader(f))
    length = np.array([int(r["l"]) for r in rows])
    return {"steps": np.cumsum(length), "return": np.array([float(r["r"]) for r in rows]),
            "success": np.array([r.get("is_success") in ("True", "1", "1.0") for r in rows], dtype=float)}


def _binned(x: np.ndarray, y: np.ndarray, edges: np.ndarray) -> np.ndarray:
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
    out = np.full(len(edges) - 1, np.nan)
    for b in range(len(edges) - 1):
        if np.any(idx == b):
            out[b] = y[idx == b].mean()
    return out


def plot(runs: list[Path], out: Path) -> Path:
    """Draw the learning curves of ``runs`` into ``out`` (PNG); returns ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups: dict[str, list[tuple[dict, dict]]] = defaultdict(list)
    for r in runs:
        meta_file = Path(r) / "run.json"
        if not meta_file.is_file():
            raise ValueError(f"{r}: no run.json (an unfinished or foreign run?)")
        meta = json.loads(meta_file.read_text())
        groups[f"{meta['algo']} {meta['obs']} {meta['reward']} {meta['task']}"].append((meta, episodes(Path(r))))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for label, members in sorted(groups.items()):
        total = max(m["steps"] for m, _ in members)
        edges = np.linspace(0, total, BINS + 1)
        mid = 0.5 * (edges[1:] + edges[:-1])
        for ax, key in zip(axes, ("success", "return")):
            curves = np.array([_binned(e["steps"], e[key], edges) for _, e in members])
            with warnings.catch_warnings():  # bins no run has an episode ending in stay empty (NaN)
                warnings.simplefilter("ignore", RuntimeWarning)
                mean, lo, hi = np.nanmean(curves, axis=0), np.nanmin(curves, axis=0), np.nanmax(curves, axis=0)
            ax.plot(mid, mean, marker=".", label=f"{label} ({len(members)} seeds)")
            ax.fill_between(mid, lo, hi, alpha=0.2)
    axes[0].set_ylabel("success rate")
    axes[1].set_ylabel("episode return")
    for ax in axes:
        ax.set_xlabel("env steps")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
