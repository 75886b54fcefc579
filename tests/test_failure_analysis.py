"""The per-segment failure analysis of Table 1 runs (benchmarks.segments, issue #29 item 2)."""

import json

import numpy as np
import pytest

from benchmarks import perturbation, segments
from benchmarks.segments import (DRIFT_GROWTH, PLANNING_POS_ERROR, failure_detail, first_failure, planar_rms,
                                 signature, topology_difference)
from lfd_env.topology.diagram import project

TASK = "OverhandKnot-v0"


def _rope(n=64, loop=False):
    """A rope on a table (z ~ 0.75): nearly straight, or laid in one loop (a trochoid; the rope
    between its parameters -1.895 and 1.895 closes the loop, one passage higher than the other)."""
    s = np.linspace(-np.pi - 0.8, np.pi + 0.8, n)
    b = 0.06 if loop else 0.01
    return np.stack([0.5 + 0.03 * s - b * np.sin(s), b * (1 - np.cos(s)), 0.75 + 0.004 * np.sin(s / 2 + 0.3)], axis=1)


def test_a_rigidly_moved_rope_is_at_no_distance():
    rng = np.random.default_rng(0)
    a = _rope(loop=True) + rng.normal(0, 0.003, (64, 3))
    th = 0.7
    rot = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
    b = a @ rot.T + np.array([0.13, -0.2, 0.01])
    assert planar_rms(a, b) < 1e-9 and planar_rms(b, a) < 1e-9
    # a deformation is not aligned away: one end dragged by 5 cm
    c = b.copy()
    c[-10:, 1] += 0.05 * np.linspace(0, 1, 10)
    assert 0.005 < planar_rms(a, c) < 0.05
    # a mirror image is not a rigid motion on the table
    m = a * np.array([1.0, -1.0, 1.0])
    assert planar_rms(a, m) > 0.01
    with pytest.raises(ValueError, match="vertex by vertex"):
        planar_rms(a, a[:-1])


def test_the_signature_sees_a_loop_and_an_end_inside_it():
    straight, loop = signature(_rope()), signature(_rope(loop=True))
    assert straight == {"crossings": 0, "ends_in": [0, 0], "code": "", "knot": "unknot"}
    assert loop["crossings"] == 1 and loop["ends_in"] == [0, 0] and loop["code"] in ("o1+u1", "o1-u1", "u1+o1", "u1-o1")
    # the count agrees with lfd_env.topology's projection of the open rope from above
    assert len(project(_rope(loop=True), np.array([0.0, 0.0, 1.0]), closed=False).signs) == 1
    # the last end laid inside the loop: it crosses the loop's strand on its way in
    p = _rope(loop=True)
    p[-1, :2] = (0.5, 0.03)
    p[-2, :2] = (0.503, 0.033)
    inside = signature(p)
    assert inside["crossings"] == 2 and inside["ends_in"][0] == 0 and inside["ends_in"][1] >= 1
    assert topology_difference(inside, loop) == "extra crossings, end inside a loop"
    assert topology_difference({**loop, "ends_in": [0, 0]}, {**loop, "ends_in": [0, 1]}) == "end outside the loop"
    assert topology_difference({**loop, "ends_in": [1, 0]}, {**loop, "ends_in": [0, 1]}) == "end inside a loop"
    assert topology_difference(signature(_rope()), loop) == "loop not formed (fewer crossings)"
    assert topology_difference(loop, signature(_rope())) == "extra crossings"
    assert topology_difference(loop, loop) is None and topology_difference(None, loop) is None
    assert topology_difference({**loop, "code": loop["code"].replace("-", "+") if "-" in loop["code"]
                                else loop["code"].replace("+", "-")}, loop) == "over/under differs"
    assert topology_difference({**loop, "knot": "3_1"}, loop) == "wrong knot"
    # every difference, most telling first (the real overhand's failed cover: a third crossing,
    # the end not through the loop, no knot)
    cover = {"crossings": 2, "ends_in": [2, 0], "code": "u1-o2-o1u2", "knot": "3_1"}
    got = {"crossings": 3, "ends_in": [0, 0], "code": "u1+u2-o3-o1o2u3", "knot": "unknot"}
    assert topology_difference(got, cover) == "extra crossings, end outside the loop, wrong knot"


