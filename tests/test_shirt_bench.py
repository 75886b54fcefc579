"""``lfd-bench shirt``: the T-shirt table (benchmarks/shirt.py)."""

import json

import pytest

from benchmarks import shirt
from benchmarks.cli import main


def _info(**gaps):
    base = {"left_sleeve_gap": 0.1, "right_sleeve_gap": 0.1, "left_hem_gap": 0.05, "right_hem_gap": 0.05,
            "area_ratio": 0.4, "holding": {"left": None, "right": None}}
    return {**base, **gaps}


def test_failed_parts_names_what_the_fold_check_misses():
    assert shirt.failed_parts(_info()) == []
    assert shirt.failed_parts(_info(right_sleeve_gap=0.31, area_ratio=0.6)) == ["right_sleeve", "area"]
    assert shirt.failed_parts(_info(left_hem_gap=0.45, holding={"left": 12, "right": None})) == ["left_hem", "held"]


def test_summary_counts_successes_with_wilson_intervals_and_causes():
    recs = [{"size": "S", "seed": 1000 + i, "success": i < 18, "cause": None if i < 18 else "not_folded",
             "missed": [] if i < 18 else ["left_sleeve"]} for i in range(20)]
    recs.append({"size": "L", "seed": 1000, "success": False, "cause": "policy_error", "missed": []})
    s = shirt.summarise(recs)
    assert list(s) == ["S", "L"]
    assert s["S"]["successes"] == 18 and s["S"]["trials"] == 20 and s["S"]["failed_seeds"] == [1018, 1019]
    lo, hi = s["S"]["wilson95"]
    assert 0.68 < lo < 0.71 and 0.97 < hi < 0.98  # Wilson's 95 % interval of 18/20
    assert s["S"]["missed"] == {"left_sleeve": 2} and s["L"]["causes"] == {"policy_error": 1}
    from benchmarks import meta

    md = shirt.table_markdown(s, {**meta.header(), "policy": "agent", "base_seed": 1000, "trials": 20})
    assert "| S | 18/20 | 0.70-0.97 |" in md and "| L | 0/1 |" in md and "1000..1019" in md


def test_bad_sizes_and_a_used_out_are_refused(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["shirt", "--sizes", "XL", "--out", str(tmp_path)])
    assert "unknown sizes" in capsys.readouterr().err
    (tmp_path / "trials.jsonl").write_text("")
    assert main(["shirt", "--policy", "oracle", "--out", str(tmp_path)]) == 2
    assert "--resume" in capsys.readouterr().err


def test_the_oracle_folds_a_small_shirt_through_the_command(tmp_path):
    out = tmp_path / "run"
    assert main(["shirt", "--policy", "oracle", "--sizes", "S", "--trials", "1", "--out", str(out)]) == 0
    (rec,) = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    assert rec["size"] == "S" and rec["seed"] == shirt.BASE_SEED and rec["success"], rec
    assert rec["steps"] > 200 and rec["missed"] == []
    assert "| S | 1/1 |" in (out / "table.md").read_text()
    assert (out / "frames" / f"S_{shirt.BASE_SEED}.png").stat().st_size > 1000
    summary = json.loads((out / "table.json").read_text())
    assert summary["summary"]["S"]["successes"] == 1 and summary["header"]["policy"] == "oracle"


def test_the_speed_section_measures_every_size():
    from benchmarks.speed import SECTIONS
    from benchmarks.speed import shirt as speed

    assert "shirt" in SECTIONS
    sec = speed.run(quick=True)
    assert [r["size"] for r in sec.rows] == ["S", "M", "L"]
    assert [r["vertices"] for r in sec.rows] == [96, 114, 140]
    assert all(0 < r["env / physics limit"] <= 1.5 and r["env steps/s"] > 0 for r in sec.rows)


def test_an_info_without_the_fold_check_misses_nothing_named():
    assert shirt.failed_parts({"physics_error": "cloth_stretched"}) == []


def _fake_trials(calls):
    def run_trials(trial, jobs, workers=1, **_):
        for j in jobs:
            calls.append((j["size"], j["seed"]))
            yield {"task": shirt.TASK, "size": j["size"], "seed": j["seed"], "policy": j["policy"], "spec": j["spec"],
                   "kwargs": j["kwargs"], "time_limit": j["time_limit"], "success": j["seed"] % 2 == 0,
                   "cause": None if j["seed"] % 2 == 0 else "not_folded", "missed": [], "wall_s": 0.0}
    return run_trials


def test_resume_runs_what_is_missing_and_counts_only_what_was_asked(tmp_path, monkeypatch):
    import benchmarks.runner

    calls = []
    monkeypatch.setattr(benchmarks.runner, "run_trials", _fake_trials(calls))
    out = tmp_path / "run"
    s = shirt.run("oracle", out, ["S"], 3, base_seed=10, frames=False, progress=False)
    assert calls == [("S", 10), ("S", 11), ("S", 12)] and s["S"]["successes"] == 2
    calls.clear()
    s = shirt.run("oracle", out, ["S", "M"], 2, base_seed=10, resume=True, frames=False, progress=False)
    assert calls == [("M", 10), ("M", 11)]  # S 10 and 11 were run
    assert s["S"]["trials"] == 2 and s["M"]["trials"] == 2  # S 12 is stored but not asked for
    header = json.loads((out / "table.json").read_text())["header"]
    assert header["spec"].endswith("ShirtFoldDemonstrator") and header["resumed_with"] == 3
    with pytest.raises(ValueError, match="another policy's run"):
        shirt.run("random", out, ["S"], 2, base_seed=10, resume=True, frames=False, progress=False)
    calls.clear()
    s = shirt.run("oracle", out, ["S"], 2, base_seed=10, resume=True, frames=False, progress=False)
    assert calls == [] and s["S"]["trials"] == 2  # nothing left to run: the table again
    with pytest.raises(ValueError, match="unknown policy"):
        shirt.run("nope", out, ["S"], 1, overwrite=True, frames=False, progress=False)
    assert len((out / "trials.jsonl").read_text().splitlines()) == 5  # a refused overwrite deletes nothing
    shirt.run("oracle", out, ["L"], 1, overwrite=True, frames=False, progress=False)
    assert [json.loads(x)["size"] for x in (out / "trials.jsonl").read_text().splitlines()] == ["L"]
