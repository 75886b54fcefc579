"""The ``lfd-bench`` console script.

Exit status: 0 done (and, for ``tie``, the knot tied), 1 ran but the knot was not tied or a
speed section failed, 2 bad input: argparse's usage message for a bad argument, one line
``error: ...`` for bad input found later (a missing or damaged file, a used ``--out``).
"""

from __future__ import annotations

import argparse
import sys

from benchmarks.args import InputError, choice_list


def _speed(args: argparse.Namespace) -> int:
    from benchmarks.speed.runner import run

    sections = run(args.only, quick=args.quick)
    return 1 if any(s.title.endswith("FAILED") for s in sections) else 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with one sub-command per experiment."""
    from benchmarks.speed import SECTIONS

    p = argparse.ArgumentParser(prog="lfd-bench", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("speed", help="measure the speed of env, topology, registration, trajopt, agent")
    s.add_argument("--only", type=choice_list(SECTIONS, "speed sections"),
                   help=f"comma-separated sections ({','.join(SECTIONS)})")
    s.add_argument("--quick", action="store_true", help="fewer repetitions (smoke test)")
    s.set_defaults(func=_speed)
    from benchmarks import divergence, evalset, evaluate, leaderboard, noise, perturbation, plate, rl, select_demo, shirt, soak, tie

    tie.add_parser(sub)
    perturbation.add_parser(sub)
    divergence.add_parser(sub)
    noise.add_parser(sub)
    soak.add_parser(sub)
    select_demo.add_parser(sub)
    evalset.add_parser(sub)
    evaluate.add_parser(sub)
    leaderboard.add_parser(sub)
    rl.add_parser(sub)
    shirt.add_parser(sub)
    plate.add_parser(sub)
    return p


def _error(message: str) -> int:
    print(f"error: {message}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``lfd-bench`` (see the module's docstring for the exit status)."""
    from lfd_env.demos import DemoFileError

    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    try:
        check = getattr(args, "check", None)
        if check is not None:
            check(args)
        return int(args.func(args) or 0)
    except SystemExit as e:  # a sub-command's own message for bad input
        if isinstance(e.code, str):
            return _error(e.code)
        raise
    except (InputError, DemoFileError) as e:
        return _error(str(e))


if __name__ == "__main__":
    raise SystemExit(main())
