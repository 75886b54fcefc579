"""The shirt demonstrator's geometry (policies.scripted.shirt_fold.reflect)."""

import numpy as np

from policies.scripted.shirt_fold import reflect


def test_reflect_mirrors_in_the_line_and_keeps_height():
    a, b = np.array([0.0, 0.0, 0.1]), np.array([1.0, 1.0, 0.1])  # the line y = x
    p = np.array([1.0, 0.0, 0.3])
    np.testing.assert_allclose(reflect(p, a, b), [0.0, 1.0, 0.3], atol=1e-12)
    q = np.array([0.5, 0.5, 0.2])  # on the line: stays
    np.testing.assert_allclose(reflect(q, a, b), q, atol=1e-12)
    np.testing.assert_allclose(reflect(reflect(p, a, b), a, b), p, atol=1e-12)
