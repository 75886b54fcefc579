"""Speed of ``lfd_env.topology.knot_type`` (called by the knot tasks on every step).

Ropes: a 100-vertex and a 300-vertex rope tied in a tight overhand (trefoil with strands
1.2 cm apart, long straight tails, 1.5 m in all, 1 mm noise), and a straight 100-vertex rope
as baseline. Reports median and 90th percentile per call and the ratio to the baseline's
median.
"""

from __future__ import annotations

import time

import numpy as np

from benchmarks.speed import Section
from lfd_env.topology import is_clove_hitch, knot_type


def _overhand(n: int, rng: np.random.Generator) -> np.ndarray:
    """A tight overhand rope with ``n`` vertices: the knot densely sampled, tails straight."""
    k = max(16, n - 10) if n <= 120 else 200
    t0 = np.pi / 2 + 0.02  # a point on the outside of the trefoil below
    t = t0 + np.linspace(0.03, 2 * np.pi - 0.03, k)

    def f(u: np.ndarray) -> np.ndarray:
        return np.stack([np.sin(u) + 2 * np.sin(2 * u), np.cos(u) - 2 * np.cos(2 * u), -np.sin(3 * u)], 1)

    arc = f(t) * 0.012 / 1.214  # closest strands 1.2 cm apart (min strand distance 1.214)
    arc -= arc[0]
    a0, a1 = arc[0], arc[-1]
    out = (a0 + a1) / 2 - arc.mean(0)
    out /= np.linalg.norm(out)
    side = np.cross(out, [0, 0, 1.0])
    tail_a = a0 + 0.7 * (out - 0.3 * side)
    tail_b = a1 + 0.7 * (out + 0.3 * side)
    m = max(1, (n - k) // 2)
    pts = np.concatenate([np.linspace(tail_a, a0, m + 1)[:-1], arc, np.linspace(a1, tail_b, n - k - m + 1)[1:]])
    if len(pts) != n or n > 120:
        s = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        q = np.linspace(0, s[-1], n)
        pts = np.stack([np.interp(q, s, pts[:, i]) for i in range(3)], 1)
    return pts + rng.normal(scale=0.001, size=pts.shape)


def _time(fn, arg, reps: int) -> tuple[float, float]:
    fn(arg)
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn(arg)
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)), float(np.percentile(ts, 90))


def run(quick: bool) -> Section:
    """Measure knot_type on tied and straight ropes (see the module docstring)."""
    rng = np.random.default_rng(0)
    reps = 50 if quick else 500
    x = np.linspace(0.0, 1.5, 100)
    straight = np.stack([x, 0.002 * np.sin(9 * x), np.zeros_like(x)], 1) + rng.normal(scale=0.001, size=(100, 3))
    ropes = [("straight rope (baseline)", straight), ("overhand, 100 vertices", _overhand(100, rng)),
             ("overhand, 300 vertices", _overhand(300, rng))]
    rows = []
    base = None
    for name, pts in ropes:
        kt = knot_type(pts)
        med, p90 = _time(knot_type, pts, reps)
        base = med if base is None else base
        rows.append({"rope": name, "vertices": len(pts), "knot_type": kt, "median_ms": med * 1e3,
                     "p90_ms": p90 * 1e3, "ratio_to_baseline": med / base})
    # the clove-hitch check, for reference (not called every step by the knot tasks)
    u = np.linspace(0, 4 * np.pi, 200)
    helix = np.stack([0.03 * np.cos(u), 0.03 * np.sin(u), 0.5 + 0.01 * u], 1)
    med, p90 = _time(lambda p: is_clove_hitch(p, ((0, 0, 0), 0.02, 1.0)), helix, max(10, reps // 10))
    rows.append({"rope": "is_clove_hitch, round turn", "vertices": 200, "knot_type": "",
                 "median_ms": med * 1e3, "p90_ms": p90 * 1e3, "ratio_to_baseline": med / base})
    ok = rows[1]["knot_type"] == rows[2]["knot_type"] == "3_1" and rows[0]["knot_type"] == "unknot"
    notes = [f"{reps} calls per rope after one warm-up call; times per call, single thread.",
             "Ratio: median over the straight rope's median, measured in the same run.",
             "Target: median under 2 ms for the 100-vertex tied rope "
             f"({'met' if rows[1]['median_ms'] < 2.0 else 'NOT met'}).",
             "Knot types " + ("as expected." if ok else "NOT as expected: " + str([r["knot_type"] for r in rows[:3]]))]
    return Section("topology: knot_type", rows, notes)
