"""GL-free arrays the renderer uploads: draw ranges, colours, markers; image helpers.

Nothing here imports OpenGL.  Colours are linear RGBA floats in [0, 1] (glTF
``baseColorFactor``); images are ``(h, w, 3) uint8`` sRGB, top row first.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import cast

import numpy as np

from olga.errors import OlgaError

#: which of a box's (min, max) corners each of its 8 corners takes, per axis (the renderer's
#: view test of the parts and clusters, the level of detail's nearest point)
BOX_CORNERS = np.array([[i >> 2 & 1, i >> 1 & 1, i & 1] for i in range(8)])


@dataclass(frozen=True)
class DrawRange:
    """One part as the renderer draws it: ``count`` triangles from triangle ``first``."""

    name: str
    first: int
    count: int
    color: tuple[float, float, float, float]
    two_sided: bool
    roughness: float
    outline: bool


SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "software", "swiftshader")


def animation_samples(gl_renderer: str) -> int:
    """Multisampling for animation frames on the GL renderer named ``gl_renderer``: 4 on
    hardware, none on software rasterisers (llvmpipe), where 4x costs about as much as the
    rest of the frame.  Still frames and exported images always use 4x."""
    name = gl_renderer.lower()
    return 0 if any(s in name for s in SOFTWARE_RENDERERS) else 4


def draw_ranges(character) -> list[DrawRange]:
    """The parts of ``character`` as draw ranges, checked against its triangle count.

    Two-sided parts (lips, inside of the mouth) get no outline: an inverted hull of an open
    surface would draw a dark rim inside the mouth.
    """
    m = len(character.triangles)
    out = []
    for part in character.parts:
        first, count = int(part.first), int(part.count)
        if first < 0 or count < 0 or first + count > m:
            raise OlgaError(
                f"part {part.name!r} of the character covers triangles {first}..{first + count - 1}"
                f" but the mesh has {m} triangles"
            )
        rgba = tuple(float(c) for c in part.color)
        color = cast(tuple[float, float, float, float], rgba if len(rgba) != 3 else (*rgba, 1.0))
        two_sided = bool(getattr(part, "two_sided", False))
        out.append(
            DrawRange(
                name=part.name, first=first, count=count, color=color, two_sided=two_sided,
                roughness=float(getattr(part, "roughness", 0.6)), outline=not two_sided,
            )
        )
    if not out and m:  # a mesh without parts is drawn as one grey part
        out.append(DrawRange("mesh", 0, m, (0.7, 0.7, 0.7, 1.0), False, 0.6, True))
    return out


def specular_shape(roughness: float) -> tuple[float, float, float]:
    """The highlight of a part: ``(strength, edge0, edge1)`` of a smoothstep on N.H; glossy
    parts (small roughness) get a small, bright, crisp highlight; parts of roughness >= 0.5
    none (a faint wide highlight reads as a stain on matte skin)."""
    gloss = 1.0 - min(max(float(roughness), 0.0), 1.0)
    t = min(max((gloss - 0.5) / 0.4, 0.0), 1.0)
    strength = 0.45 * t * t * (3.0 - 2.0 * t)
    start = 0.93 + 0.06 * gloss
    return strength, start, start + 0.006 + 0.02 * (1.0 - gloss)


@dataclass
class MeshLayout:
    """How the character's mesh is laid out in GPU buffers, built once.

    Materials are baked into per-vertex attributes, so that a whole group of parts is one draw
    call: triangles are reordered, one-sided parts first (they get the outline), then two-sided
    ones; ``parts`` give each part's new triangle range.  A GPU vertex is the character's
    vertex of the same index, unless some vertex is shared by two parts: then every part gets
    its own copies and ``remap (n_gpu,) int64`` names the character vertex of each GPU vertex.
    """

    n_gpu: int
    remap: np.ndarray | None
    triangles: np.ndarray  # (m, 3) uint32, GPU vertex numbers, grouped as described
    colors: np.ndarray  # (n_gpu, 4) float32 linear: part colour x vertex colour
    materials: np.ndarray  # (n_gpu, 4) float32: highlight strength, edge0, edge1, 0
    parts: list[DrawRange]  # first/count in the reordered triangles
    n_one_sided: int  # triangles of the one-sided group (the first ones)
    #: (k, 2) int64 ``first, count`` triangles of each cluster (:func:`clustered_layout`);
    #: from :func:`mesh_layout` one per part with triangles
    clusters: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    #: (k,) int64: the part of each cluster (its index in ``parts``)
    cluster_parts: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))

    def gather(self, per_vertex: np.ndarray) -> np.ndarray:
        """A per-character-vertex array ``(n, k)`` as per-GPU-vertex ``(n_gpu, k)``."""
        # np.take: a tenth of the time of ``per_vertex[self.remap]`` on (n, 3) rows (numpy 2.4)
        return per_vertex if self.remap is None else np.take(per_vertex, self.remap, axis=0)


def mesh_layout(character) -> MeshLayout:
    """The :class:`MeshLayout` of ``character`` (see there)."""
    ranges = draw_ranges(character)
    triangles = np.asarray(character.triangles, dtype=np.int64).reshape(-1, 3)
    n = len(character.rest_vertices)
    used = [np.unique(triangles[r.first:r.first + r.count]) for r in ranges]
    all_used = np.concatenate(used) if used else np.zeros(0, dtype=np.int64)
    shared = len(np.unique(all_used)) < len(all_used)
    base_colors = vertex_color_array(character)
    order = [i for i, r in enumerate(ranges) if not r.two_sided]
    order += [i for i, r in enumerate(ranges) if r.two_sided]
    if shared:
        remap = all_used
        starts = np.cumsum([0] + [len(u) for u in used])
        n_gpu = len(remap)
        colors = base_colors[remap].copy()
    else:
        remap = None
        n_gpu = n
        colors = base_colors.copy()
    materials = np.zeros((n_gpu, 4), dtype=np.float32)
    out_triangles, out_parts, first = [], [], 0
    for i in order:
        r = ranges[i]
        tri = triangles[r.first:r.first + r.count]
        if shared:
            gpu_ids = starts[i] + np.arange(len(used[i]))
            tri = starts[i] + np.searchsorted(used[i], tri)
        else:
            gpu_ids = used[i]
        colors[gpu_ids] *= np.asarray(r.color, dtype=np.float32)
        materials[gpu_ids, :3] = specular_shape(r.roughness)
        out_triangles.append(tri)
        out_parts.append(DrawRange(r.name, first, r.count, r.color, r.two_sided, r.roughness,
                                   r.outline))
        first += r.count
    tris = (np.concatenate(out_triangles) if out_triangles else np.zeros((0, 3))).astype(np.uint32)
    return MeshLayout(n_gpu, remap, np.ascontiguousarray(tris), np.ascontiguousarray(colors),
                      materials, out_parts, _one_sided(out_parts), *_part_clusters(out_parts))


def _one_sided(parts: list[DrawRange]) -> int:
    """Triangles of the one-sided parts (which come first in a layout)."""
    return sum(r.count for r in parts if not r.two_sided)


def _part_clusters(parts: list[DrawRange]) -> tuple[np.ndarray, np.ndarray]:
    """One cluster per part with triangles: ``(clusters (k, 2), cluster_parts (k,))`` of a
    :class:`MeshLayout`."""
    whole = [i for i, r in enumerate(parts) if r.count]
    return (np.array([[parts[i].first, parts[i].count] for i in whole],
                     dtype=np.int64).reshape(-1, 2), np.array(whole, dtype=np.int64))


def vertex_cache_order(triangles: np.ndarray, spans) -> np.ndarray:
    """The index buffer to upload: ``triangles (m, 3)`` with the triangles of each span
    ``(first, count)`` (a part, or a cluster of :func:`clustered_layout`) reordered by their
    lowest vertex number (stable), so that each stretch of it uses a compact window of
    vertices; every span keeps its range.

    Mesa's draw module (llvmpipe, softpipe) shades vertices on the calling thread and caches
    them in a small table keyed by vertex number; in the order the meshes are built, Olga's
    vertices were shaded 1.7 times per pass, in this order 1.1 times (28,000 vertex shader runs
    a frame instead of 44,000; 0.1-0.6 ms of an 800 x 600 frame on llvmpipe, interleaved runs).
    The picture is the same, pixel for pixel: the mesh is opaque and depth-tested.
    """
    out = np.array(triangles, copy=True)
    for first, count in spans:
        part = out[first:first + count]
        part[:] = part[np.argsort(part.min(axis=1), kind="stable")]
    return out


def _morton(cells: np.ndarray) -> np.ndarray:
    """Z-order codes ``(k,) uint64`` of integer cells ``(k, 3)`` in [0, 1024)."""
    code = np.zeros(len(cells), dtype=np.uint64)
    c = cells.astype(np.uint64)
    for bit in range(10):
        for axis in range(3):
            code |= ((c[:, axis] >> np.uint64(bit)) & np.uint64(1)) << np.uint64(3 * bit + axis)
    return code


def _cluster_parts(triangles: np.ndarray, parts: list[DrawRange], rest: np.ndarray,
                   size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The ``triangles`` of each of ``parts`` (ranges into them) in Z order of their centres
    at ``rest``, cut into clusters of ``size``: ``(triangles, clusters (k, 2), owners (k,))``
    or None when there are no triangles."""
    size = max(int(size), 1)
    rest = np.asarray(rest, dtype=np.float64)
    pieces, clusters, owners = [], [], []
    for index, r in enumerate(parts):
        tri = triangles[r.first:r.first + r.count].astype(np.int64)
        if not len(tri):
            continue
        centres = rest[tri].mean(axis=1)
        lo, hi = centres.min(axis=0), centres.max(axis=0)
        cells = np.clip((centres - lo) / max(float((hi - lo).max()), 1e-12) * 1023.0, 0, 1023)
        pieces.append(tri[np.argsort(_morton(cells.astype(np.int64)), kind="stable")])
        starts = np.arange(r.first, r.first + r.count, size)
        clusters.append(np.c_[starts, np.minimum(size, r.first + r.count - starts)])
        owners.append(np.full(len(starts), index))
    if not pieces:
        return None
    return (np.concatenate(pieces), np.concatenate(clusters).astype(np.int64),
            np.concatenate(owners).astype(np.int64))


