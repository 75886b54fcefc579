"""``lfd-bench tie``: the paper's agent ties a knot from a perturbed demonstration start state.

Prints each segment's decision and whether the knot was tied, and saves a video and three
pictures (before, during, after) a person can check. Video frames are rendered at
``--video-fps`` (default 10: one per control step at the tasks' 10 Hz control, never one per
physics step; 5 renders half as many) by :class:`lfd_env.video.VideoFrames`, without shadows or
reflections; ``--video-fps 0`` renders none (no video, no pictures). The agent's observations do
not depend on the video: the same episode, step for step, at any rate.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Collection
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import lfd_env
from lfd_env import catalogue
from benchmarks import args as argtypes
from benchmarks.episode import run_loop
from benchmarks.agent_input import POLICIES, add_input_arguments, describe_input, input_from_args
from lfd_env.demos import load_demos
from lfd_env.demos.format import check_library
from lfd_env.paths import asset_path
from lfd_env.video import DEFAULT_VIEW_SIZE, VideoFrames, frame_interval
from policies.lfd import ObjectOutOfView, TrajectoryTransferAgent
from policies.lfd.true_correspondence import TrueCorrespondenceAgent
from policies.replay import OpenLoopReplay

#: The shipped demonstration file of each task (from the task catalogue).
DEMO_FILES = {s.id: s.demos for s in catalogue.specs() if s.demos}


#: The tasks' control rate (``lfd_env``'s default ``control_hz``), which ``lfd-bench tie`` uses.
CONTROL_HZ = 10.0


def _video_fps(text: str) -> float:
    """An argparse type: video frames per second, 0 (no video) or in (0, CONTROL_HZ]."""
    v = argtypes.finite_float(text)
    if not 0.0 <= v <= CONTROL_HZ:
        raise argparse.ArgumentTypeError(f"frames per second in [0, {CONTROL_HZ:g}] expected "
                                         f"(at most one per control step), got {text!r}")
    return v


def shipped_demos(task: str) -> Path:
    """Path of the demonstration file shipped for ``task``.

    Raises:
        ValueError: if no demonstration is shipped for the task.
    """
    if task not in DEMO_FILES:
        raise ValueError(f"no demonstrations are shipped for {task}; known: {sorted(DEMO_FILES)}")
    return asset_path("demos", DEMO_FILES[task])


def run_episode(task: str, demos: Path, *, seed: int, perturb: float, mode: str = "sequential",
                demo: int = 0, max_steps: int = 1000, frame_every: int = 0, video_fps: float | None = None,
                camera_views: tuple[str, ...] = ("overview", "head_camera"), obs_points: int | None = None,
                voxel_min_fraction: float = 0.0, voxel: float | None = None,
                interpolation: str | None = None, policy: str = "agent", obs_sampling: str = "stride",
                agent: dict[str, Any] | None = None, demos_dir: str | None = None,
                frame_steps: Collection[int] | None = None, rope: dict[str, Any] | None = None) -> dict[str, Any]:
    """One episode of the agent from demo ``demo``'s start state perturbed by ``perturb`` m.

    ``obs_points``: points in the observed cloud (default: the task's); ``voxel`` (``None``: the
    agent's default), ``voxel_min_fraction`` and ``interpolation`` (``None``: the agent's
    default): the agent's settings of those names (:class:`policies.lfd.AgentSettings`).
    ``policy``: ``"agent"``, the paper's agent, or ``"replay"``, the demonstration's actions sent
    blind (:class:`policies.replay.OpenLoopReplay`; the agent's settings then do not apply).
    ``obs_sampling``: the env's (see :class:`lfd_env.env.LfdEnv`); ``agent``: more
    :class:`policies.lfd.AgentSettings`; ``demos_dir``: take the demonstration file of the same
    name as ``demos`` from this folder instead; ``rope``: the env's ``rope`` option (fields of
    :class:`lfd_env.props.RopeParams` replaced, e.g. ``{"rolling_friction": 0}`` for the rope
    before session 19).
    Video frames (:class:`lfd_env.video.VideoFrames`, the ``camera_views`` side by side): one
    every ``frame_every`` control steps, or, given ``video_fps``, every
    :func:`lfd_env.video.frame_interval` steps for that rate; none if both are 0 / ``None``.
    ``frame_steps``: also (or only) a frame after each of these numbers of env steps (0: the
    start), for pictures of chosen moments.

    Returns:
        A dict: success, knot_type, steps, decisions, physics_error, object_lost (the agent's
        message when the rope left the head camera's view and the episode ended there, else None),
        rope_off_table (fraction of rope vertices below the table top at the end), seconds,
        frames (the list of video frames, empty if none were asked) and video_fps (their rate in
        simulated time, so a video of them plays in real time; 0 if none), segments (the failure
        analysis's compact record of each segment the episode started:
        :class:`benchmarks.segments.SegmentRecorder`; privileged, for analysis only).
    """
    from benchmarks.segments import SegmentRecorder

    if policy not in POLICIES:
        raise ValueError(f"unknown policy {policy!r}; known: {POLICIES}")
    if demos_dir is not None:
        demos = Path(demos_dir) / Path(demos).name
    lib = load_demos(demos, task)
    kwargs = {"obs_sampling": obs_sampling} if obs_points is None else {"obs_points": obs_points,
                                                                       "obs_sampling": obs_sampling}
    if rope is not None:
        kwargs["rope"] = dict(rope)
    env = gym.make(task, disable_env_checker=True, **kwargs).unwrapped
    check_library(lib, env)  # recorded with this env's rope (and its task, state size, action space)
    t0 = time.perf_counter()
    options: dict[str, Any] = {"state": lib.demos[demo].segments[0].state}
    if perturb > 0:
        options["perturb"] = {"distance": perturb, "points": 5}
    obs, info = env.reset(seed=seed, options=options)
    if policy == "replay":  # the policy was checked before the environment was made
        agent: Any = OpenLoopReplay(env, lib, demo)
    else:
        extra = {k: v for k, v in (("voxel", voxel), ("interpolation", interpolation)) if v is not None}
        cls = TrueCorrespondenceAgent if policy == "true_correspondence" else TrajectoryTransferAgent
        agent = cls(env, lib, mode=mode, demo=demo, voxel_min_fraction=voxel_min_fraction, **extra, **(agent or {}))
    if video_fps:
        frame_every = frame_interval(video_fps, 1.0 / env.control_dt)
    frames: list[np.ndarray] = []
    video = VideoFrames(env.model, camera_views, DEFAULT_VIEW_SIZE)

    def grab() -> None:
        frames.append(video.grab(env.data))

    recorder = SegmentRecorder(env, lib.demos[demo])
    at = set(frame_steps or ())
    misses = 0

    def after_step(step_info: dict[str, Any], taken: int) -> None:
        nonlocal misses
        recorder.stepped(step_info)
        misses += sum(e == "miss" for e in step_info.get("grasp_events", {}).values())
        if (frame_every and taken % frame_every == 0) or taken in at:
            grab()

    try:
        if frame_every or 0 in at:
            grab()
        # Table 1's protocol: the agent runs to its end and the knot is judged there.
        end = run_loop(env, agent, obs, info, max_steps=max_steps, stop_on_success=False,
                       after_act=lambda taken: recorder.looked(agent, taken), after_step=after_step)
        if end.error is not None and not isinstance(end.error, ObjectOutOfView):
            raise end.error
        # the rope left the view: the agent cannot go on (``info`` is still the last step's)
        lost = str(end.error) if end.error is not None else None
        info, taken = end.info, end.steps
        steps = taken + (end.cause in ("policy_done", "policy_error"))  # a last look that stopped the episode counts
        if frame_every:
            grab()
    finally:
        video.close()  # its GL context, also when the episode raised
    out = {"task": task, "seed": seed, "perturb": perturb, "mode": mode, "success": bool(info["is_success"]),
           "knot_type": info.get("knot_type"), "steps": steps, "physics_error": info.get("physics_error"),
           "missed_grasps": misses, "object_lost": lost, "rope_off_table": rope_off_table(env),
           "decisions": agent.decisions(), "seconds": time.perf_counter() - t0, "frames": frames,
           "video_fps": 1.0 / (frame_every * env.control_dt) if frame_every else 0.0}
    out["segments"] = recorder.records(taken, out["decisions"], finished=bool(agent.done or lost))  # last: it sets the env to the demo's states
    env.close()
    return out


def output_stem(task: str, perturb: float, seed: int, policy: str = "agent") -> str:
    """The file name stem of one ``lfd-bench tie`` run: task, perturbation (cm), seed, and the
    policy unless it is the agent, so that runs differing in any of them do not overwrite each
    other (e.g. ``overhandknot_3cm_seed0``)."""
    who = "" if policy == "agent" else f"_{policy}"
    return f"{task.split('-')[0].lower()}_{100 * perturb:g}cm_seed{seed}{who}"


def rope_off_table(env: Any) -> float:
    """Fraction of the rope's vertices more than 2 cm below the table top (fallen off it)."""
    z = env.physics.rope_vertices("world")[:, 2]
    return float(np.mean(z < env.spec_scene.table.height - 0.02))


def describe_decision(d: dict[str, Any]) -> str:
    """One line on one of the agent's looks (an entry of ``run_episode(...)["decisions"]``)."""
    if d["done"]:
        return "done"
    return (f"segment {d['index']}: demo {d['demo']} segment {d['segment']} ({d['segment_name']}), "
            f"{d['n_points']} points, registration {d['registration_time']:.2f} s, trajopt "
            f"{d['trajopt_time']:.2f} s ({d['trajopt_status']}, worst pose error "
            f"{d['max_pos_error'] * 1000:.1f} mm, {np.degrees(d['max_rot_error']):.1f} deg)")


def main(args: argparse.Namespace) -> int:
    """Run the agent once and report (the README's main job)."""
    from lfd_env.video import write_video

    demos = Path(args.demos) if args.demos else shipped_demos(args.task)
    who = {"replay": "the demonstration replayed blind",
           "true_correspondence": "the agent with the rope's true correspondences (privileged diagnostic)"}.get(
        args.policy, f"the paper's agent ({args.mode})")
    print(f"{args.task}: {who} from demonstration {args.demo} of {demos.name}, "
          f"rope perturbed by {args.perturb * 100:.0f} cm (seed {args.seed})", flush=True)
    try:
        inp = input_from_args(args)
    except ValueError as e:
        raise SystemExit(str(e)) from e
    print(f"  {describe_input(inp)}", flush=True)
    res = run_episode(args.task, demos, seed=args.seed, perturb=args.perturb, mode=args.mode,
                      demo=args.demo, video_fps=args.video_fps, **inp)
    for d in res["decisions"]:
        print("  " + describe_decision(d))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    frames = res.pop("frames")
    fps = res.pop("video_fps")
    stem = output_stem(args.task, args.perturb, args.seed, args.policy)
    video = None
    if frames:
        import imageio.v2 as imageio

        t0 = time.perf_counter()
        video = write_video(out / f"{stem}.mp4", frames, fps=fps)  # plays in real time
        for name, idx in (("before", 0), ("during", len(frames) // 2), ("after", -1)):
            imageio.imwrite(out / f"{stem}_{name}.png", frames[idx])
        res["video"] = {"frames": len(frames), "fps": fps, "write_seconds": time.perf_counter() - t0}
    (out / f"{stem}.json").write_text(json.dumps(res, indent=2) + "\n")
    verdict = "TIED" if res["success"] else "NOT tied"
    if res["object_lost"]:
        print(f"  the episode ended early: {res['object_lost']} ({100 * res['rope_off_table']:.0f} % of the "
              "rope below the table top)")
    print(f"result: knot {verdict} (knot type {res['knot_type']}, {res['steps']} steps, "
          f"{res['seconds']:.0f} s){'; physics error ' + res['physics_error'] if res['physics_error'] else ''}")
    if video is not None:
        print(f"video: {video} ({len(frames)} frames at {fps:g} fps)\n"
              f"pictures: {out / (stem + '_before.png')}, _during.png, _after.png")
    else:
        print(f"no video (--video-fps 0); result: {out / (stem + '.json')}")
    return 0 if res["success"] else 1


def add_parser(sub: Any) -> None:
    """Register ``lfd-bench tie``."""
    p = sub.add_parser("tie", help="the paper's agent ties a knot from a perturbed start (video + pictures)")
    p.add_argument("--task", default="OverhandKnot-v0", choices=catalogue.ids("rope"),
                   help="a rope task (the shirt: lfd-bench shirt)")
    p.add_argument("--demos", help="demonstration file (default: the one shipped for the task)")
    p.add_argument("--demo", type=argtypes.non_negative_int, default=0,
                   help="which demonstration's start state and segments")
    p.add_argument("--perturb", type=argtypes.distance, default=0.03,
                   help=f"perturbation distance d_pert in [0, {argtypes.MAX_DISTANCE:g}] m")
    p.add_argument("--seed", type=argtypes.non_negative_int, default=0)
    p.add_argument("--mode", default="sequential", choices=("sequential", "nearest"))
    add_input_arguments(p)
    p.add_argument("--video-fps", type=_video_fps, default=10.0,
                   help="video frames per second of simulated time (default 10: one per control step at "
                        f"{CONTROL_HZ:g} Hz control; rounded to a whole number of control steps per frame; "
                        "0: no video or pictures)")
    p.add_argument("--out", default="out", help="folder for the video, pictures and JSON")
    p.set_defaults(func=main, check=argtypes.check_demos)
