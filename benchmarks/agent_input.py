"""What acts in a benchmark episode and what it is given, stored with every trial.

``--policy`` picks the paper's agent or the blind replay baseline; ``--obs-points`` sets the
observed cloud's size, ``--voxel`` the agent's voxel size, ``--voxel-min-fraction`` its
``voxel_min_fraction`` and ``--interpolation`` how it fills in the joints between optimised
steps. All default to the agent with the task's and its own settings. The input studies in the
README measured other settings on the same trials.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from policies.lfd import AgentSettings
from policies.lfd.agent import INTERPOLATIONS
from policies.cli_types import json_object
from policies.registration import check_min_fraction

#: What acts in an episode: the paper's agent, its demonstration replayed blind
#: (:class:`policies.replay.OpenLoopReplay`, a baseline), or the agent registering with the rope's
#: true correspondences (:class:`policies.lfd.true_correspondence.TrueCorrespondenceAgent`, a
#: privileged diagnostic: what the agent would tie with a perfect registration).
POLICIES = ("agent", "replay", "true_correspondence")

#: The agent's voxel size (m) in runs stored before the voxel size was part of the input.
STORED_VOXEL = 0.02


def agent_input(obs_points: int | None = None, voxel_min_fraction: float = 0.0,
                voxel: float | None = None, interpolation: str | None = None,
                policy: str = "agent", obs_sampling: str = "stride", agent: dict[str, Any] | None = None,
                demos_dir: str | None = None, rope: dict[str, Any] | None = None) -> dict[str, Any]:
    """What the agent is given: the observed cloud's size (``None``: the task's) and how it is
    sampled (the env's ``obs_sampling``), the agent's voxel size (m), its ``voxel_min_fraction``
    and its joint ``interpolation`` (``None``: the agent's defaults), further
    :class:`policies.lfd.AgentSettings` in ``agent``; the folder of the demonstration files
    (``None``: the shipped ones); the env's ``rope`` option (``None``: the task's rope); and which
    ``policy`` acts (see :data:`POLICIES`). Stored with every trial."""
    from lfd_env.camera import SAMPLING_MODES

    if obs_sampling not in SAMPLING_MODES:
        raise ValueError(f"obs_sampling must be one of {SAMPLING_MODES}, got {obs_sampling!r}")
    agent = dict(agent or {})
    reserved = {"voxel", "voxel_min_fraction", "interpolation", "mode", "demo"} & set(agent)
    unknown = sorted(set(agent) - set(AgentSettings.__dataclass_fields__))
    if reserved or unknown:
        raise ValueError(f"agent settings {sorted(reserved) + unknown} cannot be given this way "
                         f"(known and allowed: {sorted(set(AgentSettings.__dataclass_fields__) - reserved)})")
    AgentSettings(**agent)  # types are checked by the agent itself
    if obs_points is not None and int(obs_points) < 1:
        raise ValueError(f"obs_points must be a positive integer, got {obs_points}")
    v = AgentSettings().voxel if voxel is None else float(voxel)
    if not (math.isfinite(v) and 0.0 < v <= 0.2):
        raise ValueError(f"voxel must be a size in (0, 0.2] m, got {voxel!r}")
    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {POLICIES}, got {policy!r}")
    interp = AgentSettings().interpolation if interpolation is None else interpolation
    if interp not in INTERPOLATIONS:
        raise ValueError(f"interpolation must be one of {INTERPOLATIONS}, got {interpolation!r}")
    out = {"obs_points": None if obs_points is None else int(obs_points),
           "voxel_min_fraction": check_min_fraction(voxel_min_fraction, "voxel_min_fraction"), "voxel": v,
           "interpolation": interp, "policy": policy, "obs_sampling": obs_sampling}
    if agent:  # stored only when given, so runs made before these options compare as before
        out["agent"] = {k: (list(x) if isinstance(x, tuple) else x) for k, x in sorted(agent.items())}
    if demos_dir is not None:
        out["demos_dir"] = str(demos_dir)
    if rope is not None:
        from lfd_env.env import rope_params
        from lfd_env.tasks.knots import KnotEnv

        rope_params(KnotEnv, rope)  # checked here, before any trial runs
        out["rope"] = dict(sorted(rope.items()))
    return out


def stored_input(inp: dict[str, Any] | None) -> dict[str, Any]:
    """A stored trial's or run's input, with the settings it predates filled in with the values
    in effect when it was run (the task's cloud size, every voxel kept, 2 cm voxels, linear
    interpolation)."""
    return {"obs_points": None, "voxel_min_fraction": 0.0, "voxel": STORED_VOXEL, "interpolation": "linear",
            "policy": "agent", "obs_sampling": "random", **(inp or {})}


def describe_input(inp: dict[str, Any]) -> str:
    """The agent's input in words, for the tables."""
    inp = stored_input(inp)
    if inp["policy"] == "replay":
        return "no agent: the demonstration's actions replayed blind"
    pts = "the task's default size" if inp["obs_points"] is None else f"{inp['obs_points']} points"
    frac = inp["voxel_min_fraction"]
    keep = (f"voxels holding under {frac:g} x the median count dropped" if frac > 0 else "every voxel kept")
    extra = "".join(f"; {k} {v}" for k, v in (inp.get("agent") or {}).items())
    demos = f"; demonstrations from {inp['demos_dir']}" if inp.get("demos_dir") else ""
    demos += "".join(f"; rope {k} {v}" for k, v in (inp.get("rope") or {}).items())
    if inp["policy"] == "true_correspondence":
        return (f"registration from the rope's true correspondences (privileged, a diagnostic); "
                f"{inp['interpolation']} joint interpolation{extra}{demos}")
    return (f"observed cloud: {pts}, {inp['obs_sampling']} sampling; {100 * inp['voxel']:g} cm voxels, {keep}; "
            f"{inp['interpolation']} joint interpolation{extra}{demos}")


def add_input_arguments(p: argparse.ArgumentParser) -> None:
    """``--policy``, ``--obs-points``, ``--voxel``, ``--interpolation`` and
    ``--voxel-min-fraction`` (defaults: the agent, with the task's and its own settings)."""
    from benchmarks.args import positive_int, voxel

    p.add_argument("--obs-points", type=positive_int, default=None,
                   help="points in the observed cloud (default: the task's, 1024)")
    p.add_argument("--voxel", type=voxel, default=None,
                   help=f"the agent's voxel size in m (default: its own, {AgentSettings().voxel:g})")
    p.add_argument("--policy", choices=POLICIES, default="agent",
                   help="the paper's agent (default), the demonstration replayed blind (a baseline), or "
                        "the agent registering with the rope's true correspondences (privileged; a diagnostic)")
    p.add_argument("--interpolation", choices=INTERPOLATIONS, default=None,
                   help=f"how the agent fills in the joints between optimised steps (default: its own, "
                        f"{AgentSettings().interpolation})")
    p.add_argument("--voxel-min-fraction", type=float, default=0.0,
                   help="the agent drops voxels holding under this fraction of the median count (default 0: none)")
    p.add_argument("--obs-sampling", choices=("stride", "random"), default="stride",
                   help="how the env reduces the visible points to the observed cloud (default stride: "
                        "deterministic; random: a seeded random subset, as runs before it)")
    p.add_argument("--agent-kwargs", type=json_object, default=None, metavar="JSON",
                   help='more agent settings, e.g. \'{"plan_arms": "acting", "voxel_anchor": "cloud"}\'')
    p.add_argument("--demos-dir", default=None, metavar="DIR",
                   help="take each task's demonstration file (same name as the shipped one) from DIR")
    p.add_argument("--rope", type=json_object, default=None, metavar="JSON",
                   help='the env\'s rope option, e.g. \'{"rolling_friction": 0}\' (the free-rolling rope of the '
                        'demonstrations recorded before session 19; give their files with --demos-dir)')


def input_from_args(args: argparse.Namespace) -> dict[str, Any]:
    """:func:`agent_input` from the arguments :func:`add_input_arguments` adds."""
    return agent_input(args.obs_points, args.voxel_min_fraction, args.voxel, args.interpolation, args.policy,
                       obs_sampling=args.obs_sampling, agent=args.agent_kwargs, demos_dir=args.demos_dir,
                       rope=args.rope)