def clustered_layout(layout: MeshLayout, rest: np.ndarray, size: int = 256) -> MeshLayout:
    """``layout`` with each part's triangles cut into clusters of ``size`` triangles that lie
    close together (in Z order of their centres at ``rest (n_gpu, 3)``, the GPU vertices'
    rest positions), and the GPU vertices renumbered in the order the clusters first use them,
    so that a cluster's own vertices are contiguous in the buffers.  The renderer keeps a box
    of each cluster's current vertices and leaves out the clusters wholly outside the view or
    the scissored rectangle (their vertices are then not shaded).

    Only the GPU buffers change: ``remap`` (always set here) still names the character vertex
    of each GPU vertex, each part keeps its triangles (in another order, each triangle with its
    corners in the same order) and its range, and the colours and materials follow their
    vertices.
    ``clusters (k, 2) int64``: ``first, count`` triangles, in triangle order, each inside one
    part; ``cluster_parts (k,) int64``: the index of its part in ``parts``."""
    cut = _cluster_parts(layout.triangles, layout.parts, rest, size)
    if cut is None:
        return layout
    tris, clusters, owners = cut
    used, first_use = np.unique(tris.ravel(), return_index=True)
    unused = np.setdiff1d(np.arange(layout.n_gpu), used)
    order = np.concatenate([used[np.argsort(first_use, kind="stable")], unused])  # new -> old
    renumber = np.empty(layout.n_gpu, dtype=np.int64)
    renumber[order] = np.arange(layout.n_gpu)
    remap = order if layout.remap is None else layout.remap[order]
    out = MeshLayout(layout.n_gpu, remap, np.ascontiguousarray(renumber[tris].astype(np.uint32)),
                     np.ascontiguousarray(layout.colors[order]),
                     np.ascontiguousarray(layout.materials[order]), layout.parts,
                     layout.n_one_sided)
    out.clusters = clusters
    out.cluster_parts = owners
    return out


