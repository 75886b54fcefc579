"""benchmarks.cloth_crossings: its table and its arguments (the episodes are the shirt bench's)."""

import pytest

from benchmarks import cloth_crossings


def _rec(policy, size, far, checks_far):
    return {"policy": policy, "size": size, "seed": 1000, "steps": 253, "folded": far == 0, "end": "policy_done",
            "adjacent_max": 2, "far_max": far, "checks": 126, "checks_with_adjacent": 40, "checks_with_far": checks_far,
            "lowest_above_table_mm": 1.53, "final_adjacent": 1, "final_far": far, "wall_s": 50.0}


def test_the_table_shows_far_crossings_as_they_are():
    header = {"command": "python -m benchmarks.cloth_crossings", "date": "d", "versions": {},
              "machine": {"cpu": "c", "cores": 2, "system": "s"},
              "every": 2}
    md = cloth_crossings.table_markdown([_rec("agent", "L", 0, 0), _rec("oracle", "S", 3, 7)], header)
    rows = [line for line in md.splitlines() if line.startswith("| agent") or line.startswith("| oracle")]
    assert rows[0].startswith("| agent | L | 1000 | yes | 253 | 0 (0/126) | 2 (40/126) | 0, 1 | 1.5 |")
    assert rows[1].startswith("| oracle | S | 1000 | no | 253 | 3 (7/126)")
    assert "Two layers through each other: 7 of 252 checks in 2 episodes." in md


@pytest.mark.parametrize("argv", [["--sizes", "XL", "--out", "x"], ["--trials", "0", "--out", "x"], []])
def test_bad_arguments_are_refused(argv, capsys):
    with pytest.raises(SystemExit) as e:
        cloth_crossings.main(argv)
    assert e.value.code == 2
