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

    The work is laid out for numpy: vertices are transposed once to ``(3, n)`` so the corner
    gathers and the cross product run over long contiguous rows, and the face-to-vertex sum is
    one sparse matrix product (the incidence matrix is built once).
    """

    def __init__(self, triangles: np.ndarray, n_vertices: int):
        import scipy.sparse

        self.triangles = np.ascontiguousarray(triangles, dtype=np.int64)
        self.n = int(n_vertices)
        self._corners = [np.ascontiguousarray(self.triangles[:, c]) for c in range(3)]
        m = len(self.triangles)
        self._incidence = scipy.sparse.csr_matrix(
            (np.ones(3 * m, np.float32), (self.triangles.reshape(-1), np.repeat(np.arange(m), 3))),
            shape=(self.n, m),
        )

    def face_normals_t(self, vertices: np.ndarray) -> np.ndarray:
        """Area-weighted face normals, transposed: ``(3, m) float32``."""
        vt = np.ascontiguousarray(vertices[:, :3].T)
        p0, p1, p2 = (np.take(vt, c, axis=1) for c in self._corners)
        p1 -= p0
        p2 -= p0
        a, b = p1, p2
        return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                         a[0] * b[1] - a[1] * b[0]])

    def normals(self, vertices: np.ndarray) -> np.ndarray:
        """Unit vertex normals ``(n, 3) float32`` of ``vertices (n, 3)`` (or ``(n, 4)``
        homogeneous rows)."""
        faces = np.ascontiguousarray(self.face_normals_t(vertices).T)  # (m, 3)
        out = np.asarray(self._incidence @ faces, dtype=np.float32)
        length = np.sqrt(np.einsum("ij,ij->i", out, out))
        length[length == 0] = 1.0
        out /= length[:, None]
        return out
