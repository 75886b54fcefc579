"""``lfd-bench rl``: train the RL baselines (stable-baselines3, the ``rl`` extra) and plot them.

- ``lfd-bench rl train --algo ppo|sac --task T --obs pointcloud|state --reward sparse|dense
  --steps N --seed S [--out DIR]``: one seeded run (:mod:`.train`; settings in :mod:`.config`);
- ``lfd-bench rl plot RUN [RUN ...] [--out PNG]``: learning curves (success rate and return against
  env steps; mean and spread over the runs of each algorithm, observation and task) (:mod:`.plot`).

A trained model is evaluated like any policy: ``lfd-bench evaluate --policy policies.rl:SB3Policy
--policy-kwargs '{"path": "RUN/model.zip"}' --env-kwargs '<run.json's env_kwargs>'``
(``policies.rl:SB3StatePolicy`` for ``--obs state``).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from benchmarks import args as argtypes


def _train(args: argparse.Namespace) -> int:
    from benchmarks.meta import results_dir
    from benchmarks.rl.train import train

    out = Path(args.out) if args.out else results_dir() / "rl" / f"{args.algo}_{args.task}_{args.obs}_{args.reward}_seed{args.seed}"
    try:
        run = train(args.algo, args.task, args.obs, args.reward, args.steps, args.seed, out)
    except ValueError as e:
        raise SystemExit(str(e)) from e
    print(f"trained {run['algo']} on {run['task']} ({run['obs']}, {run['reward']}) for {run['steps']} steps "
          f"in {run['seconds']:.0f} s: {out / 'model.zip'}")
    return 0


def _plot(args: argparse.Namespace) -> int:
    from benchmarks.rl.plot import plot

    try:
        path = plot([Path(r) for r in args.runs], Path(args.out))
    except ValueError as e:
        raise SystemExit(str(e)) from e
    print(f"learning curves: {path}")
    return 0


def add_parser(sub: Any) -> None:
    """Register ``lfd-bench rl train`` and ``lfd-bench rl plot``."""
    from benchmarks.rl.train import ALGOS, OBS, REWARDS

    p = sub.add_parser("rl", help="train and plot the RL baselines (stable-baselines3)")
    rl = p.add_subparsers(dest="rl_command", required=True)
    t = rl.add_parser("train", help="one seeded training run")
    t.add_argument("--algo", required=True, choices=ALGOS)
    t.add_argument("--task", required=True, type=argtypes.choice_list(argtypes.registered_tasks, "tasks"))
    t.add_argument("--obs", default="pointcloud", choices=OBS)
    t.add_argument("--reward", default="dense", choices=REWARDS)
    t.add_argument("--steps", required=True, type=argtypes.positive_int, help="env steps to train for")
    t.add_argument("--seed", type=argtypes.non_negative_int, default=0)
    t.add_argument("--out", help="the run's folder (default benchmarks/results/rl/<algo>_<task>_<obs>_<reward>_seed<S>)")
    t.set_defaults(func=_train, check=_one_task)
    pl = rl.add_parser("plot", help="learning curves of training runs")
    pl.add_argument("runs", nargs="+", help="run folders of lfd-bench rl train")
    pl.add_argument("--out", default=str(Path("benchmarks") / "results" / "rl" / "learning_curves.png"))
    pl.set_defaults(func=_plot)


def _one_task(args: argparse.Namespace) -> None:
    if len(args.task) != 1:
        raise SystemExit(f"--task takes one task, got {args.task}")
    args.task = args.task[0]
