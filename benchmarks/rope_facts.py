"""Does the simulated rope behave like a real one? Three measured facts (issue #29 item 5).

A real rope laid on a table stays where it is laid; dragging one point of it moves the rope near
that point but not far along it; and its strands never pass through each other (docs/rope.md has
the facts and their sources). This module measures each on the real task environment, from the
shipped demonstrations' segment start states, for the scene as it is today and for *variants* of
its MuJoCo options (friction cone, impratio, NoSlip):

- :func:`creep`: restore a state, hold the robot still, and report how far the rope's vertices
  move in the next 3 s of simulated time;
- :func:`drag_locality`: drag one vertex 10 cm horizontally (the perturbation's mocap handle,
  :func:`lfd_env.perturb.hold_vertices`) and report how far the vertices 30 cm or more away along
  the rope moved;
- :func:`push_through`: drag one vertex 10 cm *toward the nearest other strand* and report the
  smallest distance, relative to the rope's diameter, between rope edges that are not neighbours
  along the rope (:func:`min_strand_gap`), over every physics step (a pass-through has to go
  through a gap of 0).

A variant changes the options of the env's compiled model in place (:func:`apply_variant`):
``MjModel.opt`` is read at every step, and :func:`variant_model` (the scene's MJCF with the
``<option>`` edited, compiled) is bit-for-bit the same simulation (``tests/test_rope_facts.py``),
so nothing in ``lfd_env`` is changed. Run ``python -m benchmarks.rope_facts`` for the table.
"""

from __future__ import annotations

import argparse
import json
import re
import time
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

import lfd_env  # noqa: F401  (registers the tasks)
from lfd_env import perturb
from lfd_env.demos import load_demos
from lfd_env.props.rope import ROLLING_RESISTANCE
from lfd_env.scene import room_xml, scene_mjspec

#: The facts' thresholds (docs/rope.md).
CREEP_SECONDS = 3.0  # s a released rope is watched
CREEP_BOUND = 0.001  # m: a real rope laid down moves less than this in CREEP_SECONDS
DRAG_DISTANCE = 0.10  # m a point is dragged
FAR_ARC = 0.30  # m along the rope: points at least this far from the dragged one ...
FAR_BOUND = 0.01  # m: ... move less than this
#: Edges whose indices differ by less than this are neighbours along the rope (they share a vertex
#: or have one edge between them, so a tight bend may legitimately bring them closer than a
#: diameter); all other pairs of edges are separate pieces of strand.
NEIGHBOUR_GAP = 3
#: A gap between non-neighbouring edges below this many diameters counts as strands passing into
#: each other (two strands in contact sit at 1 diameter, less the contact's soft penetration).
PASS_THROUGH_RATIO = 0.75
SETTLE_AFTER_DRAG = 1.0  # s simulated after the handle lets go


@dataclass(frozen=True)
class Variant:
    """A set of MuJoCo ``<option>`` values (``MjModel.opt`` field name -> value), and of the env's
    ``rope`` option (:class:`lfd_env.props.RopeParams` fields replaced)."""

    name: str
    options: dict[str, Any] = field(default_factory=dict)
    rope: dict[str, Any] = field(default_factory=dict)

    def xml_attrs(self) -> str:
        """The options as MJCF ``<option>`` attributes."""
        out = []
        for k, v in self.options.items():
            if k == "cone":
                v = {int(mujoco.mjtCone.mjCONE_PYRAMIDAL): "pyramidal", int(mujoco.mjtCone.mjCONE_ELLIPTIC): "elliptic"}[int(v)]
            out.append(f'{k}="{v}"')
        return " ".join(out)


ELLIPTIC = int(mujoco.mjtCone.mjCONE_ELLIPTIC)
PYRAMIDAL = int(mujoco.mjtCone.mjCONE_PYRAMIDAL)

