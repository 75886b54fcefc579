"""Failure analysis per segment (issue #29, item 2): where a Table 1 trial first went wrong, and how.

:func:`benchmarks.tie.run_episode` keeps, with a :class:`SegmentRecorder`, the rope's vertices at
every segment start (each time the agent plans) and at the end, the grasp events of each segment
and its plan's trajectory optimisation report. The vertices are privileged (the agent never sees
them) and never stored: the trial's record gets a compact list ``segments``, one entry per
segment the episode started, with

* ``rms_start`` / ``rms_end`` (m): the rope's RMS distance to the demonstration's rope at the same
  boundary after the best planar rigid alignment (:func:`planar_rms`: a rotation about the
  vertical and a translation in x, y, plus the mean z offset); the demonstration's rope at segment
  k's start is its recorded ``segments[k].state``, at the end its ``final_state``;
* ``topo_end`` / ``demo_topo_end``: the trial's and the demonstration's topological signature
  after the segment (:func:`signature`: crossings of the rope's diagram seen from above, how many
  of those crossings' loops hold each end, the over/under code, the knot type with the ends lifted
  straight up); the first entry also has ``topo_start`` / ``demo_topo_start``;
* ``grasps``, ``misses``, ``releases``, ``slips``: the grasp events during the segment;
* ``status``, ``pos_err``, ``rot_err``: its plan's trajopt status and largest pose errors;
  ``contact_pos_err``, ``contact_rot_err``: the largest at the steps where a planned arm acts
  (gripper closed or changing; :func:`policies.lfd.agent.contact_steps`);
* ``start_step``, ``steps``, ``complete`` (False: the episode ended before the segment did).

:func:`first_failure` names the first segment that went wrong and the kind; :func:`where_tables`
makes the "where trials fail" tables of ``perturbation.md``; :func:`make_pictures` re-runs a few
failed trials with frames and saves a triptych of the failing segment.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from lfd_env.topology import knot_type

UP = np.array([0.0, 0.0, 1.0])

#: Planning failure: a plan whose optimised poses miss the warped ones by more than this (m), or
#: whose status is ``collision``. The same test as :func:`benchmarks.perturbation.classify`'s
#: ``trajopt_failure`` (its ``_TRAJOPT_FAIL_POS``), so the two analyses agree on what failed to plan:
#: the status alone is no failure (``not_converged`` and ``unreachable`` plans with sub-millimetre
#: errors tie knots: the committed overhand trials are full of them).
PLANNING_POS_ERROR = 0.02

#: Drift: the rope lies this much (m, RMS after the planar alignment) farther from the
#: demonstration's after the segment than it did at the trial's start, with the same topology.
#: Measured against the start because the agent does not undo the perturbation (it warps the
#: demonstration onto the perturbed rope), and the perturbation's own non-rigid part is large:
#: over 20 seeded resets each of the overhand, the figure-eight and the clove hitch, the start
#: lies 17-23 mm (median; largest 29-38 mm) from the demonstration's after the alignment at 3 cm,
#: and 54-61 mm (largest 85-113 mm) at 10 cm. Any absolute threshold that passes a 3 cm trial would
#: call nearly every 10 cm trial a drift. 3 cm over the start: more than the 18 mm (RMS, without
#: alignment) the unperturbed overhand lies from its demonstration after its loop while still tying
#: (``lfd-bench divergence``), and more than the registration's noise (a warp of the very same rope
#: moves grasps by 7 mm median, 19 mm at the 90th percentile, ``lfd-bench noise``); less than the
#: square knot's 96 mm after its failed ``place_end``. In the first recorded run (2 overhand trials
#: at 3 cm, both failed at the cover on topology) the rope lay 16 mm from the demonstration's at the
#: start and 6-23 mm at the later boundaries before the cover: the segments that the topology test
#: passes stay well inside the threshold. Provisional: it should be re-chosen from the tied and
#: failed trials' medians of a full recorded run (the table prints them).
DRIFT_GROWTH = 0.03

#: The kinds :func:`first_failure` tells, in the order it tests them within a segment.
KINDS = ("planning", "missed_grasp", "slip", "physics_error", "object_lost", "cut_short", "topology", "drift",
         "other")
#: Grasp events counted per segment (``info["grasp_events"]``).
EVENTS = {"grasp": "grasps", "miss": "misses", "release": "releases", "slip": "slips"}


# ---- distances and signatures ------------------------------------------------------------------

def planar_align(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rope ``a`` (n, 3) moved by the rigid motion that best fits it onto ``b`` (n, 3), vertex by
    vertex, among a rotation about z with a translation in x, y (2-D Procrustes, no reflection)
    and a z offset (the mean one): the moves a rope lying on a table can make without changing
    its shape."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"ropes of shapes {a.shape} and {b.shape} cannot be compared vertex by vertex")
    ca, cb = a[:, :2].mean(axis=0), b[:, :2].mean(axis=0)
    h = (a[:, :2] - ca).T @ (b[:, :2] - cb)
    u, _, vt = np.linalg.svd(h)
    r = vt.T @ u.T
    if np.linalg.det(r) < 0:  # a reflection: the best proper rotation flips the last axis
        vt[-1] *= -1
        r = vt.T @ u.T
    out = np.empty_like(a)
    out[:, :2] = (a[:, :2] - ca) @ r.T + cb
    out[:, 2] = a[:, 2] + (b[:, 2].mean() - a[:, 2].mean())
    return out


def planar_rms(a: np.ndarray, b: np.ndarray) -> float:
    """RMS distance (m) between corresponding vertices of ropes ``a`` and ``b`` after
    :func:`planar_align` (0 for a rope moved rigidly on the table)."""
    d = planar_align(a, b) - np.asarray(b, dtype=float)
    return float(np.sqrt(np.mean(np.sum(d * d, axis=1))))


def crossings_from_above(points: np.ndarray) -> list[dict[str, Any]]:
    """The crossings of the open rope seen from above (projected along z), in no order: each with
    ``a`` < ``b``, the two passages' positions along the rope (segment index + fraction),
    ``a_over`` (whether the passage at ``a`` is the higher one), ``sign`` (+1 / -1) and ``xy``."""
    p = np.asarray(points, dtype=float)
    x, z = p[:, :2], p[:, 2]
    x0, x1 = x[:-1], x[1:]
    lo, hi = np.minimum(x0, x1), np.maximum(x0, x1)
    ov = ((lo[:, None, 0] <= hi[None, :, 0]) & (hi[:, None, 0] >= lo[None, :, 0])
          & (lo[:, None, 1] <= hi[None, :, 1]) & (hi[:, None, 1] >= lo[None, :, 1]))
    ov = np.triu(ov, 2)  # neighbouring segments share a vertex, not a crossing
    ii, jj = np.nonzero(ov)
    r, s, q = x1[ii] - x0[ii], x1[jj] - x0[jj], x0[jj] - x0[ii]
    den = r[:, 0] * s[:, 1] - r[:, 1] * s[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        ti = (q[:, 0] * s[:, 1] - q[:, 1] * s[:, 0]) / den
        tj = (q[:, 0] * r[:, 1] - q[:, 1] * r[:, 0]) / den
    hit = (den != 0) & (ti >= 0) & (ti < 1) & (tj >= 0) & (tj < 1)
    out = []
    for i, j, t, u, d in zip(ii[hit], jj[hit], ti[hit], tj[hit], den[hit]):
        zi = z[i] + t * (z[i + 1] - z[i])
        zj = z[j] + u * (z[j + 1] - z[j])
        over = bool(zi > zj)
        out.append({"a": float(i + t), "b": float(j + u), "a_over": over,
                    "sign": int(np.sign(d) if over else -np.sign(d)), "xy": x0[i] + t * (x1[i] - x0[i])})
    return out


def _inside(pt: np.ndarray, poly: np.ndarray) -> bool:
    """Whether the 2-D point lies inside the closed polygon (even-odd rule)."""
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = (y > pt[1]) != (yn > pt[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        xs = x + (pt[1] - y) * (xn - x) / (yn - y)
    return bool(np.count_nonzero(cross & (xs > pt[0])) % 2)


def signature(points: np.ndarray) -> dict[str, Any]:
    """The rope's topological signature, cheap enough for every segment boundary (~2-8 ms).

    ``crossings``: crossings of its diagram seen from above, the open rope as it lies, nothing
    simplified (a loop laid on the table is one crossing; :func:`lfd_env.topology.knot_type`'s
    simplified diagram would drop it as a kink). ``ends_in``: for each end of the rope (first,
    last vertex), how many of the loops those crossings close (the rope between a crossing's two
    passages) hold it, seen from above: "the end through the loop" is 1 there, "the end outside
    the loop" 0. ``code``: the over/under code along the rope, a crossing numbered when first met,
    ``o``/``u`` for over/under and its sign at the first passage (e.g. ``o1+u1`` for one loop).
    ``knot``: :func:`lfd_env.topology.knot_type` with the ends lifted straight up (the tasks' own
    check).
    """
    p = np.asarray(points, dtype=float)
    cs = crossings_from_above(p)
    passages = sorted([(c["a"], k, c["a_over"]) for k, c in enumerate(cs)]
                      + [(c["b"], k, not c["a_over"]) for k, c in enumerate(cs)])
    label: dict[int, int] = {}
    code = []
    for _, k, over in passages:
        first = k not in label
        label.setdefault(k, len(label) + 1)
        code.append(f"{'o' if over else 'u'}{label[k]}" + (("+" if cs[k]["sign"] > 0 else "-") if first else ""))
    ends = [0, 0]
    for c in cs:
        i0, i1 = int(math.floor(c["a"])) + 1, int(math.floor(c["b"]))
        loop = np.vstack([c["xy"][None], p[i0:i1 + 1, :2], c["xy"][None]])
        if len(loop) >= 3:
            ends[0] += _inside(p[0, :2], loop)
            ends[1] += _inside(p[-1, :2], loop)
    try:
        knot = knot_type(p, lift=UP)
    except ValueError:  # a degenerate rope (repeated vertices): no knot can be named
        knot = "invalid"
    return {"crossings": len(cs), "ends_in": ends, "code": "".join(code), "knot": knot}


def topology_difference(trial: dict[str, Any] | None, demo: dict[str, Any] | None) -> str | None:
    """How signature ``trial`` differs from ``demo`` (None: not at all, or nothing to compare):
    every difference found, most telling first, joined by ", ".

    ``loop not formed (fewer crossings)`` or ``extra crossings``; ``end outside the loop`` (fewer
    loops hold an end than in the demonstration) or ``end inside a loop`` (more, or another end);
    ``wrong knot`` (another knot type); ``over/under differs`` (only the over/under code differs, the
    crossings and the ends as the demonstration's: a strand on the wrong side, e.g. a cover that
    went under)."""
    if not trial or not demo:
        return None
    out = []
    if trial["crossings"] != demo["crossings"]:
        out.append("loop not formed (fewer crossings)" if trial["crossings"] < demo["crossings"] else "extra crossings")
    if sum(trial["ends_in"]) < sum(demo["ends_in"]):
        out.append("end outside the loop")
    elif list(trial["ends_in"]) != list(demo["ends_in"]):
        out.append("end inside a loop")
    if trial["knot"] != demo["knot"]:
        out.append("wrong knot")
    if not out and trial["code"] != demo["code"]:
        out.append("over/under differs")
    return ", ".join(out) or None


# ---- recording during an episode ----------------------------------------------------------------

def _r(x: float | None, nd: int = 5) -> float | None:
    return None if x is None else round(float(x), nd)


class SegmentRecorder:
    """Collects the privileged record of one episode, segment by segment (see the module's doc).

    ``demo``: the :class:`lfd_env.demos.Demonstration` the episode transfers. Call
    :meth:`looked` after each ``agent.act`` (a new entry in ``agent.log`` that is not ``done``
    starts a segment; for a policy without a log, such as the blind replay, a segment starts when
    as many steps have run as the demonstration's earlier segments hold), :meth:`stepped` after
    each ``env.step``, and :meth:`records` once the episode is over.
    """

    def __init__(self, env: Any, demo: Any) -> None:
        self.env = env
        self.demo = demo
        self.offsets = np.cumsum([0] + [len(s.actions) for s in demo.segments[:-1]]).tolist()
        self.starts: list[dict[str, Any]] = []  # per segment: step, rope, events, decision index
        self._seen = 0

    def looked(self, agent: Any, taken: int) -> None:
        """After ``agent.act``: start a segment if the agent just planned one (``taken``: env steps so far)."""
        log = getattr(agent, "log", None)
        if log is not None:
            while self._seen < len(log):
                d = log[self._seen]
                self._seen += 1
                if not d.done:
                    self._start(taken, self._seen - 1)
        elif len(self.starts) < len(self.offsets) and taken == self.offsets[len(self.starts)]:
            self._start(taken, None)

    def _start(self, taken: int, decision: int | None) -> None:
        self.starts.append({"step": taken, "rope": self.env.physics.rope_vertices().copy(),
                            "events": Counter(), "decision": decision})

    def stepped(self, info: dict[str, Any]) -> None:
        """After ``env.step``: count its grasp events in the current segment."""
        if self.starts:
            for e in info.get("grasp_events", {}).values():
                if e in EVENTS:
                    self.starts[-1]["events"][e] += 1

    def records(self, taken: int, decisions: Sequence[dict[str, Any]], finished: bool = True) -> list[dict[str, Any]]:
        """The compact per-segment list, once the episode is over (``taken``: env steps in all;
        ``decisions``: ``agent.decisions()``; ``finished``: whether the last segment ran to its
        end, i.e. the policy was done or the next look found the rope out of view, rather than a
        truncation or the step limit). Sets the env to the demonstration's states to read its
        rope: call it last."""
        if not self.starts:
            return []
        final = self.env.physics.rope_vertices().copy()
        n = len(self.starts)
        segs = self.demo.segments

        def demo_rope(state: Any) -> np.ndarray | None:
            if state is None:
                return None
            self.env.set_state(np.asarray(state, dtype=float))
            return self.env.physics.rope_vertices().copy()

        refs = [demo_rope(segs[k].state) for k in range(min(n + 1, len(segs)))]
        refs.append(demo_rope(self.demo.final_state) if n >= len(segs) else None)
        out = []
        for k, st in enumerate(self.starts):
            end_rope = self.starts[k + 1]["rope"] if k + 1 < n else final
            end_step = self.starts[k + 1]["step"] if k + 1 < n else taken
            ref_end = refs[k + 1] if k + 1 < len(refs) else None
            complete = k + 1 < n or finished
            d = decisions[st["decision"]] if st["decision"] is not None and st["decision"] < len(decisions) else {}
            rec = {"name": segs[k].name if k < len(segs) else f"segment_{k}", "start_step": st["step"],
                   "steps": end_step - st["step"], "complete": bool(complete),
                   "rms_start": _r(planar_rms(st["rope"], refs[k]), 4) if refs[k] is not None else None,
                   "rms_end": _r(planar_rms(end_rope, ref_end), 4) if ref_end is not None else None,
                   "topo_end": signature(end_rope),
                   "demo_topo_end": signature(ref_end) if ref_end is not None else None,
                   **{EVENTS[e]: int(st["events"][e]) for e in EVENTS},
                   "status": d.get("trajopt_status"), "pos_err": _r(d.get("max_pos_error"), 6),
                   "rot_err": _r(d.get("max_rot_error"), 4),
                   "contact_pos_err": _r(d.get("contact_pos_error"), 6),
                   "contact_rot_err": _r(d.get("contact_rot_error"), 4)}
            if k == 0:
                rec["topo_start"] = signature(st["rope"])
                rec["demo_topo_start"] = signature(refs[0])
            out.append(rec)
        return out


# ---- the classifier ---------------------------------------------------------------------------

def _planning_failed(s: dict[str, Any]) -> bool:
    return s.get("status") == "collision" or (s.get("pos_err") or 0.0) > PLANNING_POS_ERROR


def failure_detail(trial: dict[str, Any]) -> dict[str, Any] | None:
    """:func:`first_failure` with its reason: ``{"segment", "kind", "detail"}`` (None for a success)."""
    if trial.get("success"):
        return None
    segs = trial.get("segments")
    if trial.get("failure") == "error":
        return {"segment": None, "kind": "error", "detail": trial.get("error")}
    if segs is None:
        return {"segment": None, "kind": "not_recorded", "detail": "no per-segment record (an older run)"}
    if not segs:
        kind = "object_lost" if trial.get("object_lost") else "physics_error" if trial.get("physics_error") else "other"
        return {"segment": None, "kind": kind, "detail": "before the first segment"}
    base = segs[0].get("rms_start")
    for k, s in enumerate(segs):
        last = k == len(segs) - 1
        if _planning_failed(s):
            return {"segment": s["name"], "kind": "planning",
                    "detail": f"{s.get('status')}, position error {1000 * (s.get('pos_err') or 0):.0f} mm"}
        if s.get("misses", 0) > 0:
            return {"segment": s["name"], "kind": "missed_grasp", "detail": f"{s['misses']} missed"}
        if s.get("slips", 0) > 0:
            return {"segment": s["name"], "kind": "slip", "detail": f"{s['slips']} slipped"}
        if last and trial.get("physics_error"):
            return {"segment": s["name"], "kind": "physics_error", "detail": trial["physics_error"]}
        if last and trial.get("object_lost"):
            return {"segment": s["name"], "kind": "object_lost", "detail": "the rope left the camera's view"}
        if last and not s.get("complete", True):
            return {"segment": s["name"], "kind": "cut_short", "detail": "the episode ended inside the segment"}
        diff = topology_difference(s.get("topo_end"), s.get("demo_topo_end"))
        if diff:
            return {"segment": s["name"], "kind": "topology", "detail": diff}
        if base is not None and s.get("rms_end") is not None and s["rms_end"] - base > DRIFT_GROWTH:
            return {"segment": s["name"], "kind": "drift",
                    "detail": f"{1000 * s['rms_end']:.0f} mm after it, {1000 * base:.0f} mm at the start"}
    return {"segment": segs[-1]["name"], "kind": "other",
            "detail": "every boundary as the demonstration's, yet not tied" if len(segs) else ""}


def first_failure(trial: dict[str, Any]) -> tuple[str | None, str] | None:
    """The first segment of a failed trial that went wrong, and how: ``(segment name, kind)``.

    None for a success. Within each segment, in order: ``planning`` (its plan's status is
    ``collision`` or its poses miss the warped ones by more than :data:`PLANNING_POS_ERROR`: the
    execution was wrong from the start), ``missed_grasp`` and ``slip`` (grasp events during it),
    for the last segment of an episode that ended abnormally ``physics_error``, ``object_lost``
    (the rope left the head camera's view) or ``cut_short`` (the episode ended before the segment
    did: truncation or the step limit), then ``topology`` (the signature after the segment differs
    from the demonstration's after the same segment, :func:`topology_difference`) and ``drift``
    (the same topology, but the rope more than :data:`DRIFT_GROWTH` farther from the
    demonstration's than at the trial's start). A failed trial whose every segment passes is
    ``other`` in its last segment (the end looks like the demonstration's to these tests, but the
    task's check failed). A crashed trial is ``(None, "error")``; a failed trial stored without
    ``segments`` (runs before this analysis) ``(None, "not_recorded")``.
    """
    d = failure_detail(trial)
    return None if d is None else (d["segment"], d["kind"])


# ---- tables ------------------------------------------------------------------------------------

def _cell(results: list[dict[str, Any]], task: str, d: float) -> list[dict[str, Any]]:
    return [r for r in results if r["task"] == task and abs(r["perturb"] - d) < 1e-9]


def segment_names(results: list[dict[str, Any]], task: str) -> list[str]:
    """The task's segment names in order, from its longest stored record (empty if none)."""
    best: list[str] = []
    for r in results:
        if r["task"] == task and r.get("segments") and len(r["segments"]) > len(best):
            best = [s["name"] for s in r["segments"]]
    return best


def _median_mm(values: list[float]) -> str:
    return f"{1000 * float(np.median(values)):.0f}" if values else "-"


def failure_summary(results: list[dict[str, Any]], tasks: Sequence[str], distances: Sequence[float]) -> list[dict]:
    """Per (task, distance): how many trials first failed in which segment by which kind, the
    topology details, and the median rope RMS at each boundary for tied and failed trials (JSON)."""
    rows = []
    for t in tasks:
        names = segment_names(results, t)
        for d in distances:
            cell = _cell(results, t, d)
            rec = [r for r in cell if "segments" in r or r.get("failure") == "error"]  # a crash: no segments
            where: dict[str, Counter] = {}
            details: Counter = Counter()
            for r in rec:
                f = failure_detail(r)
                if f is None:
                    continue
                where.setdefault(f["segment"] or "-", Counter())[f["kind"]] += 1
                if f["kind"] == "topology":
                    details[f"{f['segment']}: {f['detail']}"] += 1
            medians, counts = {}, {}
            for group, keep in (("tied", True), ("failed", False)):
                cols = {}
                for k, name in enumerate(names + ["end"]):
                    vals = []
                    for r in rec:
                        if bool(r["success"]) != keep or "segments" not in r:
                            continue
                        segs = r["segments"]
                        v = (segs[k]["rms_start"] if k < len(segs) else None) if k < len(names) else \
                            (segs[-1]["rms_end"] if len(segs) == len(names) and segs else None)
                        if v is not None:
                            vals.append(v)
                    cols[name] = float(np.median(vals)) if vals else None
                medians[group] = cols
                counts[group] = sum(bool(r["success"]) == keep and "segments" in r for r in rec)
            rows.append({"task": t, "d_pert": d, "trials": len(cell), "recorded": len(rec), "with_rms": counts,
                         "tied": sum(bool(r["success"]) for r in rec),
                         "where": {s: dict(c) for s, c in where.items()}, "topology": dict(details),
                         "median_rms": medians})
    return rows


def where_tables(results: list[dict[str, Any]], tasks: Sequence[str], distances: Sequence[float]) -> list[str]:
    """Markdown lines: the "where trials fail" section of ``perturbation.md``."""
    lines = ["## Where trials fail", "",
             "Each failed trial's first segment that went wrong and how (`benchmarks.segments.first_failure`): "
             f"`planning` (the plan misses the warped poses by more than {100 * PLANNING_POS_ERROR:.0f} cm, or "
             "collides), `missed_grasp`, `slip`, `physics_error` / `object_lost` / `cut_short` (the episode "
             "ended there), `topology` (the rope's crossings seen from above, which loops hold its ends, or its "
             "knot differ from the demonstration's after the same segment), `drift` (the same topology, but the "
             f"rope more than {100 * DRIFT_GROWTH:.0f} cm RMS farther from the demonstration's than at the "
             "start, after the best rigid motion on the table), `other` (every boundary passes, yet not tied). "
             "Trials stored before this analysis: not recorded.", ""]
    for t in tasks:
        names = segment_names(results, t)
        if not names:
            lines += [f"{t}: not recorded (no trial of this run stored its segments).", ""]
            continue
        summary = [r for r in failure_summary(results, tasks, distances) if r["task"] == t]
        extra = [s for r in summary for s in r["where"] if s not in names]
        cols = names + sorted(set(extra), key=str)
        lines += [f"### {t}", "", "| d_pert | tied | " + " | ".join(cols) + " | not recorded |",
                  "|---|---|" + "---|" * len(cols) + "---|"]
        for r in summary:
            cells = [", ".join(f"{k} {v}" for k, v in sorted(r["where"].get(c, {}).items(),
                                                               key=lambda kv: KINDS.index(kv[0])
                                                               if kv[0] in KINDS else len(KINDS))) or "-"
                     for c in cols]
            nr = r["trials"] - r["recorded"]
            lines.append(f"| {100 * r['d_pert']:.0f} cm | {r['tied']}/{r['recorded']} | " + " | ".join(cells)
                         + f" | {nr or '-'} |")
        lines += ["", "Median rope RMS (mm) to the demonstration's at each segment's start and at the end, "
                  "after the best rigid motion on the table:", "",
                  "| d_pert | trials | " + " | ".join(names) + " | end |", "|---|---|" + "---|" * (len(names) + 1)]
        for r in summary:
            for group in ("tied", "failed"):
                n = r["with_rms"][group]
                vals = [r["median_rms"][group][c] for c in names + ["end"]]
                lines.append(f"| {100 * r['d_pert']:.0f} cm | {group} ({n}) | "
                             + " | ".join("-" if v is None else f"{1000 * v:.0f}" for v in vals) + " |")
        topo = Counter()
        for r in summary:
            topo.update(r["topology"])
        if topo:
            lines += ["", "Topology failures: " + "; ".join(f"{k} ({v})" for k, v in topo.most_common()) + "."]
        lines.append("")
    return lines


#: Tolerances at the steps where an arm acts on the rope (:func:`trajopt_tables`): the tool frame
#: lies between the fingertips, so a position error under the rope's radius (6 mm) keeps the rope
#: between the fingers, and a rotation about the tool frame of 0.1 rad moves the finger roots
#: (about 5 cm behind it) by 5 mm, within the 8 cm opening. The planner's own tolerances (5 mm,
#: 0.02 rad at every step) are the ``ok`` status.
CONTACT_POS_TOL = 0.005
CONTACT_ROT_TOL = 0.1


def _reached_where_acting(d: dict[str, Any]) -> bool | None:
    if "contact_pos_error" not in d:
        return None  # stored before the contact errors were
    return d["trajopt_status"] != "collision" and d["contact_pos_error"] <= CONTACT_POS_TOL \
        and d["contact_rot_error"] <= CONTACT_ROT_TOL


def trajopt_summary(results: list[dict[str, Any]], tasks: Sequence[str], distances: Sequence[float]) -> list[dict]:
    """Per (task, distance): the planned segments' trajopt statuses, how many reached their warped
    poses within :data:`CONTACT_POS_TOL`/:data:`CONTACT_ROT_TOL` where an arm acts, and the
    median and 90th percentile of the largest rotation error, at every step and where acting."""
    rows = []
    for t in tasks:
        for d in distances:
            decs = [x for r in _cell(results, t, d) for x in r.get("decisions", []) if not x["done"]]
            status = Counter(x["trajopt_status"] for x in decs)
            reached = [_reached_where_acting(x) for x in decs]
            known = [x for x in reached if x is not None]
            rot = [x["max_rot_error"] for x in decs]
            crot = [x["contact_rot_error"] for x in decs if "contact_rot_error" in x]
            q = (lambda v, p: float(np.percentile(v, p)) if v else None)
            rows.append({"task": t, "d_pert": d, "segments": len(decs), "status": dict(status),
                         "reached_where_acting": sum(known), "with_contact_errors": len(known),
                         "rot_err_median": q(rot, 50), "rot_err_p90": q(rot, 90),
                         "contact_rot_err_median": q(crot, 50), "contact_rot_err_p90": q(crot, 90)})
    return rows


def trajopt_tables(results: list[dict[str, Any]], tasks: Sequence[str], distances: Sequence[float]) -> list[str]:
    """Markdown lines: the trajectory optimisation section of ``perturbation.md``."""
    from policies.trajopt.result import STATUSES

    lines = ["## Trajectory optimisation", "",
             "Every planned segment's trajopt status (`ok`: every optimised step within 5 mm and 0.02 rad of "
             "its warped pose, safely), and how many reached their warped poses where an arm acts on the "
             f"rope (gripper closed or changing) within {1000 * CONTACT_POS_TOL:.0f} mm and "
             f"{CONTACT_ROT_TOL:g} rad (`benchmarks.segments.CONTACT_ROT_TOL` says why). Rotation errors: "
             "the largest per segment, median / 90th percentile, in degrees.", "",
             "| task | d_pert | segments | " + " | ".join(STATUSES) + " | reached where acting | "
             "rotation error, all steps | rotation error, acting steps |",
             "|---|---|---|" + "---|" * len(STATUSES) + "---|---|---|"]
    deg = (lambda v: "-" if v is None else f"{math.degrees(v):.1f}")
    for r in trajopt_summary(results, tasks, distances):
        if not r["segments"]:
            continue
        reach = (f"{r['reached_where_acting']}/{r['with_contact_errors']}" if r["with_contact_errors"]
                 else "not recorded")
        lines.append(f"| {r['task']} | {100 * r['d_pert']:.0f} cm | {r['segments']} | "
                     + " | ".join(str(r["status"].get(s, 0)) for s in STATUSES)
                     + f" | {reach} | {deg(r['rot_err_median'])} / {deg(r['rot_err_p90'])} | "
                     f"{deg(r['contact_rot_err_median'])} / {deg(r['contact_rot_err_p90'])} |")
    return lines + [""]


# ---- pictures ----------------------------------------------------------------------------------

PICTURE_VIEWS = ("top", "overview")


def picture_jobs(results: list[dict[str, Any]], n: int) -> list[dict[str, Any]]:
    """Up to ``n`` failed trials of each task and kind (in trial order) whose failing segment was
    recorded: ``{"trial": record, "failure": failure_detail, "segment": its entry}``."""
    picked: Counter = Counter()
    jobs = []
    for r in sorted(results, key=lambda r: (r["task"], r["perturb"], r.get("trial", 0))):
        f = failure_detail(r)
        if f is None or f["segment"] is None or not r.get("segments"):
            continue
        key = (r["task"], f["kind"])
        if picked[key] >= n:
            continue
        seg = next(s for s in r["segments"] if s["name"] == f["segment"])
        picked[key] += 1
        jobs.append({"trial": r, "failure": f, "segment": seg})
    return jobs


def picture_name(trial: dict[str, Any], kind: str) -> str:
    """``<task>_<cm>_<trial>_<kind>.png``."""
    return f"{trial['task'].split('-')[0].lower()}_{100 * trial['perturb']:.0f}cm_{trial.get('trial', 0)}_{kind}.png"


def _picture_trial(job: dict[str, Any]) -> dict[str, Any]:
    """Re-run one trial up to the end of its failing segment, grabbing three frames (a runner trial)."""
    from benchmarks.tie import run_episode, shipped_demos

    r, seg = job["trial"], job["segment"]
    s0, s1 = seg["start_step"], seg["start_step"] + seg["steps"]
    steps = sorted({s0, (s0 + s1) // 2, s1})
    res = run_episode(r["task"], shipped_demos(r["task"]), seed=r["seed"], perturb=r["perturb"],
                      camera_views=PICTURE_VIEWS, frame_steps=steps, max_steps=max(s1, 1), **r.get("input", {}))
    got = {s["name"]: s for s in res["segments"]}.get(seg["name"], {})
    same = (got.get("start_step") == s0 and got.get("status") == seg.get("status")
            and got.get("topo_end") == seg.get("topo_end"))
    return {"frames": res["frames"], "steps": steps, "same": bool(same), "job": job}


def save_triptych(path: Path, frames: Sequence[np.ndarray], steps: Sequence[int], title: str) -> Path:
    """Three frames (before, during, after) one above the other, captioned, as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from benchmarks import results_io

    frames = list(frames)
    while len(frames) < 3:  # a segment of one step: the same frame twice
        frames.append(frames[-1])
        steps = [*steps, steps[-1]]
    h, w = frames[0].shape[:2]
    fig, axes = plt.subplots(3, 1, figsize=(w / 100, 3 * h / 100 + 0.8))
    for ax, f, label, s in zip(axes, frames, ("before", "during", "after"), steps):
        ax.imshow(f)
        ax.set_axis_off()
        ax.set_title(f"{label} (step {s}): top | overview", fontsize=9)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    results_io.save_figure(fig, path, dpi=100)
    plt.close(fig)
    return path


def make_pictures(results: list[dict[str, Any]], n: int, out: Path, workers: int = 1) -> list[Path]:
    """For up to ``n`` failed trials of each task and kind, re-run the trial (same seed and input:
    the same episode) to the end of its first failing segment with frames from the ``top`` and
    ``overview`` cameras, and save the segment's start, middle and end under
    ``out/pictures/<task>_<cm>_<trial>_<kind>.png``. Returns the paths."""
    from benchmarks import runner

    jobs = picture_jobs(results, n)
    paths = []
    for res in runner.run_trials(_picture_trial, jobs, workers):
        job = res["job"]
        r, f = job["trial"], job["failure"]
        title = (f"{r['task']}, {100 * r['perturb']:.0f} cm, trial {r.get('trial', 0)} (seed {r['seed']}): "
                 f"first failure {f['kind']} in {f['segment']} ({f['detail']})"
                 + ("" if res["same"] else " [re-run differs from the stored trial]"))
        if not res["frames"]:
            continue
        path = Path(out) / "pictures" / picture_name(r, f["kind"])
        paths.append(save_triptych(path, res["frames"], res["steps"], title))
    return paths
