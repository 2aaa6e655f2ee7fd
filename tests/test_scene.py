"""GL-free render arrays: mesh layout, draw spans, colours, markers, geometry."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from olga.errors import OlgaError
from olga.render import scene


def part(name, first, count, color=(1, 1, 1, 1), two_sided=False, roughness=0.6):
    return SimpleNamespace(name=name, first=first, count=count, color=color,
                           two_sided=two_sided, roughness=roughness)


def strip(shared: bool):
    """Two parts of two triangles each; with ``shared`` they share an edge (vertices 2, 3)."""
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 2, 0], [1, 2, 0],
                  [0, 1, 0], [1, 1, 0]], dtype=np.float32)
    top = [[2, 3, 5], [2, 5, 4]] if shared else [[6, 7, 5], [6, 5, 4]]
    t = np.array([[0, 1, 3], [0, 3, 2], *top], dtype=np.uint32)
    parts = [part("lips", 0, 2, (1, 0, 0, 1), two_sided=True), part("skin", 2, 2, (0, 0, 1, 1))]
    return SimpleNamespace(rest_vertices=v, triangles=t, parts=parts, vertex_colors=None)


def test_layout_puts_one_sided_parts_first():
    layout = scene.mesh_layout(strip(shared=False))
    assert [p.name for p in layout.parts] == ["skin", "lips"]
    assert layout.n_one_sided == 2
    assert layout.remap is None and layout.n_gpu == 8
    assert np.array_equal(layout.triangles[:2], [[6, 7, 5], [6, 5, 4]])
    assert np.allclose(layout.colors[[0, 1, 2, 3]], (1, 0, 0, 1))
    assert np.allclose(layout.colors[[4, 5, 6, 7]], (0, 0, 1, 1))


def test_layout_copies_vertices_shared_by_two_parts():
    character = strip(shared=True)
    layout = scene.mesh_layout(character)
    assert layout.remap is not None and layout.n_gpu == 8  # 4 + 4 vertices, 2 of them copies
    tri = layout.triangles
    # the same corners, in GPU numbering, map back to the character's triangles
    skin = layout.remap[tri[:2]]
    lips = layout.remap[tri[2:]]
    assert np.array_equal(skin, character.triangles[2:])
    assert np.array_equal(lips, character.triangles[:2])
    # each copy carries its own part's colour
    assert np.allclose(layout.colors[tri[:2].ravel()], (0, 0, 1, 1))
    assert np.allclose(layout.colors[tri[2:].ravel()], (1, 0, 0, 1))
    values = np.arange(8 * 3, dtype=np.float32).reshape(8, 3)
    assert np.array_equal(layout.gather(values), values[layout.remap])


def test_vertex_colours_multiply_part_colours():
    character = strip(shared=False)
    character.vertex_colors = np.full((8, 4), 0.5, dtype=np.float32)
    layout = scene.mesh_layout(character)
    assert np.allclose(layout.colors[0], (0.5, 0, 0, 0.5))


def test_draw_spans_merge_consecutive_visible_parts():
    parts = [scene.DrawRange(n, f, c, (1, 1, 1, 1), False, 0.5, True)
             for n, f, c in (("a", 0, 10), ("b", 10, 5), ("c", 15, 5))]
    assert scene.draw_spans(parts, {}, two_sided=False) == [(0, 20)]
    assert scene.draw_spans(parts, {"b": False}, two_sided=False) == [(0, 10), (15, 5)]
    assert scene.draw_spans(parts, {}, two_sided=True) == []


def test_part_outside_the_mesh_is_an_error():
    character = strip(shared=False)
    character.parts[1] = part("skin", 2, 5)
    with pytest.raises(OlgaError, match="part 'skin'.*4 triangles"):
        scene.mesh_layout(character)


def test_specular_shape_is_none_for_matte_parts():
    assert scene.specular_shape(0.6)[0] == 0.0
    strength, lo, hi = scene.specular_shape(0.1)
    assert strength > 0.3 and 0.9 < lo < hi <= 1.0


def test_heat_colours():
    c = scene.heat_colors(np.array([0.0, 0.01, 1.0]))
    assert c.shape == (3, 4) and c.dtype == np.float32
    assert c[0, 3] == 0.0 and c[1, 3] > 0.5
    assert c[1, 2] > c[1, 0] and c[2, 0] > c[2, 2]  # low weights blue, high red


def test_overlay_shapes():
    assert scene.overlay_array(np.ones((4, 3)), 4).shape == (4, 4)
    with pytest.raises(OlgaError, match=r"\(4, 4\)"):
        scene.overlay_array(np.ones((3, 4)), 4)


def test_marker_rows_and_errors():
    rows = scene.marker_array([((1, 2, 3), (1, 0, 0), 8), ((0, 0, 0), (0, 1, 0, 0.5), 4)])
    assert rows.shape == (2, 8)
    assert np.allclose(rows[0], (1, 2, 3, 1, 0, 0, 1, 8))
    assert scene.marker_array([]).shape == (0, 8)
    with pytest.raises(OlgaError, match="marker 1"):
        scene.marker_array([((1, 2, 3), (1, 0, 0), 8), "pivot"])


def test_srgb_encode_known_values():
    assert np.allclose(scene.srgb_encode([0.0, 0.0031308, 0.5, 1.0]),
                       [0.0, 0.04045, 0.7353569, 1.0], atol=1e-5)


def test_shader_srgb_fit_is_close():
    """The shader's cheap encoding s * (1.138 - 0.138 s), s = sqrt(c), is within 1/255 of the
    exact curve above 0.05, 2/255 above 0.02 and 7/255 anywhere (it lifts the deepest darks)."""
    for low, bound in ((0.05, 1.0), (0.02, 2.0), (0.0, 7.0)):
        c = np.linspace(low, 1.0, 2000)
        s = np.sqrt(c)
        assert 255 * np.abs(s * (1.138 - 0.138 * s) - scene.srgb_encode(c)).max() < bound


def test_uv_sphere_is_closed_and_faces_outwards():
    v, t = scene.uv_sphere((1, 2, 3), (10, 20, 30), 8, 12)
    assert v.dtype == np.float32 and t.dtype == np.uint32
    edges = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert np.all(counts == 2)  # every edge has two triangles: closed
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    normal = np.cross(b - a, c - a)
    outward = ((a + b + c) / 3 - (1, 2, 3))
    assert np.all(np.einsum("ij,ij->i", normal, outward) > 0)


def test_importing_the_render_package_loads_neither_gl_nor_tk():
    import subprocess
    import sys

    code = (
        "import sys, olga.render, olga.render.camera, olga.render.scene, olga.render.offscreen, "
        "olga.render.tkview, olga.render.bench; "
        "print(sorted(m for m in ('OpenGL', 'tkinter', 'pyopengltk') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def grid_character(rows: int = 12, cols: int = 16):
    """A flat grid of ``2 * rows * cols`` triangles in two parts (top half two-sided)."""
    y, x = np.mgrid[0:rows + 1, 0:cols + 1]
    v = np.c_[x.ravel(), y.ravel(), np.zeros(x.size)].astype(np.float32)
    a = (np.arange(rows)[:, None] * (cols + 1) + np.arange(cols)[None, :]).ravel()
    t = np.concatenate([np.c_[a, a + 1, a + cols + 2], np.c_[a, a + cols + 2, a + cols + 1]])
    t = t[np.argsort(np.tile(np.arange(len(a)), 2), kind="stable")].astype(np.uint32)
    half = len(t) // 2
    parts = [part("skin", 0, half, (0, 0, 1, 1)), part("lips", half, half, (1, 0, 0, 1), True)]
    return SimpleNamespace(rest_vertices=v, triangles=t, parts=parts, vertex_colors=None)


def test_clusters_keep_each_parts_triangles_and_colours():
    character = grid_character()
    plain = scene.mesh_layout(character)
    layout = scene.clustered_layout(plain, plain.gather(character.rest_vertices), size=20)
    assert plain.remap is not None  # the two parts share a row: each has its own copies
    assert layout.n_gpu == plain.n_gpu and sorted(layout.remap) == sorted(plain.remap)
    for r in layout.parts:
        got = layout.remap[layout.triangles[r.first:r.first + r.count]]
        want = plain.remap[plain.triangles[r.first:r.first + r.count]]
        # the same triangles, each with its corners in the same order (the winding kept)
        assert sorted(map(tuple, got.tolist())) == sorted(map(tuple, want.tolist()))
        colour = np.asarray(r.color, np.float32)
        assert np.allclose(layout.colors[layout.triangles[r.first:r.first + r.count].ravel()],
                           colour)
    first, count = layout.clusters[:, 0], layout.clusters[:, 1]
    assert (count <= 20).all() and (count > 0).all()
    assert np.array_equal(first[1:], first[:-1] + count[:-1]) and count.sum() == 384
    assert [layout.parts[i].name for i in layout.cluster_parts[[0, -1]]] == ["skin", "lips"]


def test_a_clusters_own_vertices_are_contiguous_and_the_cluster_is_compact():
    character = grid_character()
    plain = scene.mesh_layout(character)
    layout = scene.clustered_layout(plain, plain.gather(character.rest_vertices), size=16)
    seen = -1
    for a, c in layout.clusters:
        new = np.setdiff1d(layout.triangles[a:a + c], np.arange(seen + 1))
        if len(new):  # vertices first used here come right after the ones before
            assert np.array_equal(new, np.arange(seen + 1, seen + 1 + len(new)))
            seen += len(new)

    def mean_length(lay, spans):  # of the longer side of each span's box
        rest = lay.gather(character.rest_vertices)
        return np.mean([np.ptp(rest[lay.triangles[a:a + c].ravel()], axis=0).max()
                        for a, c in spans])

    # as many triangles in the order the mesh was built (row by row): strips 8 quads long
    rows = [(a, 16) for a in range(0, len(plain.triangles), 16)]
    assert mean_length(plain, rows) == 8.0
    assert mean_length(layout, layout.clusters) <= 4.5  # patches of about 4 x 2 quads


def test_cluster_vertices_and_spans():
    tri = np.array([[0, 1, 2], [2, 1, 3], [4, 5, 6], [7, 8, 9]], dtype=np.uint32)
    clusters = np.array([[0, 2], [2, 1], [3, 1]])
    index, offsets = scene.cluster_vertices(tri, clusters)
    assert index.tolist() == [0, 1, 2, 3, 4, 5, 6, 7, 8, 9] and offsets.tolist() == [0, 4, 7]
    assert scene.cluster_spans(clusters, np.array([True, True, False])) == [(0, 3)]
    assert scene.cluster_spans(clusters, np.array([True, False, True])) == [(0, 2), (3, 1)]
    assert scene.cluster_spans(clusters, np.zeros(3, bool)) == []
    plain = scene.mesh_layout(strip(shared=False))
    assert plain.clusters.tolist() == [[0, 2], [2, 2]] and plain.cluster_parts.tolist() == [0, 1]
