"""The Tk OpenGL view under a real X server (Xvfb): it shows the character, follows the mouse,
renders offscreen in its own context and lives alongside an EGL offscreen view."""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
import time

import numpy as np
import pytest

pytestmark = pytest.mark.gui

if not os.environ.get("DISPLAY"):
    pytest.skip("no DISPLAY: the Tk view tests need an X server (run under xvfb-run)",
                allow_module_level=True)

W, H = 360, 270


def pump(root, seconds: float = 0.05):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        root.update()
        time.sleep(0.005)


@pytest.fixture(scope="module")
def window(toy_character):
    import tkinter as tk

    from olga.render.tkview import TkView

    root = tk.Tk()
    root.geometry(f"{W}x{H}+0+0")
    view = TkView(root, toy_character, width=W, height=H)
    view.pack(fill="both", expand=True)
    deadline = time.monotonic() + 10
    while view.frames_drawn == 0 and time.monotonic() < deadline:
        pump(root)
    assert view.frames_drawn > 0, "the view never drew"
    yield root, view
    view.destroy()
    root.destroy()


@pytest.fixture
def view(window):
    """The mapped view, with no GL error pending before or after the test."""
    from OpenGL import GL

    root, view = window
    view.tkMakeCurrent()
    assert GL.glGetError() == GL.GL_NO_ERROR
    yield view
    view.tkMakeCurrent()
    assert GL.glGetError() == GL.GL_NO_ERROR


def character_mask(image: np.ndarray) -> np.ndarray:
    """Pixels that are not the background gradient (which is grey-blue: b > r)."""
    r, g, b = (image[..., i].astype(int) for i in range(3))
    return r > b + 15