def _topo(c, ends=(0, 0), knot="unknot", code=None):
    return {"crossings": c, "ends_in": list(ends), "knot": knot, "code": code if code is not None else "x" * c}


#: The overhand's demonstration signatures after each segment (as the shipped demonstration has them).
DEMO = {"loop": _topo(1), "place_end": _topo(1), "cover": _topo(2, (2, 0), "3_1")}


def _seg(name, *, rms_start=0.02, rms_end=0.02, topo=None, status="not_converged", pos_err=1e-5, **kw):
    s = {"name": name, "start_step": 0, "steps": 10, "complete": True, "rms_start": rms_start, "rms_end": rms_end,
         "topo_end": topo or DEMO[name], "demo_topo_end": DEMO[name], "grasps": 1, "misses": 0, "releases": 1,
         "slips": 0, "status": status, "pos_err": pos_err, "rot_err": 0.1}
    s.update(kw)
    return s


def _trial(segs, success=False, trial=0, perturb=0.03, **kw):
    return {"task": TASK, "perturb": perturb, "trial": trial, "seed": trial, "success": success,
            "failure": None if success else "wrong_or_no_knot", "segments": segs, **kw}


def test_the_classifier_names_the_first_segment_that_went_wrong():
    ok = [_seg("loop"), _seg("place_end"), _seg("cover")]
    assert first_failure(_trial(ok, success=True)) is None
    # planning: the status alone is no failure, the position error over 2 cm (or a collision) is
    assert first_failure(_trial([_seg("loop", status="unreachable", pos_err=PLANNING_POS_ERROR + 0.001),
                                 *ok[1:]])) == ("loop", "planning")
    assert first_failure(_trial([_seg("loop", status="collision"), *ok[1:]])) == ("loop", "planning")
    # grasp events
    assert first_failure(_trial([ok[0], _seg("place_end", misses=1), ok[2]])) == ("place_end", "missed_grasp")
    assert first_failure(_trial([ok[0], _seg("place_end", slips=1), ok[2]])) == ("place_end", "slip")
    # planning comes first within a segment, an earlier segment before a later one
    both = _seg("place_end", misses=1, pos_err=0.05)
    assert first_failure(_trial([ok[0], both, ok[2]])) == ("place_end", "planning")
    assert first_failure(_trial([_seg("loop", topo=_topo(0)), both, ok[2]])) == ("loop", "topology")
    assert failure_detail(_trial([_seg("loop", topo=_topo(0)), *ok[1:]]))["detail"] == \
        "loop not formed (fewer crossings)"
    # topology: the cover missed (no knot), an end outside the loop
    f = failure_detail(_trial([*ok[:2], _seg("cover", topo=_topo(2, (2, 0), "unknot"))]))
    assert (f["segment"], f["kind"], f["detail"]) == ("cover", "topology", "wrong knot")
    f = failure_detail(_trial([*ok[:2], _seg("cover", topo=_topo(2, (0, 0), "unknot"))]))
    assert f["detail"] == "end outside the loop, wrong knot"
    # drift: same topology, the rope farther than DRIFT_GROWTH beyond the start's distance
    drift = _seg("place_end", rms_end=0.02 + DRIFT_GROWTH + 0.005)
    assert first_failure(_trial([ok[0], drift, ok[2]])) == ("place_end", "drift")
    near = _seg("place_end", rms_end=0.02 + DRIFT_GROWTH - 0.005)
    assert first_failure(_trial([ok[0], near, ok[2]])) == ("cover", "other")  # nothing found: other, at the end
    # an episode that ended inside a segment, or lost the rope after it
    assert first_failure(_trial([ok[0], _seg("place_end", complete=False, topo=_topo(3))])) == \
        ("place_end", "cut_short")
    assert first_failure(_trial([ok[0], _seg("place_end", topo=_topo(3))], object_lost="out of view")) == \
        ("place_end", "object_lost")
    assert first_failure(_trial([_seg("loop", complete=False)], physics_error="rope_stretched")) == \
        ("loop", "physics_error")
    assert first_failure(_trial([], object_lost="out of view")) == (None, "object_lost")
    # records without the analysis, crashed trials
    old = _trial(ok)
    del old["segments"]
    assert first_failure(old) == (None, "not_recorded")
    assert first_failure({"task": TASK, "success": False, "failure": "error", "error": "boom"}) == (None, "error")


