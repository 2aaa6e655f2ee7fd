"""Levels of detail for drawing: each part decimated by half-edge collapses (GL-free).

A level of detail (LOD) here is a *vertex subset*: every vertex it keeps is one of the mesh's
own vertices, at its own position, so at draw time the level's triangles index the same GPU
vertices as the full mesh (:class:`olga.render.scene.MeshLayout`): the deformation and the
normals stay those of the full mesh, exact, and only fewer triangles are drawn.

:func:`decimate` collapses half-edges ``u -> v`` (vertex ``u`` is removed, its triangles join
``v``) in rounds: every candidate gets the quadric error (Garland and Heckbert) of the faces
it replaces, summed over several poses of the character (deformation moves kept and removed
vertices differently), each vertex picks its cheapest valid collapse, and a set of collapses
no two of which lie within two edges of each other is applied at once (vectorised; no Python
loop over vertices).  A collapse is valid when it keeps the surface a manifold (the link
condition: ``u`` and ``v`` share exactly two neighbours), turns no triangle by more than 60
degrees in any pose, and keeps ``u`` and every removed vertex that ``u`` or a neighbour
stands for within the tolerance of the triangles around the kept vertex that stands for it
afterwards, in every pose (so every removed vertex stays within the tolerance of the level,
round after round).  Vertices on a boundary of their
part (a part's seam with another, the lips' and eyelids' edges, any edge not shared by exactly
two of the part's triangles) are never removed, so boundary edges never collapse.

:func:`surface_error` measures what the level costs: the distance of each removed vertex, in
each pose, from the nearest of the level's triangles found near it (an upper bound of its
distance to the level's surface); the renderer uses it (at most the tolerance).

:func:`level_of_detail` makes the :class:`Level` a renderer draws, from the character at rest
and in four extreme poses (:func:`poses`), cached on disk by the hash of that geometry.  The
renderer draws it when its error, projected at the nearest point of the character, is at most
:data:`MAX_ERROR_PX` pixels (docs/rendering.md, "Scale").

Units: those of the positions (millimetres); arrays ``positions (p, n, 3)`` float64 (``p``
poses), ``triangles (m, 3)`` int64.
"""

from __future__ import annotations

import hashlib
import io
import os
import time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from olga.errors import OlgaError
from olga.geometry import unique_edges, vertex_faces
from olga.maths import unit
from olga.render.camera import Camera
from olga.render.scene import BOX_CORNERS, MeshLayout

if TYPE_CHECKING:
    import scipy.sparse

#: how far (mm) a removed vertex may lie from the level's surface in any pose, when decimating
TOLERANCE = 0.12
#: the level is drawn while its error projects to at most this many pixels of the view
MAX_ERROR_PX = 0.5
#: ... and a level not drawn the frame before is taken only at this share of it (hysteresis)
RETURN_SHARE = 0.8
#: what the renderer's ``detail`` argument accepts
DETAILS = ("auto", "full")
#: bumped when the decimation changes, so that cached levels made before are not used
VERSION = 2

#: a collapse may turn a triangle's normal by at most this much (cosine of 60 degrees)
MIN_NORMAL_COS = 0.5
#: rounds of collapses at most (each round removes up to about a tenth of the vertices) ...
MAX_ROUNDS = 40
#: ... ending sooner when a round removes fewer than this share of the vertices
MIN_ROUND_SHARE = 0.002


def part_boundary(triangles: np.ndarray, n: int) -> np.ndarray:
    """``(n,) bool``: the vertices on an edge that is not shared by exactly two of
    ``triangles (m, 3)`` (the part's boundary, and any non-manifold edge)."""
    edges, counts = unique_edges(triangles)
    out = np.zeros(n, dtype=bool)
    odd = edges[counts != 2]
    out[odd.ravel()] = True
    return out