def test_view_shows_the_character(view):
    image = view.grab()
    assert image.shape == (view.winfo_height(), view.winfo_width(), 3)
    mask = character_mask(image)
    h, w = mask.shape
    assert mask[h // 2, w // 2], "no character in the middle of the view"
    assert not mask[:5, :5].any() and not mask[-5:, -5:].any()
    assert 0.15 < mask.mean() < 0.8


def test_screen_shows_what_grab_returns(view):
    """The window on the X screen (read with xwd) shows the same picture."""
    if shutil.which("xwd") is None:
        pytest.skip("xwd is not installed (apt-get install x11-apps)")
    image = view.grab()
    view.redraw_now()
    pump(view.master, 0.1)
    data = subprocess.run(["xwd", "-silent", "-id", str(view.winfo_id())], capture_output=True,
                          check=True, timeout=20).stdout
    screen = read_xwd(data)
    assert screen.shape == image.shape
    assert np.abs(screen.astype(int) - image.astype(int)).mean() < 3.0


def test_update_vertices_is_scheduled_not_immediate(view, toy_character):
    before = view.grab().copy()
    drawn = view.frames_drawn
    v = toy_character.rest_vertices * np.float32([1.3, 1.0, 1.0])  # a wider head
    view.update_vertices(v, toy_character.normals(v))
    assert view.frames_drawn == drawn
    pump(view.master, 0.1)
    assert view.frames_drawn > drawn
    after = view.grab()
    assert character_mask(after).sum() > 1.15 * character_mask(before).sum()
    view.update_vertices(toy_character.rest_vertices, toy_character.normals(toy_character.rest_vertices))
    pump(view.master, 0.1)


def test_left_drag_orbits_and_wheel_zooms(view):
    from olga.render.camera import Camera

    view.camera = Camera.preset("face", view.character, aspect=W / H)
    yaw, distance = view.camera.yaw, view.camera.distance
    before = view.grab().copy()
    view.event_generate("<ButtonPress-1>", x=100, y=100)
    view.event_generate("<B1-Motion>", x=160, y=100)
    view.event_generate("<ButtonRelease-1>", x=160, y=100)
    assert view.camera.yaw == pytest.approx(yaw - 60 * 0.4)
    view.event_generate("<Button-4>", x=100, y=100)
    assert view.camera.distance < distance
    pump(view.master, 0.1)
    assert (np.abs(view.grab().astype(int) - before.astype(int)).max(axis=2) > 8).mean() > 0.05


def test_right_drag_pans(view):
    from olga.render.camera import Camera

    view.camera = Camera.preset("face", view.character, aspect=W / H)
    target = view.camera.project([view.camera.target], W, H)[0]
    start = view.camera.target.copy()
    view.event_generate("<ButtonPress-3>", x=100, y=100)
    view.event_generate("<B3-Motion>", x=130, y=100)
    view.event_generate("<ButtonRelease-3>", x=130, y=100)
    moved = view.camera.project([start], W, H)[0]
    assert moved[0] - target[0] == pytest.approx(30, abs=1.5)  # the scene follows the mouse
    view.camera = Camera.preset("face", view.character, aspect=W / H)


def test_resizing_the_window_resizes_the_frame(view):
    root = view.master
    root.geometry(f"{W + 80}x{H - 40}")
    pump(root, 0.3)
    try:
        image = view.grab()
        assert image.shape == (H - 40, W + 80, 3)
        assert character_mask(image)[image.shape[0] // 2, image.shape[1] // 2]
    finally:
        root.geometry(f"{W}x{H}")
        pump(root, 0.3)
    assert view.grab().shape == (H, W, 3)


def test_render_image_in_the_windows_context(view):
    image = view.render_image(200, 150)
    assert image.shape == (150, 200, 3)
    assert character_mask(image)[75, 100]


def test_offscreen_egl_view_alongside_the_window(view, toy_character):
    from olga.render.offscreen import render_character

    image = render_character(toy_character, width=120, height=90)
    assert character_mask(image)[45, 60]
    view.redraw_now()  # the window's GLX context is made current again
    assert character_mask(view.grab())[view.winfo_height() // 2, view.winfo_width() // 2]


def test_new_view_while_an_egl_context_is_current(window, gl, toy_character):
    """A GLX make-current with an EGL context current is a fatal X error (BadAccess); the
    view releases the EGL context first, also when pyopengltk makes its context."""
    import tkinter as tk

    from olga.render.tkview import TkView

    root, _ = window
    gl.make_current()  # the EGL offscreen context is current on this thread
    top = tk.Toplevel(root)
    second = TkView(top, toy_character, width=120, height=90)
    second.pack()
    deadline = time.monotonic() + 10
    while second.frames_drawn == 0 and time.monotonic() < deadline:
        pump(root)
    try:
        assert second.frames_drawn > 0
        assert character_mask(second.grab())[45, 60]
    finally:
        second.destroy()
        top.destroy()
    gl.make_current()


def test_overlay_and_markers_through_the_view(view, toy_character):
    before = view.grab().copy()
    view.set_overlay_colors(np.ones(len(toy_character.rest_vertices), dtype=np.float32))
    view.set_markers([((0, 0, 120), (0, 1, 0), 10)])
    pump(view.master, 0.1)
    after = view.grab().copy()
    view.set_overlay_colors(None)
    view.set_markers([])
    pump(view.master, 0.1)
    assert changed_share(after, before) > 0.1
    # back to the plain picture (up to edge pixels: the still frame may be the 4x MSAA one)
    assert changed_share(view.grab(), before) < 0.02


def changed_share(a: np.ndarray, b: np.ndarray) -> float:
    return float((np.abs(a.astype(int) - b.astype(int)).max(axis=2) > 8).mean())


def read_xwd(data: bytes) -> np.ndarray:
    """An XWD dump of a 24/32-bit TrueColor window as ``(h, w, 3) uint8``."""
    fields = struct.unpack(">25I", data[:100])
    header_size, width, height = fields[0], fields[4], fields[5]
    byte_order, bits_per_pixel, bytes_per_line = fields[7], fields[11], fields[12]
    red_mask, ncolors = fields[14], fields[19]
    assert bits_per_pixel == 32, f"xwd: {bits_per_pixel} bits per pixel"
    start = header_size + 12 * ncolors
    raw = np.frombuffer(data[start:start + bytes_per_line * height], dtype=np.uint8)
    pixels = raw.reshape(height, bytes_per_line)[:, : 4 * width].reshape(height, width, 4)
    if byte_order == 0:  # LSBFirst: B G R X
        pixels = pixels[..., ::-1][..., 1:]  # X R G B -> R G B
    else:
        pixels = pixels[..., 1:]
    if red_mask == 0xFF:  # red in the low byte
        pixels = pixels[..., ::-1]
    return np.ascontiguousarray(pixels)


def test_bench_measures_the_window_path(toy_character):
    """``olga bench render`` times the same loop in a Tk window where a display exists."""
    from olga.render import bench

    result = bench.measure_window(toy_character, frames=6, warmup=2, width=160, height=120)
    assert result["window_fps"] > 0, result
    assert result["window_size"] == [160, 120]
    assert result["window_path"] in ("direct", "framebuffer + blit")
    for key in ("window_draw_ms", "window_swap_ms", "window_normals_ms"):
        assert result[key] >= 0


def test_direct_frames_grab_what_the_screen_shows(view):
    """On llvmpipe animation frames go straight into the window; grab() draws the same frame
    into a framebuffer, and the window's stats name the path and its stages."""
    samples, view.samples = view.samples, 0
    try:
        view.redraw_now()
        assert view.stats["path"] == "direct" and view.stats["blit_ms"] == 0.0
        for key in ("draw_ms", "swap_ms", "display_ms"):
            assert view.stats[key] >= 0
        image = view.grab()
    finally:
        view.samples = samples
    assert image.shape == (view.winfo_height(), view.winfo_width(), 3)
    assert character_mask(image)[view.winfo_height() // 2, view.winfo_width() // 2]


def test_the_window_draws_only_what_changed_and_shows_every_pixel_of_a_full_draw(window):
    """Olga speaking in a view of her own, single-sampled (llvmpipe's animation frames): each
    frame is drawn into the kept picture only where it changed and blitted; what the view
    shows is, pixel for pixel, a full draw of the same vertices by another renderer in the
    same context.  When everything moves the view draws straight into the window instead."""
    import tkinter as tk

    from olga import charfile
    from olga.paths import CHARACTERS
    from olga.render import bench
    from olga.render.renderer import Framebuffer, Renderer
    from olga.render.tkview import DIRECT_FRAMES, TkView

    if not (CHARACTERS / "olga.glb").exists():
        pytest.skip("characters/olga.glb not built")
    olga = charfile.load(CHARACTERS / "olga.glb")
    root, _ = window
    top = tk.Toplevel(root)
    view = TkView(top, olga, width=W, height=H, samples=0)
    view.changes_only = True
    view.pack()
    deadline = time.monotonic() + 10
    while view.frames_drawn == 0 and time.monotonic() < deadline:
        pump(root)
    reference = full = None
    paths, drawn = [], []
    try:
        for i in range(8):
            motion = bench.speaking_values if i < 5 else bench.moving_values
            v = olga.evaluate(motion(olga, i / 25.0))
            n = olga.normals(v)
            view.update_vertices(v, n)
            view.redraw_now()
            paths.append(view.stats["path"])
            drawn.append(view.stats["drawn_fraction"])
            shown = view.grab()
            view.tkMakeCurrent()
            if reference is None:
                reference, full = Renderer(olga), Framebuffer(shown.shape[1], shown.shape[0], 0)
            reference.update(v, n)
            full.bind()
            reference.draw(view.camera, full.width, full.height)
            want = full.read()
            assert np.array_equal(shown, want), (i, paths[-1], drawn[-1])
    finally:
        view.tkMakeCurrent()
        for x in (reference, full):
            if x is not None:
                x.release()
        view.destroy()
        top.destroy()
    assert paths[:6] == ["framebuffer + blit"] * 6
    assert all(0.0 < d < 0.6 for d in drawn[1:5]), drawn  # the mouth and the face
    assert drawn[5] == 1.0 and paths[6:] == ["direct", "direct"] and DIRECT_FRAMES > 2
