"""``python -m benchmarks.plate_grasp``: does a held plate stay put, and does a poor grasp slip?

The plate's grasps are the pads' physical contacts (pyramidal friction cone, condim 3, the pads'
friction 1.5 against the plate's 0.4, MuJoCo's default solref 0.02 s / solimp), no weld. This runs
the scripted demonstrator on PlatePick-v0's round plate with its grasp moved along the wall by
``--insets`` (m inside the rim's edge: the default 5 mm pinches 2 cm of wall, a negative inset
pinches only the rim's last millimetres) and measures, over the hold at the end (the arms still,
the plate lifted), how far the plate moves relative to the left gripper's tool frame (slip) and
whether it is still held and lifted. Writes ``grasp.md`` and ``grasp.json`` into ``--out``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks import meta, results_io

HOLD_STEPS = 30  # env steps (3 s) held still after the demonstrator ends
REST_STEPS = 10  # the last 1 s of them: the slip at rest


def run_trial(job: dict[str, Any]) -> dict[str, Any]:
    """One episode with the demonstrator's grasp ``inset`` (m), on layout ``seed``."""
    import gymnasium as gym

    import lfd_env  # noqa: F401
    from policies.scripted.plate_pick import PlatePickDemonstrator

    env = gym.make("PlatePick-v0", obs_mode="state", disable_env_checker=True)
    u = env.unwrapped
    obs, info = env.reset(seed=job["seed"])
    pol = PlatePickDemonstrator(env, inset=job["inset"])
    rel: list[np.ndarray] = []
    steps, truncated, highest = 0, False, 0.0
    while not truncated and steps < 400:
        a = pol.act(obs)
        if pol.done:
            if len(rel) == HOLD_STEPS:
                break
            T = u.physics.tool_pose("left")  # the hold: the plate's centre in the left tool's frame
            rel.append(T[:3, :3].T @ (obs["plate"][:3].astype(float) - T[:3, 3]))
        obs, _, _, truncated, info = u.step(a)  # on past success (the task would end there): the hold
        steps += 1
        highest = max(highest, float(info.get("lift", 0.0)))
    env.close()
    settle = float(np.linalg.norm(rel[HOLD_STEPS - REST_STEPS] - rel[0])) if len(rel) == HOLD_STEPS else float("nan")
    slip = float(np.linalg.norm(rel[-1] - rel[HOLD_STEPS - REST_STEPS])) if len(rel) == HOLD_STEPS else float("nan")
    return {"inset": job["inset"], "seed": job["seed"], "steps": steps, "settle_mm": 1000 * settle, "slip_mm": 1000 * slip,
            "lift": float(info.get("lift", np.nan)), "highest_lift": highest, "held": bool(info.get("held_left") or info.get("held_right")),
            "success": bool(info.get("is_success")), "physics_error": info.get("physics_error")}


def table_markdown(records: list[dict[str, Any]], header: dict[str, Any]) -> str:
    lines = ["# PlatePick-v0: slip of the plate in a held grasp", "", meta.header_markdown(header), "",
             f"The demonstrator on the round plate, layout seeds {header['seeds']}, its grasp `inset` m inside the "
             f"rim's edge; then {HOLD_STEPS} env steps with the arms still. The plate's displacement in the left "
             f"tool's frame: 'settling', over the first {HOLD_STEPS - REST_STEPS} of them; 'at rest', over the last "
             f"{REST_STEPS} (1 s).", "",
             "| inset (mm) | seed | held at the end | lift at the end (cm) | highest lift (cm) | settling (mm) | "
             "at rest (mm) | success |", "|---|---|---|---|---|---|---|---|"]
    for r in sorted(records, key=lambda r: (-r["inset"], r["seed"])):
        lines.append(f"| {1000 * r['inset']:.0f} | {r['seed']} | {'yes' if r['held'] else 'no'} | "
                     f"{100 * r['lift']:.1f} | {100 * r['highest_lift']:.1f} | {r['settle_mm']:.1f} | {r['slip_mm']:.1f} | {'yes' if r['success'] else 'no'} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    from benchmarks import args as argtypes
    from benchmarks.runner import run_trials

    p = argparse.ArgumentParser(prog="python -m benchmarks.plate_grasp", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--insets", type=argtypes.float_list(argtypes.finite_float, "inset"), default=[0.005, 0.0, -0.005, -0.01])
    p.add_argument("--seeds", type=argtypes.seeds, default=[1000, 1001, 1002])
    p.add_argument("--workers", type=argtypes.integer(1), default=1)
    p.add_argument("--out", type=Path, required=True)
    a = p.parse_args(argv)
    jobs = [{"inset": i, "seed": s} for i in a.insets for s in a.seeds]
    records = []
    for k, r in enumerate(run_trials(run_trial, jobs, workers=a.workers), 1):
        records.append(r)
        print(f"[{k}/{len(jobs)}] inset {r['inset']}: held {r['held']}, slip {r['slip_mm']:.1f} mm", flush=True)
    header = {**meta.header(), "insets": a.insets, "seeds": a.seeds}
    a.out.mkdir(parents=True, exist_ok=True)
    results_io.write_json(a.out / "grasp.json", {"header": header, "records": records})
    results_io.write_text(a.out / "grasp.md", table_markdown(records, header))
    print(f"wrote {a.out / 'grasp.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