#: The measured variants: today's scene first (it is the reference for speed).
VARIANTS: dict[str, Variant] = {v.name: v for v in (
    Variant("today", {"cone": PYRAMIDAL, "impratio": 1.0, "noslip_iterations": 0}),
    Variant("rolling_friction", {"cone": PYRAMIDAL, "impratio": 1.0, "noslip_iterations": 0},
            {"rolling_friction": ROLLING_RESISTANCE}),
    Variant("rolling_friction_elliptic_impratio10", {"cone": ELLIPTIC, "impratio": 10.0, "noslip_iterations": 0},
            {"rolling_friction": ROLLING_RESISTANCE}),
    Variant("elliptic_impratio10", {"cone": ELLIPTIC, "impratio": 10.0, "noslip_iterations": 0}),
    Variant("elliptic_impratio100", {"cone": ELLIPTIC, "impratio": 100.0, "noslip_iterations": 0}),
    Variant("elliptic_impratio10_noslip3", {"cone": ELLIPTIC, "impratio": 10.0, "noslip_iterations": 3}),
    Variant("pyramidal_noslip3", {"cone": PYRAMIDAL, "impratio": 1.0, "noslip_iterations": 3}),
)}
#: Variants that do not run: MuJoCo 4.0.1 refuses NoSlip with a flex under the discrete integrator
#: ("mj_checkDiscrete: discrete integrator: PGS and noslip not yet supported with flex"), and the
#: implicit integrators no longer integrate flex elasticity implicitly (the same check refuses them).
DOES_NOT_RUN = ("elliptic_impratio10_noslip3", "pyramidal_noslip3")
#: The variants measured by default.
MEASURED = tuple(v for v in VARIANTS if v not in DOES_NOT_RUN)

#: Shipped demonstration files measured by default (benchmarks.tie.DEMO_FILES has them all).
DEFAULT_TASKS = ("OverhandKnot-v0", "CloveHitch-v0")


# ---- the environment and its variants ------------------------------------------------------------
def make_env(task: str = "OverhandKnot-v0", variant: str | Variant = "today") -> Any:
    """The task's environment (``env.unwrapped``) with ``variant``'s rope and options applied."""
    v = _variant(variant)
    env = gym.make(task, disable_env_checker=True, **({"rope": v.rope} if v.rope else {})).unwrapped
    apply_variant(env, variant)
    return env


def _variant(variant: str | Variant) -> Variant:
    if isinstance(variant, Variant):
        return variant
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; known: {sorted(VARIANTS)}")
    return VARIANTS[variant]


def apply_variant(env: Any, variant: str | Variant) -> Variant:
    """Set the variant's options on ``env.model.opt`` (in place; unnamed options keep the scene's)."""
    v = _variant(variant)
    for k, val in v.options.items():
        if not hasattr(env.model.opt, k):
            raise ValueError(f"variant {v.name}: MjOption has no field {k!r}")
        setattr(env.model.opt, k, val)
    return v


def variant_model(env: Any, variant: str | Variant) -> mujoco.MjModel:
    """The env's scene compiled with the variant's options written into the room's MJCF ``<option>``
    (to check that :func:`apply_variant` is the same simulation)."""
    v = _variant(variant)
    xml = room_xml(env.spec_scene)
    head = '<option timestep='
    if xml.count(head) != 1:
        raise RuntimeError("the scene's MJCF has not exactly one <option ...> element")
    i = xml.index(head)
    j = xml.index("/>", i)
    opt = xml[i:j]
    for k in v.options:  # drop the scene's own value of each option the variant sets
        opt = re.sub(rf'\s{k}="[^"]*"', "", opt)
    xml = xml[:i] + opt + " " + v.xml_attrs() + xml[j:]
    return scene_mjspec(env.spec_scene, room=xml).compile()