def level_layout(layout: MeshLayout, triangles: np.ndarray, counts: np.ndarray) -> MeshLayout:
    """The layout of a level of detail of ``layout`` (:mod:`olga.render.detail`): ``triangles
    (m', 3)`` in ``layout``'s GPU vertex numbers, part after part in the order of
    ``layout.parts``, ``counts (parts,)`` each.  Its GPU vertices are only those its triangles
    use (``remap`` names their character vertices; colours and materials follow them), one
    cluster per part (:func:`clustered_layout` cuts it further, numbering the vertices in the
    order its own clusters use them: llvmpipe draws a level in the full mesh's vertex order
    about a third slower)."""
    tris = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    counts = np.asarray(counts, dtype=np.int64)
    if len(counts) != len(layout.parts) or int(counts.sum()) != len(tris):
        raise OlgaError(f"a level of {len(tris)} triangles in {int(counts.sum())} for "
                        f"{len(counts)} parts does not fit a layout of {len(layout.parts)} parts")
    kept, inverse = np.unique(tris, return_inverse=True)
    firsts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    parts = [DrawRange(r.name, int(a), int(c), r.color, r.two_sided, r.roughness, r.outline)
             for r, a, c in zip(layout.parts, firsts, counts, strict=True)]
    return MeshLayout(
        len(kept), kept if layout.remap is None else layout.remap[kept],
        np.ascontiguousarray(inverse.reshape(-1, 3).astype(np.uint32)),
        np.ascontiguousarray(layout.colors[kept]), np.ascontiguousarray(layout.materials[kept]),
        parts, _one_sided(parts), *_part_clusters(parts))


