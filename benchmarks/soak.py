"""``lfd-bench soak``: random and extreme actions in every task and control mode, bad reset options.

A seeded, bounded robustness run, as a learning policy would drive the env: counts crashes
(uncaught exceptions), NaN observations, and *silent* integrity violations (rope stretched or
through the table beyond :mod:`lfd_env.integrity`'s bounds while ``info["physics_error"]`` is
None). The test suite runs a short one; the closing figures come from a long one.
"""

from __future__ import annotations

import time
import traceback
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

#: Kinds of action a soak sends, drawn per episode.
ACTION_KINDS = ("uniform", "bang_bang", "beyond_range", "sticky", "small_steps")

#: Reset options that must be refused with a ValueError (and must not touch the env's state).
BAD_RESET_OPTIONS: tuple[Any, ...] = (
    [1, 2], "perturb", {"perturb": {"distance": 0.5}}, {"perturb": {"distance": -0.05}},
    {"perturb": {"distance": float("nan")}}, {"perturb": {"distance": 1e6}}, {"perturb": {"points": 2.7}},
    {"perturb": {"points": 0}}, {"perturb": {"radius": 1}}, {"perturb": 3}, {"unknown": 1},
    {"state": np.zeros(5)}, {"state": np.full(3, np.nan)},
)


@dataclass
class SoakStats:
    """What one task and control mode did under a soak."""

    task: str
    control_mode: str
    episodes: int = 0
    steps: int = 0
    crashes: int = 0
    nan_observations: int = 0
    silent_violations: int = 0
    truncations: dict[str, int] = field(default_factory=dict)
    grasp_slips: int = 0
    bad_options_refused: int = 0
    bad_options_accepted: int = 0
    crash_messages: list[str] = field(default_factory=list)
    seconds: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return asdict(self)


def _action(kind: str, space_dim: int, rng: np.random.Generator, prev: np.ndarray) -> np.ndarray:
    if kind == "uniform":
        return rng.uniform(-1, 1, space_dim)
    if kind == "bang_bang":
        return rng.choice([-1.0, 1.0], space_dim)
    if kind == "beyond_range":
        return rng.uniform(-5, 5, space_dim)  # clipped by the env
    if kind == "sticky":
        return prev if rng.random() < 0.8 else rng.uniform(-1, 1, space_dim)
    return np.clip(prev + rng.normal(0, 0.05, space_dim), -1, 1)


def _silent_violation(env: Any, info: dict[str, Any]) -> bool:
    from lfd_env import integrity

    if info.get("physics_error") or not env.physics.has_rope:
        return False
    pts = env.physics.rope_vertices("world")
    if env.spec_scene.rope is None:  # another deformable (a cloth): its mesh's edges at their rest lengths
        mesh = env.spec_scene.deformable.mesh
        e = mesh.edges_unique
        rest = np.linalg.norm(mesh.vertices[e[:, 1]] - mesh.vertices[e[:, 0]], axis=1)
        stretch = float(np.max(np.linalg.norm(pts[e[:, 1]] - pts[e[:, 0]], axis=1) / rest - 1.0))
        return (stretch > integrity.STRETCH_BOUND
                or (env._slab is not None and integrity.table_penetration(pts, env._slab) > integrity.PENETRATION_BOUND))
    return (integrity.rope_stretch(pts, env.spec_scene.rope.spacing) > integrity.STRETCH_BOUND
            or (env._slab is not None and integrity.table_penetration(pts, env._slab) > integrity.PENETRATION_BOUND))


def soak(task: str, control_mode: str, steps: int, seed: int = 0, episode_steps: int = 60,
         obs_points: int = 64, camera_size: tuple[int, int] = (160, 120)) -> SoakStats:
    """Drive ``task`` in ``control_mode`` for ``steps`` env steps of random/extreme actions.

    Each episode starts from a seeded reset, sometimes perturbed, after a bad reset option that
    must be refused. A small camera keeps it cheap (the camera's size does not change physics).
    """
    import gymnasium as gym

    import lfd_env  # noqa: F401  (registers the tasks)
    from lfd_env.camera import CameraParams

    stats = SoakStats(task, control_mode)
    t0 = time.perf_counter()
    env = gym.make(task, control_mode=control_mode, obs_mode="state", obs_points=obs_points,
                   camera=CameraParams(*camera_size), disable_env_checker=True).unwrapped
    rng = np.random.default_rng(seed)
    dim = env.action_space.shape[0]
    try:
        while stats.steps < steps:
            bad = BAD_RESET_OPTIONS[stats.episodes % len(BAD_RESET_OPTIONS)]
            try:
                env.reset(seed=int(rng.integers(1 << 30)), options=bad)
                stats.bad_options_accepted += 1
            except ValueError:
                stats.bad_options_refused += 1
            # (a task without a rope has no perturbation; the draws of a rope task's stream are unchanged)
            options = ({"perturb": {"distance": float(rng.uniform(0, 0.15))}}
                       if rng.random() < 0.3 and env.spec_scene.rope is not None else None)
            try:
                obs, info = env.reset(seed=int(rng.integers(1 << 30)), options=options)
            except Exception as e:  # noqa: BLE001 - a soak counts every crash
                stats.crashes += 1
                stats.crash_messages.append(f"reset: {type(e).__name__}: {e}")
                continue
            stats.episodes += 1
            kind = ACTION_KINDS[int(rng.integers(len(ACTION_KINDS)))]
            a = rng.uniform(-1, 1, dim)
            for _ in range(min(episode_steps, steps - stats.steps)):
                a = _action(kind, dim, rng, a)
                try:
                    obs, _, terminated, truncated, info = env.step(a.astype(np.float32))
                except Exception as e:  # noqa: BLE001
                    stats.crashes += 1
                    stats.crash_messages.append(f"step: {type(e).__name__}: {e}\n{traceback.format_exc(limit=3)}")
                    break
                stats.steps += 1
                if any(not np.all(np.isfinite(v)) for v in obs.values()):
                    stats.nan_observations += 1
                stats.grasp_slips += sum(e == "slip" for e in info.get("grasp_events", {}).values())
                if _silent_violation(env, info):
                    stats.silent_violations += 1
                if truncated:
                    cause = info.get("physics_error") or "time"
                    stats.truncations[cause] = stats.truncations.get(cause, 0) + 1
                if terminated or truncated:
                    break
    finally:
        env.close()
    stats.seconds = time.perf_counter() - t0
    return stats


