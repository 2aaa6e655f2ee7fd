"""A character with a denser mesh: midpoint subdivision that keeps the rig.

``subdivided(character, times)`` splits every triangle into four at its edge midpoints
(``times`` rounds: about 4× the vertices each) and carries everything the file holds over to
the new mesh, so the result is a character of its own, saved like any other:

- the vertices keep their numbers; the midpoints are appended, so landmarks, control points
  (pivot, prototype, target) and joints stay as they are;
- each triangle's four children lie in its place, so every part owns a contiguous slice still;
- a midpoint belongs to a deformator's influence when either end of its edge does, with the
  mean of the two weights (an end outside the influence counts 0); morph offsets are
  interpolated so the midpoint moves by the mean of its ends' displacements;
- vertex colours are the mean of the two ends.

Midpoints lie on the smooth surface the vertex normals describe (or, with ``smooth=False``, on
the flat triangles), so the result looks the same and deforms the same, to within the
curvature of a weight gradient across one edge.  It is what a scale test needs (``characters/build_olga_dense.py`` makes a 100k-vertex
Olga for the renderer and exporter benchmarks) and what a coarse imported mesh needs before
its deformators are painted finely.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from olga.character import Character
from olga.deform import Deformator

#: refuse to make more vertices than this (a character must stay loadable and drawable)
MAX_VERTICES = 4_000_000


def midpoint_split(vertices: np.ndarray, triangles: np.ndarray, split: np.ndarray | None = None,
                   normals: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One midpoint subdivision of the triangles where ``split`` (``(m,) bool``, default all).

    Returns ``(vertices (n + e, 3), triangles, edges (e, 2))``: the old vertices first, then one
    midpoint per distinct edge of a split triangle (``edges[k]`` are the ends of midpoint
    ``n + k``).  The triangles keep their order: a split one is replaced by its four children
    (the three corners, then the middle one, wound as their parent), the others stay.  A
    triangle that is not split must not share an edge with one that is (it would leave a
    crack): ValueError.

    With ``normals`` (unit vertex normals, ``(n, 3)``) a midpoint lies on the smooth curve
    between its ends instead of on the flat edge: the cubic Hermite curve whose tangents are
    the edge projected into each end's tangent plane, at its middle ``(a + b) / 2 + (t_a -
    t_b) / 8`` (as curved PN triangles place their edge points).  Flat regions stay flat, a
    sphere's midpoints land near the sphere, and the shading of the finer mesh matches the
    smooth normals the coarse one was drawn with."""
    v = np.asarray(vertices)
    f = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    n, m = len(v), len(f)
    split = np.ones(m, dtype=bool) if split is None else np.asarray(split, dtype=bool)
    fs = f[split]
    ms = len(fs)
    e = np.concatenate([fs[:, [0, 1]], fs[:, [1, 2]], fs[:, [2, 0]]])
    e.sort(axis=1)
    edges, inv = np.unique(e, axis=0, return_inverse=True)
    if not split.all() and len(edges):
        kept = f[~split]
        ke = np.concatenate([kept[:, [0, 1]], kept[:, [1, 2]], kept[:, [2, 0]]])
        ke.sort(axis=1)
        shared = np.intersect1d(ke[:, 0] * n + ke[:, 1], edges[:, 0] * n + edges[:, 1])
        if shared.size:
            a, b = divmod(int(shared[0]), n)
            raise ValueError(f"subdivision: the edge of vertices {a}-{b} lies on a split and "
                             f"an unsplit triangle (split whole connected parts)")
    mid = n + np.asarray(inv).reshape(3, ms).T  # midpoints of the edges 01, 12, 20
    a64, b64 = v[edges[:, 0]].astype(np.float64), v[edges[:, 1]].astype(np.float64)
    middle = 0.5 * (a64 + b64)
    if normals is not None:
        na, nb = normals[edges[:, 0]].astype(np.float64), normals[edges[:, 1]].astype(np.float64)
        d = b64 - a64
        ta = d - np.einsum("ij,ij->i", d, na)[:, None] * na
        tb = d - np.einsum("ij,ij->i", d, nb)[:, None] * nb
        middle += (ta - tb) / 8.0
    new_v = np.vstack([v, middle]).astype(v.dtype)
    a, b, c = fs[:, 0], fs[:, 1], fs[:, 2]
    ab, bc, ca = mid[:, 0], mid[:, 1], mid[:, 2]
    children = np.stack([np.stack([a, ab, ca], 1), np.stack([ab, b, bc], 1),
                         np.stack([ca, bc, c], 1), np.stack([ab, bc, ca], 1)], axis=1)
    rows = np.where(split, 4, 1)
    out = np.empty((int(rows.sum()), 3), dtype=np.int64)
    start = np.cumsum(rows) - rows
    out[start[~split]] = f[~split]
    at = start[split][:, None] + np.arange(4)
    out[at.reshape(-1)] = children.reshape(-1, 3)
    return new_v, out, edges