def test_the_planning_threshold_is_the_tables_trajopt_failure():
    assert PLANNING_POS_ERROR == perturbation._TRAJOPT_FAIL_POS


def test_where_trials_fail_table_with_new_and_old_records(tmp_path):
    ok = [_seg("loop"), _seg("place_end"), _seg("cover")]
    old = {"task": TASK, "perturb": 0.03, "trial": 4, "seed": 4, "success": False, "failure": "wrong_or_no_knot"}
    results = [_trial(ok, success=True, trial=0),
               _trial([_seg("loop", topo=_topo(0), rms_end=0.05), *ok[1:]], trial=1),
               _trial([_seg("loop", topo=_topo(0)), *ok[1:]], trial=2),
               _trial([ok[0], _seg("place_end", misses=1)], trial=3), old,
               {"task": TASK, "perturb": 0.03, "trial": 5, "seed": 5, "success": False, "failure": "error",
                "error": "RuntimeError: x"},
               {"task": TASK, "perturb": 0.10, "trial": 0, "seed": 9, "success": False, "failure": "missed_grasp"}]
    perturbation.write_tables(results, [TASK, "CloveHitch-v0"], [0.03, 0.10], 6, 0, tmp_path)
    md = (tmp_path / "perturbation.md").read_text()
    assert "## Where trials fail" in md
    assert "| d_pert | tied | loop | place_end | cover | - | not recorded |" in md
    assert "| 3 cm | 1/5 | topology 2 | missed_grasp 1 | - | error 1 | 1 |" in md
    assert "| 10 cm | 0/0 | - | - | - | - | 1 |" in md  # an older cell: not recorded
    assert "CloveHitch-v0: not recorded" in md
    assert "loop: loop not formed (fewer crossings) (2)" in md
    # medians at each boundary, tied and failed apart (mm)
    assert "| 3 cm | tied (1) | 20 | 20 | 20 | 20 |" in md
    assert "| 3 cm | failed (3) | 20 | 20 | 20 | 20 |" in md  # the crashed trial has no distances
    data = json.loads((tmp_path / "perturbation.json").read_text())
    cell = data["failure_analysis"][0]
    assert cell["where"] == {"loop": {"topology": 2}, "place_end": {"missed_grasp": 1}, "-": {"error": 1}}
    assert cell["recorded"] == 5 and cell["trials"] == 6


def test_the_committed_runs_still_render(tmp_path):
    """Runs stored before the analysis load, and their tables say "not recorded"."""
    from pathlib import Path

    folder = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "perturbation_overhand"  # the checkout's, not the installed package's
    data = perturbation.read_run(folder, "trials", "cells")
    tasks = list(dict.fromkeys(r["task"] for r in data["trials"]))
    dists = sorted({r["perturb"] for r in data["trials"]})
    perturbation.write_tables(data["trials"], tasks, dists, data["trials_per_cell"], data["base_seed"], tmp_path,
                              header=data["meta"], inp=data["input"])
    md = (tmp_path / "perturbation.md").read_text()
    assert f"{TASK}: not recorded" in md and "OverhandKnot-v0 | 3 cm | 8/20" in md


