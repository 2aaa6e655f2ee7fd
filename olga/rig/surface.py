"""Surface maths of the rigger: components, geodesic distances, a front height field, the cut
along the lip line.

Millimetres; +Y up, the face looks towards +Z, +X is the character's left.  ``vertices (n, 3)
float64``, ``faces (m, 3) int64``.  Nothing here knows about parameters.
"""

from __future__ import annotations

import numpy as np

from olga.geometry import unique_edges


def components(n: int, faces: np.ndarray) -> np.ndarray:
    """``(n,) int64`` connected-component label of every vertex (unused vertices get their own)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    e = unique_edges(faces)[0]
    g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    return connected_components(g, directed=False)[1].astype(np.int64)


class SurfaceGraph:
    """Mesh edges weighted by their length, plus *links* between vertices of different
    components closer than ``link`` mm (a lip part lying on the skin, a nose ball stuck on the
    face): geodesic distances run along the surface and cross such seams, never through the air
    across an open mouth.  ``allowed`` restricts the graph to some vertices."""

    def __init__(self, vertices, faces, link: float = 0.0, allowed=None):
        from scipy.sparse import csr_matrix
        from scipy.spatial import cKDTree

        v = np.asarray(vertices, np.float64)
        n = len(v)
        e = unique_edges(faces)[0]
        if link > 0:
            comp = components(n, faces)
            pairs = cKDTree(v).query_pairs(link, output_type="ndarray")
            if len(pairs):
                pairs = pairs[comp[pairs[:, 0]] != comp[pairs[:, 1]]]
                e = np.concatenate([e, np.sort(pairs, axis=1)])
        if allowed is not None:
            ok = np.zeros(n, bool)
            ok[np.asarray(allowed, np.int64)] = True
            e = e[ok[e[:, 0]] & ok[e[:, 1]]]
        length = np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1) + 1e-9
        self.n = n
        self.matrix = csr_matrix(
            (np.concatenate([length, length]),
             (np.concatenate([e[:, 0], e[:, 1]]), np.concatenate([e[:, 1], e[:, 0]]))),
            shape=(n, n))

    def distance(self, sources, limit: float = np.inf) -> np.ndarray:
        """``(n,)`` geodesic distance (mm) from the nearest of ``sources``; inf where it cannot
        be reached (or lies beyond ``limit``)."""
        from scipy.sparse.csgraph import dijkstra

        src = np.unique(np.asarray(sources, np.int64))
        if src.size == 0:
            return np.full(self.n, np.inf)
        return dijkstra(self.matrix, directed=False, indices=src, min_only=True, limit=limit)

    def path(self, a: int, b: int) -> list[int]:
        """The shortest edge path from vertex ``a`` to ``b`` (both included)."""
        from scipy.sparse.csgraph import dijkstra

        _, pred = dijkstra(self.matrix, directed=False, indices=int(a), return_predecessors=True)
        if pred[b] < 0 and a != b:
            raise ValueError(f"vertex {b} cannot be reached from vertex {a} along the surface")
        out = [int(b)]
        while out[-1] != a:
            out.append(int(pred[out[-1]]))
        return out[::-1]


class HeightField:
    """The front-most surface point along -Z of a mesh, for many queries: the triangles are
    prepared once.  ``front_only``: only triangles facing +Z (a surface seen from the front,
    not the inside of the back of a head seen through an open mouth)."""

    def __init__(self, vertices, faces, front_only: bool = False):
        v = np.asarray(vertices, np.float64)
        f = np.asarray(faces, np.int64).reshape(-1, 3)
        t = v[f]
        a, b, c = t[:, 0], t[:, 1], t[:, 2]
        det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
        ok = det > 1e-12 if front_only else np.abs(det) > 1e-12
        self.ids = np.flatnonzero(ok)
        t = t[self.ids]
        self.a, self.b, self.c, self.det = t[:, 0], t[:, 1], t[:, 2], det[self.ids]
        self.tmin, self.tmax = t[:, :, :2].min(axis=1), t[:, :, :2].max(axis=1)

    def __call__(self, xy, chunk: int = 96) -> tuple[np.ndarray, np.ndarray]:
        """``(z (k,), face (k,))`` at each ``xy (k, 2)``; NaN (face -1) where no triangle covers
        the point.  Points in spatially sorted chunks, each tested against the triangles whose
        box meets the chunk's box."""
        q = np.asarray(xy, np.float64).reshape(-1, 2)
        z_out = np.full(len(q), np.nan)
        f_out = np.full(len(q), -1, np.int64)
        if not len(q) or not len(self.ids):
            return z_out, f_out
        lo, hi = q.min(axis=0), q.max(axis=0)
        cells = max(int(np.sqrt(len(q) / chunk)), 1)
        cell = np.floor((q - lo) / np.maximum((hi - lo) / cells, 1e-12)).clip(0, cells - 1)
        order = np.lexsort((q[:, 1], cell[:, 1], cell[:, 0]))
        tmin, tmax = self.tmin, self.tmax
        for s in range(0, len(q), chunk):
            sel = order[s:s + chunk]
            p = q[sel]
            plo, phi = p.min(axis=0), p.max(axis=0)
            fi = np.flatnonzero((tmax[:, 0] >= plo[0]) & (tmin[:, 0] <= phi[0])
                                & (tmax[:, 1] >= plo[1]) & (tmin[:, 1] <= phi[1]))
            if not len(fi):
                continue
            A, B, C, D = self.a[fi], self.b[fi], self.c[fi], self.det[fi]
            px, py = p[:, None, 0], p[:, None, 1]
            l1 = ((B[:, 0] - px) * (C[:, 1] - py) - (C[:, 0] - px) * (B[:, 1] - py)) / D
            l2 = ((C[:, 0] - px) * (A[:, 1] - py) - (A[:, 0] - px) * (C[:, 1] - py)) / D
            l3 = 1.0 - l1 - l2
            inside = (l1 >= -1e-9) & (l2 >= -1e-9) & (l3 >= -1e-9)
            z = np.where(inside, l1 * A[:, 2] + l2 * B[:, 2] + l3 * C[:, 2], -np.inf)
            k = np.argmax(z, axis=1)
            best = z[np.arange(len(k)), k]
            hit = np.isfinite(best)
            z_out[sel[hit]] = best[hit]
            f_out[sel[hit]] = self.ids[fi[k[hit]]]
        return z_out, f_out


