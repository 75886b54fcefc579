"""Where a triangle mesh passes through itself: its edges that cross its triangles.

A cloth that passes through itself has an edge of one layer piercing a triangle of another.
:func:`crossings` counts such (edge, triangle) pairs, split by how near they are in the mesh:

- ``adjacent``: the triangle shares a vertex with a triangle of the edge. MuJoCo's flex
  self-collision never tests such element pairs (they touch by construction), so a fan of
  triangles round one vertex can fold through itself where the cloth is crumpled sharply;
- ``far``: the others, two layers crossing (what ``selfcollide`` should prevent).

Pure numpy (Moller-Trumbore segment-triangle tests over all pairs); a few hundred edges and
triangles take about a millisecond.
"""

from __future__ import annotations

import numpy as np


class MeshCrossings:
    """Counts crossings of one mesh's topology (its faces and edges fixed) for any vertex positions.

    Args:
        faces: ``(F, 3)`` vertex indices of the triangles.
        edges: ``(E, 2)`` vertex indices of the unique edges.
    """

    def __init__(self, faces: np.ndarray, edges: np.ndarray) -> None:
        self.faces = np.asarray(faces, dtype=np.intp)
        self.edges = np.asarray(edges, dtype=np.intp)
        if self.faces.ndim != 2 or self.faces.shape[1] != 3 or self.edges.ndim != 2 or self.edges.shape[1] != 2:
            raise ValueError(f"faces must be (F, 3) and edges (E, 2), got {self.faces.shape} and {self.edges.shape}")
        in_face = self.faces[None, :, :, None] == self.edges[:, None, None, :]  # (E, F, 3, 2)
        self._shares = in_face.any(axis=(2, 3))  # the triangle holds a vertex of the edge
        own = in_face.any(axis=2).all(axis=2)  # (E, F): triangles the edge belongs to
        n = int(max(self.faces.max(), self.edges.max())) + 1
        face_verts = np.zeros((len(self.faces), n), dtype=bool)
        face_verts[np.arange(len(self.faces))[:, None], self.faces] = True
        ring = (own.astype(np.int32) @ face_verts.astype(np.int32)) > 0  # (E, n): vertices of the edge's triangles
        self._adjacent = (ring.astype(np.int32) @ face_verts.T.astype(np.int32)) > 0  # (E, F)

    def pairs(self, vertices: np.ndarray) -> np.ndarray:
        """``(E, F)`` bool: edge ``e`` crosses triangle ``f`` (pairs sharing a vertex excluded)."""
        v = np.asarray(vertices, dtype=float)
        a, b, c = (v[self.faces[:, k]][None] for k in range(3))
        p0, p1 = v[self.edges[:, 0]][:, None], v[self.edges[:, 1]][:, None]
        d = np.broadcast_to(p1 - p0, (len(self.edges), len(self.faces), 3))
        e1, e2 = np.broadcast_to(b - a, d.shape), np.broadcast_to(c - a, d.shape)
        h = np.cross(d, e2)
        det = np.einsum("efk,efk->ef", e1, h)
        ok = np.abs(det) > 1e-15
        inv = np.divide(1.0, det, out=np.zeros_like(det), where=ok)
        s = p0 - a
        u = np.einsum("efk,efk->ef", s, h) * inv
        q = np.cross(s, e1)
        w = np.einsum("efk,efk->ef", d, q) * inv
        t = np.einsum("efk,efk->ef", e2, q) * inv
        return ok & (u >= 0) & (w >= 0) & (u + w <= 1) & (t >= 0) & (t <= 1) & ~self._shares

    def count(self, vertices: np.ndarray) -> dict[str, int]:
        """``{"adjacent": ..., "far": ...}`` crossing pairs at these vertex positions (see the module)."""
        hit = self.pairs(vertices)
        far = int((hit & ~self._adjacent).sum())
        return {"adjacent": int(hit.sum()) - far, "far": far}