def add_parser(sub: Any) -> None:
    """The ``soak`` sub-command."""
    from benchmarks.args import choice_list, integer, registered_tasks
    from lfd_env.control import CONTROL_MODES

    p = sub.add_parser("soak", help="random and extreme actions in every task and control mode: crashes, "
                                    "NaN observations and silent physics breakdowns")
    p.add_argument("--tasks", type=choice_list(registered_tasks, "tasks"), default=None,
                   help="comma-separated task ids (default: every registered task)")
    p.add_argument("--modes", type=choice_list(CONTROL_MODES, "control modes"), default=None,
                   help=f"comma-separated control modes (default: {','.join(CONTROL_MODES)})")
    p.add_argument("--steps", type=integer(1), default=1000, help="env steps per task and mode (default 1000)")
    p.add_argument("--seed", type=integer(0), default=0)
    p.add_argument("--out", default=None, help="results folder (default benchmarks/results/soak)")
    p.add_argument("--overwrite", action="store_true", help="replace the results in --out")
    p.set_defaults(func=main)


def main(args: Any) -> int:
    """Run the soak, write ``soak.json`` and ``soak.md``; exit 1 if anything failed."""
    from pathlib import Path

    from tqdm import tqdm

    from benchmarks import meta
    from benchmarks.args import InputError
    from benchmarks.results_io import check_out, write_json, write_text
    from lfd_env import registered_tasks
    from lfd_env.control import CONTROL_MODES

    out = Path(args.out) if args.out else meta.results_dir() / "soak"
    try:
        check_out(out, ("soak.json", "soak.md"), overwrite=args.overwrite, what="a soak", resumable=False)
    except ValueError as e:
        raise InputError(str(e)) from None
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(t, m) for t in (args.tasks or registered_tasks()) for m in (args.modes or CONTROL_MODES)]
    results = []
    for k, (task, mode) in enumerate(tqdm(jobs, desc="soak", unit="task x mode")):
        results.append(soak(task, mode, args.steps, seed=args.seed + k))
    header = meta.header()
    write_json(out / "soak.json", {"meta": header, "steps_per_cell": args.steps, "seed": args.seed,
                                   "results": [r.as_dict() for r in results]})
    rows = ["| task | control mode | steps | episodes | crashes | NaN obs | silent violations | "
            "truncated (cause: count) | grasp slips | bad options refused | seconds |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        causes = ", ".join(f"{c}: {n}" for c, n in sorted(r.truncations.items())) or "-"
        rows.append(f"| {r.task} | {r.control_mode} | {r.steps} | {r.episodes} | {r.crashes} | {r.nan_observations} "
                    f"| {r.silent_violations} | {causes} | {r.grasp_slips} | {r.bad_options_refused}/"
                    f"{r.bad_options_refused + r.bad_options_accepted} | {r.seconds:.0f} |")
    tot = {k: sum(getattr(r, k) for r in results) for k in ("steps", "crashes", "nan_observations", "silent_violations")}
    text = (f"# Soak: random and extreme actions\n\n{meta.header_markdown(header)}\n"
            f"Seed {args.seed}, {args.steps} env steps per task and control mode; episodes of up to 60 steps "
            "from seeded resets (30 % perturbed by 0-15 cm), each after a bad reset option that must be refused; "
            f"actions uniform, saturating, beyond [-1, 1], sticky or small steps.\n\n"
            f"Total: {tot['steps']} steps, {tot['crashes']} crashes, {tot['nan_observations']} NaN observations, "
            f"{tot['silent_violations']} silent integrity violations.\n\n" + "\n".join(rows) + "\n")
    crashes = [m for r in results for m in r.crash_messages]
    if crashes:
        text += "\n## Crashes\n\n" + "\n".join(f"```\n{m}\n```" for m in crashes[:20]) + "\n"
    write_text(out / "soak.md", text)
    print(text)
    return 1 if tot["crashes"] or tot["nan_observations"] or tot["silent_violations"] else 0
