"""``python -m benchmarks.cloth_crossings``: does the shirt pass through itself or the table?

Runs policies (default the scripted demonstrator and the paper's agent) on ShirtFold-v0 layouts
(the shirt table's base seed, 1000) and, after every ``--every``-th env step, counts the cloth's
edges that cross its own triangles (:class:`lfd_env.mesh_crossings.MeshCrossings`: ``adjacent``
crossings lie round one vertex, which MuJoCo's flex self-collision never tests; ``far`` ones are two
layers through each other) and the lowest vertex centre above the table top. Writes
``crossings.md`` and ``crossings.json`` into ``--out``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks import meta, results_io
from benchmarks.shirt import BASE_SEED, SIZES, TASK


def run_trial(job: dict[str, Any]) -> dict[str, Any]:
    """One episode of ``job`` (policy, size, seed, every), checked along the way."""
    import gymnasium as gym

    import lfd_env  # noqa: F401
    import policies
    from benchmarks.episode import is_privileged, resolve_policy, run_loop
    from lfd_env.mesh_crossings import MeshCrossings

    t0 = time.perf_counter()
    spec, kw = resolve_policy(job["policy"], TASK, None)
    env = gym.make(TASK, size=job["size"], obs_mode="state" if is_privileged(spec) else "pointcloud",
                   disable_env_checker=True)
    u = env.unwrapped
    mesh = u.spec_scene.deformable.mesh
    mc = MeshCrossings(mesh.faces, mesh.edges_unique)
    table = u.spec_scene.table.height
    worst = {"adjacent_max": 0, "far_max": 0, "checks": 0, "checks_with_adjacent": 0, "checks_with_far": 0,
             "lowest_above_table_mm": np.inf}

    def check(info: dict[str, Any], steps: int) -> None:
        v = u.physics.rope_vertices("world")
        worst["lowest_above_table_mm"] = min(worst["lowest_above_table_mm"], 1000.0 * float(v[:, 2].min() - table))
        if steps % job["every"]:
            return
        c = mc.count(v)
        worst["checks"] += 1
        worst["checks_with_adjacent"] += c["adjacent"] > 0
        worst["checks_with_far"] += c["far"] > 0
        worst["adjacent_max"] = max(worst["adjacent_max"], c["adjacent"])
        worst["far_max"] = max(worst["far_max"], c["far"])

    try:
        obs, info = env.reset(seed=job["seed"])
        policy = policies.make(spec, env, **kw)
        policy.reset(seed=job["seed"])
        end = run_loop(env, policy, obs, info, stop_on_success=False, after_step=check)
        final = mc.count(u.physics.rope_vertices("world"))
    finally:
        env.close()
    return {"policy": job["policy"], "size": job["size"], "seed": job["seed"], "steps": end.steps,
            "folded": bool(end.info.get("is_success")), "end": end.cause, **worst,
            "final_adjacent": final["adjacent"], "final_far": final["far"], "wall_s": time.perf_counter() - t0}


def table_markdown(records: list[dict[str, Any]], header: dict[str, Any]) -> str:
    lines = [f"# {TASK}: does the cloth pass through itself or the table?", "", meta.header_markdown(header), "",
             f"Crossings counted every {header['every']} env steps and at the end; 'adjacent': an edge through "
             "a triangle next to its own (round one vertex: MuJoCo's flex self-collision never tests these pairs); "
             "'far': two layers through each other. 'lowest': the lowest vertex centre above the table top over the "
             "episode (the cloth's contact radius is 3 mm).", "",
             "| policy | size | seed | folded | steps | far: max (checks with any) | adjacent: max (checks with any) | "
             "at the end: far, adjacent | lowest above table (mm) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(records, key=lambda r: (r["policy"], SIZES.index(r["size"]), r["seed"])):
        lines.append(f"| {r['policy']} | {r['size']} | {r['seed']} | {'yes' if r['folded'] else 'no'} | {r['steps']} | "
                     f"{r['far_max']} ({r['checks_with_far']}/{r['checks']}) | {r['adjacent_max']} "
                     f"({r['checks_with_adjacent']}/{r['checks']}) | {r['final_far']}, {r['final_adjacent']} | "
                     f"{r['lowest_above_table_mm']:.1f} |")
    far = sum(r["checks_with_far"] for r in records)
    lines += ["", f"Two layers through each other: {far} of {sum(r['checks'] for r in records)} checks in "
              f"{len(records)} episodes."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    from benchmarks import args as argtypes
    from benchmarks.runner import run_trials

    p = argparse.ArgumentParser(prog="python -m benchmarks.cloth_crossings", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policies", type=argtypes.name_list, default=["oracle", "agent"])
    p.add_argument("--sizes", type=argtypes.choice_list(SIZES, "size"), default=list(SIZES))
    p.add_argument("--trials", type=argtypes.integer(1), default=3, help="layouts per size and policy")
    p.add_argument("--base-seed", type=argtypes.integer(0), default=BASE_SEED)
    p.add_argument("--every", type=argtypes.integer(1), default=2, help="check after every N-th env step")
    p.add_argument("--workers", type=argtypes.integer(1), default=1)
    p.add_argument("--out", type=Path, required=True)
    a = p.parse_args(argv)
    jobs = [{"policy": pol, "size": s, "seed": a.base_seed + i, "every": a.every}
            for pol in a.policies for s in a.sizes for i in range(a.trials)]
    records = []
    for k, r in enumerate(run_trials(run_trial, jobs, workers=a.workers), 1):
        records.append(r)
        print(f"[{k}/{len(jobs)}] {r['policy']} {r['size']} {r['seed']}: far {r['far_max']}, adjacent {r['adjacent_max']}, "
              f"lowest {r['lowest_above_table_mm']:.1f} mm", flush=True)
    header = {**meta.header(), "policies": a.policies, "sizes": a.sizes, "trials": a.trials, "base_seed": a.base_seed,
              "every": a.every, "workers": a.workers}
    a.out.mkdir(parents=True, exist_ok=True)
    results_io.write_json(a.out / "crossings.json", {"header": header, "records": records})
    results_io.write_text(a.out / "crossings.md", table_markdown(records, header))
    print(f"wrote {a.out / 'crossings.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