def _welded(vertices: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """The normals averaged over vertices at the same position: along a seam (a part's
    vertices doubled where its triangles meet) both sides then put the midpoints of the seam's
    edges at the same place, and the finer mesh has no crack."""
    _, group = np.unique(vertices, axis=0, return_inverse=True)
    group = np.asarray(group).reshape(-1)
    total = np.zeros((group.max() + 1, 3), dtype=np.float64)
    np.add.at(total, group, normals)
    length = np.linalg.norm(total, axis=1, keepdims=True)
    return np.where(length > 1e-12, total / np.maximum(length, 1e-12), 0.0)[group]


def _spread(d: Deformator, n: int, edges: np.ndarray) -> Deformator:
    """``d`` on the subdivided mesh (``n`` old vertices, midpoints of ``edges`` after them)."""
    w = np.zeros(n, dtype=np.float64)
    w[d.indices] = d.weights
    wm = 0.5 * (w[edges[:, 0]] + w[edges[:, 1]])
    touched = np.flatnonzero(wm > 0.0)
    offsets = None
    if d.offsets is not None:
        # the midpoint's displacement w o is the mean of its ends' (w_a o_a + w_b o_b) / 2
        o = np.zeros((n, 3), dtype=np.float64)
        o[d.indices] = d.offsets
        a, b = edges[touched, 0], edges[touched, 1]
        moved = 0.5 * (w[a, None] * o[a] + w[b, None] * o[b]) / wm[touched, None]
        offsets = np.vstack([d.offsets, moved])
    return dataclasses.replace(d, indices=np.concatenate([d.indices, n + touched]),
                               weights=np.concatenate([d.weights, wm[touched]]),
                               offsets=offsets)


def subdivided(character: Character, times: int = 1, name: str | None = None,
               parts: list[str] | None = None, smooth: bool = True) -> Character:
    """``character`` with its mesh subdivided ``times`` times (see the module docstring);
    ``parts``: only these parts (by name; each must share no edge with a part left out);
    ``smooth``: midpoints on the smooth surface the normals describe (see
    :func:`midpoint_split`), else on the flat edges."""
    times = int(times)
    if times < 0:
        raise ValueError(f"subdivision rounds: {times} is negative")
    names = {p.name for p in character.parts}
    unknown = sorted(set(parts or ()) - names)
    if unknown:
        raise ValueError(f"subdivision: no part {', '.join(unknown)} in {character.name}")
    chosen = names if parts is None else set(parts)
    share = sum(p.count for p in character.parts if p.name in chosen) / max(len(character.triangles), 1)
    estimate = character.n_vertices * (1 + share * (4 ** times - 1))
    if estimate > MAX_VERTICES:
        raise ValueError(f"subdivision rounds: {times} would make about {estimate:,.0f} "
                         f"vertices (at most {MAX_VERTICES:,})")
    v, f = character.rest_vertices, character.triangles
    parameters = character.parameters
    colors = character.vertex_colors
    layout = list(character.parts)
    for _ in range(times):
        n = len(v)
        split = np.zeros(len(f), dtype=bool)
        for p in layout:
            if p.name in chosen:
                split[p.first:p.first + p.count] = True
        normals = None
        if smooth:
            from olga.geometry import NormalSolver

            normals = _welded(v, NormalSolver(f, n).normals(v))
        v, f, edges = midpoint_split(v, f, split, normals)
        if colors is not None:
            colors = np.vstack([colors, 0.5 * (colors[edges[:, 0]] + colors[edges[:, 1]])])
        parameters = [dataclasses.replace(q, deformators=[_spread(d, n, edges)
                                                          for d in q.deformators])
                      for q in parameters]
        rows = np.where(split, 4, 1)
        start = np.concatenate([[0], np.cumsum(rows)])  # old triangle -> its first new row
        layout = [dataclasses.replace(p, first=int(start[p.first]),
                                      count=int(start[p.first + p.count] - start[p.first]))
                  for p in layout]
    metadata = dict(character.metadata)
    if times:
        metadata["subdivided"] = {"from": character.name, "times": times,
                                  "parts": sorted(chosen), "vertices_before": character.n_vertices}
    return Character(name or character.name, v, f.astype(np.uint32), layout, parameters,
                     character.landmarks, character.joints, colors, metadata)


def at_least(character: Character, vertices: int) -> tuple[Character, str]:
    """``character`` subdivided to at least ``vertices`` vertices, not many more: whole rounds
    while the next one stays under the goal, then one more round over its biggest parts (by
    triangles) until the goal is reached.  Parts must not share vertices with each other (true
    of the characters built here and of most imported meshes; else ValueError).  Returns the
    character and how it was made, in words."""
    vertices = int(vertices)
    if not 0 < vertices <= MAX_VERTICES:
        raise ValueError(f"vertices: {vertices} is not in 1 .. {MAX_VERTICES:,}")
    times = 0
    while character.n_vertices * 4 ** (times + 1) <= vertices:
        times += 1
    dense = subdivided(character, times)
    by_size = [p.name for p in sorted(dense.parts, key=lambda p: -p.count)]
    count = {p.name: p.count for p in dense.parts}
    chosen: list[str] = []
    # a closed mesh has 1.5 edges (new vertices) per triangle
    while dense.n_vertices + 1.5 * sum(count[n] for n in chosen) < vertices \
            and len(chosen) < len(by_size):
        chosen.append(by_size[len(chosen)])
    finer = subdivided(dense, 1, parts=chosen) if chosen else dense
    while finer.n_vertices < vertices and len(chosen) < len(by_size):
        chosen.append(by_size[len(chosen)])
        finer = subdivided(dense, 1, parts=chosen)
    how = f"{character.n_vertices} vertices subdivided {times} whole round(s)"
    if chosen:
        how += f", then its {len(chosen)} biggest parts once more"
    return finer, how