def test_pictures_pick_a_few_of_each_kind_and_name_them(tmp_path, monkeypatch):
    ok = [_seg("loop"), _seg("place_end"), _seg("cover")]
    results = [_trial([_seg("loop", topo=_topo(0)), *ok[1:]], trial=k) for k in range(3)]
    results += [_trial([ok[0], _seg("place_end", misses=1, start_step=124, steps=96)], trial=7),
                _trial(ok, success=True, trial=8)]
    jobs = segments.picture_jobs(results, 2)
    assert [(j["trial"]["trial"], j["failure"]["kind"]) for j in jobs] == \
        [(0, "topology"), (1, "topology"), (7, "missed_grasp")]
    assert segments.picture_name(results[3], "missed_grasp") == "overhandknot_3cm_7_missed_grasp.png"
    seen = []

    def fake_episode(task, demos, **kw):
        seen.append(kw)
        frame = np.zeros((36, 96, 3), np.uint8)
        return {"frames": [frame] * len(kw["frame_steps"]),
                "segments": [{**s, "start_step": s["start_step"]} for s in results[3]["segments"]]}

    from benchmarks import tie

    monkeypatch.setattr(tie, "run_episode", fake_episode)
    paths = segments.make_pictures(results[3:], 1, tmp_path)
    assert [p.name for p in paths] == ["overhandknot_3cm_7_missed_grasp.png"] and paths[0].exists()
    assert seen[0]["frame_steps"] == [124, 172, 220] and seen[0]["max_steps"] == 220
    assert seen[0]["camera_views"] == ("top", "overview") and seen[0]["seed"] == 7


def test_a_real_episode_records_its_segments():
    """The demonstration replayed on its own start (~20 s): every boundary where the
    demonstration's rope was, the same topology, and the grasps it made; nothing failed."""
    from benchmarks import tie

    res = tie.run_episode(TASK, tie.shipped_demos(TASK), seed=3, perturb=0.0, policy="replay")
    segs = res["segments"]
    assert [s["name"] for s in segs] == ["loop", "place_end", "cover"]
    assert all(s["rms_start"] < 1e-3 and s["rms_end"] < 1e-3 and s["complete"] for s in segs)
    assert all(s["topo_end"] == s["demo_topo_end"] for s in segs)
    assert segs[-1]["topo_end"]["knot"] == "3_1" and segs[0]["topo_end"]["crossings"] == 1
    assert sum(s["grasps"] for s in segs) >= 3 and sum(s["misses"] + s["slips"] for s in segs) == 0
    assert segs[1]["start_step"] == segs[0]["steps"]
    assert res["success"] and first_failure(res) is None
    assert len(json.dumps(segs)) < 3000  # compact: no vertex arrays


def test_contact_steps_are_where_a_gripper_holds_or_changes():
    from policies.lfd.agent import contact_steps

    g = np.array([[0.08, 0.08], [0.08, 0.08], [0.0, 0.08], [0.0, 0.08], [0.08, 0.08], [0.08, 0.08]])
    acts = contact_steps(g)
    assert acts[:, 0].tolist() == [False, True, True, True, True, False]  # closing at 1-2, open again at 3-4
    assert not acts[:, 1].any()


def test_trajopt_table_counts_statuses_and_reached_where_acting():
    def dec(status, rot, crot=None):
        d = {"done": False, "trajopt_status": status, "max_pos_error": 1e-5, "max_rot_error": rot}
        if crot is not None:
            d.update(contact_pos_error=1e-5, contact_rot_error=crot)
        return d

    results = [{"task": TASK, "perturb": 0.03, "trial": 0, "success": True,
                "decisions": [dec("ok", 0.01, 0.01), dec("not_converged", 0.4, 0.05), {"done": True}]},
               {"task": TASK, "perturb": 0.03, "trial": 1, "success": False,
                "decisions": [dec("unreachable", 0.3, 0.3)]},
               {"task": TASK, "perturb": 0.10, "trial": 0, "success": False, "decisions": [dec("ok", 0.0)]}]
    rows = segments.trajopt_summary(results, [TASK], [0.03, 0.10])
    assert rows[0]["status"] == {"ok": 1, "not_converged": 1, "unreachable": 1}
    assert (rows[0]["reached_where_acting"], rows[0]["with_contact_errors"]) == (2, 3)
    md = "\n".join(segments.trajopt_tables(results, [TASK], [0.03, 0.10]))
    assert f"| {TASK} | 3 cm | 3 | 1 | 1 | 1 | 0 | 2/3 |" in md
    assert f"| {TASK} | 10 cm | 1 | 1 | 0 | 0 | 0 | not recorded |" in md  # stored before the contact errors