def _face_quadrics(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area-weighted plane quadrics ``(m, p, 10)`` of the triangles in each pose (the upper
    triangle of the symmetric 4 x 4 ``w q q^T``, ``q = (n, d)``)."""
    a, b, c = (positions[:, triangles[:, k]] for k in range(3))  # (p, m, 3)
    normal = np.cross(b - a, c - a)
    double_area = np.linalg.norm(normal, axis=-1)
    unit = normal / np.maximum(double_area, 1e-30)[..., None]
    d = -np.einsum("pmk,pmk->pm", unit, a)
    q = np.concatenate([unit, d[..., None]], axis=-1)  # (p, m, 4)
    w = 0.5 * double_area
    rows, cols = np.triu_indices(4)
    out = w[..., None] * q[..., rows] * q[..., cols]  # (p, m, 10)
    return np.ascontiguousarray(out.transpose(1, 0, 2))


def _quadric_cost(quadrics: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``x^T Q x`` summed over the poses: ``quadrics (k, p, 10)``, ``points (k, p, 3)`` ->
    ``(k,)``."""
    x = np.concatenate([points, np.ones(points.shape[:-1] + (1,))], axis=-1)
    rows, cols = np.triu_indices(4)
    factor = np.where(rows == cols, 1.0, 2.0)
    return np.einsum("kpj,kpj->k", quadrics * factor, x[..., rows] * x[..., cols])


def _neighbour_min(values: np.ndarray, adjacency: scipy.sparse.csr_matrix) -> np.ndarray:
    """``min(values[i], values of i's neighbours)`` for every vertex ``i``."""
    out = values.copy()
    indptr, indices = adjacency.indptr, adjacency.indices
    has = np.diff(indptr) > 0
    if len(indices):
        starts = indptr[:-1][has]
        out[has] = np.minimum(out[has], np.minimum.reduceat(values[indices], starts))
    return out


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products over the last axis (of length 3), by components: faster than
    ``np.cross`` on many short rows."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def _normals(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Unit face normals ``(p, m, 3)`` (zero for a triangle of no area)."""
    a, b, c = (positions[:, triangles[:, k]] for k in range(3))
    return unit(_cross(b - a, c - a))


def decimate(positions: np.ndarray, triangles: np.ndarray, tolerance: float,
             locked: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Half-edge collapses of ``triangles (m, 3)`` over vertices at ``positions (p, n, 3)``
    (the rest and other poses), cheapest first by the quadric error summed over the poses,
    while every removed vertex stays within ``tolerance`` of the triangles around the kept
    vertex that stands for it, in every pose (measured afterwards by :func:`surface_error`).

    Returns ``(triangles (m', 3) int64, origin (m',) int64, kept_by (n,) int64)``: the level's
    triangles, each of kept vertices and wound as the surface; the input triangle each one
    was (so its part); and for each vertex the kept vertex that replaced it (itself if kept).
    ``locked (n,) bool``: vertices never removed, besides the boundary (:func:`part_boundary`)."""

    positions = np.asarray(positions, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    n = positions.shape[1]
    fixed = part_boundary(tri, n)
    if locked is not None:
        fixed |= np.asarray(locked, dtype=bool)
    kept_by = np.arange(n)
    origin = np.arange(len(tri))
    if not len(tri):
        return tri, origin, kept_by
    m = len(tri)
    incidence = vertex_faces(tri, n, np.float64)
    p = positions.shape[0]
    quadrics = (incidence @ _face_quadrics(positions, tri).reshape(m, -1)).reshape(n, p, 10)
    area = (quadrics[..., 0] + quadrics[..., 4] + quadrics[..., 7]).sum(axis=1)  # sum of w
    state = _State(positions, fixed, quadrics, area, float(tolerance))
    for _ in range(MAX_ROUNDS):
        chosen = state.round(tri)
        if chosen is None:
            break
        u, v = chosen
        step = np.arange(n)
        step[u] = v
        tri = step[tri]
        keep = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 2] != tri[:, 0])
        tri, origin = tri[keep], origin[keep]
        kept_by = step[kept_by]
        state.owner = kept_by
        if len(u) < MIN_ROUND_SHARE * n:  # the tail: many rounds for little
            break
    return tri, origin, kept_by


class _State:
    """What :func:`decimate` carries from round to round: per vertex its quadrics ``(n, p,
    10)``, their area ``(n,)`` and the kept vertex that stands for it (``owner (n,)``), and
    the collapses found invalid (``refused``, keys ``u * n + v``)."""

    def __init__(self, positions: np.ndarray, fixed: np.ndarray, quadrics: np.ndarray,
                 area: np.ndarray, tolerance: float):
        self.positions, self.fixed, self.quadrics = positions, fixed, quadrics
        self.area, self.tolerance = area, tolerance
        self.owner = np.arange(positions.shape[1])
        self.refused = np.zeros(0, dtype=np.int64)

    def round(self, tri: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """The collapses ``(u, v)`` of one round of ``tri (m, 3)``, the quadrics and areas
        updated for them; None when none is left."""
        import scipy.sparse

        n = self.positions.shape[1]
        edges, counts = unique_edges(tri)
        fixed = self.fixed.copy()
        fixed[edges[counts != 2].ravel()] = True
        inner = edges[counts == 2]
        u = np.concatenate([inner[:, 0], inner[:, 1]])
        v = np.concatenate([inner[:, 1], inner[:, 0]])
        free = ~fixed[u] & ~np.isin(u * n + v, self.refused)
        u, v = u[free], v[free]
        if not len(u):
            return None
        cost = _quadric_cost(self.quadrics[u] + self.quadrics[v],
                             self.positions[:, v].transpose(1, 0, 2))
        cost /= np.maximum(self.area[u] + self.area[v], 1e-30)
        cheap = cost <= self.tolerance ** 2
        u, v, cost = u[cheap], v[cheap], cost[cheap]
        if not len(u):
            return None
        order = np.lexsort((cost, u))
        first = np.r_[True, u[order][1:] != u[order][:-1]]
        pick = order[first]
        u, v, cost = u[pick], v[pick], cost[pick]
        adjacency = scipy.sparse.csr_matrix(
            (np.ones(2 * len(edges), dtype=np.int32),
             (np.concatenate([edges[:, 0], edges[:, 1]]),
              np.concatenate([edges[:, 1], edges[:, 0]]))), shape=(n, n))
        winners = _independent(u, cost, adjacency, n)
        u, v = u[winners], v[winners]
        good = _collapse_error(u, v, adjacency, vertex_faces(tri, n, np.int32), tri,
                               self.positions) \
            <= self.tolerance
        good[good] = _owned_error(u[good], v[good], self.owner, adjacency, tri,
                                  self.positions) <= self.tolerance
        self.refused = np.union1d(self.refused, u[~good] * n + v[~good])
        u, v = u[good], v[good]
        self.quadrics[v] += self.quadrics[u]
        self.area[v] += self.area[u]
        return u, v


def _independent(u: np.ndarray, cost: np.ndarray, adjacency: scipy.sparse.csr_matrix,
                 n: int) -> np.ndarray:
    """``(k,) bool``: a maximal set of the vertices ``u`` (each with its collapse's
    ``cost``) no two of which lie within two edges of each other, each the cheapest of its
    two-ring among those left (Luby's rounds, vectorised)."""
    rank = np.full(n, np.inf)
    order = np.lexsort((u, cost))
    rank[u[order]] = np.arange(len(order), dtype=np.float64)
    active = np.isfinite(rank)
    chosen = np.zeros(n, dtype=bool)
    while active.any():
        r = np.where(active, rank, np.inf)
        winners = active & (r == _neighbour_min(_neighbour_min(r, adjacency), adjacency))
        chosen |= winners
        ring = _neighbour_min(np.where(winners, 0.0, 1.0), adjacency)
        active &= _neighbour_min(ring, adjacency) > 0.0
    return chosen[u]


def _collapse_error(u: np.ndarray, v: np.ndarray, adjacency: scipy.sparse.csr_matrix,
                    faces_of: scipy.sparse.csr_matrix, tri: np.ndarray,
                    positions: np.ndarray) -> np.ndarray:
    """``(k,)``: how far (the largest over the poses) vertex ``u`` lies from the triangles
    that replace its own when it collapses into ``v``; infinite where the collapse would
    break the manifold (``u`` and ``v`` must share exactly two neighbours) or turn a triangle
    by more than 60 degrees in some pose."""
    if not len(u):
        return np.zeros(0)
    common = np.asarray(adjacency[u].multiply(adjacency[v]).sum(axis=1)).ravel()
    rows = faces_of[u]
    which = np.repeat(np.arange(len(u)), np.diff(rows.indptr))
    old = tri[rows.indices]
    has_v = (old == v[which, None]).any(axis=1)
    which, old = which[~has_v], old[~has_v]
    new = old.copy()
    new[new == u[which, None]] = v[which]
    cos = _dot(_normals(positions, old), _normals(positions, new)).min(axis=0)
    turned = np.zeros(len(u), dtype=bool)
    turned[which[cos < MIN_NORMAL_COS]] = True
    d = _point_triangle_distance(positions[:, u[which]], positions[:, new[:, 0]],
                                 positions[:, new[:, 1]], positions[:, new[:, 2]]).max(axis=0)
    nearest = np.full(len(u), np.inf)
    np.minimum.at(nearest, which, d)
    return np.where((common == 2) & ~turned, nearest, np.inf)


def _owned_error(u: np.ndarray, v: np.ndarray, owner: np.ndarray,
                 adjacency: scipy.sparse.csr_matrix, tri: np.ndarray, positions: np.ndarray
                 ) -> np.ndarray:
    """``(k,)``: for each collapse ``u -> v`` (no two within two edges), the largest distance
    (over the poses) of a vertex it concerns from the triangles around the kept vertex that
    stands for it afterwards: ``u`` itself and every removed vertex that ``u`` or one of its
    neighbours stands for.  Kept below the tolerance, this keeps every removed vertex within
    it of the triangles around its ``owner``, round after round (the level's error is then
    at most the tolerance)."""

    n, k = len(owner), len(u)
    if not k:
        return np.zeros(0)
    region = np.full(n, -1, dtype=np.int64)
    ring = adjacency[u]
    region[ring.indices] = np.repeat(np.arange(k), np.diff(ring.indptr))
    region[u] = np.arange(k)
    step = np.arange(n)
    step[u] = v
    new = step[tri]
    new = new[(new[:, 0] != new[:, 1]) & (new[:, 1] != new[:, 2]) & (new[:, 2] != new[:, 0])]
    removed = np.flatnonzero(owner != np.arange(n))
    removed = removed[region[owner[removed]] >= 0]
    members = np.concatenate([u, removed])
    which = np.concatenate([np.arange(k), region[owner[removed]]])
    stands = np.concatenate([v, step[owner[removed]]])
    rows = vertex_faces(new, n, np.int32)[stands]
    pair = np.repeat(np.arange(len(members)), np.diff(rows.indptr))
    faces = new[rows.indices]
    d = _point_triangle_distance(positions[:, members[pair]], positions[:, faces[:, 0]],
                                 positions[:, faces[:, 1]], positions[:, faces[:, 2]])
    worst = np.zeros(len(members))
    for pose in d:  # the nearest triangle in each pose, the worst pose
        best = np.full(len(members), np.inf)
        np.minimum.at(best, pair, pose)
        worst = np.maximum(worst, best)
    out = np.zeros(k)
    np.maximum.at(out, which, worst)
    return out


def _point_triangle_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray
                             ) -> np.ndarray:
    """Distances ``(...,)`` from points ``p (..., 3)`` to triangles ``a, b, c (..., 3)``: to
    the plane where the point projects inside the triangle, else to the nearest edge."""
    ab, ac, ap = b - a, c - a, p - a
    n = _cross(ab, ac)
    nn = _dot(n, n)
    flat = nn <= 1e-24 * np.maximum(_dot(ab, ab) * _dot(ac, ac), 1e-300)  # no area: edges only
    nn = np.where(flat, 1.0, nn)
    gamma = _dot(_cross(ab, ap), n) / nn
    beta = _dot(_cross(ap, ac), n) / nn
    inside = (beta >= 0) & (gamma >= 0) & (beta + gamma <= 1) & ~flat
    plane = np.abs(_dot(ap, n)) / np.sqrt(nn)

    def segment(x: np.ndarray, d: np.ndarray) -> np.ndarray:
        t = np.clip(_dot(p - x, d) / np.maximum(_dot(d, d), 1e-30), 0.0, 1.0)
        r = p - x - t[..., None] * d
        return _dot(r, r)

    edge = np.sqrt(np.minimum(np.minimum(segment(a, ab), segment(b, c - b)), segment(a, ac)))
    return np.where(inside, plane, edge)


def surface_error(positions: np.ndarray, full: np.ndarray, triangles: np.ndarray,
                  kept_by: np.ndarray | None = None, near: int = 16) -> np.ndarray:
    """``(p,)``: in each pose of ``positions (p, n, 3)``, the largest distance of a vertex of
    the ``full (m, 3)`` triangles from the level's ``triangles``: for each removed vertex the
    nearest of the ``near`` level triangles whose centres lie nearest it at rest (a k-d tree)
    and, with ``kept_by`` (from :func:`decimate`), of the level's triangles around the kept
    vertices that replaced it and its neighbours.  An upper bound of the distance (equal to it
    unless the nearest triangle is among neither).  Kept vertices are at distance 0."""
    import scipy.sparse
    from scipy.spatial import cKDTree

    positions = np.asarray(positions, dtype=np.float64)
    full = np.asarray(full, dtype=np.int64).reshape(-1, 3)
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    n = positions.shape[1]
    removed = np.setdiff1d(np.unique(full), np.unique(triangles))
    if not len(removed):
        return np.zeros(positions.shape[0])
    if not len(triangles):
        return np.full(positions.shape[0], np.inf)
    rest = positions[0]
    k = min(int(near), len(triangles))
    _, nearest = cKDTree(rest[triangles].mean(axis=1)).query(rest[removed], k=k)
    which = np.repeat(np.arange(len(removed)), k)
    faces = np.asarray(nearest).reshape(-1)
    if kept_by is not None:
        edges, _ = unique_edges(full)
        ring = scipy.sparse.csr_matrix(
            (np.ones(2 * len(edges) + n, dtype=np.int32),
             (np.concatenate([edges[:, 0], edges[:, 1], np.arange(n)]),
              np.concatenate([edges[:, 1], edges[:, 0], np.arange(n)]))), shape=(n, n))
        kept = scipy.sparse.csr_matrix(
            (np.ones(n, dtype=np.int32), (np.arange(n), np.asarray(kept_by))), shape=(n, n))
        around = (ring[removed] @ kept @ vertex_faces(triangles, n, np.int32)).tocsr()
        which = np.concatenate([which, np.repeat(np.arange(len(removed)), np.diff(around.indptr))])
        faces = np.concatenate([faces, around.indices])
    corners = triangles[faces]
    out = np.zeros(positions.shape[0])
    for i, pose in enumerate(positions):
        d = _point_triangle_distance(pose[removed[which]], pose[corners[:, 0]],
                                     pose[corners[:, 1]], pose[corners[:, 2]])
        best = np.full(len(removed), np.inf)
        np.minimum.at(best, which, d)
        out[i] = best.max()
    return out


# ---------------------------------------------------------------------- levels for the renderer


@dataclass(frozen=True)
class Level:
    """A level of detail of a :class:`~olga.render.scene.MeshLayout`: ``triangles (m', 3)
    uint32`` in the layout's GPU vertex numbers, part after part in the layout's order
    (``counts (parts,) int64`` triangles each), and ``error``: the largest distance (mm) of a
    vertex of the full mesh from the level's surface measured over :func:`poses`."""

    triangles: np.ndarray
    counts: np.ndarray
    error: float
    tolerance: float

    def projected_error(self, camera: Camera, height: int, nearest: float) -> float:
        """The level's ``error`` in pixels of a view ``height`` pixels high whose nearest
        point of the character is ``nearest`` mm in front of the eye (infinite at or behind
        it)."""
        if nearest <= 1e-9:
            return float("inf")
        focal = height / (2.0 * np.tan(np.radians(camera.fov) / 2.0))
        return float(self.error * focal / nearest)


def nearest_depth(box: np.ndarray, view: np.ndarray) -> float:
    """How far in front of the eye (mm, along the view axis) the nearest point of ``box (2,
    3)`` (min and max corner) is, for the ``view (4, 4)`` matrix; 0 or less when the eye is
    level with the box or inside it."""
    corners = np.asarray(box, np.float64)[BOX_CORNERS, np.arange(3)]  # (8, 3)
    view = np.asarray(view, np.float64)
    return float((-(corners @ view[2, :3] + view[2, 3])).min())


def poses(character) -> np.ndarray:
    """``(p, n, 3) float64``: the character at rest and in four poses with every parameter at
    one of its extremes (all at the minimum, all at the maximum, and the two alternations),
    what the decimation keeps the surface within tolerance of.  Only the rest without
    parameters."""
    out = [np.asarray(character.rest_vertices, dtype=np.float64)]
    parameters = list(getattr(character, "parameters", ()) or ())
    if parameters and callable(getattr(character, "evaluate", None)):
        for j in range(4):
            values = {p.name: (p.max if (j >> (i % 2)) & 1 else p.min)
                      for i, p in enumerate(parameters)}
            out.append(np.asarray(character.evaluate(values), dtype=np.float64))
    return np.stack(out)


def check_detail(detail: str) -> str:
    """``detail`` if it is one of :data:`DETAILS`, else an OlgaError naming it."""
    if detail not in DETAILS:
        raise OlgaError(f"detail {detail!r}: expected one of {', '.join(DETAILS)}")
    return detail


def default_detail() -> str:
    """The renderer's detail when none is given: ``OLGA_DETAIL`` (``auto`` or ``full``) from
    the environment, else ``auto``; an OlgaError names a bad value."""
    value = os.environ.get("OLGA_DETAIL", "auto").strip() or "auto"
    if value not in DETAILS:
        raise OlgaError(f"OLGA_DETAIL={value!r}: expected one of {', '.join(DETAILS)}")
    return value


def cache_folder() -> Path:
    """Where levels are kept between runs: ``OLGA_CACHE_DIR/detail``, else
    ``XDG_CACHE_HOME/olga/detail``, else ``~/.cache/olga/detail``."""
    root = os.environ.get("OLGA_CACHE_DIR")
    if root:
        return Path(root) / "detail"
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "olga" / "detail"


class LevelMaker:
    """How one character's level of detail is got: the inputs made at once (its layout's
    triangles and the positions of :func:`poses`, cheap), then :meth:`cached` (the file of
    :func:`cache_folder` named by their hash, or None) or :meth:`make` (decimated, measured
    and written to the cache atomically: about 35 s for the dense Olga).  :meth:`make` uses
    only these arrays, so it may run on a thread of its own (the window draws every triangle
    meanwhile)."""

    def __init__(self, layout: MeshLayout, character, tolerance: float = TOLERANCE,
                 cache: bool = True):
        self.layout, self.tolerance, self.cache = layout, float(tolerance), cache
        self.positions = np.stack([layout.gather(p) for p in poses(character)])
        self.triangles = np.asarray(layout.triangles, dtype=np.int64)
        key = hashlib.sha256()
        for part in (np.int64(VERSION), np.float64(tolerance), self.triangles,
                     np.array([r.count for r in layout.parts]),
                     self.positions.astype(np.float32)):
            key.update(np.ascontiguousarray(part).tobytes())
        self.path = cache_folder() / f"{key.hexdigest()[:32]}.npz"

    def cached(self) -> Level | None:
        """The level in the cache, or None (no cache, no file, a file that cannot be read or
        does not fit this layout: made again)."""
        if not self.cache:
            return None
        level = _read_level(self.path)
        if level is None or len(level.counts) != len(self.layout.parts) \
                or int(level.counts.sum()) != len(level.triangles) \
                or (len(level.triangles) and int(level.triangles.max()) >= self.layout.n_gpu) \
                or not np.isfinite(level.error):
            return None
        return level

    def make(self, say: Callable[[str], None] | None = None) -> Level:
        """The level, decimated and measured now (and cached); ``say(line)``: told when it
        is ready, with its size, error and time."""
        t0 = time.perf_counter()
        level = _make_level(self.layout, self.positions, self.triangles, self.tolerance)
        if self.cache:
            _write_level(self.path, level)
        if say is not None:
            say(f"olga: level of detail ready: {len(level.triangles):,} of "
                f"{len(self.triangles):,} triangles, within {level.error:.3f} mm "
                f"({time.perf_counter() - t0:.1f} s)")
        return level

    def notice(self, meanwhile: str) -> str:
        """The one line said when a level is made (it takes a while, once)."""
        return (f"olga: making a level of detail of a {len(self.triangles):,}-triangle mesh, "
                f"once (cached in {self.path.parent}); {meanwhile}")


def level_of_detail(layout: MeshLayout, character, tolerance: float = TOLERANCE,
                    cache: bool = True) -> Level:
    """The :class:`Level` of ``layout`` (the character's :class:`~olga.render.scene.
    MeshLayout`): every part decimated on its own (the layout's parts share no vertex), the
    error measured over :func:`poses`.  With ``cache`` it is kept in :func:`cache_folder`
    under the hash of everything it is made from (the triangles, the positions in every
    pose, the tolerance, :data:`VERSION`), written atomically; a cached file that cannot be
    read is made again (:class:`LevelMaker`)."""
    maker = LevelMaker(layout, character, tolerance, cache)
    level = maker.cached()
    return level if level is not None else maker.make()


def _make_level(layout: MeshLayout, positions: np.ndarray, triangles: np.ndarray,
                tolerance: float) -> Level:
    new, origin, kept_by = decimate(positions, triangles, tolerance)
    firsts = np.array([r.first for r in layout.parts], dtype=np.int64)
    order = np.argsort(origin, kind="stable")  # part after part, as in the layout
    new, origin = new[order], origin[order]
    part = np.searchsorted(firsts, origin, side="right") - 1
    counts = np.bincount(part, minlength=len(layout.parts)).astype(np.int64)
    error = float(surface_error(positions, triangles, new, kept_by).max())
    return Level(np.ascontiguousarray(new.astype(np.uint32)), counts, error, float(tolerance))


def _read_level(path: Path) -> Level | None:
    try:
        with np.load(path) as f:
            return Level(f["triangles"].astype(np.uint32), f["counts"].astype(np.int64),
                         float(f["error"]), float(f["tolerance"]))
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile):
        return None


def _write_level(path: Path, level: Level) -> None:
    from olga.fileio import atomic_write

    buffer = io.BytesIO()
    np.savez(buffer, triangles=level.triangles, counts=level.counts, error=level.error,
             tolerance=level.tolerance)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, buffer.getvalue())
    except OSError:
        pass  # no cache where it cannot be written: the level is made again next time
