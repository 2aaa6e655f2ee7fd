"""Mesh maths of the editor: picking, adjacency, brush falloffs, left/right mirroring.

Pure, vectorised functions; no Tk, no GL.  Conventions: millimetres, +Y up, the character looks
towards +Z, +X is its left.  ``vertices (n, 3) float32``, ``triangles (m, 3)`` integer,
selections ``(n,) bool`` masks, weights ``(n,) float32`` dense in [0, 1].
"""

from __future__ import annotations

import numpy as np

#: brush and point falloff profiles: weight at distance t = d / radius, t in [0, 1]
FALLOFFS = ("smooth", "linear", "constant", "sphere")


def falloff(t: np.ndarray, kind: str = "smooth") -> np.ndarray:
    """Profile ``f(t) (k,) float32`` for ``t = distance / radius``: 1 at the centre, 0 from
    ``t >= 1`` on.  ``smooth`` is 1 - smoothstep, ``sphere`` sqrt(1 - t^2)."""
    t = np.clip(np.asarray(t, dtype=np.float32), 0.0, 1.0)
    if kind == "smooth":
        f = 1.0 - t * t * (3.0 - 2.0 * t)
    elif kind == "linear":
        f = 1.0 - t
    elif kind == "constant":
        f = np.ones_like(t)
    elif kind == "sphere":
        f = np.sqrt(1.0 - t * t)
    else:
        raise ValueError(f"unknown falloff {kind!r}, expected one of {', '.join(FALLOFFS)}")
    return np.where(t < 1.0, f, 0.0).astype(np.float32)


