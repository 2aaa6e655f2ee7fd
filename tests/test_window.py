"""The main window under a real X server (Xvfb): console, sliders, menu, animation loop.

Run under ``xvfb-run`` (``make test`` does); without a DISPLAY the module is skipped.
"""

from __future__ import annotations

import os
import time

import numpy as np
import pytest
from tclhelp import pump_until
from windowhelp import open_main_window, pump

pytestmark = pytest.mark.gui

if not os.environ.get("DISPLAY"):
    pytest.skip("no DISPLAY: the main-window tests need an X server (run under xvfb-run)",
                allow_module_level=True)

# keysyms of the characters typed into the console
KEYSYMS = {" ": "space", "_": "underscore", ".": "period", "-": "minus", "{": "braceleft",
           "}": "braceright", "$": "dollar", "[": "bracketleft", "]": "bracketright",
           ":": "colon", '"': "quotedbl", ";": "semicolon", "*": "asterisk", "/": "slash",
           "'": "apostrophe", "+": "plus", "=": "equal", "\\": "backslash"}


def type_keys(widget, text: str):
    """Type ``text`` into ``widget`` key by key with Tk's ``event generate``, then Return."""
    widget.focus_force()
    widget.delete("input", "end-1c")  # whatever was left on the input line
    pump(widget, 0.02)
    for ch in text:
        widget.event_generate("<KeyPress>", keysym=KEYSYMS.get(ch, ch), when="tail")
    widget.event_generate("<KeyPress>", keysym="Return", when="tail")
    pump(widget, 0.05)


def screenshot(root):
    from PIL import ImageGrab

    pump(root, 0.1)
    x, y = root.winfo_rootx(), root.winfo_rooty()
    w, h = root.winfo_width(), root.winfo_height()
    image = ImageGrab.grab(bbox=(x, y, x + w, y + h), xdisplay=os.environ["DISPLAY"])
    return np.asarray(image.convert("RGB"))


def character_mask(image):
    """Pixels that are not the background (a vertical gradient: each row's left-edge colour)."""
    background = image[:, 2:3, :].astype(int)
    return np.abs(image.astype(int) - background).sum(axis=2) > 16