def height_field(vertices, faces, xy, front_only: bool = False):
    """:class:`HeightField` of ``(vertices, faces)`` queried once at ``xy``."""
    return HeightField(vertices, faces, front_only)(xy)


def cut(vertices, faces, path: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cut the surface along the vertex ``path`` (an open chain of edges): every interior vertex
    of the path is duplicated and the faces on its lower side (-Y) take the copy.  The ends (the
    mouth corners) stay shared.  Returns ``(vertices, faces, copies)``: ``copies[k]`` is the new
    vertex of ``path[k + 1]`` (the lower lip's copy of that lip-line vertex)."""
    v = np.asarray(vertices, np.float64)
    faces = np.asarray(faces, np.int64)
    f = faces.copy()
    centroids = v[f].mean(axis=1)
    interior = path[1:-1]
    on_path = {p: k for k, p in enumerate(path)}
    copies = np.arange(len(v), len(v) + len(interior))
    new_of = dict(zip(interior, copies.tolist(), strict=True))
    # faces around each interior vertex, split into two fans by the path edges at it
    incident: dict[int, list[int]] = {p: [] for p in interior}
    for face in np.flatnonzero(np.isin(f, interior).any(axis=1)).tolist():
        for p in f[face]:
            if int(p) in incident:
                incident[int(p)].append(face)
    for k, p in enumerate(interior, start=1):
        fans = _split_fan(faces, incident[p], p, {path[k - 1], path[k + 1]})
        if len(fans) < 2:
            raise ValueError(f"the lip line does not split the surface at vertex {p} "
                             "(a boundary or a non-manifold vertex on the line)")
        centroid_y = [float(np.mean(centroids[fan, 1])) for fan in fans]
        lower = fans[int(np.argmin(centroid_y))]
        for fi in lower:
            f[fi][f[fi] == p] = new_of[p]
    del on_path
    return np.concatenate([v, v[interior]]), f, copies


def _split_fan(f, around: list[int], p: int, barrier: set[int]) -> list[list[int]]:
    """The faces ``around`` vertex ``p`` grouped into fans that meet across an edge (p, q) with q
    not in ``barrier``."""
    by_edge: dict[int, list[int]] = {}
    for fi in around:
        for q in f[fi]:
            q = int(q)
            if q != p and q not in barrier:
                by_edge.setdefault(q, []).append(fi)
    parent = {fi: fi for fi in around}

    def root(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for group in by_edge.values():
        for a in group[1:]:
            parent[root(a)] = root(group[0])
    fans: dict[int, list[int]] = {}
    for fi in around:
        fans.setdefault(root(fi), []).append(fi)
    return list(fans.values())


def signed_depth(vertices, faces, points) -> np.ndarray:
    """How far (mm) each point lies in front of the front surface along +Z (negative: behind
    it, i.e. inside a head looking along +Z); NaN where no surface is in front of or behind it."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    z, _ = height_field(vertices, faces, p[:, :2], front_only=True)
    return p[:, 2] - z