def ray_hits(origin, direction, vertices: np.ndarray, triangles: np.ndarray):
    """Every crossing of the ray with the triangles (Moller-Trumbore, both sides).

    Returns ``(t (h,) float64, tri (h,) int64)``: distances along the unit ``direction`` and
    triangle rows, sorted nearest first."""
    o = np.asarray(origin, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    if tri.size == 0:
        return np.zeros(0), np.zeros(0, dtype=np.int64)
    v = np.asarray(vertices, dtype=np.float64)
    v0 = v[tri[:, 0]]
    e1 = v[tri[:, 1]] - v0
    e2 = v[tri[:, 2]] - v0
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    ok = np.abs(det) > 1e-12
    inv = np.zeros_like(det)
    inv[ok] = 1.0 / det[ok]
    s = o - v0
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    w = (q @ d) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    hit = ok & (u >= 0) & (w >= 0) & (u + w <= 1) & (t > 0)
    rows = np.nonzero(hit)[0]
    order = np.argsort(t[rows])
    return t[rows][order], rows[order]


def pick(origin, direction, vertices: np.ndarray, triangles: np.ndarray):
    """The nearest surface crossing: ``(point (3,), triangle row, nearest vertex)`` or None."""
    t, rows = ray_hits(origin, direction, vertices, triangles)
    if t.size == 0:
        return None
    point = np.asarray(origin, dtype=np.float64) + t[0] * np.asarray(direction, dtype=np.float64)
    corners = np.asarray(triangles[rows[0]], dtype=np.int64)
    dist = np.linalg.norm(np.asarray(vertices, dtype=np.float64)[corners] - point, axis=1)
    return point, int(rows[0]), int(corners[int(np.argmin(dist))])


def pick_inside(origin, direction, vertices: np.ndarray, triangles: np.ndarray):
    """The point half-way between where the ray enters and where it last leaves the mesh
    (a point *inside* a head, e.g. a jaw pivot clicked from the side), or None."""
    t, _ = ray_hits(origin, direction, vertices, triangles)
    if t.size == 0:
        return None
    mid = 0.5 * (t[0] + t[-1])
    return np.asarray(origin, dtype=np.float64) + mid * np.asarray(direction, dtype=np.float64)


def edges(triangles: np.ndarray) -> np.ndarray:
    """Unique undirected edges ``(e, 2) int64`` (smaller index first) of a triangle list."""
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    e.sort(axis=1)
    return np.unique(e, axis=0)


def surface_distance(vertices: np.ndarray, edge_list: np.ndarray, centre, seeds,
                     radius: float, allowed: np.ndarray | None = None) -> np.ndarray:
    """Distance over the surface from ``centre (3,)`` (a point on the mesh), along mesh edges,
    up to ``radius``: ``(n,) float64``, ``inf`` beyond it (and for vertices not ``allowed``).

    Dijkstra (``scipy.sparse.csgraph``) from a virtual source joined to the ``seeds`` (the
    corners of the triangle under the point, or its nearest vertex) by their straight-line
    distances.  Only vertices within ``radius`` in a straight line can be within it over the
    surface, so the graph is the mesh cut to that ball: a dab costs about what its ball holds.
    Edge paths overestimate the true geodesic a little (up to ~8 % across triangles)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    v = np.asarray(vertices, dtype=np.float64)
    c = np.asarray(centre, dtype=np.float64).reshape(3)
    n = len(v)
    straight = np.linalg.norm(v - c, axis=1)
    inside = straight <= radius
    if allowed is not None:
        inside &= allowed
    out = np.full(n, np.inf)
    seeds = np.asarray(seeds, dtype=np.int64).reshape(-1)
    seeds = seeds[inside[seeds]]
    if seeds.size == 0:
        return out
    sub = np.nonzero(inside)[0]
    local = np.full(n, -1, dtype=np.int64)
    local[sub] = np.arange(sub.size)
    a, b = edge_list[:, 0], edge_list[:, 1]
    keep = inside[a] & inside[b]
    a, b = a[keep], b[keep]
    length = np.linalg.norm(v[a] - v[b], axis=1)
    source = sub.size
    rows = np.concatenate([local[a], np.full(seeds.size, source)])
    cols = np.concatenate([local[b], local[seeds]])
    # explicit zeros would be missing edges: a seed at the centre is 1e-9 mm away
    data = np.concatenate([np.maximum(length, 1e-9), np.maximum(straight[seeds], 1e-9)])
    graph = coo_matrix((data, (rows, cols)), shape=(source + 1, source + 1)).tocsr()
    dist = dijkstra(graph, directed=False, indices=source, limit=radius)
    out[sub] = dist[:source]
    return out


def grow(mask: np.ndarray, edge_list: np.ndarray, steps: int = 1) -> np.ndarray:
    """The selection ``mask (n,) bool`` grown by ``steps`` rings of mesh neighbours."""
    out = np.asarray(mask, dtype=bool).copy()
    a, b = edge_list[:, 0], edge_list[:, 1]
    for _ in range(max(0, int(steps))):
        new = out.copy()
        new[b[out[a]]] = True
        new[a[out[b]]] = True
        out = new
    return out


def shrink(mask: np.ndarray, edge_list: np.ndarray, steps: int = 1) -> np.ndarray:
    """The selection shrunk by ``steps`` rings: a vertex stays if all its neighbours are in."""
    return ~grow(~np.asarray(mask, dtype=bool), edge_list, steps)


def smooth(weights: np.ndarray, edge_list: np.ndarray) -> np.ndarray:
    """The mean of each vertex's neighbours' weights ``(n,) float32`` (the vertex's own weight
    where it has none)."""
    w = np.asarray(weights, dtype=np.float64)
    n = len(w)
    a, b = edge_list[:, 0], edge_list[:, 1]
    total = np.bincount(a, weights=w[b], minlength=n) + np.bincount(b, weights=w[a], minlength=n)
    count = np.bincount(a, minlength=n) + np.bincount(b, minlength=n)
    out = w.copy()
    has = count > 0
    out[has] = total[has] / count[has]
    return out.astype(np.float32)


def in_rectangle(pixels: np.ndarray, x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    """Mask ``(k,) bool`` of pixel coordinates ``(k, 2)`` inside the rectangle (any corners)."""
    lx, hx = sorted((x0, x1))
    ly, hy = sorted((y0, y1))
    px, py = pixels[:, 0], pixels[:, 1]
    return (px >= lx) & (px <= hx) & (py >= ly) & (py <= hy)


def mirror_map(vertices: np.ndarray, tolerance: float | None = None) -> np.ndarray:
    """For every vertex the index of the vertex nearest to its mirror image (x -> -x),
    ``(n,) int64``; -1 where none lies within ``tolerance`` mm (default 1 % of the mesh size)."""
    from scipy.spatial import cKDTree

    v = np.asarray(vertices, dtype=np.float64)
    if tolerance is None:
        tolerance = 0.01 * float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)) or 1.0)
    mirrored = v * np.array([-1.0, 1.0, 1.0])
    dist, idx = cKDTree(v).query(mirrored, k=1)
    out = np.asarray(idx, dtype=np.int64)
    out[dist > tolerance] = -1
    return out


def mirror_point(p) -> tuple[float, float, float]:
    x, y, z = (float(c) for c in p)
    return (-x, y, z)


def mirror_axis(axis) -> tuple[float, float, float]:
    """A rotation axis under the reflection x -> -x (an axial vector: the angle is kept)."""
    x, y, z = (float(c) for c in axis)
    return (x, -y, -z)
