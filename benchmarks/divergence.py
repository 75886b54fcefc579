"""``lfd-bench divergence``: where the agent's run departs from its own demonstration.

From the demonstration's start state, unperturbed, the registration is close to the identity,
so the agent's run should follow the demonstration. This runs the agent there and measures, at
the start of each segment and at the end, how far the rope lies from where the demonstration
had it (RMS and largest distance over the rope's vertices). ``replay`` names segments whose
optimised joints are replaced by the demonstration's own (the optimiser still runs, for its
report), which tells the trajectory optimiser's share of a departure from the rest.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import lfd_env
from benchmarks import args as argtypes
from benchmarks import results_io
from benchmarks.tie import describe_decision, shipped_demos
from lfd_env.demos import DemoLibrary, load_demos
from lfd_env.demos.format import Segment
from policies.lfd import ObjectOutOfView, TrajectoryTransferAgent


class ReplayAgent(TrajectoryTransferAgent):
    """The agent, except that the segments named in ``replay`` run the demonstration's joints
    instead of the optimised ones (the log keeps the optimiser's report)."""

    def __init__(self, env: Any, library: DemoLibrary | str | Path, replay: Iterable[str] = (),
                 **settings: Any) -> None:
        super().__init__(env, library, **settings)
        self.replay = set(replay)

    def _optimise(self, seg: Segment, poses: np.ndarray, observation: dict[str, np.ndarray]):
        joints, report, contact = super()._optimise(seg, poses, observation)
        if seg.name in self.replay:
            joints = seg.joints.copy()
            joints[:, 7], joints[:, 15] = seg.gripper[:, 0], seg.gripper[:, 1]
        return joints, report, contact


def rope_distance(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    """RMS and largest distance (m) between two ropes' corresponding vertices (n, 3)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"ropes of shapes {a.shape} and {b.shape} cannot be compared vertex by vertex")
    d = np.linalg.norm(a - b, axis=1)
    return {"rms": float(np.sqrt(np.mean(d ** 2))), "max": float(d.max())}


def grasp_shift(seg: Segment, warped: np.ndarray, acting_only: bool = False) -> float:
    """Largest distance (m) the warp moved a tool point at the steps where a gripper closes or
    opens (the grasps and releases) from the demonstration's: both arms' tool points at those
    steps, or with ``acting_only`` only the arm whose gripper closes or opens there."""
    change = np.diff(seg.gripper, axis=0) != 0  # (T-1, 2): which gripper changes after each step
    steps = np.flatnonzero(change.any(axis=1))
    if len(steps) == 0:
        return 0.0
    d = np.linalg.norm(warped[steps, :, :3, 3] - seg.tool_poses[steps, :, :3, 3], axis=-1)
    return float(d[change[steps]].max() if acting_only else d.max())


def divergence(task: str, demos: Path, *, seed: int = 0, demo: int = 0, replay: Iterable[str] = (),
               max_steps: int = 1000, voxel: float | None = None) -> dict[str, Any]:
    """Run the agent from demonstration ``demo``'s start state, unperturbed, and compare the rope
    with the demonstration's at each segment start and at the end.

    ``seed`` seeds the reset (the camera's resampling of its points to the observation's size);
    ``voxel``: the agent's voxel size (``None``: its default).

    Returns:
        A dict: task, seed, demo, replay, segments (per look: name, rms, max, grasp_shift (see
        :func:`grasp_shift`), the decision),
        final (rms, max; None if the demonstration stores no final state), knot_type, success.

    Raises:
        ValueError: a ``replay`` name that is not one of the demonstration's segments.
    """
    lib = load_demos(demos, task)
    if not 0 <= demo < len(lib.demos):
        raise ValueError(f"demonstration {demo} does not exist: the file holds {len(lib.demos)}")
    d = lib.demos[demo]
    names = [s.name for s in d.segments]
    unknown = sorted(set(replay) - set(names))
    if unknown:
        raise ValueError(f"no segment named {unknown} in demonstration {demo}; its segments: {names}")
    env = gym.make(task, disable_env_checker=True).unwrapped

    def rope_of(state: np.ndarray) -> np.ndarray:
        env.reset(options={"state": state})
        return env.physics.rope_vertices().copy()

    ref = [rope_of(seg.state) for seg in d.segments]  # the demonstration's, before the run
    ref_final = None if d.final_state is None else rope_of(d.final_state)
    obs, info = env.reset(seed=seed, options={"state": d.segments[0].state})
    agent = ReplayAgent(env, lib, replay, mode="sequential", demo=demo, **({} if voxel is None else {"voxel": voxel}))
    looks: list[np.ndarray] = []
    for _ in range(max_steps):
        try:
            action = agent.act(obs)
        except ObjectOutOfView:
            break
        if len(agent.log) > len(looks):
            looks.append(env.physics.rope_vertices().copy())
        if agent.done:
            break
        obs, _, _, truncated, info = env.step(action)
        if truncated:
            break
    rope = env.physics.rope_vertices().copy()
    segments = []
    for k, (look, dec) in enumerate(zip(looks, agent.decisions())):
        if dec["done"] or k >= len(d.segments):
            break
        seg = d.segments[k]
        segments.append({"name": seg.name, **rope_distance(look, ref[k]),
                         "grasp_shift": grasp_shift(seg, agent.warped[k]), "decision": dec})
    final = None if ref_final is None else rope_distance(rope, ref_final)
    out = {"task": task, "seed": seed, "demo": demo, "replay": sorted(set(replay)), "segments": segments,
           "final": final, "knot_type": info.get("knot_type"), "success": bool(info.get("is_success", False))}
    env.close()
    return out


def main(args: argparse.Namespace) -> int:
    """Print where the agent's unperturbed run departs from the demonstration."""
    demos = Path(args.demos) if args.demos else shipped_demos(args.task)
    replay = [s for s in (args.replay or "").split(",") if s]
    try:
        res = divergence(args.task, demos, seed=args.seed, demo=args.demo, replay=replay, voxel=args.voxel)
    except ValueError as e:
        raise SystemExit(str(e)) from e
    print(f"{args.task}: the agent from demonstration {args.demo}'s start, unperturbed (seed {args.seed}); "
          f"demonstration's joints in: {', '.join(res['replay']) or 'no segment'}")
    print("  rope's distance from the demonstration's (RMS / largest over its vertices):")
    for s in res["segments"]:
        print(f"  start of {s['name']:12s} {1000 * s['rms']:6.1f} / {1000 * s['max']:6.1f} mm; the warp moves its "
              f"grasps and releases by up to {1000 * s['grasp_shift']:.1f} mm")
        print(f"    {describe_decision(s['decision'])}")
    if res["final"] is not None:
        print(f"  end                   {1000 * res['final']['rms']:6.1f} / {1000 * res['final']['max']:6.1f} mm")
    print(f"result: {'tied' if res['success'] else 'NOT tied'} (knot type {res['knot_type']})")
    if args.out:
        results_io.write_text(Path(args.out), json.dumps(res, indent=2) + "\n")
    return 0


def _check(args: argparse.Namespace) -> None:
    """Before anything runs: the demonstration file and ``--demo`` (:func:`benchmarks.args.check_demos`),
    and an ``--out`` file that exists only with ``--overwrite``."""
    argtypes.check_demos(args)
    if args.out and not args.overwrite:
        if Path(args.out).is_dir():
            raise argtypes.InputError(f"--out {args.out} is a folder: --out names the JSON file to write")
        if Path(args.out).exists():
            raise argtypes.InputError(f"{args.out} already exists: pass --overwrite to replace it, or choose "
                                      "another --out")


def add_parser(sub: Any) -> None:
    """Register ``lfd-bench divergence``."""
    p = sub.add_parser("divergence", help="where the agent's unperturbed run departs from its demonstration")
    p.add_argument("--task", default="OverhandKnot-v0", choices=lfd_env.catalogue.ids("rope"))
    p.add_argument("--demos", help="demonstration file (default: the one shipped for the task)")
    p.add_argument("--demo", type=argtypes.non_negative_int, default=0, help="which demonstration")
    p.add_argument("--seed", type=argtypes.non_negative_int, default=0)
    p.add_argument("--replay", help="comma-separated segment names that run the demonstration's own joints")
    p.add_argument("--voxel", type=argtypes.voxel, help="the agent's voxel size in m (default: its own)")
    p.add_argument("--out", help="JSON file for the result")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out file (else refused)")
    p.set_defaults(func=main, check=_check)