def segment_states(task: str) -> list[tuple[str, np.ndarray]]:
    """(label, state) of every segment start of the task's shipped demonstrations."""
    from benchmarks.tie import shipped_demos

    lib = load_demos(shipped_demos(task), task)
    return [(f"{task.split('-')[0]} demo {i} seg {k} ({s.name})", s.state)
            for i, d in enumerate(lib.demos) for k, s in enumerate(d.segments)]


def hold_action(env: Any) -> np.ndarray:
    """The action that keeps the robot's current joint targets (the robot holds still)."""
    return env.controller.normalise(env.controller.target)


def rope_points(env: Any) -> np.ndarray:
    """The rope's vertex centres (n, 3), world frame."""
    return env.physics.rope_vertices("world")


# ---- geometry ----------------------------------------------------------------------------------------
def segment_distances(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Smallest distances between 3D segments [p1, q1] and [p2, q2] (arrays (k, 3)); each segment must
    have a positive length (closest points by Ericson, Real-Time Collision Detection, 5.1.9)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = np.einsum("ij,ij->i", d1, d1)
    e = np.einsum("ij,ij->i", d2, d2)
    f = np.einsum("ij,ij->i", d2, r)
    c = np.einsum("ij,ij->i", d1, r)
    b = np.einsum("ij,ij->i", d1, d2)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-12 * a * e, np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
        t = (b * s + f) / e
        s = np.where(t < 0, np.clip(-c / a, 0.0, 1.0), np.where(t > 1, np.clip((b - c) / a, 0.0, 1.0), s))
        t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm((p1 + d1 * s[:, None]) - (p2 + d2 * t[:, None]), axis=1)


_PAIRS: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}


def min_strand_gap(points: np.ndarray, gap: int = NEIGHBOUR_GAP) -> tuple[float, int, int]:
    """The smallest centreline distance (m) between two edges of the rope polyline ``points`` (n, 3)
    whose indices differ by ``gap`` or more, and those edges' indices (edge i joins vertices i, i+1)."""
    n = len(points) - 1
    key = (n, gap)
    if key not in _PAIRS:
        _PAIRS[key] = np.triu_indices(n, k=gap)
    i, j = _PAIRS[key]
    dist = segment_distances(points[i], points[i + 1], points[j], points[j + 1])
    k = int(np.argmin(dist))
    return float(dist[k]), int(i[k]), int(j[k])


class GapWatch:
    """The smallest :func:`min_strand_gap` over the states it is shown."""

    def __init__(self) -> None:
        self.min = np.inf
        self.edges = (-1, -1)

    def see(self, points: np.ndarray) -> None:
        g, i, j = min_strand_gap(points)
        if g < self.min:
            self.min, self.edges = g, (i, j)


# ---- (a) creep ------------------------------------------------------------------------------------
def creep(env: Any, state: np.ndarray | None, seconds: float = CREEP_SECONDS) -> dict[str, Any]:
    """Restore ``state`` (None: measure from the env's current state), hold the robot still and
    simulate ``seconds``; how far did the rope move?

    Returns a dict: ``max_mm`` (the largest vertex displacement, start to end), ``last_second_mm``
    (the same over the last simulated second: the ongoing slide, without any settling at the
    start), ``vertex`` (which moved most), ``min_gap_ratio`` (the smallest non-neighbour edge
    distance / diameter seen at any control step), ``wall_per_sim_s`` and ``physics_error``.
    """
    if state is not None:
        env.reset(options={"state": state})
    a = hold_action(env)
    n = int(round(seconds / env.control_dt))
    n_last = int(round(min(1.0, seconds) / env.control_dt))
    p0 = rope_points(env)
    watch = GapWatch()
    watch.see(p0)
    p_last = p0 if n - n_last <= 0 else None
    error = None
    t0 = time.perf_counter()
    for k in range(1, n + 1):
        _, _, _, truncated, info = env.step(a)
        if truncated:
            error = info["physics_error"]
            break
        watch.see(rope_points(env))
        if k == n - n_last:
            p_last = rope_points(env)
    wall = time.perf_counter() - t0
    p1 = rope_points(env)
    disp = np.linalg.norm(p1 - p0, axis=1)
    last = np.linalg.norm(p1 - p_last, axis=1) if p_last is not None else np.full(len(p1), np.nan)
    return {"max_mm": 1000 * float(disp.max()), "last_second_mm": 1000 * float(last.max()),
            "vertex": int(np.argmax(disp)), "min_gap_ratio": watch.min / (2 * env.physics.rope_radius),
            "wall_per_sim_s": wall / (n * env.control_dt), "physics_error": error}


