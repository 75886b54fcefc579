"""``lfd-bench noise``: the registration's noise floor, the warp between two views of one scene.

Each segment of a task's shipped demonstration is looked at again from its own start state, so
the scene is exactly the demonstration's and only the camera's resampling of its points differs
(seeded). A perfect registration would then be the identity. This measures how far the agent's
transfer warp moves the segment's tool points at its grasps and releases
(:func:`benchmarks.divergence.grasp_shift`), for each voxel size asked for: the error every
transfer starts with before the scene differs at all.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import lfd_env
from benchmarks import args as argtypes
from benchmarks import meta, results_io
from benchmarks.agent_input import agent_input
from benchmarks.divergence import grasp_shift
from benchmarks.tie import DEMO_FILES, shipped_demos
from lfd_env.demos import load_demos
from policies.lfd import AgentSettings
from policies.registration import tps_rpm_bij, voxel_downsample
from policies.registration.rpm import resolve_settings
from policies.transfer import warp_poses


def views(task: str, seeds: Sequence[int], sampling: str = "stride",
          demos: Path | None = None) -> list[tuple[Any, int, np.ndarray]]:
    """(segment, seed, observed points) for each segment of the task's demonstration (the
    shipped one, or the file ``demos``) and each seed: the camera's view of the segment's own
    start state, its points reduced by the env's ``sampling`` (with ``"stride"``, every seed sees
    the same cloud)."""
    lib = load_demos(demos or shipped_demos(task), task)
    env = gym.make(task, disable_env_checker=True, obs_sampling=sampling).unwrapped
    out = []
    for seg in lib.demos[0].segments:
        for s in seeds:
            obs, _ = env.reset(seed=int(s), options={"state": seg.state})
            out.append((seg, int(s), np.asarray(obs["points"], dtype=float)))
    env.close()
    return out


def shifts(looks: list[tuple[Any, int, np.ndarray]], voxel: float, registration: str = "transfer",
           rot_reg: Sequence[float] | None = None, anchor: str = "origin", acting_only: bool = False) -> list[float]:
    """Per look, the largest distance (m) the transfer warp at ``voxel`` moves a grasp or release
    (``rot_reg``: the registration's linear-part regulariser instead of the preset's; ``anchor``:
    the voxel grid's; ``acting_only``: only the arm whose gripper acts, see :func:`grasp_shift`)."""
    settings = resolve_settings(registration, **({} if rot_reg is None else {"rot_reg": tuple(rot_reg)}))
    out = []
    for seg, _, pts in looks:
        x = voxel_downsample(np.asarray(seg.look_points, dtype=float), voxel, anchor=anchor)
        reg = tps_rpm_bij(x, voxel_downsample(pts, voxel, anchor=anchor), settings)
        out.append(grasp_shift(seg, warp_poses(reg.f, seg.tool_poses), acting_only))
    return out


def summary(mm: Sequence[float]) -> dict[str, float]:
    """Median, 90th percentile and largest of a list of shifts (mm)."""
    a = np.asarray(mm, dtype=float)
    return {"median": float(np.median(a)), "p90": float(np.percentile(a, 90)), "max": float(a.max())}


def run(tasks: Sequence[str], voxels: Sequence[float], seeds: Sequence[int], out: Path | None = None, *,
        sampling: str = "stride", demos_dir: Path | None = None, rot_reg: Sequence[float] | None = None,
        anchor: str = "origin", acting_only: bool = False) -> list[dict[str, Any]]:
    """The noise floor of every (task, voxel), and of all tasks together per voxel; written as
    ``noise.json`` and ``noise.md`` under ``out`` if given. The keyword arguments: the env's
    observation ``sampling``, a folder of demonstration files instead of the shipped ones, and the
    options of :func:`shifts`."""
    for v in voxels:
        agent_input(voxel=v)  # the same checks as the agent's input
    rows, pooled = [], {v: [] for v in voxels}
    for task in tasks:
        looks = views(task, seeds, sampling, None if demos_dir is None else Path(demos_dir) / DEMO_FILES[task])
        for v in voxels:
            mm = [1000 * s for s in shifts(looks, v, rot_reg=rot_reg, anchor=anchor, acting_only=acting_only)]
            pooled[v] += mm
            rows.append({"task": task, "voxel": v, "looks": len(mm), **summary(mm), "shifts_mm": mm})
    for v in voxels:
        rows.append({"task": "all", "voxel": v, "looks": len(pooled[v]), **summary(pooled[v])})
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        head = meta.header()
        setup = {"sampling": sampling, "demos_dir": None if demos_dir is None else str(demos_dir),
                 "rot_reg": None if rot_reg is None else list(rot_reg), "anchor": anchor, "acting_only": acting_only}
        meta.write_json(out / "noise.json", {"meta": head, "seeds": list(seeds), "setup": setup, "rows": rows})
        lines = ["# Registration noise floor: the transfer warp between two views of one scene", "",
                 meta.header_markdown(head), "",
                 "Each segment's start state of the task's shipped demonstration, observed again with "
                 f"seeds {', '.join(map(str, seeds))} (the camera's resampling); the agent's transfer "
                 "registration (TPS-RPM, preset `transfer`) of the segment's cloud onto that view. "
                 "Shift: the largest distance the warp moves a tool point at the segment's grasps and "
                 f"releases (mm){', of the arm whose gripper acts there' if acting_only else ', both arms'}. "
                 f"The agent's default voxel: {100 * AgentSettings().voxel:g} cm. Observation sampling "
                 f"{sampling}; voxel grid anchored at the {anchor}; linear-part regulariser "
                 f"{'the preset' + chr(39) + 's' if rot_reg is None else tuple(rot_reg)}; demonstrations "
                 f"{'shipped' if demos_dir is None else 'from ' + str(demos_dir)}.", "",
                 "| task | voxel | looks | median | 90th percentile | largest |", "|---|---|---|---|---|---|"]
        lines += [f"| {r['task']} | {100 * r['voxel']:g} cm | {r['looks']} | {r['median']:.1f} | {r['p90']:.1f} | "
                  f"{r['max']:.1f} |" for r in rows]
        results_io.write_text(out / "noise.md", "\n".join(lines) + "\n")
    return rows


def main(args: argparse.Namespace) -> int:
    """Print (and write) the noise floor."""
    tasks = args.tasks or _rope_demos()
    out = Path(args.out) if args.out else meta.results_dir() / "registration_noise"
    try:
        results_io.check_out(out, ["noise.json"], overwrite=args.overwrite, what="a noise table",
                             resumable=False)
        rows = run(tasks, args.voxels, args.seeds, out, sampling=args.sampling, demos_dir=args.demos_dir,
                   rot_reg=args.rot_reg, anchor=args.voxel_anchor, acting_only=not args.both_arms)
    except ValueError as e:
        raise SystemExit(str(e)) from e
    print("task                 voxel  looks  median   p90   largest (mm the warp moves a grasp or release)")
    for r in rows:
        print(f"{r['task']:20s} {100 * r['voxel']:4g} cm {r['looks']:5d} {r['median']:7.1f} {r['p90']:6.1f} {r['max']:7.1f}")
    return 0


def _rope_demos() -> list[str]:
    return [t for t in DEMO_FILES if t in argtypes.rope_tasks()]


def add_parser(sub: Any) -> None:
    """Register ``lfd-bench noise``."""
    p = sub.add_parser("noise", help="the registration's noise floor: the warp between two views of one scene")
    p.add_argument("--tasks", type=argtypes.choice_list(_rope_demos, "rope tasks with a shipped demonstration"),
                   help="comma-separated task ids (default: every rope task with a shipped demonstration)")
    p.add_argument("--voxels", type=argtypes.voxels, default=[0.02, 0.025],
                   help=f"comma-separated voxel sizes in (0, {argtypes.MAX_VOXEL:g}] m (default 0.02,0.025)")
    p.add_argument("--seeds", type=argtypes.seeds, default=list(range(8)),
                   help="camera resampling seeds, e.g. 0-7 (the default)")
    p.add_argument("--sampling", choices=("stride", "random"), default="stride",
                   help="the env's observation sampling (default stride: every seed sees the same cloud)")
    p.add_argument("--demos-dir", default=None, help="demonstration files (shipped names) from this folder")
    p.add_argument("--rot-reg", type=_rot_reg, default=None,
                   help="the registration's linear-part regulariser x,y,z (default: the transfer preset's)")
    p.add_argument("--voxel-anchor", choices=("origin", "cloud"), default="origin")
    p.add_argument("--both-arms", action="store_true",
                   help="measure both arms' tool points at every grasp and release (default: the acting arm's)")
    p.add_argument("--out", help="output folder (default benchmarks/results/registration_noise)")
    p.add_argument("--overwrite", action="store_true", help="replace the table already in --out (else refused)")
    p.set_defaults(func=main)


def _rot_reg(text: str) -> tuple[float, float, float]:
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"three comma-separated numbers expected, got {text!r}") from None
    if len(v) != 3 or not all(np.isfinite(x) and x >= 0 for x in v):
        raise argparse.ArgumentTypeError(f"three non-negative finite numbers x,y,z expected, got {text!r}")
    return v  # type: ignore[return-value]
