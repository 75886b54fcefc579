"""The shirt demonstrator's geometry (policies.scripted.shirt_fold: reflect, fold_arc)."""

import numpy as np

from policies.scripted.shirt_fold import fold_arc, reflect


def test_reflect_mirrors_in_the_line_and_keeps_height():
    a, b = np.array([0.0, 0.0, 0.1]), np.array([1.0, 1.0, 0.1])  # the line y = x
    p = np.array([1.0, 0.0, 0.3])
    np.testing.assert_allclose(reflect(p, a, b), [0.0, 1.0, 0.3], atol=1e-12)
    q = np.array([0.5, 0.5, 0.2])  # on the line: stays
    np.testing.assert_allclose(reflect(q, a, b), q, atol=1e-12)
    np.testing.assert_allclose(reflect(reflect(p, a, b), a, b), p, atol=1e-12)


def test_fold_arc_carries_a_point_over_without_pulling_the_cloth_taut():
    p, target = np.array([0.2, 0.1, 0.0]), np.array([0.2, -0.1, 0.0])  # fold line y = 0, r = 0.1
    c = 0.5 * (p + target)
    for slack in (0.9, 1.0):
        arc = fold_arc(p, target, rise=0.7, slack=slack, n=8)
        assert len(arc) == 8
        dist = [np.hypot(np.linalg.norm((xy - c)[:2]), h) for xy, h in arc]
        assert max(dist) <= 0.1 + 1e-12  # never farther from the fold line than it lay
        assert np.isclose(max(h for _, h in arc), 0.07)  # rise: 0.7 of half the travel, at the top
        np.testing.assert_allclose(arc[-1][0][:2], c[:2] + slack * (target - c)[:2], atol=1e-12)
        assert np.isclose(arc[-1][1], 0.0, atol=1e-12)
    # past the target (slack > 1), the last points overshoot across the fold line
    assert fold_arc(p, target, 0.7, 1.1, 8)[-1][0][1] < target[1]