# ---- (b) drag locality and (c) pushing into another strand ---------------------------------------
def _horizontal_normal(points: np.ndarray, v: int) -> np.ndarray:
    """Unit horizontal vector perpendicular to the rope's tangent at vertex ``v``."""
    a, b = points[max(v - 1, 0)], points[min(v + 1, len(points) - 1)]
    t = (b - a)[:2]
    t /= np.linalg.norm(t) + 1e-12
    return np.array([-t[1], t[0]])


def drag_vertex(env: Any, vertex: int, displacement: np.ndarray, settle: float = SETTLE_AFTER_DRAG,
                watch: GapWatch | None = None) -> dict[str, Any]:
    """Drag rope vertex ``vertex`` by the horizontal ``displacement`` (2,) (m) with a perturbation
    handle (the speed profile of :func:`lfd_env.perturb.drag`), release it and simulate ``settle`` s
    with the robot held. ``watch`` sees the rope after every physics step.

    Returns the rope's vertices at the start, at the end of the drag (still held) and after settling,
    and the lowest vertex centre (world z) seen.
    """
    m, d = env.model, env.data
    disp = np.asarray(displacement, dtype=float)
    p0 = rope_points(env)
    n_steps = int(np.ceil(max(perturb.MIN_DRAG_TIME, np.linalg.norm(disp) / perturb.DRAG_SPEED) / m.opt.timestep))
    mocap = perturb.hold_vertices(env.physics, np.array([vertex]))[0]
    start = d.mocap_pos[mocap].copy()
    zmin = p0[:, 2].min()
    for i in range(1, n_steps + 1):
        s = i / n_steps
        s = s * s * (3 - 2 * s)
        d.mocap_pos[mocap, :2] = start[:2] + s * disp
        env._physics_step_held()
        p = rope_points(env)
        zmin = min(zmin, p[:, 2].min())
        if watch is not None:
            watch.see(p)
    p_held = rope_points(env)
    perturb.release_vertices(env.physics)
    for _ in range(int(round(settle / m.opt.timestep))):
        env._physics_step_held()
        p = rope_points(env)
        zmin = min(zmin, p[:, 2].min())
        if watch is not None:
            watch.see(p)
    return {"start": p0, "held": p_held, "settled": rope_points(env), "zmin": float(zmin)}


def far_vertices(n: int, vertex: int, spacing: float, arc: float = FAR_ARC) -> np.ndarray:
    """Indices of the vertices at least ``arc`` (m) from ``vertex`` along the rope."""
    k = int(np.ceil(arc / spacing - 1e-9))
    idx = np.arange(n)
    return idx[np.abs(idx - vertex) >= k]


