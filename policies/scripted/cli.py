"""``lfd-demos``: record demonstrations with scripted demonstrators, replay them, show them.

    lfd-demos record --task OverhandKnot-v0 --seeds 1 --out assets/demos/overhand.h5
    lfd-demos replay assets/demos/overhand.h5
    lfd-demos show assets/demos/overhand.h5 --video overhand.mp4

Exit status: 0 done (every replay tied its knot), 1 ran but a demonstration or replay failed,
2 bad input (an argument, a missing or damaged file), with one line ``error: ...``.
"""

from __future__ import annotations

import argparse
import importlib.metadata as md
import platform
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import lfd_env
from lfd_env.demos import DemoFileError, load_demos, save_demos
from lfd_env.demos.format import check_library
from lfd_env.demos.recorder import record_episode, replay
from policies.cli_types import integer, json_object, positive_float
from policies.scripted import demonstrators

#: The scripted demonstrator of each task.
DEMONSTRATORS = demonstrators()


class InputError(ValueError):
    """Bad input to a command: reported as one ``error: ...`` line, exit status 2."""


def parse_seeds(text: str) -> list[int]:
    """``"0-3,7"`` -> ``[0, 1, 2, 3, 7]``: non-negative integers and ascending ranges, each seed once.

    Raises:
        ValueError: naming the part of ``text`` that is not a seed or a range.
    """
    out: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        bounds = part.split("-")
        if len(bounds) > 2 or not all(b.strip().isdigit() for b in bounds):
            raise ValueError(f"seeds are non-negative integers or ranges like 0-19, got {part!r}"
                             + (f" in {text!r}" if part != str(text).strip() else ""))
        a, b = int(bounds[0]), int(bounds[-1])
        if b < a:
            raise ValueError(f"seed range {part!r} ends before it starts")
        out.extend(range(a, b + 1))
    if not out:
        raise ValueError(f"no seeds in {text!r}")
    twice = sorted({s for s in out if out.count(s) > 1})
    if twice:
        raise ValueError(f"seeds {twice} are given twice in {text!r}")
    return out


