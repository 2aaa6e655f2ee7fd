"""Offscreen rendering, compared structurally: where the character is, what a change changes."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from olga.errors import OlgaError
from olga.render import scene
from olga.render.camera import Camera

pytestmark = pytest.mark.gl

W, H = 320, 240


@pytest.fixture
def renderer(gl, toy_character):
    from olga.render.renderer import Renderer

    r = Renderer(toy_character)
    yield r
    r.release()


def front(character) -> Camera:
    return Camera.preset("face", character, aspect=W / H)


def background_image(gl, renderer, camera) -> np.ndarray:
    names = [r.name for r in renderer.ranges]
    for name in names:
        renderer.set_part_visible(name, False)
    image = gl.render(renderer, camera)
    for name in names:
        renderer.set_part_visible(name, True)
    return image


def changed(a: np.ndarray, b: np.ndarray, threshold: int = 8) -> np.ndarray:
    """``(h, w) bool``: pixels whose colour differs by more than ``threshold``."""
    return np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2) > threshold


def box_of(mask: np.ndarray) -> tuple[int, int, int, int]:
    ys, xs = np.nonzero(mask)
    return int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())


def projected_box(camera, points) -> tuple[float, float, float, float]:
    p = camera.project(points, W, H)
    return p[:, 0].min(), p[:, 1].min(), p[:, 0].max(), p[:, 1].max()


def test_image_shape_and_type(gl, renderer, toy_character):
    image = gl.render(renderer, front(toy_character))
    assert image.shape == (H, W, 3)
    assert image.dtype == np.uint8


def test_character_covers_its_projected_bounds(gl, renderer, toy_character):
    cam = front(toy_character)
    image = gl.render(renderer, cam)
    mask = changed(image, background_image(gl, renderer, cam))
    x0, y0, x1, y1 = box_of(mask)
    px0, py0, px1, py1 = projected_box(cam, toy_character.rest_vertices)
    # the silhouette lies inside the projected bounding box (plus the outline) and fills it
    assert px0 - 4 <= x0 <= px0 + 12 and px1 - 12 <= x1 <= px1 + 4
    assert py0 - 4 <= y0 <= py0 + 12 and py1 - 12 <= y1 <= py1 + 4
    cx, cy = (px0 + px1) / 2, (py0 + py1) / 2
    assert mask[int(cy), int(cx)]
    assert not mask[2, 2] and not mask[H - 3, W - 3]


def test_top_row_first(gl, renderer, toy_character):
    """The image is upright: with the camera target moved down the head sits in the top half."""
    cam = front(toy_character)
    cam.target = cam.target - np.array([0.0, 90.0, 0.0])
    image = gl.render(renderer, cam)
    mask = changed(image, background_image(gl, renderer, cam))
    assert mask[: H // 2].sum() > 3 * mask[H // 2 :].sum()


def test_same_scene_renders_identically(gl, renderer, toy_character):
    cam = front(toy_character)
    a = gl.render(renderer, cam).copy()
    b = gl.render(renderer, cam)
    assert np.array_equal(a, b)


def test_moving_one_part_changes_only_its_region(gl, renderer, toy_character):
    cam = front(toy_character)
    before = gl.render(renderer, cam).copy()
    nose = toy_character.parts[1]
    assert nose.name == "nose"
    idx = np.unique(toy_character.triangles[nose.first:nose.first + nose.count])
    moved = toy_character.rest_vertices.copy()
    moved[idx] += np.float32([18.0, 10.0, 0.0])
    renderer.update(moved, toy_character.normals(moved))
    after = gl.render(renderer, cam)
    diff = changed(before, after)
    assert diff.sum() > 100
    old = projected_box(cam, toy_character.rest_vertices[idx])
    new = projected_box(cam, moved[idx])
    x0, y0 = min(old[0], new[0]) - 4, min(old[1], new[1]) - 4
    x1, y1 = max(old[2], new[2]) + 4, max(old[3], new[3]) + 4
    ys, xs = np.nonzero(diff)
    inside = (xs >= x0) & (xs <= x1) & (ys >= y0) & (ys <= y1)
    assert inside.all(), f"{(~inside).sum()} changed pixels outside the nose's region"


def test_two_sided_part_visible_from_behind(gl, card_character):
    from olga.render.renderer import Renderer

    r = Renderer(card_character, outline=False)
    cam = Camera.preset("body", card_character, aspect=W / H)
    bg = background_image(gl, r, cam)
    image_front = gl.render(r, cam).copy()
    cam.orbit(180.0, 0.0)  # from behind: the two-sided square is now on the left
    image_back = gl.render(r, cam).copy()
    r.release()
    half = W // 2
    front_mask = changed(image_front, bg)
    back_mask = changed(image_back, bg)
    assert front_mask[:, :half].mean() > 0.15 and front_mask[:, half:].mean() > 0.15
    assert back_mask[:, :half].mean() > 0.15, "the two-sided square vanished from behind"
    assert back_mask[:, half:].mean() < 0.01, "the one-sided square is not culled from behind"


def test_wireframe_differs(gl, renderer, toy_character):
    cam = front(toy_character)
    solid = gl.render(renderer, cam).copy()
    renderer.set_wireframe(True)
    wire = gl.render(renderer, cam).copy()
    renderer.set_wireframe(False)
    again = gl.render(renderer, cam)
    assert changed(solid, wire).mean() > 0.05
    assert np.array_equal(solid, again)


def test_hidden_part_disappears(gl, renderer, toy_character):
    cam = front(toy_character)
    shown = gl.render(renderer, cam).copy()
    renderer.set_part_visible("nose", False)
    hidden = gl.render(renderer, cam).copy()
    renderer.set_part_visible("nose", True)
    nose_tip = toy_character.rest_vertices[toy_character.landmarks["nose_tip"]]
    x, y = cam.project(nose_tip, W, H)[0]
    box = changed(shown, hidden)[int(y) - 3:int(y) + 4, int(x) - 3:int(x) + 4]
    assert box.all()
    with pytest.raises(OlgaError, match="no part 'ear'"):
        renderer.set_part_visible("ear", False)


def test_overlay_colours_tint_the_mesh(gl, renderer, toy_character):
    cam = front(toy_character)
    plain = gl.render(renderer, cam).copy()
    n = len(toy_character.rest_vertices)
    weights = np.zeros(n, dtype=np.float32)
    weights[toy_character.rest_vertices[:, 0] > 0] = 1.0  # the character's left half: red
    renderer.set_overlay_colors(weights)
    tinted = gl.render(renderer, cam).copy()
    renderer.set_overlay_colors(None)
    assert np.array_equal(gl.render(renderer, cam), plain)
    diff = changed(plain, tinted)
    # the character's left (+X) is on the right of the image seen from the front
    assert diff[:, W // 2 + 10:].sum() > 20 * max(diff[:, : W // 2 - 10].sum(), 1)
    y = H // 2 - 20
    column = np.nonzero(diff[y, W // 2 + 10:])[0]
    r, g, b = tinted[y, W // 2 + 10 + column[len(column) // 2]].astype(int)
    assert r > g + 40 and r > b + 40


def test_markers_draw_on_top(gl, renderer, toy_character):
    cam = front(toy_character)
    plain = gl.render(renderer, cam).copy()
    point = toy_character.rest_vertices[toy_character.landmarks["nose_tip"]] - (0, 0, 150)
    renderer.set_markers([(point, (0.0, 1.0, 0.0), 12)])  # inside the head: still visible
    marked = gl.render(renderer, cam).copy()
    renderer.set_markers([])
    x, y = cam.project(point, W, H)[0]
    diff = changed(plain, marked)
    ys, xs = np.nonzero(diff)
    assert abs(xs.mean() - x) < 2 and abs(ys.mean() - y) < 2
    assert xs.max() - xs.min() <= 13
    r, g, b = marked[int(y), int(x)].astype(int)
    assert g > 200 and r < 80 and b < 80
    with pytest.raises(OlgaError, match="marker 0"):
        renderer.set_markers([((0, 0), (1, 1, 1), 5)])


def test_flat_background_is_gamma_encoded(gl, toy_character):
    from olga.render.renderer import Renderer

    r = Renderer(toy_character, background=(0.2, 0.2, 0.2))
    image = gl.render(r, front(toy_character))
    r.release()
    expected = np.round(255 * scene.srgb_encode(0.2))  # 124, not 51
    assert abs(int(image[0, 0, 0]) - expected) <= 1


def test_multisampling_smooths_edges(gl, toy_character):
    from olga.render.renderer import Framebuffer, Renderer, render_image

    if gl.samples < 2:
        pytest.skip("the context offers no multisampling")
    r = Renderer(toy_character, outline=False, background=(1.0, 1.0, 1.0))
    cam = front(toy_character)
    aliased = Framebuffer(W, H, samples=0)
    hard = render_image(r, cam, aliased)
    aliased.release()
    soft = gl.render(r, cam)
    r.release()

    def edge_levels(image):  # distinct values along the silhouette on one row
        row = image[H // 2, :, 1]
        return len(np.unique(row[row > 0]))

    assert edge_levels(soft) > edge_levels(hard)


def test_update_checks_shapes_and_release(gl, toy_character):
    from olga.render.renderer import Renderer

    r = Renderer(toy_character)
    with pytest.raises(OlgaError, match=r"shape \(3, 3\)"):
        r.update(np.zeros((3, 3)), np.zeros((3, 3)))
    r.release()
    r.release()  # idempotent
    with pytest.raises(OlgaError, match="released"):
        r.update(toy_character.rest_vertices, toy_character.normals(toy_character.rest_vertices))


def test_update_uses_buffer_sub_data(gl, renderer, toy_character, monkeypatch):
    """Per-frame updates refresh the existing buffers; nothing is allocated again."""
    from OpenGL import GL

    calls = []
    monkeypatch.setattr(GL, "glBufferData", lambda *a: calls.append("data"))
    monkeypatch.setattr(GL, "glGenBuffers", lambda *a: calls.append("gen"))
    v = toy_character.rest_vertices * np.float32(1.01)
    renderer.update(v, toy_character.normals(v))
    gl.render(renderer, front(toy_character))
    assert calls == []


def test_resize_and_save_png(gl, renderer, toy_character, tmp_path):
    from PIL import Image

    gl.resize(200, 100)
    image = gl.render(renderer, Camera.preset("face", toy_character, aspect=2.0))
    assert image.shape == (100, 200, 3)
    path = tmp_path / "face.png"
    gl.save_png(path)
    assert np.array_equal(np.asarray(Image.open(path).convert("RGB")), image)


def test_bench_measure_reports_every_stage(gl, toy_character):
    from olga.render import bench

    for pipelined in (True, False):
        result = bench.measure(toy_character, frames=3, warmup=1, width=160, height=120,
                               view=gl, pipelined=pipelined)
        for key in ("fps", "deform_ms", "normals_ms", "pose_wait_ms", "values_ms", "upload_ms",
                    "draw_ms"):
            assert result[key] >= 0
        assert result["fps"] > 0 and result["pipelined"] is pipelined
        # pipelined, every frame but the first was posed ahead (while the one before drew)
        assert result["poses_ahead"] == (3 + 1 - 1 if pipelined else 0)


def test_bench_p10_is_the_slow_tail_and_the_motion_can_be_chosen(gl):
    """``fps_p10``: nine frames in ten are at least this fast (the 90th percentile of the frame
    time), so it never exceeds the median rate; ``fps_best10`` is the fastest tenth.  The
    ``speaking`` motion moves only the speech and face parameters."""
    from olga.render import bench

    assert bench._p10_fps(np.array([0.010] * 9 + [0.100])) == (
        pytest.approx(1000.0 / 19.0, rel=1e-3), 100.0)
    from olga.character import Character
    from olga.paths import CHARACTERS

    head = Character.load(CHARACTERS / "olga.glb")  # a body too: it stays still
    result = bench.measure(head, frames=12, warmup=1, width=160, height=120, view=gl,
                           motion=bench.speaking_values)
    assert result["fps_p10"] <= result["fps"] <= result["fps_best10"]
    moving = bench.speaking_values(head, 0.3)
    assert moving and set(moving) == {p.name for p in head.parameters
                                      if p.group in ("speech", "face")}
    assert len(moving) < len(head.parameters)


@pytest.mark.slow
def test_renders_with_no_x_server(tmp_path):
    """A fresh process without DISPLAY renders the character through an EGL context: a context is
    current while it draws, the GL reports its renderer, and the image holds the character."""
    script = (
        "import sys, json; sys.path.insert(0, 'tests'); from conftest import _toy_character\n"
        "import numpy as np\n"
        "from olga.render.offscreen import OffscreenView, _shared_display\n"
        "from olga.render.renderer import Renderer\n"
        "from olga.render.camera import Camera\n"
        "from olga.render.scene import save_png\n"
        "c = _toy_character()\n"
        "with OffscreenView(64, 48) as view:\n"
        "    egl, _ = _shared_display()\n"
        "    from OpenGL import GL\n"
        "    r = Renderer(c)\n"
        "    image = view.render(r, Camera.preset('face', c, aspect=64 / 48))\n"
        "    info = {'context': bool(egl.eglGetCurrentContext()),\n"
        "            'is_view': view.context.is_current(),\n"
        "            'renderer': GL.glGetString(GL.GL_RENDERER).decode(),\n"
        "            'version': GL.glGetString(GL.GL_VERSION).decode()}\n"
        "    r.release()\n"
        f"save_png(image, {str(tmp_path / 'a.png')!r})\n"
        "info['colours'] = int(len(np.unique(image.reshape(-1, 3), axis=0)))\n"
        "info['centre_differs'] = bool((image[24, 32] != image[1, 1]).any())\n"
        "print(json.dumps(info))\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY",
                                                            "PYOPENGL_PLATFORM", "EGL_PLATFORM")}
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = subprocess.run([sys.executable, "-c", script], env=env, cwd=root, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    info = json.loads(out.stdout.strip().splitlines()[-1])
    assert info["context"] and info["is_view"], info  # an EGL context was current while drawing
    assert info["renderer"] and info["version"][0].isdigit(), info
    assert int(info["version"].split(".")[0]) >= 3, info
    assert info["colours"] > 10 and info["centre_differs"], info  # the character, not a blank
    assert (tmp_path / "a.png").stat().st_size > 100


def test_normals_recompute_only_what_moved(toy_character):
    """When a few vertices move, only the normals around them are recomputed, and they are
    what a full recompute gives; the same vertices again cost nothing."""
    from olga.geometry import NormalSolver

    c = toy_character
    solver = NormalSolver(c.triangles, c.n_vertices)
    rest = c.evaluate({})
    assert np.array_equal(solver.normals(rest), NormalSolver(c.triangles, c.n_vertices).normals(rest))
    assert solver.last_recomputed == c.n_vertices
    moved = rest.copy()
    nose = rest[:, 2] > 85.0  # the nose moves, the rest of the head does not
    moved[nose] += np.float32([4.0, 6.0, 3.0]) * (rest[nose, 2:3] - 85.0) / 20.0
    changed = int((moved != rest).any(axis=1).sum())
    assert 0 < changed < 0.3 * c.n_vertices
    got = solver.normals(moved)
    assert 0 < solver.last_recomputed < c.n_vertices
    assert np.allclose(got, NormalSolver(c.triangles, c.n_vertices).normals(moved), atol=1e-6)
    got[:] = 0  # the caller owns what it gets
    again = solver.normals(moved)
    assert solver.last_recomputed == 0
    assert np.allclose(again, NormalSolver(c.triangles, c.n_vertices).normals(moved), atol=1e-6)
    assert np.array_equal(solver.normals(rest), NormalSolver(c.triangles, c.n_vertices).normals(rest))


def _olga():
    from olga import charfile
    from olga.paths import CHARACTERS

    path = CHARACTERS / "olga.glb"
    if not path.exists():
        pytest.skip("characters/olga.glb not built")
    return charfile.load(path)


def _kept_and_full(character, values: dict, kept, full, cam, changes_only: bool):
    """One frame of ``values`` drawn twice: by ``kept`` (a (renderer, framebuffer) keeping its
    picture, drawing only what changed when ``changes_only``) and by ``full`` (everything);
    returns the changed rectangle and the two pictures (full, kept)."""
    (kept_r, kept_fb), (full_r, full_fb) = kept, full
    v = character.evaluate(values)
    n = character.normals(v)
    for r in (kept_r, full_r):
        r.update(v, n)
    kept_fb.bind()
    rect = kept_r.draw(cam, W, H, keep_picture=True, changes_only=changes_only)
    if rect is not None:
        kept_fb.resolve(rect)
    full_fb.bind()
    full_r.draw(cam, W, H)
    full_fb.resolve()
    return rect, full_fb.read(), kept_fb.read()


@pytest.mark.parametrize("samples", [0, 4])
def test_background_last_and_frustum_culling_draw_the_same_pixels(gl, samples):
    """The drawing of issue 16 (gradient behind, parts outside the view skipped) against the
    drawing before it, on Olga: face and body views, a moved pose, an orbit, with and without
    MSAA: every pixel the same."""
    from olga.render import bench
    from olga.render.renderer import Renderer

    olga = _olga()
    gl.resize(W, H, samples)
    new, old = Renderer(olga), Renderer(olga, **bench.BASELINE_OPTIONS)
    try:
        for preset, t, yaw in [("face", 0.0, 0.0), ("face", 0.4, 25.0), ("body", 0.7, -40.0)]:
            v = olga.evaluate(bench.moving_values(olga, t))
            normals = olga.normals(v)
            cam = Camera.preset(preset, olga, v, aspect=W / H)
            cam.orbit(yaw, 0.0)
            for r in (new, old):
                r.update(v, normals)
            a, b = gl.render(old, cam), gl.render(new, cam)
            assert a.std() > 10  # a real picture
            assert np.array_equal(a, b), (preset, t, yaw, int(np.abs(a.astype(int) - b).max()))
    finally:
        new.release()
        old.release()


def test_frustum_culling_skips_the_parts_outside_the_view(gl):
    from olga.render.renderer import Renderer

    olga = _olga()
    r = Renderer(olga)
    try:
        gl.render(r, Camera.preset("face", olga, aspect=W / H))
        culled = {r.ranges[i].name for i in r._culled}
        assert {"palm_left", "palm_right", "belt"} <= culled
        assert not culled & {"skin", "nose", "eye_left", "upper_lip"}
        gl.render(r, Camera.preset("body", olga, aspect=W / H))
        assert r._culled == ()
        away = Camera.preset("face", olga, aspect=W / H)
        away.orbit(180.0, 0.0)
        away.target = away.target + 5000.0 * (away.target - away.eye) / away.distance
        image = gl.render(r, away)
        assert len(r._culled) == len([p for p in r.ranges if p.count])
        assert np.array_equal(image, background_image(gl, r, away))
    finally:
        r.release()


@pytest.mark.parametrize("samples", [0, 4])
def test_drawing_only_the_changes_gives_the_pixels_of_a_full_draw(gl, samples):
    """``draw(changes_only=True)`` into a framebuffer that keeps the last picture: Olga
    speaking (face and speech parameters moving, the body still), then a camera move, a hidden
    part and a still frame, each compared with a full draw into another framebuffer."""
    from olga.render import bench
    from olga.render.renderer import Framebuffer, Renderer

    olga = _olga()
    gl.resize(W, H, samples)
    kept_fb, full_fb = Framebuffer(W, H, samples), Framebuffer(W, H, samples)
    kept, full = Renderer(olga), Renderer(olga)
    cam = Camera.preset("face", olga, aspect=W / H)
    rects = []
    try:
        steps = [("speak", t / 25.0) for t in range(8)]
        steps += [("orbit", 0.3), ("speak", 0.35), ("hide", 0.4), ("speak", 0.45),
                  ("still", 0.45)]
        for i, (what, t) in enumerate(steps):
            if what == "orbit":
                cam.orbit(10.0, 4.0)
            if what == "hide":
                for r in (kept, full):
                    r.set_part_visible("nose", False)
            rect, a, b = _kept_and_full(olga, bench.speaking_values(olga, t), (kept, kept_fb),
                                        (full, full_fb), cam, changes_only=i > 0)
            rects.append((what, rect))
            assert np.array_equal(a, b), (what, t, rect, int(np.abs(a.astype(int) - b).max()))
    finally:
        for x in (kept, full, kept_fb, full_fb):
            x.release()
    whole = (0, 0, W, H)
    assert rects[0][1] == whole  # nothing kept yet
    speaking = [rect for what, rect in rects[1:8]]
    assert all(rect is not None and rect[2] * rect[3] < 0.5 * W * H for rect in speaking)
    assert dict(rects)["orbit"] == whole and dict(rects)["hide"] == whole  # camera, setting
    assert rects[-1] == ("still", None)  # nothing moved: nothing drawn


def test_drawing_only_the_changes_skips_the_parts_outside_them(gl):
    from olga.render import bench
    from olga.render.renderer import Renderer

    olga = _olga()
    r = Renderer(olga)
    cam = Camera.preset("body", olga, aspect=W / H)
    try:
        for i, t in enumerate((0.0, 0.04)):
            v = olga.evaluate(bench.speaking_values(olga, t))
            r.update(v, olga.normals(v))
            gl.framebuffer.bind()
            r.draw(cam, W, H, keep_picture=True, changes_only=i > 0)
        culled = {r.ranges[i].name for i in r._culled}
        assert {"belt", "palm_left", "palm_right"} <= culled  # far below the mouth
        assert "upper_lip" not in culled
    finally:
        r.release()


def _dense_olga():
    from olga.subdivide import at_least

    return at_least(_olga(), 100_000)[0]


def _gesture_values(character, t: float) -> dict:
    """Olga speaking while her right arm waves and, later, her head turns: the changed
    rectangle moves over the view and the clusters it leaves out change."""
    from olga.render import bench

    values = bench.speaking_values(character, t)
    values.update(shoulder_right_pitch=60.0 + 80.0 * t, elbow_right=40.0 + 60.0 * t,
                  wrist_right_pitch=30.0 * t)
    if t > 0.3:
        values["neck_yaw"] = 40.0 * (t - 0.3)
    return values


@pytest.mark.parametrize("which", ["olga", "dense"])
def test_clusters_left_out_of_a_drawing_of_the_changes_give_the_pixels_of_a_full_draw(
        gl, which):
    """Olga and the 100,000-vertex Olga, 4x MSAA, "body" view: speaking, a gesture of the arm,
    a turn of the head, drawn only where they changed (the clusters of triangles outside that
    rectangle left out), each frame compared with a full draw."""
    from olga.render.renderer import Framebuffer, Renderer

    character = _olga() if which == "olga" else _dense_olga()
    gl.resize(W, H, 4)
    kept_fb, full_fb = Framebuffer(W, H, 4), Framebuffer(W, H, 4)
    # (Olga alone would get one cluster per part: Renderer.CLUSTER_FROM)
    kept, full = (Renderer(character, cluster_triangles=256) for _ in range(2))
    cam = Camera.preset("body", character, aspect=W / H)
    left_out = []
    try:
        for i, t in enumerate((0.0, 0.04, 0.08, 0.2, 0.35, 0.5)):
            rect, a, b = _kept_and_full(character, _gesture_values(character, t),
                                        (kept, kept_fb), (full, full_fb), cam,
                                        changes_only=i > 0)
            whole_parts = sum(kept.drawn_parts[p].count for p in kept._culled)
            left_out.append((rect, kept.culled_triangles, whole_parts))
            assert a.std() > 10  # a real picture
            assert np.array_equal(a, b), (t, rect, int(np.abs(a.astype(int) - b).max()))
    finally:
        for x in (kept, full, kept_fb, full_fb):
            x.release()
    partial = [(c, p) for rect, c, p in left_out[1:] if rect != (0, 0, W, H)]
    assert len(partial) >= 3
    # clusters of parts that are partly in the rectangle were left out too
    assert all(culled > whole for culled, whole in partial), left_out


def test_only_big_meshes_are_cut_into_clusters(gl):
    from olga.render.renderer import CLUSTER_FROM, Renderer

    olga = _olga()
    assert len(olga.triangles) < CLUSTER_FROM
    r = Renderer(olga)
    try:
        assert len(r.layout.clusters) == len([p for p in r.ranges if p.count])
        assert r.layout.remap is None  # the GPU vertices are the character's, in order
    finally:
        r.release()
    dense = _dense_olga()
    r = Renderer(dense)
    try:
        assert len(r.layout.clusters) > 4 * len(r.ranges)
    finally:
        r.release()
