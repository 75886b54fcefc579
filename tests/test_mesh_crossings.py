"""Self-crossing counts of a triangle mesh (lfd_env.mesh_crossings)."""

import numpy as np
import pytest
import trimesh

from lfd_env.mesh_crossings import MeshCrossings


def _grid(n: int = 4) -> trimesh.Trimesh:
    xs = np.arange(n + 1, dtype=float)
    v = np.array([(x, y, 0.0) for x in xs for y in xs])
    f = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = i * (n + 1) + j, i * (n + 1) + j + 1, (i + 1) * (n + 1) + j, (i + 1) * (n + 1) + j + 1
            f += [(a, c, b), (b, c, d)]
    return trimesh.Trimesh(v, np.array(f), process=False)


def test_a_flat_or_smoothly_bent_sheet_does_not_cross_itself():
    m = _grid()
    mc = MeshCrossings(m.faces, m.edges_unique)
    v = np.asarray(m.vertices).copy()
    assert mc.count(v) == {"adjacent": 0, "far": 0}
    v[:, 2] = 0.3 * np.sin(v[:, 0])  # a smooth wave
    assert mc.count(v) == {"adjacent": 0, "far": 0}


def test_a_vertex_pushed_through_a_distant_layer_is_a_far_crossing():
    m = _grid()
    v = np.asarray(m.vertices).copy()
    mc = MeshCrossings(m.faces, m.edges_unique)
    # fold the sheet at x = 2 so that the x > 2 half lies 0.2 above the x < 2 half, then push one of
    # its inner vertices down through the lower layer
    top = v[:, 0] > 2
    v[top, 0] = 4 - v[top, 0]
    v[top, 2] = 0.2
    assert mc.count(v)["far"] == 0
    k = int(np.flatnonzero(top & np.isclose(v[:, 0], 1) & np.isclose(v[:, 1], 2))[0])
    v[k, 2] = -0.3
    assert mc.count(v)["far"] > 0


def test_a_crossing_next_to_a_shared_vertex_is_adjacent_and_one_between_strangers_far():
    v = np.array([(0, 0, 0), (1, 0, 0), (0, 1, 0),            # T1, flat
                  (0.2, 0.2, 0.5), (0.3, 0.2, -0.5),           # T2 = (2, 3, 4) shares vertex 2 with T1
                  (0.7, 0.1, 0.5), (0.6, 0.1, 0.5), (0.6, 0.15, -0.5)], dtype=float)  # T3 = (5, 6, 7): no shared vertex
    faces = np.array([(0, 1, 2), (2, 3, 4), (5, 6, 7)])
    edges = np.array([(0, 1), (1, 2), (0, 2), (2, 3), (3, 4), (2, 4), (5, 6), (6, 7), (5, 7)])
    mc = MeshCrossings(faces, edges)
    hit = mc.pairs(v)
    assert hit[4, 0] and hit[7, 0] and hit[8, 0] and hit.sum() == 3  # edges 3-4, 6-7 and 5-7 pierce T1
    assert mc.count(v) == {"adjacent": 1, "far": 2}
    v[[4, 7], 2] = 0.1  # T2 and T3 lifted above T1
    assert not mc.pairs(v).any()


def test_bad_topology_is_named():
    with pytest.raises(ValueError, match="faces must be"):
        MeshCrossings(np.zeros((3, 4), int), np.zeros((2, 2), int))