def drag_locality(env: Any, state: np.ndarray | None, vertex: int, distance: float = DRAG_DISTANCE,
                  direction: str | float = "normal", arc: float = FAR_ARC) -> dict[str, Any]:
    """Restore ``state`` (None: the env's current), drag ``vertex`` by ``distance`` horizontally, and
    measure how far the vertices at least ``arc`` along the rope moved.

    ``direction``: ``"normal"`` (perpendicular to the rope there, in the table's plane) or an angle
    (rad, world frame). Returns a dict: ``dragged_mm`` (the dragged vertex's horizontal displacement
    at the end of the drag), ``far_held_mm`` / ``far_settled_mm`` (the largest displacement of a far
    vertex at the end of the drag and 1 s after release), ``far_count``, ``min_gap_ratio`` over the
    whole run, ``below_table`` (a vertex centre went below the table top).
    """
    if state is not None:
        env.reset(options={"state": state})
    p0 = rope_points(env)
    u = _horizontal_normal(p0, vertex) if direction == "normal" else np.array([np.cos(direction), np.sin(direction)])
    watch = GapWatch()
    watch.see(p0)
    r = drag_vertex(env, vertex, distance * u, watch=watch)
    far = far_vertices(len(p0), vertex, env.spec_scene.rope.spacing, arc)
    held = np.linalg.norm(r["held"] - r["start"], axis=1)
    settled = np.linalg.norm(r["settled"] - r["start"], axis=1)
    return {"vertex": vertex, "dragged_mm": 1000 * float(np.linalg.norm((r["held"] - r["start"])[vertex, :2])),
            "far_held_mm": 1000 * float(held[far].max()) if far.size else np.nan,
            "far_settled_mm": 1000 * float(settled[far].max()) if far.size else np.nan,
            "far_vertex": int(far[np.argmax(held[far])]) if far.size else -1,
            "far_count": int(far.size), "min_gap_ratio": watch.min / (2 * env.physics.rope_radius),
            "below_table": bool(r["zmin"] < env.spec_scene.table.height)}


def push_target(points: np.ndarray, min_arc_vertices: int = 10, reach: tuple[float, float] = (0.03, 0.08)) -> tuple[int, int]:
    """A (vertex, other) pair to push together: ``other`` is the vertex nearest to ``vertex`` in the
    table's plane among those at least ``min_arc_vertices`` away along the rope, and the pair is the
    one whose horizontal distance is nearest the middle of ``reach`` (m); so a 10 cm drag of
    ``vertex`` toward ``other`` runs 2 to 7 cm into the other strand."""
    n = len(points)
    xy = points[:, :2]
    dist = np.linalg.norm(xy[:, None] - xy[None], axis=2)
    idx = np.arange(n)
    dist[np.abs(idx[:, None] - idx[None]) < min_arc_vertices] = np.inf
    nearest = np.argmin(dist, axis=1)
    dn = dist[idx, nearest]
    mid = 0.5 * (reach[0] + reach[1])
    v = int(np.argmin(np.abs(dn - mid)))
    return v, int(nearest[v])


def push_through(env: Any, state: np.ndarray | None, distance: float = DRAG_DISTANCE) -> dict[str, Any]:
    """Restore ``state`` and drag a vertex ``distance`` toward the nearest other strand
    (:func:`push_target`): the case where a strand could be forced through another. Returns a dict:
    ``vertex``, ``other``, ``start_gap_mm`` (their horizontal distance), ``min_gap_ratio`` (the
    smallest non-neighbour edge distance / diameter over every physics step), ``passed`` (it fell
    below :data:`PASS_THROUGH_RATIO`), ``below_table``."""
    if state is not None:
        env.reset(options={"state": state})
    p0 = rope_points(env)
    v, w = push_target(p0)
    u = p0[w, :2] - p0[v, :2]
    gap0 = float(np.linalg.norm(u))
    watch = GapWatch()
    watch.see(p0)
    start_ratio = watch.min / (2 * env.physics.rope_radius)
    r = drag_vertex(env, v, distance * u / gap0, watch=watch)
    ratio = watch.min / (2 * env.physics.rope_radius)
    return {"vertex": v, "other": w, "start_gap_mm": 1000 * gap0, "start_min_gap_ratio": start_ratio,
            "min_gap_ratio": ratio, "edges": watch.edges, "passed": bool(ratio < PASS_THROUGH_RATIO),
            "below_table": bool(r["zmin"] < env.spec_scene.table.height)}


