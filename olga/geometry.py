"""Small mesh maths: smooth vertex normals, edges, vertex-face incidence.

Conventions: ``vertices (n, 3) float32``, ``triangles (m, 3)`` integer, counter-clockwise seen
from outside; normals ``(n, 3) float32`` unit length (zero for vertices of no triangle).
"""

from __future__ import annotations

import numpy as np

from olga.maths import unit


def unique_edges(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The undirected edges ``(e, 2) int64`` (lower vertex first, sorted) of ``triangles (m,
    3)`` and how many triangles use each ``(e,) int64`` (2 inside a closed surface, 1 on a
    boundary)."""
    f = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    if not len(f):
        return np.zeros((0, 2), np.int64), np.zeros(0, np.int64)
    a = np.concatenate([f[:, 0], f[:, 1], f[:, 2]])
    b = np.concatenate([f[:, 1], f[:, 2], f[:, 0]])
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    span = int(hi.max()) + 1
    keys, counts = np.unique(lo * span + hi, return_counts=True)
    return np.stack([keys // span, keys % span], axis=1), counts.astype(np.int64)


def vertex_faces(triangles: np.ndarray, n: int, dtype=np.float32):
    """The incidence matrix ``(n, m)`` (scipy CSR, ones of ``dtype``): row ``i`` holds the
    triangles that use vertex ``i``."""
    import scipy.sparse

    f = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    m = len(f)
    return scipy.sparse.csr_matrix(
        (np.ones(3 * m, dtype=dtype), (f.reshape(-1), np.repeat(np.arange(m), 3))),
        shape=(int(n), m))


class NormalSolver:
    """Smooth vertex normals for a fixed triangle list, recomputed per frame.

    The work is laid out for numpy: vertices are transposed once to ``(3, n)`` so the corner
    gathers and the cross product run over long contiguous rows, and the face-to-vertex sum is
    one sparse matrix product (the incidence matrix is built once).

    Only what moved is recomputed: the solver keeps the last vertices, face normals and vertex
    normals (derived data, thrown away at will), and when fewer than ``partial_limit`` of the
    vertices changed since the last call (the face moves, the body does not) it recomputes the
    faces around the moved vertices and the normals of those faces' vertices; the result is
    the same as a full recompute.
    """

    #: above this share of moved vertices the full recompute is cheaper
    partial_limit = 0.4

    def __init__(self, triangles: np.ndarray, n_vertices: int):
        self.triangles = np.ascontiguousarray(triangles, dtype=np.int64)
        self.n = int(n_vertices)
        self._corners = [np.ascontiguousarray(self.triangles[:, c]) for c in range(3)]
        self._incidence = vertex_faces(self.triangles, self.n)
        self._last: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # v, faces (3, m), normals
        #: vertices recomputed by the last call (n for a full recompute), for measurements
        self.last_recomputed = 0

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
        homogeneous rows).  A new array each call."""
        v = np.array(vertices[:, :3], dtype=np.float32)  # a copy: kept to compare next time
        if self._last is not None:
            last_v, faces, last_normals = self._last
            ne = v != last_v
            row = ne[:, 0] | ne[:, 1]
            row |= ne[:, 2]
            moved = np.flatnonzero(row)
            if len(moved) == 0:
                self.last_recomputed = 0
                return last_normals.copy()
            if len(moved) < self.partial_limit * self.n:
                out = self._partial(v, moved, faces, last_normals)
                self._last = (v, faces, out.copy())
                return out
        faces = self.face_normals_t(v)  # (3, m): no transposed copy (1.2 of 7.3 ms, dense Olga)
        out = self._vertex_normals(self._incidence, faces)
        self.last_recomputed = self.n
        self._last = (v, faces, out.copy())
        return out

    @staticmethod
    def _vertex_normals(rows, faces_t: np.ndarray) -> np.ndarray:
        """Unit sums of the face normals ``faces_t (3, m)`` over the rows of an incidence
        matrix, ``(k, 3) float32``: one sparse product per coordinate (each row sums its
        faces in the order the product of the whole ``(m, 3)`` array did, so the same
        result)."""
        sums = [np.asarray(rows @ faces_t[c], dtype=np.float32) for c in range(3)]
        out = np.empty((len(sums[0]), 3), dtype=np.float32)
        for c in range(3):
            out[:, c] = sums[c]
        return unit(out, out=out)

    def _partial(self, v: np.ndarray, moved: np.ndarray, faces: np.ndarray,
                 last_normals: np.ndarray) -> np.ndarray:
        """Update ``faces (3, m)`` (transposed) in place around the ``moved`` vertex indices and return the
        vertex normals with those of the faces' vertices recomputed."""
        dirty, touched, rows, corners = self._region(moved)
        vt = np.ascontiguousarray(v.T)
        a, b, p0 = (np.take(vt, c, axis=1) for c in corners)
        a -= p0
        b -= p0
        faces[:, dirty] = np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                                    a[0] * b[1] - a[1] * b[0]])
        out = last_normals.copy()
        out[touched] = self._vertex_normals(rows, faces)
        self.last_recomputed = len(touched)
        return out

    def _region(self, moved: np.ndarray):
        """``(dirty faces, touched vertices, their rows of the incidence matrix)`` of a set of
        moved vertices; the same parameters move the same vertices frame after frame, so the
        last few regions are kept."""
        key = moved.tobytes()
        cache = self.__dict__.setdefault("_regions", {})
        region = cache.get(key)
        if region is None:
            mask = np.zeros(self.n, dtype=bool)
            mask[moved] = True
            dirty = np.flatnonzero(mask[self.triangles].any(axis=1))
            mask[self.triangles[dirty]] = True
            touched = np.flatnonzero(mask)
            tri = self.triangles[dirty]
            corners = [np.ascontiguousarray(tri[:, c]) for c in (1, 2, 0)]
            region = (dirty, touched, self._incidence[touched], corners)
            if len(cache) >= 8:
                cache.pop(next(iter(cache)))
            cache[key] = region
        return region
