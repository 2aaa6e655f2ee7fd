"""Levels of detail (olga/render/detail.py): vertex-subset decimation, its error, the cache,
and the renderer drawing the level only where its error is under a pixel."""

from __future__ import annotations

import io

import numpy as np
import pytest

from olga.errors import OlgaError
from olga.render import detail, scene
from olga.render.camera import Camera


def _cap(rows: int = 40, cols: int = 80):
    """The upper two thirds of a fine ellipsoid: an open surface with one boundary loop,
    ``(vertices (n, 3) float64, triangles (m, 3) int64)``, in millimetres."""
    v, t = scene.uv_sphere((0, 0, 0), (60, 80, 50), rows, cols)
    t = t[np.all(v[t][:, :, 1] > -40.0, axis=1)].astype(np.int64)
    used, inverse = np.unique(t, return_inverse=True)
    return v[used].astype(np.float64), inverse.reshape(-1, 3)


def _bent(v: np.ndarray) -> np.ndarray:
    """A pose: the cap sheared and bent (the top leans over, one side bulges)."""
    out = v.copy()
    out[:, 0] += 0.004 * (v[:, 1] + 40.0) ** 2
    out[:, 2] += 8.0 * np.sin(v[:, 0] / 25.0)
    return out


def _boundary_edges(t: np.ndarray) -> set[tuple[int, int]]:
    e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    edges, counts = np.unique(e, axis=0, return_counts=True)
    return {(int(a), int(b)) for a, b in edges[counts == 1]}