def seeds_arg(text: str) -> list[int]:
    """:func:`parse_seeds` as an argparse ``type``."""
    try:
        return parse_seeds(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _check_demo(path: Path, lib: object, demo: int | None) -> None:
    n = len(lib.demos)  # type: ignore[attr-defined]
    if demo is not None and not 0 <= demo < n:
        raise InputError(f"{path}: no demonstration {demo}: the file holds {n} (--demo 0-{n - 1})")


def _load(path: Path, demo: int | None) -> tuple[object, object]:
    """The file, checked against its task's env, and the env (``obs_mode="state"``)."""
    lib = load_demos(path)
    if lib.task_id not in lfd_env.registered_tasks():
        raise InputError(f"{path}: demonstrations of {lib.task_id!r}, which is not a registered task "
                         f"(registered: {', '.join(lfd_env.registered_tasks())})")
    _check_demo(path, lib, demo)
    env = gym.make(lib.task_id, obs_mode="state", disable_env_checker=True, **_recorded_rope(lib)).unwrapped
    check_library(lib, env)
    return lib, env


def _rope_attr(env: object) -> dict:
    """The env's rope parameters, as stored in a demonstration file's ``rope`` attribute (empty for a
    task without a rope)."""
    from dataclasses import asdict

    if env.spec_scene.rope is None:  # type: ignore[attr-defined]
        return {}
    return {k: v for k, v in asdict(env.spec_scene.rope).items() if k != "rgba"}  # type: ignore[attr-defined]


def _recorded_rope(lib: object) -> dict:
    """``{"rope": ...}`` for an env with the rope ``lib`` was recorded with (``{}`` without a rope)."""
    from lfd_env.demos.format import recorded_rope

    rope = recorded_rope(lib)
    return {"rope": rope} if rope else {}


def _versions() -> dict[str, str]:
    v = {"python": platform.python_version()}
    for p in ("lfd-env", "mujoco", "gymnasium", "numpy", "cvxpy", "clarabel"):
        try:
            v[p] = md.version(p)
        except md.PackageNotFoundError:
            pass
    return v


def _record(args: argparse.Namespace) -> int:
    import policies

    spec = args.demonstrator or DEMONSTRATORS.get(args.task)
    if spec is None:
        raise InputError(f"no scripted demonstrator for {args.task}; known: {sorted(DEMONSTRATORS)} "
                         "(or give --demonstrator package.module:Class)")
    try:
        env = gym.make(args.task, obs_mode="state", disable_env_checker=True,
                       **({"rope": args.rope} if args.rope is not None else {})).unwrapped
    except ValueError as e:  # a bad --rope
        raise InputError(f"--rope: {e}") from None
    params = args.params or {}
    try:
        policy = policies.make(spec, env, **params)
    except TypeError as e:  # a demonstrator class without motion parameters
        if not params:
            raise
        raise InputError(f"--params: {spec} takes no motion parameters ({e})") from None
    except ModuleNotFoundError as e:
        if e.name is None or not spec.split(":")[0].startswith(e.name):
            raise  # a module the demonstrator imports is missing: a bug or a broken install
        raise InputError(f"--demonstrator {spec}: no module {e.name!r}") from None
    except ValueError as e:  # a malformed spec, a class that is not a policy, or bad --params
        if params and "motion parameter" in str(e):
            raise InputError(f"--params: {e}") from None
        if args.demonstrator is None:
            raise
        raise InputError(f"--demonstrator {spec}: {e}") from None
    if args.joint_transit is not None:
        if not hasattr(policy, "JOINT_TRANSIT"):
            raise InputError(f"--joint-transit: {spec} is not a scripted demonstrator")
        policy.JOINT_TRANSIT = args.joint_transit
    demos, ok = [], 0
    seeds = args.seeds
    for seed in seeds:
        try:
            demo, info = record_episode(env, policy, seed, segment_names=getattr(policy, "SEGMENTS", ()))
        except ValueError as e:  # a segment the planner cannot plan (an unreachable pose, a lost feature)
            print(f"seed {seed}: FAILURE (planning error: {e})", flush=True)
            continue
        ok += demo.attrs["success"]
        chosen = policy.record_attrs() if hasattr(policy, "record_attrs") else {}
        demo.attrs.update(chosen)
        print(f"seed {seed}: {'success' if demo.attrs['success'] else 'FAILURE'} "
              f"({_metrics(demo.final_info)}, {len(demo.segments)} segments, "
              f"{sum(s.steps for s in demo.segments)} steps"
              + "".join(f", {k} {v}" for k, v in chosen.items()) + ")", flush=True)
        demo.attrs["demonstrator"] = spec
        if args.joint_transit is not None:
            demo.attrs["joint_transit"] = args.joint_transit
        if params:
            demo.attrs["params"] = dict(policy.params)
        if demo.attrs["success"] or args.keep_failures:
            demos.append(demo)
    print(f"{ok}/{len(seeds)} demonstrations succeeded")
    if not demos:
        print("nothing to write", file=sys.stderr)
        return 1
    save_demos(args.out, args.task, demos, {"command": " ".join(["lfd-demos", *sys.argv[1:]]),
                                           "versions": _versions(), "seeds": seeds, "rope": _rope_attr(env)})
    print(f"wrote {len(demos)} demonstrations to {args.out}")
    return 0


def _metrics(info: dict) -> str:
    """A task's end metrics for a line of output, e.g. ``knot_type 3_1``."""
    return ", ".join(f"{k} {v}" for k, v in sorted(info.items())) or "no task metrics"


def _replay(args: argparse.Namespace) -> int:
    lib, env = _load(args.file, args.demo)
    ids = [args.demo] if args.demo is not None else range(len(lib.demos))
    n_ok = 0
    for i in ids:
        r = replay(env, lib, i)
        n_ok += r.success
        print(f"demo {i} (seed {lib.demos[i].attrs.get('seed')}): {'success' if r.success else 'FAILURE'}, "
              f"{_metrics(r.info)}, {r.steps} steps" + (f", physics error {r.physics_error}" if r.physics_error else ""))
    print(f"{n_ok}/{len(list(ids))} replays succeeded")
    return 0 if n_ok == len(list(ids)) else 1


def _relook(args: argparse.Namespace) -> int:
    from lfd_env.demos.recorder import relook

    lib, env = _load(args.file, None)
    new = relook(env, lib)
    attrs = dict(lib.attrs)
    attrs["relooked"] = {"command": " ".join(["lfd-demos", *sys.argv[1:]]), "obs_sampling": env.obs_sampling,
                         "obs_points": env.obs_points, "versions": _versions()}
    out = args.out or args.file
    save_demos(out, lib.task_id, new.demos, attrs)
    print(f"wrote {out}: {len(new.demos)} demonstrations, looks taken again with obs_sampling={env.obs_sampling!r}")
    return 0


def _splice(args: argparse.Namespace) -> int:
    from lfd_env.demos.splice import splice

    first, env = _load(args.first, 0)
    second = load_demos(args.second)
    if first.task_id != second.task_id:
        raise InputError(f"{args.first} holds {first.task_id}, {args.second} holds {second.task_id}")
    _check_demo(args.second, second, 0)
    check_library(second, env)  # the same task's data, recorded with the first's rope
    try:
        demo = splice(first.demos[0], second.demos[0], args.at)
    except ValueError as e:
        raise InputError(f"cannot splice {args.first} and {args.second} at segment {args.at}: {e}") from None
    attrs = dict(first.attrs)
    attrs["command"] = " ".join(["lfd-demos", *sys.argv[1:]])
    attrs["spliced"] = {"first": str(args.first), "second": str(args.second), "at": args.at,
                        "second_command": second.attrs.get("command")}
    save_demos(args.out, first.task_id, [demo], attrs)
    print(f"wrote {args.out}: segments 0-{args.at - 1} of {args.first}, then "
          f"{', '.join(s.name for s in demo.segments[args.at:])} of {args.second}")
    return 0


def _show(args: argparse.Namespace) -> int:
    from lfd_env.video import write_video

    if args.video:
        lib, env = _load(args.file, args.demo)
    else:
        lib = load_demos(args.file)
        _check_demo(args.file, lib, args.demo)
    print(f"{args.file}: task {lib.task_id}, {len(lib.demos)} demonstrations")
    for k in ("command", "created", "versions"):
        if k in lib.attrs:
            print(f"  {k}: {lib.attrs[k]}")
    for i, d in enumerate(lib.demos):
        segs = ", ".join(f"{s.name} ({s.steps} steps)" for s in d.segments)
        print(f"  demo {i}: seed {d.attrs.get('seed')}, success {d.attrs.get('success')}: {segs}")
    if args.video:
        frames: list[np.ndarray] = []
        size = (args.width, args.width * 3 // 4)
        count = [0]

        from lfd_env.video import VideoFrames

        video = VideoFrames(env.model, ("overview", "head_camera"), size)  # no shadows: about 3x cheaper

        def grab(e) -> None:
            if count[0] % args.every == 0:
                frames.append(video.grab(e.data))
            count[0] += 1

        with video:
            r = replay(env, lib, args.demo or 0, on_step=grab)
        write_video(args.video, frames, fps=10 / args.every)
        print(f"wrote {args.video} ({len(frames)} frames, replay {'succeeded' if r.success else 'FAILED'})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``lfd-demos`` argument parser."""
    p = argparse.ArgumentParser(prog="lfd-demos", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("record", help="run a scripted demonstrator and write the demonstrations")
    r.add_argument("--task", required=True, choices=lfd_env.registered_tasks())
    r.add_argument("--seeds", default=[0], type=seeds_arg, help="e.g. 0 or 0-19 or 0,3,5 (non-negative)")
    r.add_argument("--out", required=True, type=Path)
    r.add_argument("--demonstrator", help="policy spec package.module:Class (default: the task's)")
    r.add_argument("--keep-failures", action="store_true", help="also write demonstrations that failed")
    r.add_argument("--params", type=json_object, default=None, metavar="JSON",
                   help="the demonstrator's motion parameters (its PARAMS), e.g. '{\"cover_beyond\": 0.08}' "
                        "(stored with each demonstration; default: the module's)")
    r.add_argument("--joint-transit", type=positive_float, default=None, metavar="RAD",
                   help="move an open gripper's arm to a keyframe on another IK branch in joint space "
                        "(policies.scripted.motion.plan_segment's joint_transit; default: off)")
    r.add_argument("--rope", type=json_object, default=None, metavar="JSON",
                   help='the env\'s rope option, e.g. \'{"rolling_friction": 0}\' (stored in the file)')
    r.set_defaults(func=_record)
    rp = sub.add_parser("replay", help="re-execute demonstrations from their start states")
    rp.add_argument("file", type=Path)
    rp.add_argument("--demo", type=integer(0), help="only this demonstration (default: all)")
    rp.set_defaults(func=_replay)
    rl = sub.add_parser("relook", help="take each segment's look (point cloud) again with the env's camera, "
                                       "replaying the recorded actions (states and actions unchanged)")
    rl.add_argument("file", type=Path)
    rl.add_argument("--out", type=Path, help="where to write (default: the file itself)")
    rl.set_defaults(func=_relook)
    sp = sub.add_parser("splice", help="one demonstration from two: the first's segments before --at, the second's "
                                       "from it on (the first's scene at --at kept bit for bit): isolates a segment")
    sp.add_argument("first", type=Path)
    sp.add_argument("second", type=Path)
    sp.add_argument("--at", type=integer(1), required=True, help="the first segment taken from the second file")
    sp.add_argument("--out", type=Path, required=True)
    sp.set_defaults(func=_splice)
    s = sub.add_parser("show", help="summarise a file and render a demonstration")
    s.add_argument("file", type=Path)
    s.add_argument("--demo", type=integer(0), help="the demonstration to render (default 0)")
    s.add_argument("--video", type=Path, help="write a video (.mp4 or .gif) of the demonstration")
    s.add_argument("--every", type=integer(1), default=1, help="keep every k-th frame (smaller files)")
    s.add_argument("--width", type=integer(16), default=480, help="width of each of the two views (px)")
    s.set_defaults(func=_show)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``lfd-demos``: 0 done, 1 a demonstration or replay failed, 2 bad input
    (argparse's usage message for a bad argument; one ``error: ...`` line for a missing,
    damaged or mismatched file)."""
    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    try:
        return int(args.func(args) or 0)
    except (DemoFileError, InputError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
