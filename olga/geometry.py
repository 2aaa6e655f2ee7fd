"""Small mesh maths: smooth vertex normals.

Conventions: ``vertices (n, 3) float32``, ``triangles (m, 3)`` integer, counter-clockwise seen
from outside; normals ``(n, 3) float32`` unit length (zero for vertices of no triangle).
"""

from __future__ import annotations

import numpy as np


def face_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area-weighted (unnormalised) face normals ``(m, 3) float32``."""
    v0 = vertices[triangles[:, 0]]
    return np.cross(vertices[triangles[:, 1]] - v0, vertices[triangles[:, 2]] - v0)


class NormalSolver:
    """Smooth vertex normals for a fixed triangle list, recomputed per frame.

    The vertex-to-corner incidence is fixed, so each call is three ``bincount`` passes over the
    triangle corners: no Python loop, no ``np.add.at``.
    """

    def __init__(self, triangles: np.ndarray, n_vertices: int):
        self.triangles = np.ascontiguousarray(triangles, dtype=np.int64)
        self.n = int(n_vertices)
        self._corners = self.triangles.reshape(-1)

    def normals(self, vertices: np.ndarray) -> np.ndarray:
        fn = face_normals(vertices, self.triangles)
        out = np.empty((self.n, 3), dtype=np.float32)
        for c in range(3):  # three components, not a loop over vertices
            out[:, c] = np.bincount(self._corners, weights=np.repeat(fn[:, c], 3), minlength=self.n)
        length = np.sqrt(np.einsum("ij,ij->i", out, out))
        length[length == 0] = 1.0
        out /= length[:, None]
        return out
