"""The paper's agent on the shipped overhand demonstration (issue 8's acceptance, short form)."""

import pytest

from benchmarks.tie import run_episode, shipped_demos


@pytest.fixture(scope="module")
def demos():
    return shipped_demos("OverhandKnot-v0")


def test_ties_the_knot_from_the_demonstration_start(demos):
    res = run_episode("OverhandKnot-v0", demos, seed=0, perturb=0.0)
    assert res["success"], (res["knot_type"], res["decisions"])


def test_ties_the_knot_from_a_3cm_perturbation(demos):
    # A regression check on one seed; the success rate over seeds is what lfd-bench perturbation measures.
    res = run_episode("OverhandKnot-v0", demos, seed=0, perturb=0.03)
    assert res["success"], (res["knot_type"], res["decisions"])