# ---- the table -------------------------------------------------------------------------------------
#: Vertices dragged for drag locality (each has 30 cm of rope on at least one side).
DRAG_VERTICES = (16, 31, 47)


def straight_rope(env: Any, state: np.ndarray | None = None, settle: float = 1.0) -> None:
    """Reset the env to its own layout (seed 0; ``state`` is ignored: a demonstration state also
    restores the rod's plastic state, which then fights a straight rope, stretching it by 90 % in
    a step), lay the rope straight across the table's middle (along y, at rest, touching the top)
    and let it settle ``settle`` s: the reference case whose real behaviour is simplest
    (docs/rope.md)."""
    env.reset(seed=0)
    c = env.spec_scene.table.centre
    n = len(env.physics.rope_bodies)
    half = env.spec_scene.rope.length / 2
    pts = np.stack([np.full(n, c[0]), np.linspace(-half, half, n), np.full(n, c[2] + env.physics.rope_radius)], 1)
    env.physics.set_rope_vertices(pts)
    mujoco.mj_forward(env.model, env.data)
    env._settle(settle)


def sliding_friction(env: Any, state: np.ndarray, speed: float = 0.1, seconds: float = 0.05) -> dict[str, Any]:
    """The friction the table gives a sliding rope: lay the rope straight (:func:`straight_rope`), set
    every vertex sliding sideways at ``speed`` (m/s) and simulate ``seconds``. With Coulomb friction
    mu the rope decelerates at mu g until it stops (mu = 1: in 10 ms from 0.1 m/s). Returns
    ``effective_mu`` (mean deceleration / g over the run, capped by the stop) and ``speed_after``."""
    straight_rope(env, state)
    vadr = env.physics._rope_vadr
    env.data.qvel[vadr] = speed
    n = int(round(seconds / env.model.opt.timestep))
    for _ in range(n):
        env._physics_step_held()
    v1 = float(env.data.qvel[vadr].mean())
    return {"effective_mu": (speed - v1) / (9.81 * seconds), "speed_after": v1, "seconds": seconds}


def straight_drag(env: Any, state: np.ndarray, distance: float = DRAG_DISTANCE) -> dict[str, Any]:
    """Drag the middle vertex of a straight rope (:func:`straight_rope`) ``distance`` sideways (across
    the rope). A flexible rope held by friction bends there and pulls its ends in along its length
    (by well under ``distance``); a rope sliding as a whole moves its ends sideways by ``distance``.
    Returns ``end_mm`` (the ends' largest displacement at the end of the drag) and ``dragged_mm``."""
    straight_rope(env, state)
    n = len(env.physics.rope_bodies)
    v = n // 2
    r = drag_vertex(env, v, np.array([distance, 0.0]), settle=0.0)
    disp = np.linalg.norm(r["held"] - r["start"], axis=1)
    return {"end_mm": 1000 * float(disp[[0, -1]].max()), "dragged_mm": 1000 * float(disp[v])}


