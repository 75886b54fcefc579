"""The agent's time per segment: observation, registration, trajectory optimisation, execution."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import gymnasium as gym

import lfd_env  # noqa: F401  (registers the tasks, sets the GL backend)
from benchmarks.speed import Section
from lfd_env.demos import load_demos, save_demos
from lfd_env.demos.recorder import record_episode


def _library() -> tuple[Path, str]:
    try:
        from benchmarks.tie import shipped_demos

        return shipped_demos("OverhandKnot-v0"), "shipped overhand demonstration"
    except (ValueError, FileNotFoundError):
        import policies

        env = gym.make("OverhandKnot-v0", obs_mode="state", disable_env_checker=True).unwrapped
        pol = policies.make("policies.scripted.grasp_lift:GraspLiftDemonstrator", env)
        demo, _ = record_episode(env, pol, seed=0, segment_names=pol.SEGMENTS)
        path = Path(tempfile.mkdtemp()) / "grasp_lift.h5"
        save_demos(path, "OverhandKnot-v0", [demo])
        return path, "a grasp-lift demonstration recorded on the fly (no overhand demonstration shipped)"


def run(quick: bool = False) -> Section:
    """One sequential episode from a 3 cm perturbation; times per segment."""
    from policies.lfd import TrajectoryTransferAgent

    path, what = _library()
    lib = load_demos(path)
    env = gym.make(lib.task_id, disable_env_checker=True).unwrapped
    obs, _ = env.reset(seed=0, options={"state": lib.demos[0].segments[0].state, "perturb": {"distance": 0.03}})
    agent = TrajectoryTransferAgent(env, lib)
    obs_clock = [0.0]
    observe = env._observation

    def timed_observation():  # time the env's own observation inside step, without extra calls
        t = time.perf_counter()
        out = observe()
        obs_clock[0] += time.perf_counter() - t
        return out

    env._observation = timed_observation
    t_obs = t_exec = 0.0
    per_seg: list[dict] = []
    steps = 0
    while steps < 1000:
        n_before = len(agent.log)
        a = agent.act(obs)
        if agent.done:
            break
        if len(agent.log) > n_before:  # a look happened: close the previous segment's timings
            if per_seg:
                per_seg[-1].update(obs_s=t_obs, execution_s=t_exec)
            t_obs = t_exec = 0.0
            d = agent.log[-1]
            per_seg.append({"segment": f"{d.segment} ({d.segment_name})", "steps": d.steps,
                            "registration_s": d.registration_time, "trajopt_s": d.trajopt_time,
                            "trajopt_status": d.trajopt_status})
        t0, o0 = time.perf_counter(), obs_clock[0]
        obs, _, _, truncated, info = env.step(a)
        obs_t = obs_clock[0] - o0
        t_exec += (time.perf_counter() - t0) - obs_t
        t_obs += obs_t
        steps += 1
        if truncated:
            break
    if per_seg:
        per_seg[-1].update(obs_s=t_obs, execution_s=t_exec)
    rows = []
    for r in per_seg:
        total = r["registration_s"] + r["trajopt_s"] + r.get("obs_s", 0) + r.get("execution_s", 0)
        rows.append({**r, "total_s": total, "planning share": (r["registration_s"] + r["trajopt_s"]) / total})
    notes = [f"Library: {what} ({path.name}); OverhandKnot-v0 from its start state perturbed by 3 cm, seed 0.",
             "obs_s: the observation (head-camera rendering and point cloud) inside env.step, summed over the "
             "segment's steps; execution_s: the rest of env.step (physics, control, knot check).",
             f"Final: success {info.get('is_success')}, knot {info.get('knot_type')}, {steps} steps."]
    env.close()
    return Section("Agent: time per segment", rows, notes)


__all__ = ["run"]
