"""Argument types of ``lfd-bench`` and how it reports bad input.

Each type checks its range, so a bad value stops the command before anything runs, with
argparse's usage message and exit status 2 (``--distances=-0.05`` used to run unperturbed and
report a "-5 cm" cell; ``--trials 0`` an empty table). Bad input found later (a missing or
damaged file, a used ``--out``) is one line ``error: ...``, exit status 2 too; a command that
ran but whose knot was not tied exits with 1.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence

from policies.cli_types import named, finite_float, integer, positive_float

#: The largest perturbation distance d_pert a command accepts (m): beyond it the five dragged
#: points leave the table's reach.
MAX_DISTANCE = 0.2
#: The largest voxel size (m), as :func:`benchmarks.agent_input.agent_input` checks it.
MAX_VOXEL = 0.2


class InputError(ValueError):
    """Bad input found after parsing (a used ``--out``, a file that does not fit): reported by
    ``lfd-bench`` as one ``error: ...`` line with exit status 2."""


positive_int = integer(1)
non_negative_int = integer(0)


def name_list(text: str) -> list[str]:
    """An argparse type: comma-separated non-empty names, each once."""
    parts = [t.strip() for t in text.split(",")]
    if not parts or any(not t for t in parts):
        raise argparse.ArgumentTypeError(f"comma-separated names expected, got {text!r}")
    if len(set(parts)) != len(parts):
        raise argparse.ArgumentTypeError(f"a name is given twice in {text!r}")
    return parts


def distance(text: str) -> float:
    """An argparse type: a perturbation distance in [0, :data:`MAX_DISTANCE`] m."""
    v = finite_float(text)
    if not 0.0 <= v <= MAX_DISTANCE:
        raise argparse.ArgumentTypeError(f"a distance in [0, {MAX_DISTANCE:g}] m expected, got {text!r}")
    return v


def voxel(text: str) -> float:
    """An argparse type: a voxel size in (0, :data:`MAX_VOXEL`] m."""
    v = finite_float(text)
    if not 0.0 < v <= MAX_VOXEL:
        raise argparse.ArgumentTypeError(f"a voxel size in (0, {MAX_VOXEL:g}] m expected, got {text!r}")
    return v


def float_list(item: Callable[[str], float], what: str) -> Callable[[str], list[float]]:
    """An argparse type: comma-separated values of type ``item``, at least one, none twice."""

    def parse(text: str) -> list[float]:
        parts = [t.strip() for t in text.split(",") if t.strip()]
        if not parts:
            raise argparse.ArgumentTypeError(f"no {what} in {text!r}")
        out = []
        for t in parts:
            try:
                out.append(item(t))
            except argparse.ArgumentTypeError as e:
                raise argparse.ArgumentTypeError(f"{e} (in {text!r})" if len(parts) > 1 else str(e)) from None
        twice = sorted({v for v in out if sum(abs(v - w) < 5e-5 for w in out) > 1})
        if twice:
            raise argparse.ArgumentTypeError(f"{what} {twice} given twice in {text!r}")
        return out

    return named(f"comma-separated {what}", parse)


distances = float_list(distance, "distances")
voxels = float_list(voxel, "voxel sizes")


def choice_list(known: Sequence[str] | Callable[[], Sequence[str]], what: str) -> Callable[[str], list[str]]:
    """An argparse type: comma-separated names out of ``known`` (or what ``known()`` returns),
    at least one, none twice; the message for an unknown one lists the known ones."""

    def parse(text: str) -> list[str]:
        names = list(known() if callable(known) else known)
        parts = [t.strip() for t in text.split(",") if t.strip()]
        if not parts:
            raise argparse.ArgumentTypeError(f"no {what} in {text!r}")
        unknown = [t for t in parts if t not in names]
        if unknown:
            raise argparse.ArgumentTypeError(f"unknown {what} {', '.join(map(repr, unknown))}; known: "
                                             f"{', '.join(names)}")
        twice = sorted({t for t in parts if parts.count(t) > 1})
        if twice:
            raise argparse.ArgumentTypeError(f"{what} {twice} given twice")
        return parts

    return named(f"comma-separated {what}", parse)


def seeds(text: str) -> list[int]:
    """An argparse type: seeds such as ``0-7`` or ``0,3,5`` (non-negative, each once)."""
    from policies.scripted.cli import parse_seeds

    try:
        return parse_seeds(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


seeds = named("seeds", seeds)


def registered_tasks() -> list[str]:
    import lfd_env

    return lfd_env.registered_tasks()


def rope_tasks() -> list[str]:
    """The registered tasks with a rope (those the perturbation experiments apply to)."""
    from lfd_env import catalogue

    return catalogue.ids("rope")


def check_demos(args: argparse.Namespace) -> None:
    """Before ``tie`` or ``divergence`` runs: its demonstration file (``--demos``, else the one
    shipped for ``--task``) loads, holds ``--task``'s demonstrations, and has a demonstration
    ``--demo``.

    Raises:
        InputError: no demonstration shipped for the task, or no demonstration ``--demo``.
        lfd_env.demos.DemoFileError: the file is missing, damaged, or of another task.
    """
    from pathlib import Path

    from benchmarks.tie import shipped_demos
    from lfd_env.demos import load_demos

    try:
        path = Path(args.demos) if args.demos else shipped_demos(args.task)
    except ValueError as e:
        raise InputError(f"{e}: give --demos") from None
    lib = load_demos(path, args.task)
    if not 0 <= args.demo < len(lib.demos):
        raise InputError(f"{path}: no demonstration {args.demo}: the file holds {len(lib.demos)} "
                         f"(--demo 0-{len(lib.demos) - 1})")
