"""The main window under a real X server (Xvfb): console, sliders, menu, animation loop.

Run under ``xvfb-run`` (``make test`` does); without a DISPLAY the module is skipped.
"""

from __future__ import annotations

import os
import time

import numpy as np
import pytest

pytestmark = pytest.mark.gui

if not os.environ.get("DISPLAY"):
    pytest.skip("no DISPLAY: the main-window tests need an X server (run under xvfb-run)",
                allow_module_level=True)

# keysyms of the characters typed into the console
KEYSYMS = {" ": "space", "_": "underscore", ".": "period", "-": "minus", "{": "braceleft",
           "}": "braceright", "$": "dollar", "[": "bracketleft", "]": "bracketright",
           ":": "colon", '"': "quotedbl", ";": "semicolon", "*": "asterisk", "/": "slash",
           "'": "apostrophe", "+": "plus", "=": "equal", "\\": "backslash"}


def pump(root, seconds: float = 0.05):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        root.update()
        time.sleep(0.005)


def type_keys(widget, text: str):
    """Type ``text`` into ``widget`` key by key with Tk's ``event generate``, then Return."""
    widget.focus_force()
    widget.delete("input", "end-1c")  # whatever was left on the input line
    widget.update()
    for ch in text:
        widget.event_generate("<KeyPress>", keysym=KEYSYMS.get(ch, ch), when="tail")
    widget.event_generate("<KeyPress>", keysym="Return", when="tail")
    widget.update()


def screenshot(root):
    from PIL import ImageGrab

    root.update()
    x, y = root.winfo_rootx(), root.winfo_rooty()
    w, h = root.winfo_width(), root.winfo_height()
    image = ImageGrab.grab(bbox=(x, y, x + w, y + h), xdisplay=os.environ["DISPLAY"])
    return np.asarray(image.convert("RGB"))


def skin(image):
    r, b = image[..., 0].astype(int), image[..., 2].astype(int)
    return r > b + 25


@pytest.fixture(scope="module")
def app():
    from olga import commands, paths
    from olga.anim.clock import RealClock
    from olga.app.window import MainWindow, open_root
    from olga.session import Session

    root = open_root()
    session = Session(clock=RealClock())
    session.load(paths.default_character())
    interp = commands.make_interp(session, root=root)
    window = MainWindow(root, session, interp, size=(1100, 760))
    interp.context.view = window
    root.geometry("+0+0")
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline:
        pump(root, 0.05)
        view = getattr(window.view, "view", None)
        if view is None or getattr(view, "frames_drawn", 0) > 0:
            break
    pump(root, 0.3)
    yield window
    try:
        window.quit()
    except Exception:  # already closed by the exit test
        pass


def test_window_shows_view_sliders_console(app):
    assert app.view_kind in ("opengl", "offscreen-image")
    assert set(app.panel.sliders) == {p.name for p in app.session.character.parameters}
    groups = [w.cget("text") for w in app.panel.inner.winfo_children()]
    assert groups == ["speech", "face"]
    image = screenshot(app.root)
    vx, vy = app.view_frame.winfo_rootx() - app.root.winfo_rootx(), app.view_frame.winfo_rooty() - app.root.winfo_rooty()
    vw, vh = app.view_frame.winfo_width(), app.view_frame.winfo_height()
    view = skin(image[vy:vy + vh, vx:vx + vw])
    assert view[vh // 2, vw // 2], "no face in the middle of the 3D view"
    assert 0.1 < view.mean() < 0.7
    assert "olga::help" in app.console.text.get("1.0", "end")


def test_console_typing_moves_character_and_slider(app):
    before = screenshot(app.root)
    type_keys(app.console.text, "olga::param jaw_rotation 20")
    pump(app.root, 0.3)
    assert app.session.value("jaw_rotation") == 20
    assert app.panel.vars["jaw_rotation"].get() == pytest.approx(20)
    after = screenshot(app.root)
    changed = np.abs(after.astype(int) - before.astype(int)).sum(axis=2) > 40
    vx = app.view_frame.winfo_rootx() - app.root.winfo_rootx()
    vy = app.view_frame.winfo_rooty() - app.root.winfo_rooty()
    vw, vh = app.view_frame.winfo_width(), app.view_frame.winfo_height()
    in_view = changed[vy:vy + vh, vx:vx + vw]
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
    text.update()
    assert app.console.line == "f"


def test_dragging_a_slider_moves_the_character(app):
    scale = app.panel.sliders["eyelid_closure"]
    app.panel.canvas.yview_moveto(1.0)
    pump(app.root, 0.1)
    x0, y0 = scale.coords()
    x1, _ = scale.coords(60.0)
    scale.event_generate("<ButtonPress-1>", x=int(x0), y=int(y0), when="tail")
    for i in range(1, 11):
        scale.event_generate("<B1-Motion>", x=int(x0 + (x1 - x0) * i / 10), y=int(y0),
                             state=0x100, when="tail")
    scale.event_generate("<ButtonRelease-1>", x=int(x1), y=int(y0), when="tail")
    pump(app.root, 0.3)
    assert app.session.value("eyelid_closure") == pytest.approx(60, abs=2)


def test_trajectory_animates_sliders_then_loop_idles(app):
    type_keys(app.console.text, "olga::traj mouth_width {0.4 80} -interp smooth")
    pump(app.root, 0.15)
    assert app.animator.running, app.console.text.get("end-8l", "end")
    mid = app.panel.vars["mouth_width"].get()
    assert 0 < mid < 80
    pump(app.root, 0.6)
    assert app.panel.vars["mouth_width"].get() == pytest.approx(80)
    assert not app.animator.running  # idle when nothing moves
    frames = app.animator.frames
    pump(app.root, 0.3)
    assert app.animator.frames == frames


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
    assert image.shape == (150, 200, 3) and skin(image)[75, 100]


def test_exit_closes_the_window(app):
    type_keys(app.console.text, "exit 0")
    pump(app.root, 0.2)
    assert app.interp.exit_code == 0
    import tkinter

    with pytest.raises(tkinter.TclError, match="destroyed"):
        app.root.winfo_exists()