def measure(tasks: tuple[str, ...] = DEFAULT_TASKS, variants: tuple[str, ...] = MEASURED,
            drag_vertices: tuple[int, ...] = DRAG_VERTICES, log: Any = None) -> dict[str, Any]:
    """Every measurement over every segment start of the tasks' shipped demonstrations, per variant."""
    rows: dict[str, dict[str, Any]] = {}
    for vname in variants:
        runs: list[dict[str, Any]] = []
        extra: list[dict[str, Any]] = []
        for task in tasks:
            env = make_env(task, vname)
            for label, state in segment_states(task):
                c = creep(env, state)
                drags = [drag_locality(env, state, v) for v in drag_vertices]
                p = push_through(env, state)
                runs.append({"state": label, "creep": c, "drags": drags, "push": p})
                if log:
                    log(f"{vname:28s} {label:40s} creep {c['max_mm']:6.2f} mm (last s {c['last_second_mm']:5.2f}) "
                        f"far {max(d['far_held_mm'] for d in drags):5.1f}/{max(d['far_settled_mm'] for d in drags):5.1f} mm "
                        f"push gap {p['min_gap_ratio']:.2f} d{' ERROR ' + c['physics_error'] if c['physics_error'] else ''}")
            s0 = segment_states(task)[0][1]
            extra.append({"sliding": sliding_friction(env, s0), "straight": straight_drag(env, s0)})
            env.close()
        rows[vname] = {"runs": runs, **summarise(runs),
                       "effective_mu": float(np.mean([e["sliding"]["effective_mu"] for e in extra])),
                       "straight_end_mm": max(e["straight"]["end_mm"] for e in extra)}
        if log:
            log(f"{vname:28s} sliding friction: effective mu {rows[vname]['effective_mu']:.2f}; straight rope "
                f"dragged at its middle: ends moved {rows[vname]['straight_end_mm']:.0f} mm")
    ref = rows.get("today", {}).get("wall_per_sim_s")
    for r in rows.values():
        r["speed_vs_today"] = ref / r["wall_per_sim_s"] if ref else np.nan
    return rows


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """The table's numbers from one variant's runs."""
    gaps = [r["creep"]["min_gap_ratio"] for r in runs] + [r["push"]["min_gap_ratio"] for r in runs] \
        + [d["min_gap_ratio"] for r in runs for d in r["drags"]]
    return {"creep_max_mm": max(r["creep"]["max_mm"] for r in runs),
            "creep_median_mm": float(np.median([r["creep"]["max_mm"] for r in runs])),
            "creep_last_second_max_mm": max(r["creep"]["last_second_mm"] for r in runs),
            "far_held_max_mm": max(d["far_held_mm"] for r in runs for d in r["drags"]),
            "far_settled_max_mm": max(d["far_settled_mm"] for r in runs for d in r["drags"]),
            "dragged_min_mm": min(d["dragged_mm"] for r in runs for d in r["drags"]),
            "min_gap_ratio": min(gaps),
            "passed_through": sum(r["push"]["passed"] for r in runs),
            "below_table": sum(r["push"]["below_table"] or any(d["below_table"] for d in r["drags"]) for r in runs),
            "physics_errors": sum(r["creep"]["physics_error"] is not None for r in runs),
            "wall_per_sim_s": float(np.mean([r["creep"]["wall_per_sim_s"] for r in runs]))}


def table(rows: dict[str, dict[str, Any]]) -> str:
    """The results as a Markdown table."""
    out = ["| variant | creep in 3 s, max (median) mm | creep in the last s, max mm | far points (>= 30 cm) "
           "moved, max mm: end of drag / 1 s after | min non-neighbour gap / diameter | pushes below "
           f"{PASS_THROUGH_RATIO} d | physics errors | sliding friction, effective mu | straight rope dragged 10 cm "
           "at its middle: ends moved, mm | speed vs today |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, r in rows.items():
        out.append(f"| {name} | {r['creep_max_mm']:.2f} ({r['creep_median_mm']:.2f}) | "
                   f"{r['creep_last_second_max_mm']:.2f} | {r['far_held_max_mm']:.1f} / {r['far_settled_max_mm']:.1f} | "
                   f"{r['min_gap_ratio']:.2f} | {r['passed_through']} of {len(r['runs'])} | {r['physics_errors']} | "
                   f"{r['effective_mu']:.2f} | {r['straight_end_mm']:.0f} | "
                   f"{r['speed_vs_today']:.2f}x |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--tasks", nargs="+", default=list(DEFAULT_TASKS))
    p.add_argument("--variants", nargs="+", default=list(MEASURED), choices=list(VARIANTS))
    p.add_argument("--json", help="also write every run's numbers here")
    a = p.parse_args(argv)
    rows = measure(tuple(a.tasks), tuple(a.variants), log=lambda s: print(s, flush=True))
    print(table(rows))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