def _face_normals(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def _vertex_normals(v: np.ndarray, t: np.ndarray) -> np.ndarray:
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    out = np.zeros_like(v)
    for c in range(3):
        np.add.at(out, t[:, c], n)
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def _brute_distance(points: np.ndarray, v: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Exact distances of ``points`` from the surface ``v[t]``: every triangle tried."""
    best = np.full(len(points), np.inf)
    for a in range(0, len(t), 400):
        f = t[a:a + 400]
        d = detail._point_triangle_distance(points[:, None], v[f[:, 0]][None], v[f[:, 1]][None],
                                            v[f[:, 2]][None])
        best = np.minimum(best, d.min(axis=1))
    return best


@pytest.fixture(scope="module")
def cap_level():
    v, t = _cap()
    poses = np.stack([v, _bent(v)])
    new, origin, kept_by = detail.decimate(poses, t, 0.3)
    return v, t, poses, new, origin, kept_by


def test_a_level_is_a_subset_of_the_vertices_wound_as_the_surface(cap_level):
    v, t, poses, new, origin, kept_by = cap_level
    assert len(new) < 0.5 * len(t)  # more than half of it goes
    kept = np.unique(new)
    assert np.isin(kept, np.unique(t)).all()
    assert (kept_by[kept] == kept).all()  # a kept vertex stands for itself ...
    assert np.isin(kept_by, kept).all()  # ... and every removed one for a kept one
    assert (new[:, 0] != new[:, 1]).all() and (new[:, 1] != new[:, 2]).all() \
        and (new[:, 2] != new[:, 0]).all()
    e = np.sort(np.concatenate([new[:, [0, 1]], new[:, [1, 2]], new[:, [2, 0]]]), axis=1)
    assert np.unique(e, axis=0, return_counts=True)[1].max() <= 2  # still a manifold
    for pose in poses:  # each triangle faces the way the surface does there, in every pose
        smooth = _vertex_normals(pose, t)[new].sum(axis=1)
        assert (np.einsum("ij,ij->i", _face_normals(pose, new), smooth) > 0).all()
    assert (0 <= origin).all() and (origin < len(t)).all()


def test_the_boundary_is_kept_edge_for_edge(cap_level):
    v, t, poses, new, origin, kept_by = cap_level
    boundary = _boundary_edges(t)
    assert len(boundary) == 80
    assert _boundary_edges(new) == boundary
    on_boundary = detail.part_boundary(t, len(v))
    assert (kept_by[on_boundary] == np.flatnonzero(on_boundary)).all()


def test_the_measured_error_bounds_the_distance_at_rest_and_posed(cap_level):
    v, t, poses, new, origin, kept_by = cap_level
    measured = detail.surface_error(poses, t, new, kept_by)
    assert measured.shape == (2,)
    removed = np.setdiff1d(np.arange(len(v)), np.unique(new))
    for pose, bound in zip(poses, measured, strict=True):
        exact = _brute_distance(pose[removed], pose, new).max()
        assert 0.0 < exact <= bound + 1e-9 <= 0.3 + 2e-9  # the tolerance asked for
    # a pose the decimation did not see is measured too, and can be worse
    other = np.stack([v, _bent(v) * 1.0, v + 0.01 * v[:, [1, 2, 0]] ** 2 / 10.0])
    assert np.isfinite(detail.surface_error(other, t, new, kept_by)).all()


def test_a_tolerance_of_zero_removes_only_vertices_on_flat_ground():
    # a flat grid: every inner vertex lies in the plane, so it can go at no error
    n = 12
    y, x = np.mgrid[0:n, 0:n]
    v = np.c_[x.ravel(), y.ravel(), np.zeros(n * n)].astype(np.float64) * 10.0
    i = (y[:-1, :-1] * n + x[:-1, :-1]).ravel()
    t = np.concatenate([np.c_[i, i + 1, i + n + 1], np.c_[i, i + n + 1, i + n]])
    new, _, _ = detail.decimate(v[None], t, 0.0)
    assert len(new) < len(t) / 2
    assert detail.surface_error(v[None], t, new).max() < 1e-9
    bumpy = v.copy()
    bumpy[:, 2] = np.sin(v[:, 0]) * np.cos(v[:, 1])  # no inner vertex lies in a plane
    new, _, kept = detail.decimate(bumpy[None], t, 0.0)
    assert len(new) == len(t) and (kept == np.arange(len(v))).all()


def test_a_level_is_cached_by_the_hash_of_its_geometry(tmp_path, monkeypatch, toy_character):
    monkeypatch.setenv("OLGA_CACHE_DIR", str(tmp_path))
    layout = scene.mesh_layout(toy_character)
    first = detail.level_of_detail(layout, toy_character, 0.5)
    files = sorted((tmp_path / "detail").glob("*.npz"))
    assert len(files) == 1
    again = detail.level_of_detail(layout, toy_character, 0.5)
    assert np.array_equal(first.triangles, again.triangles) and first.error == again.error
    assert int(first.counts.sum()) == len(first.triangles) < len(layout.triangles)
    good = files[0].read_bytes()
    wrong = io.BytesIO()  # a readable file that does not fit the layout: a vertex too many
    np.savez(wrong, triangles=first.triangles + np.uint32(layout.n_gpu), counts=first.counts,
             error=first.error, tolerance=first.tolerance)
    for broken in (b"not a level", good[:len(good) // 2], wrong.getvalue()):
        files[0].write_bytes(broken)  # a broken cache file is made again
        assert np.array_equal(detail.level_of_detail(layout, toy_character, 0.5).triangles,
                              first.triangles)
        assert files[0].read_bytes() == good
    detail.level_of_detail(layout, toy_character, 0.25)  # another tolerance: another file
    moved = toy_character.replace(rest_vertices=toy_character.rest_vertices * 1.01)
    detail.level_of_detail(scene.mesh_layout(moved), moved, 0.5)  # other geometry: another
    assert len(list((tmp_path / "detail").glob("*.npz"))) == 3
    assert not list((tmp_path / "detail").glob("*.tmp*"))


def test_a_bad_detail_is_named(monkeypatch):
    with pytest.raises(OlgaError, match="'coarse'"):
        detail.check_detail("coarse")
    monkeypatch.setenv("OLGA_DETAIL", "most")
    with pytest.raises(OlgaError, match="OLGA_DETAIL='most'"):
        detail.default_detail()
    monkeypatch.setenv("OLGA_DETAIL", "full")
    assert detail.default_detail() == "full"


# ---------------------------------------------------------------------- the renderer (GL)


def _olga():
    from olga import paths
    from olga.charfile import load

    return load(paths.data("characters") / "olga.glb")


@pytest.fixture(scope="module")
def dense():
    from olga.subdivide import at_least

    return at_least(_olga(), 100_000)[0]


def _draw(gl, renderer, camera, width, height, samples):
    from olga.render.renderer import Framebuffer

    gl.resize(width, height, samples)
    fb = Framebuffer(width, height, samples)
    try:
        fb.bind()
        renderer.draw(camera, width, height)
        fb.resolve()
        return fb.read()
    finally:
        fb.release()


def _pose(renderer, character, values):
    v = character.evaluate(values)
    renderer.update(v, character.normals(v))


@pytest.mark.gl
def test_olga_gets_no_level_and_her_pixels_stay_the_same(gl):
    from olga.render import bench
    from olga.render.renderer import DETAIL_FROM, Renderer

    olga = _olga()
    assert len(olga.triangles) < DETAIL_FROM
    auto, full = Renderer(olga), Renderer(olga, detail="full")
    cam = Camera.preset("face", olga, aspect=4 / 3)
    try:
        assert auto.detail_level is None
        for t in (0.0, 0.3):
            for r in (auto, full):
                _pose(r, olga, bench.moving_values(olga, t))
            a = _draw(gl, auto, cam, 400, 300, 4)
            b = _draw(gl, full, cam, 400, 300, 4)
            assert auto.drawn_detail == "full"
            assert a.std() > 10 and np.array_equal(a, b)
    finally:
        auto.release()
        full.release()


@pytest.mark.gl
def test_the_level_is_drawn_where_its_error_is_under_a_pixel(gl, dense, monkeypatch):
    from olga.render.renderer import Renderer

    r = Renderer(dense)
    try:
        level = r.detail_level
        assert level is not None and 0.0 < level.error <= detail.TOLERANCE + 1e-6  # mm
        assert len(level.triangles) < 0.35 * len(dense.triangles)
        face = Camera.preset("face", dense, aspect=800 / 600)
        _draw(gl, r, face, 800, 600, 0)
        assert r.drawn_detail == "detail"  # the window's face view
        _draw(gl, r, face, 640, 480, 4)
        assert r.drawn_detail == "detail"  # the export's
        close = face.copy()
        close.distance = face.distance / 4.0
        _draw(gl, r, close, 800, 600, 0)
        assert r.drawn_detail == "full"  # a close-up
        big = Camera.preset("face", dense, aspect=4 / 3)
        _draw(gl, r, big, 1600, 1200, 0)
        assert r.drawn_detail == "full"  # the same view, four times the pixels
        r.set_wireframe(True)
        _draw(gl, r, face, 800, 600, 0)
        assert r.drawn_detail == "full"  # the mesh itself is shown
        r.set_wireframe(False)
        r.set_overlay_colors(np.linspace(0, 1, dense.n_vertices))
        _draw(gl, r, face, 800, 600, 0)
        assert r.drawn_detail == "full"
        r.set_overlay_colors(None)
        _draw(gl, r, face, 800, 600, 0)
        assert r.drawn_detail == "detail"
        assert r.vertices.shape == (dense.n_vertices, 3)  # what is read back is the full mesh
    finally:
        r.release()
    for full in (Renderer(dense, detail="full"), None):
        if full is None:
            monkeypatch.setenv("OLGA_DETAIL", "full")
            full = Renderer(dense)
        try:
            assert full.detail_level is None
            _draw(gl, full, face, 800, 600, 0)
            assert full.drawn_detail == "full"
        finally:
            full.release()


@pytest.mark.gl
def test_a_view_near_the_limit_keeps_the_level_it_drew(gl, dense):
    """Hysteresis: between RETURN_SHARE x and 1 x the limit the level drawn the frame before is
    kept (no switching frame after frame); above the limit always every triangle, under the
    share always the level."""
    from olga.render.renderer import Renderer

    r = Renderer(dense)
    try:
        level = r.detail_level
        assert level is not None
        face = Camera.preset("face", dense, aspect=800 / 600)
        box = np.array([dense.rest_vertices.min(axis=0), dense.rest_vertices.max(axis=0)])

        def at(px):  # the face view moved along its axis until the level's error is px pixels
            nearest = detail.nearest_depth(box, face.view_matrix())
            wanted = nearest * level.projected_error(face, 600, nearest) / px
            cam = face.copy()
            cam.distance = face.distance - (nearest - wanted)
            got = level.projected_error(cam, 600, detail.nearest_depth(box, cam.view_matrix()))
            assert got == pytest.approx(px, rel=1e-3)
            return cam

        limit, share = detail.MAX_ERROR_PX, detail.RETURN_SHARE
        between, above, under = at(limit * (1 + share) / 2), at(limit * 1.05), at(limit * share * 0.95)
        drawn = []
        for cam in (face, between, above, between, under, between):
            _draw(gl, r, cam, 800, 600, 0)
            drawn.append(r.drawn_detail)
        assert drawn == ["detail", "detail", "full", "full", "detail", "detail"]
    finally:
        r.release()


@pytest.mark.gl
def test_each_part_of_the_level_keeps_its_boundary_and_only_its_own_vertices(gl, dense):
    from olga.render.renderer import Renderer

    r = Renderer(dense)
    try:
        full, lod = r._meshes[0].layout, r._meshes[1].layout
        assert [p.name for p in full.parts] == [p.name for p in lod.parts]
        assert lod.n_gpu < 0.35 * full.n_gpu  # the level's buffers hold only its vertices
        for a, b in zip(full.parts, lod.parts, strict=True):
            # in character vertex numbers (each layout numbers its GPU vertices its own way)
            mine = full.gather(np.arange(dense.n_vertices)[:, None])[:, 0][
                full.triangles[a.first:a.first + a.count].astype(np.int64)]
            kept = lod.gather(np.arange(dense.n_vertices)[:, None])[:, 0][
                lod.triangles[b.first:b.first + b.count].astype(np.int64)]
            assert 0 < len(kept) <= len(mine)
            assert np.isin(kept, mine).all(), a.name  # the part's own vertices only
            edge = detail.part_boundary(mine, dense.n_vertices)
            assert np.isin(np.flatnonzero(edge), kept).all(), a.name
            assert _boundary_edges(kept) == _boundary_edges(mine), a.name
    finally:
        r.release()


def _gesture(character, t):
    from olga.render import bench

    values = bench.speaking_values(character, t)
    values.update(shoulder_right_pitch=60.0 + 80.0 * t, elbow_right=40.0 + 60.0 * t)
    return values


@pytest.mark.gl
@pytest.mark.parametrize("size", [(800, 600, 0), (640, 480, 4)])
def test_the_level_of_the_dense_olga_looks_like_the_full_mesh(gl, dense, size):
    """The window's face view (800 x 600, no MSAA) and the export's (640 x 480, 4x), frames
    of speech and of an arm's gesture, the level against every triangle."""
    from olga.render import bench
    from olga.render.renderer import Renderer

    width, height, samples = size
    auto, full = Renderer(dense), Renderer(dense, detail="full")
    cam = Camera.preset("face", dense, aspect=width / height)
    try:
        for values in (bench.speaking_values(dense, 0.7), _gesture(dense, 0.5)):
            for r in (auto, full):
                _pose(r, dense, values)
            a = _draw(gl, auto, cam, width, height, samples)
            b = _draw(gl, full, cam, width, height, samples)
            assert auto.drawn_detail == "detail" and full.drawn_detail == "full"
            d = np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2)
            assert a.std() > 10
            assert d.mean() < 1.0 and (d > 16).mean() < 0.01, (d.mean(), (d > 16).mean())
    finally:
        auto.release()
        full.release()


def test_picking_sees_the_full_mesh(dense):
    """The editor picks on the character's own mesh: a vertex the level leaves out is still
    found under the cursor."""
    from editor.meshops import pick

    layout = scene.mesh_layout(dense)
    level = detail.level_of_detail(layout, dense, detail.TOLERANCE)
    removed = np.setdiff1d(np.arange(dense.n_vertices), np.unique(level.triangles))
    v = dense.rest_vertices
    front = removed[np.argmax(v[removed][:, 2])]  # the frontmost vertex the level leaves out
    hit = pick(v[front] + (0, 0, 500.0), (0, 0, -1.0), v, dense.triangles)
    assert hit is not None and hit[2] == front


@pytest.mark.gl
def test_the_window_makes_a_level_on_its_own_thread_and_draws_every_triangle_meanwhile(
        gl, toy_character, tmp_path, monkeypatch, capfd):
    """A level not in the cache: the window's renderer (``detail_in_background``) draws the
    full mesh at once and the level once it is made; the export's waits for it.  One line
    says what is being made, one when it is ready."""
    from olga.render.renderer import DETAIL_FROM, Renderer
    from olga.subdivide import subdivided

    monkeypatch.setenv("OLGA_CACHE_DIR", str(tmp_path))
    big = subdivided(toy_character, 2)
    assert len(big.triangles) >= DETAIL_FROM
    cam = Camera.preset("face", big, aspect=4 / 3)
    r = Renderer(big, detail_in_background=True)
    try:
        _draw(gl, r, cam, 400, 300, 0)
        assert r.drawn_detail == "full" and r.detail_level is None
        assert r._level_thread is not None
        r._level_thread.join(timeout=120)
        _draw(gl, r, cam, 400, 300, 0)
        assert r.detail_level is not None and r.drawn_detail == "detail"
    finally:
        r.release()
    err = capfd.readouterr().err
    assert "making a level of detail of a" in err and "every triangle is drawn" in err
    assert "level of detail ready:" in err
    again = Renderer(big)  # now in the cache: at once, nothing said
    try:
        assert again.detail_level is not None
        assert "making" not in capfd.readouterr().err
    finally:
        again.release()