def cluster_vertices(triangles: np.ndarray, clusters: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The vertices each cluster uses, for boxes by ``np.minimum.reduceat``: ``(index (t,)
    int64, offsets (k,) int64)``, cluster ``i``'s vertices at ``index[offsets[i]:offsets[i +
    1]]``.  ``clusters (k, 2)``: ``first, count`` triangles, none empty."""
    lists = [np.unique(triangles[a:a + c]) for a, c in clusters]
    sizes = np.array([len(v) for v in lists], dtype=np.int64)
    index = np.concatenate(lists).astype(np.int64) if lists else np.zeros(0, np.int64)
    return index, np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)


def cluster_spans(clusters: np.ndarray, keep: np.ndarray) -> list[tuple[int, int]]:
    """``(first, count)`` triangle spans of the kept clusters (``keep (k,) bool``),
    consecutive ones merged: one draw call per run."""
    if not len(clusters):
        return []
    k = np.flatnonzero(keep)
    if not len(k):
        return []
    first, count = clusters[k, 0], clusters[k, 1]
    breaks = np.flatnonzero(first[1:] != first[:-1] + count[:-1]) + 1
    starts = np.concatenate([[0], breaks])
    ends = np.concatenate([breaks, [len(k)]])
    return [(int(first[a]), int(first[b - 1] + count[b - 1] - first[a]))
            for a, b in zip(starts, ends, strict=True)]


def draw_spans(parts: list[DrawRange], visible: dict[str, bool], two_sided: bool
               ) -> list[tuple[int, int]]:
    """``(first, count)`` triangle spans covering the visible parts of one group, consecutive
    parts merged: one span per group when every part is shown."""
    spans: list[list[int]] = []
    for r in parts:
        if r.two_sided != two_sided or not r.count or not visible.get(r.name, True):
            continue
        if spans and spans[-1][0] + spans[-1][1] == r.first:
            spans[-1][1] += r.count
        else:
            spans.append([r.first, r.count])
    return [(a, b) for a, b in spans]


def vertex_color_array(character) -> np.ndarray:
    """Per-vertex linear colours ``(n, 4) float32`` (white where the character has none)."""
    n = len(character.rest_vertices)
    colors = getattr(character, "vertex_colors", None)
    if colors is None:
        return np.ones((n, 4), dtype=np.float32)
    colors = np.asarray(colors, dtype=np.float32)
    if colors.shape == (n, 3):
        colors = np.c_[colors, np.ones(n, dtype=np.float32)]
    if colors.shape != (n, 4):
        raise OlgaError(f"vertex colours have shape {colors.shape}, expected ({n}, 4)")
    return np.ascontiguousarray(colors)


def checked_vertices(array, n: int, what: str = "vertices") -> np.ndarray:
    """``array`` as a contiguous ``(n, 3) float32`` array, or an OlgaError naming the shape."""
    a = np.asarray(array)
    if a.shape != (n, 3):
        raise OlgaError(f"{what} have shape {a.shape}, expected ({n}, 3)")
    return np.ascontiguousarray(a, dtype=np.float32)


def overlay_array(rgba, n: int) -> np.ndarray:
    """Overlay colours ``(n, 4) float32``; alpha is how much the overlay hides the material.
    ``rgba`` may be ``(n, 4)``, ``(n, 3)`` (alpha 1) or ``(n,)`` weights shown as a heat map."""
    a = np.asarray(rgba, dtype=np.float32)
    if a.shape == (n,):
        return heat_colors(a)
    if a.shape == (n, 3):
        a = np.c_[a, np.ones(n, dtype=np.float32)]
    if a.shape != (n, 4):
        raise OlgaError(f"overlay colours have shape {a.shape}, expected ({n}, 4), ({n}, 3) or ({n},)")
    return np.ascontiguousarray(a)


def heat_colors(weights: np.ndarray) -> np.ndarray:
    """Influence weights ``(n,)`` in [0, 1] as overlay colours ``(n, 4) float32``: zero is
    transparent, small weights blue, large weights red (linear colours)."""
    w = np.clip(np.asarray(weights, dtype=np.float32), 0.0, 1.0)
    stops = np.array(
        [[0.02, 0.08, 0.60], [0.00, 0.55, 0.75], [0.15, 0.70, 0.10], [0.95, 0.75, 0.02],
         [0.85, 0.05, 0.02]], dtype=np.float32,
    )
    x = w * (len(stops) - 1)
    i = np.minimum(x.astype(np.int64), len(stops) - 2)
    t = (x - i)[:, None]
    rgb = stops[i] * (1.0 - t) + stops[i + 1] * t
    alpha = np.where(w > 0.0, 0.85, 0.0).astype(np.float32)
    return np.ascontiguousarray(np.c_[rgb, alpha], dtype=np.float32)


def marker_array(markers) -> np.ndarray:
    """Markers ``[(xyz, rgba, size_px), ...]`` as ``(k, 8) float32`` rows
    ``x y z r g b a size``; rgb may omit alpha."""
    rows = []
    for i, marker in enumerate(markers or ()):
        try:
            xyz, rgba, size = marker
            xyz = [float(c) for c in xyz]
            rgba = [float(c) for c in rgba]
            if len(rgba) == 3:
                rgba.append(1.0)
            if len(xyz) != 3 or len(rgba) != 4:
                raise ValueError
            rows.append([*xyz, *rgba, float(size)])
        except (TypeError, ValueError):
            raise OlgaError(
                f"marker {i} is {marker!r}: expected ((x, y, z), (r, g, b[, a]), size_px)"
            ) from None
    return np.array(rows, dtype=np.float32).reshape(-1, 8)


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """Linear values in [0, 1] to sRGB-encoded values in [0, 1] (same shape, float64)."""
    c = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def save_png(image: np.ndarray, path) -> None:
    """Write an ``(h, w, 3|4) uint8`` image (top row first) as PNG, atomically."""
    from olga.fileio import write_png

    write_png(path, image)


def uv_sphere(center, radii, rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
    """An ellipsoid: ``vertices ((rows - 1) * cols + 2, 3) float32`` and counter-clockwise
    (seen from outside) ``triangles (2 * rows * cols - 2 * cols, 3) uint32``.  Test and benchmark
    geometry."""
    rows, cols = int(rows), int(cols)
    theta = np.linspace(0.0, np.pi, rows + 1)[1:-1]  # polar angle from +Y, poles apart
    phi = np.linspace(0.0, 2.0 * np.pi, cols, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.stack([np.sin(t) * np.sin(p), np.cos(t), np.sin(t) * np.cos(p)], axis=-1).reshape(-1, 3)
    unit = np.vstack([[0.0, 1.0, 0.0], ring, [0.0, -1.0, 0.0]])
    vertices = (unit * np.asarray(radii, dtype=np.float64) + np.asarray(center, dtype=np.float64))
    r = np.arange(rows - 2)[:, None]
    c = np.arange(cols)[None, :]
    a = 1 + r * cols + c
    b = 1 + r * cols + (c + 1) % cols
    a2, b2 = a + cols, b + cols
    quads = np.stack([np.stack([a, a2, b2], -1), np.stack([a, b2, b], -1)], axis=2).reshape(-1, 3)
    c0 = np.arange(cols)
    top = np.stack([np.zeros(cols, dtype=np.int64), 1 + c0, 1 + (c0 + 1) % cols], -1)
    last = 1 + (rows - 2) * cols
    bottom_index = len(unit) - 1
    bottom = np.stack([np.full(cols, bottom_index), last + (c0 + 1) % cols, last + c0], -1)
    triangles = np.vstack([top, quads, bottom]).astype(np.uint32)
    return vertices.astype(np.float32), triangles
