"""``python -m benchmarks.plate_video``: a video of a policy picking up one PlatePick-v0 plate.

The frames are :class:`lfd_env.video.VideoFrames` (the overview and head cameras, one frame per
control step); the episode is the one ``lfd-bench plate`` runs for that plate and seed.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    import gymnasium as gym

    import lfd_env  # noqa: F401
    import policies
    from benchmarks import plate as bench
    from benchmarks.episode import is_privileged, resolve_policy, run_loop
    from lfd_env.video import VideoFrames, write_video

    p = argparse.ArgumentParser(prog="python -m benchmarks.plate_video", description=__doc__)
    p.add_argument("--policy", default="agent")
    p.add_argument("--plate", choices=bench.PLATES, default="rect")
    p.add_argument("--seed", type=int, default=bench.BASE_SEED)
    p.add_argument("--out", type=Path, required=True)
    a = p.parse_args(argv)
    spec, kw = resolve_policy(a.policy, bench.TASK, None)
    env = gym.make(bench.TASK, **bench.env_kwargs(a.plate), obs_mode="state" if is_privileged(spec) else "pointcloud",
                   disable_env_checker=True)
    obs, info = env.reset(seed=a.seed)
    policy = policies.make(spec, env, **kw)
    policy.reset(seed=a.seed)
    with VideoFrames(env.unwrapped.model) as video:
        frames = [video.grab(env.unwrapped.data)]
        end = run_loop(env, policy, obs, info, stop_on_success=False,
                       after_step=lambda info, steps: frames.append(video.grab(env.unwrapped.data)))
    env.close()
    write_video(a.out, frames, fps=10.0)
    print(f"{a.policy} on {a.plate}, seed {a.seed}: {'lifted' if end.info.get('is_success') else 'not lifted'} "
          f"({end.steps} steps); wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
