"""Splicing two demonstrations at a segment (lfd_env.demos.splice, ``lfd-demos splice``)."""

import numpy as np
import pytest

from lfd_env.demos import Demonstration, Segment, load_demos
from lfd_env.demos.splice import splice
from lfd_env.paths import asset_path
from policies.scripted.cli import main as demos


def _demo(offset: float, names=("a", "b", "c"), state_gap: float = 0.0) -> Demonstration:
    segs = []
    for k, name in enumerate(names):
        T = 3 + k
        segs.append(Segment(name=name, look_points=np.full((4, 3), k + offset, np.float32),
                            state=np.full(5, float(k)) + (state_gap if k else 0.0),
                            actions=np.full((T, 16), 0.1 * k + offset, np.float32), joints=np.zeros((T, 16)),
                            tool_poses=np.tile(np.eye(4), (T, 2, 1, 1)), gripper=np.full((T, 2), 0.08)))
    return Demonstration(segs, {"seed": 1, "who": offset}, final_points=np.full((4, 3), offset, np.float32),
                         final_state=np.full(5, offset))


def test_the_earlier_segments_and_the_scene_at_the_splice_are_the_firsts():
    first, second = _demo(0.0), _demo(0.0)
    for s in second.segments[1:]:
        s.actions += 0.5  # another motion from segment 1 on
        s.look_points += 1e-6  # the same scene, seen with rounding
    second.attrs["who"], second.final_state = "second", np.full(5, 9.0)
    out = splice(first, second, 1)
    assert out.segments[0] is first.segments[0]
    assert np.array_equal(out.segments[1].look_points, first.segments[1].look_points)
    assert np.array_equal(out.segments[1].state, first.segments[1].state)
    for k in (1, 2):
        assert np.array_equal(out.segments[k].actions, second.segments[k].actions)
    assert np.array_equal(out.segments[2].look_points, second.segments[2].look_points)
    assert out.attrs["who"] == "second" and out.attrs["spliced_at"] == 1 and out.final_state[0] == 9.0


def test_scenes_that_differ_are_refused():
    first = _demo(0.0)
    other = _demo(0.0)
    other.segments[0].actions += 0.01
    with pytest.raises(ValueError, match="other actions"):
        splice(first, other, 1)
    with pytest.raises(ValueError, match="states at segment 1"):
        splice(first, _demo(0.0, state_gap=1e-3), 1)
    with pytest.raises(ValueError, match="segments differ by name"):
        splice(first, _demo(0.0, names=("a", "x", "c")), 1)
    for at in (0, 3, True):
        with pytest.raises(ValueError, match="splice point"):
            splice(first, _demo(0.0), at)


def test_lfd_demos_splice_of_a_file_with_itself_is_that_file(tmp_path, capsys):
    shipped = asset_path("demos", "overhand.h5")
    out = tmp_path / "spliced.h5"
    assert demos(["splice", str(shipped), str(shipped), "--at", "2", "--out", str(out)]) == 0
    a, b = load_demos(shipped).demos[0], load_demos(out).demos[0]
    for s, t in zip(a.segments, b.segments, strict=True):
        for name in ("look_points", "state", "actions", "joints", "tool_poses", "gripper"):
            assert np.array_equal(getattr(s, name), getattr(t, name)), (s.name, name)
    assert demos(["splice", str(shipped), str(asset_path("demos", "square.h5")), "--at", "1", "--out",
                  str(tmp_path / "x.h5")]) == 2
    assert "OverhandKnot-v0" in capsys.readouterr().err
