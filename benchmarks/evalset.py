"""``lfd-bench evalset``: make and list the evaluation sets (:mod:`lfd_env.evalsets`).

Recipes (each state: the task's shipped demonstration's start state, five evenly spaced rope
points dragged by d_pert in seeded random directions, as in the paper's Table 1):

- ``table1-3cm``, ``table1-10cm``: the states the Table 1 trials start from (base seed 0,
  20 each): trial i's seed is ``benchmarks.perturbation.trial_seed(0, task, d, i)``;
- ``sweep``: 5 states at each of 0, 1, 3, 5, 10 and 15 cm (base seed 0, as ``--sweep``);
- ``test``: 50 states at a uniform random d_pert in [0, 15 cm] (base seed 5000, which no
  other experiment uses).

``make`` writes them into ``assets/evalsets/<task>.h5`` of the source tree (shipped in the wheel),
or ``--out-dir``; with the demonstration file, rope and versions it was made with.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks import args as argtypes
from benchmarks import meta
from benchmarks.perturbation import SWEEP, trial_seed


SWEEP_DISTANCES = tuple(round(d, 4) for d in SWEEP)


@dataclass(frozen=True)
class Recipe:
    """How a set's states are drawn: ``per_distance`` states at each of ``distances``, or (with
    ``uniform`` = (lo, hi)) ``per_distance`` states at a uniform random distance each."""

    distances: tuple[float, ...]
    per_distance: int
    base_seed: int
    uniform: tuple[float, float] | None = None
    doc: str = ""


RECIPES = {
    "table1-3cm": Recipe((0.03,), 20, 0, doc="Table 1 at 3 cm: the states its trials start from"),
    "table1-10cm": Recipe((0.10,), 20, 0, doc="Table 1 at 10 cm: the states its trials start from"),
    "sweep": Recipe(SWEEP, 5, 0, doc="5 states at each of 0-15 cm"),
    "test": Recipe((), 50, 5000, uniform=(0.0, 0.15), doc="50 states at a uniform random 0-15 cm"),
}


def draws(task: str, recipe: Recipe) -> list[tuple[int, float]]:
    """(seed, distance) of each state of the recipe."""
    if recipe.uniform is not None:
        lo, hi = recipe.uniform
        out = []
        for i in range(recipe.per_distance):
            seed = trial_seed(recipe.base_seed, task, 0.0, i)
            out.append((seed, float(np.random.default_rng(seed).uniform(lo, hi))))
        return out
    return [(trial_seed(recipe.base_seed, task, d, i), d) for d in recipe.distances for i in range(recipe.per_distance)]


def make_set(task: str, name: str, demos: Path | None = None) -> Any:
    """The evaluation set ``name`` of ``task`` (see :data:`RECIPES`)."""
    import gymnasium as gym

    import lfd_env  # noqa: F401
    from benchmarks.tie import shipped_demos
    from lfd_env.demos import load_demos
    from lfd_env.demos.format import recorded_rope
    from lfd_env.evalsets import EvalSet

    recipe = RECIPES[name]
    path = Path(demos) if demos is not None else shipped_demos(task)
    lib = load_demos(path, task)
    rope = recorded_rope(lib)
    env = gym.make(task, disable_env_checker=True, rope=rope).unwrapped
    start = lib.demos[0].segments[0].state
    states, seeds, dists = [], [], []
    try:
        for seed, d in draws(task, recipe):
            options: dict[str, Any] = {"state": start}
            if d > 0:
                options["perturb"] = {"distance": d, "points": 5}
            env.reset(seed=seed, options=options)
            states.append(env.get_state())
            seeds.append(seed)
            dists.append(d)
    finally:
        env.close()
    attrs = {"recipe": name, "doc": recipe.doc, "command": meta.header()["command"], "demos": path.name,
             "demo_created": str(lib.attrs.get("created", "")), "demo_seed": lib.demos[0].attrs.get("seed"),
             "rope": rope, "versions": meta.versions()}
    return EvalSet(task, name, np.array(states), np.array(seeds), {"perturb": np.array(dists)}, attrs)


def source_dir() -> Path:
    """``assets/evalsets`` of the source tree (what the wheel ships)."""
    return Path(__file__).resolve().parents[1] / "assets" / "evalsets"


def _make(args: argparse.Namespace) -> int:
    from lfd_env import evalsets

    out = Path(args.out_dir) if args.out_dir else source_dir()
    for t in args.tasks:
        for s in args.sets:
            es = make_set(t, s)
            path = evalsets.save(out / f"{t}.h5", es)
            print(f"{t} {s}: {len(es)} states -> {path}", flush=True)
    return 0


def _show(args: argparse.Namespace) -> int:
    from lfd_env import evalsets

    for t in args.tasks:
        path = (Path(args.dir) / f"{t}.h5") if args.dir else None
        found = evalsets.names(t, path)
        if not found:
            print(f"{t}: no evaluation sets")
        for s in found:
            es = evalsets.load(t, s, path)
            d = es.labels.get("perturb")
            rng = f", d_pert {100 * d.min():g}-{100 * d.max():g} cm" if d is not None else ""
            print(f"{t} {s}: {len(es)} states{rng}, made {es.attrs.get('created')} by `{es.attrs.get('command')}`")
    return 0


def add_parser(sub: Any) -> None:
    """Register ``lfd-bench evalset``."""
    p = sub.add_parser("evalset", help="make or list the evaluation sets")
    ss = p.add_subparsers(dest="evalset_command", required=True)
    m = ss.add_parser("make", help="draw the sets' start states and write them")
    m.add_argument("--tasks", required=True, type=argtypes.choice_list(argtypes.rope_tasks, "rope tasks"))
    m.add_argument("--sets", default=list(RECIPES), type=argtypes.choice_list(list(RECIPES), "sets"),
                   help=f"comma-separated, of {', '.join(RECIPES)} (default: all)")
    m.add_argument("--out-dir", help="folder of the <task>.h5 files (default: the source tree's assets/evalsets)")
    m.set_defaults(func=_make)
    s = ss.add_parser("show", help="list the sets of tasks")
    s.add_argument("--tasks", required=True, type=argtypes.choice_list(argtypes.registered_tasks, "tasks"))
    s.add_argument("--dir", help="folder of the <task>.h5 files (default: the shipped ones)")
    s.set_defaults(func=_show)

