"""lfd-bench divergence: the agent's unperturbed run against its own demonstration."""

import numpy as np
import pytest

from benchmarks.divergence import divergence, rope_distance
from benchmarks.tie import shipped_demos


def test_rope_distance_is_rms_and_largest_vertex_distance():
    a = np.zeros((4, 3))
    b = a.copy()
    b[1, 0] = 0.03
    b[2, 1] = -0.04
    d = rope_distance(a, b)
    assert d["max"] == pytest.approx(0.04) and d["rms"] == pytest.approx(np.sqrt((0.03 ** 2 + 0.04 ** 2) / 4))
    with pytest.raises(ValueError, match="shapes"):
        rope_distance(a, b[:3])


def test_replaying_every_segment_reproduces_the_demonstration():
    # The agent's execution path (joint targets, gripper timing, looks at segment starts) given the
    # demonstration's own joints must put the rope exactly where the demonstration had it.
    demos = shipped_demos("OverhandKnot-v0")
    res = divergence("OverhandKnot-v0", demos, seed=0, replay=["loop", "place_end", "cover"])
    assert [s["name"] for s in res["segments"]] == ["loop", "place_end", "cover"]
    assert all(s["rms"] < 1e-4 for s in res["segments"]), [s["rms"] for s in res["segments"]]
    assert res["final"]["max"] < 1e-4 and res["success"] and res["knot_type"] == "3_1"
    # the registration of a resampled view of the same rope is not the identity: its shift is reported
    assert all(0.0 <= s["grasp_shift"] < 0.1 for s in res["segments"])


def test_an_unknown_segment_to_replay_is_a_clear_error():
    with pytest.raises(ValueError, match="no segment named"):
        divergence("OverhandKnot-v0", shipped_demos("OverhandKnot-v0"), replay=["tuck"])