def central(mask):
    """The share of the middle ninth of ``mask`` that is set (0 while the view is still too
    small to have one, as during the window's first layout)."""
    h, w = mask.shape
    middle = mask[h // 3:2 * h // 3, w // 3:2 * w // 3]
    return float(middle.mean()) if middle.size else 0.0


def view_part(app, image):
    """The 3D view's part of a screenshot of the window."""
    x = app.view_frame.winfo_rootx() - app.root.winfo_rootx()
    y = app.view_frame.winfo_rooty() - app.root.winfo_rooty()
    return image[y:y + app.view_frame.winfo_height(), x:x + app.view_frame.winfo_width()]


def _open_app():
    """A main window with the default character, drawn once (what ``olga`` opens)."""
    return open_main_window(size=(1100, 760))


@pytest.fixture(scope="module")
def app():
    window = _open_app()
    yield window
    try:
        window.quit()
    except Exception:  # already closed by the exit test
        pass


def test_window_shows_view_sliders_console(app):
    assert app.view_kind in ("opengl", "offscreen-image")
    assert set(app.panel.sliders) == {p.name for p in app.session.character.parameters}
    from olga.app.window import group_parameters

    groups = [w.cget("text") for w in app.panel.inner.winfo_children()]
    assert groups == list(group_parameters(app.session.character.parameters))
    assert groups[:2] == ["speech", "face"]
    view = character_mask(view_part(app, screenshot(app.root)))
    assert central(view) > 0.6, "no face in the middle of the 3D view"
    assert not view[:8, -8:].any(), "the character covers the corner of the face view"
    assert 0.1 < view.mean() < 0.9
    assert "olga::help" in app.console.text.get("1.0", "end")


def test_console_typing_moves_character_and_slider(app):
    before = screenshot(app.root)
    type_keys(app.console.text, "olga::param jaw_rotation 20")
    pump(app.root, 0.3)
    assert app.session.value("jaw_rotation") == 20
    assert app.panel.vars["jaw_rotation"].get() == pytest.approx(20, abs=0.05)
    after = screenshot(app.root)
    changed = np.abs(after.astype(int) - before.astype(int)).sum(axis=2) > 40
    in_view = view_part(app, changed[..., None])[..., 0]
    vh = in_view.shape[0]
    ys, _ = np.nonzero(in_view)
    assert in_view.sum() > 200, "the mouth did not open on screen"
    assert ys.mean() > vh * 0.5  # the change is in the lower half of the face


def test_console_shows_results_errors_and_puts(app):
    text = app.console.text
    type_keys(text, "puts [expr 6*7]")
    type_keys(text, "olga::param nope 1")
    type_keys(text, "proc f {} {")
    assert app.console_model.prompt == "> "
    type_keys(text, "olga::param}")
    type_keys(text, "f")
    content = text.get("1.0", "end")
    assert "\n42\n" in content
    assert "no parameter 'nope'" in content
    assert 'wrong # args: should be "olga::param name ?value?"' in content
    assert '(procedure "f" line 2)' in content  # errorInfo shown
    text.focus_force()
    text.event_generate("<KeyPress>", keysym="Up", when="tail")
    pump(text, 0.05)
    assert app.console.line == "f"
    app.console.set_line("olga::showp")
    text.event_generate("<KeyPress>", keysym="Tab", when="tail")
    pump(text, 0.05)
    assert app.console.line == "olga::showparams "


def test_wheel_scrolls_the_slider_panel(app):
    canvas = app.panel.canvas
    canvas.yview_moveto(0.0)
    pump(app.root, 0.05)
    scale = app.panel.sliders[app.session.character.parameters[0].name]
    for _ in range(5):
        scale.event_generate("<Button-5>", when="tail")
    pump(app.root, 0.1)
    assert canvas.yview()[0] > 0.0
    canvas.yview_moveto(0.0)


def test_dragging_a_slider_moves_the_character(app):
    scale = app.panel.sliders["eyelid_closure"]
    inner = app.panel.inner
    top = scale.winfo_rooty() - inner.winfo_rooty()
    app.panel.canvas.yview_moveto(max(0.0, (top - 40) / max(1, inner.winfo_height())))
    pump(app.root, 0.2)
    assert scale.winfo_viewable()
    x0, y0 = scale.coords()
    x1, _ = scale.coords(60.0)
    scale.event_generate("<ButtonPress-1>", x=int(x0), y=int(y0), when="tail")
    for i in range(1, 11):
        scale.event_generate("<B1-Motion>", x=int(x0 + (x1 - x0) * i / 10), y=int(y0),
                             state=0x100, when="tail")
    scale.event_generate("<ButtonRelease-1>", x=int(x1), y=int(y0), when="tail")
    pump(app.root, 0.3)
    assert app.session.value("eyelid_closure") == pytest.approx(60, abs=2)


def test_idle_life_keeps_the_loop_running(app):
    type_keys(app.console.text, "olga::idle on")
    pump(app.root, 0.3)
    frames = app.animator.frames
    assert pump_until(pump, app.root, lambda: app.animator.frames > frames + 5)
    assert app.animator.running


def test_trajectory_animates_sliders_then_loop_idles(app):
    type_keys(app.console.text, "olga::idle off")
    app.panel.canvas.yview_moveto(0.0)  # moving sliders are redrawn only while in view
    pump(app.root, 0.4)
    assert "mouth_width" in app.panel.visible()
    type_keys(app.console.text, "olga::traj mouth_width {1.0 80} -interp smooth")
    pump(app.root, 0.3)
    assert app.animator.running, app.console.text.get("end-8l", "end")
    mid = app.panel.vars["mouth_width"].get()
    assert 0 < mid < 80
    pump(app.root, 1.0)
    assert app.panel.vars["mouth_width"].get() == pytest.approx(80, abs=0.1)  # one step
    assert not app.animator.running  # idle when nothing moves
    frames = app.animator.frames
    pump(app.root, 0.3)
    assert app.animator.frames == frames


def test_stats_give_the_loops_stages(app):
    """``olga::stats`` and the status bar give the loop's frame rate and stages while it moves;
    the sliders move at most 15 times a second, only those in view, all once it stops."""
    type_keys(app.console.text, "olga::idle off")
    panel = app.panel
    panel.canvas.yview_moveto(1.0)  # the speech sliders scrolled away
    pump(app.root, 0.3)
    assert "mouth_width" not in panel.visible() and panel.visible()
    shown, before = [], panel.vars["mouth_width"].get()
    var = panel.vars["jaw_rotation" if "jaw_rotation" in panel.visible() else panel.visible()[0]]
    name = next(n for n, v in panel.vars.items() if v is var)
    var.trace_add("write", lambda *a: shown.append(time.monotonic()))
    type_keys(app.console.text, f"olga::traj mouth_width {{1.0 {70 if before != 70 else 60}}}; olga::traj {name} "
                                f"{{1.0 {app.session.character.param(name).max}}}")
    pump(app.root, 0.6)
    assert app.animator.running
    assert panel.vars["mouth_width"].get() == before  # out of view: not redrawn while moving
    stats = app.interp.eval("olga::stats")
    assert "fps" in stats and "tick_ms" in stats and "draw_ms" in stats
    assert "fps" in app.status.cget("text")
    pump(app.root, 1.0)
    assert not app.animator.running
    assert panel.vars["mouth_width"].get() == pytest.approx(app.session.value("mouth_width"),
                                                            abs=0.1)  # caught up at rest
    assert panel.vars["mouth_width"].get() != before
    moving = shown[:-1]  # the last one: at rest, not throttled
    assert len(moving) >= 3
    # at most 15 a second over the motion (a single gap may come a little short of 1/15 s
    # when the machine is busy: the write is timed later than the throttle's decision)
    assert (len(moving) - 1) / (moving[-1] - moving[0]) <= 15.5
    figures = app.frame_stats()
    assert figures["fps"] > 0 and figures["view"] == app.view_kind
    assert figures.get("path") in (None, "direct", "framebuffer + blit")
    panel.canvas.yview_moveto(0.0)
    type_keys(app.console.text, "olga::reset")
    pump(app.root, 0.3)


def test_menu_events_run_commands(app):
    d_face = app.session.camera.distance
    app.root.event_generate("<<camera-body>>", when="tail")
    pump(app.root, 0.2)
    assert app.session.camera.distance > d_face
    app.root.event_generate("<<camera-face>>", when="tail")
    pump(app.root, 0.2)
    assert app.session.camera.distance == pytest.approx(d_face, rel=0.05)


def test_render_from_the_window(app, tmp_path):
    out = tmp_path / "w.png"
    type_keys(app.console.text, f"olga::render -o {out} -width 200 -height 150")
    pump(app.root, 0.1)
    from PIL import Image

    image = np.asarray(Image.open(out))
    assert image.shape == (150, 200, 3) and central(character_mask(image)) > 0.6


def test_loading_a_character_rebuilds_sliders_and_view(app):
    from olga import paths

    type_keys(app.console.text, "olga::param jaw_rotation 15")
    type_keys(app.console.text, f"olga::character load {paths.default_character()}")
    pump(app.root, 0.3)
    assert app.session.value("jaw_rotation") == 0  # a fresh character, at neutral
    assert app.panel.vars["jaw_rotation"].get() == 0
    assert set(app.panel.sliders) == {p.name for p in app.session.character.parameters}
    assert character_mask(view_part(app, screenshot(app.root))).mean() > 0.1


def test_exit_closes_the_window(app):
    type_keys(app.console.text, "exit 0")
    pump(app.root, 0.2)
    assert app.interp.exit_code == 0
    import tkinter

    with pytest.raises(tkinter.TclError, match="destroyed"):
        app.root.winfo_exists()


def test_a_redraw_that_finds_the_application_ended_says_nothing():
    """A script's ``exit`` may run inside a frame (the view runs Tk's idle tasks before it
    draws); the frame then finds the application gone and returns, instead of a Tk callback
    traceback on the terminal.  (A window of its own: this one is ended.)"""
    app = _open_app()
    view = getattr(app.view, "view", None)
    if app.view_kind != "opengl" or view is None:
        pytest.skip("the OpenGL view is not in use")
    app.root.after_idle(lambda: app.interp.eval("exit 3"))
    view._display()  # runs the idle exit, then must not touch the destroyed widget
    assert app.interp.exit_code == 3
    assert not view._alive()


def test_olga_without_arguments_opens_the_main_window():
    """``olga`` opens the window with the default character; Ctrl+Q (typed with xdotool) quits."""
    import shutil
    import subprocess
    import sys

    if shutil.which("xdotool") is None:
        pytest.skip("xdotool is not installed (apt-get install xdotool)")
    proc = subprocess.Popen([sys.executable, "-m", "olga.cli"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        wid = ""
        deadline = time.monotonic() + 20
        while not wid and time.monotonic() < deadline:
            time.sleep(0.2)
            found = subprocess.run(["xdotool", "search", "--name", "^Olga"],
                                   capture_output=True, text=True)
            wid = found.stdout.split()[0] if found.stdout.split() else ""
        assert wid, "no main window appeared"
        name = subprocess.run(["xdotool", "getwindowname", wid], capture_output=True, text=True)
        assert name.stdout.strip() == "Olga — testhead" or name.stdout.startswith("Olga — ")
        time.sleep(1.0)
        subprocess.run(["xdotool", "windowfocus", "--sync", wid], capture_output=True)
        subprocess.run(["xdotool", "key", "--clearmodifiers", "ctrl+q"], check=True)
        assert proc.wait(timeout=15) == 0, proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()


def test_offscreen_image_view_when_opengl_is_not_there():
    """The fallback view (EGL images in a Tk photo) shows the character and follows commands."""
    from olga import paths, toolkit
    from olga.anim.clock import RealClock
    from olga.app.window import MainWindow, open_root
    from olga.session import Session

    root = open_root()
    session = Session(clock=RealClock())
    session.load(paths.default_character())
    interp = toolkit.make_interp(session, root=root)
    window = MainWindow(root, session, interp, view="offscreen-image", size=(900, 700))
    try:
        interp.eval("olga::idle off")
        root.geometry("+0+0")
        assert window.view_kind == "offscreen-image"
        shots = []

        def shows(test):
            shots.append(view_part(window, screenshot(root)))
            return test(shots[-1])

        def has_character(image):
            return image.size > 0 and central(character_mask(image)) > 0.6

        assert pump_until(pump, root, lambda: shows(has_character), step=0.3), "no character"
        before = shots[-1]
        window.console.type_command("olga::param jaw_rotation 20")

        def moved(image):
            return image.shape == before.shape and (np.abs(image.astype(int) - before.astype(int)).sum(axis=2) > 40).sum() > 200

        assert pump_until(pump, root, lambda: shows(moved), step=0.3), "the jaw did not move"
    finally:
        window.quit()
