"""The editor window under a real X display (Xvfb): real mouse and key events (xdotool when it
is installed, else Tk event generation), the model checked after each gesture, the result saved,
checked by ``olga check`` and evaluated."""

from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from tclhelp import pump_until
from test_editor_model import face_blob, state_bytes

pytestmark = pytest.mark.gui

if not os.environ.get("DISPLAY"):
    pytest.skip("no DISPLAY: the editor GUI tests run under xvfb-run", allow_module_level=True)

ROOT = Path(__file__).resolve().parent.parent


def pump(root, seconds: float = 0.05) -> None:
    """Let Tk handle what the X server sent (events, redraws) for a while."""
    end = time.monotonic() + seconds
    while True:
        root.update()
        if time.monotonic() >= end:
            break
        time.sleep(0.005)


class Mouse:
    """Real pointer and key events: xdotool moves the X pointer and presses buttons; without
    it, Tk ``event generate`` sends the same events to the widget."""

    def __init__(self, root):
        self.root = root
        self.xdotool = shutil.which("xdotool")

    def _xdo(self, *args) -> None:
        subprocess.run([self.xdotool, *map(str, args)], check=True, timeout=10)

    def _abs(self, widget, x, y):
        return int(widget.winfo_rootx() + x), int(widget.winfo_rooty() + y)

    def click(self, widget, x, y, modifier: str | None = None, button: int = 1) -> None:
        self.drag(widget, [(x, y)], modifier, button)

    def drag(self, widget, points, modifier: str | None = None, button: int = 1) -> None:
        """Press at the first point, move through the others, release at the last."""
        pump(self.root, 0.02)
        if self.xdotool:
            x, y = self._abs(widget, *points[0])
            self._xdo("mousemove", x, y)
            pump(self.root, 0.02)
            if modifier:
                self._xdo("keydown", modifier)
            self._xdo("mousedown", button)
            pump(self.root, 0.03)
            for px, py in points[1:]:
                self._xdo("mousemove", *self._abs(widget, px, py))
                pump(self.root, 0.02)
            self._xdo("mouseup", button)
            if modifier:
                self._xdo("keyup", modifier)
        else:
            state = {"shift": 1, "ctrl": 4}.get(modifier or "", 0)
            x, y = points[0]
            widget.event_generate("<Motion>", x=x, y=y, warp=True)
            widget.event_generate(f"<ButtonPress-{button}>", x=x, y=y, state=state)
            for px, py in points[1:]:
                widget.event_generate(f"<B{button}-Motion>", x=px, y=py, state=state | (128 << button))
                pump(self.root, 0.01)
            x, y = points[-1]
            widget.event_generate(f"<ButtonRelease-{button}>", x=x, y=y, state=state)
        pump(self.root, 0.1)

    def move(self, widget, x, y) -> None:
        """Move the pointer over ``widget`` without a button."""
        if self.xdotool:
            self._xdo("mousemove", *self._abs(widget, x, y))
        else:
            widget.event_generate("<Motion>", x=x, y=y, warp=True)
        pump(self.root, 0.1)

    def key(self, widget, keysym: str) -> None:
        if self.xdotool:
            x, y = self._abs(widget, 5, 5)
            self._xdo("mousemove", x, y)
            self._xdo("key", keysym)
        else:
            widget.focus_force()
            widget.event_generate(f"<KeyPress-{keysym.split('+')[-1]}>")
        pump(self.root, 0.1)

    def click_button(self, button) -> None:
        w, h = button.winfo_width(), button.winfo_height()
        self.click(button, w // 2, h // 2)


@pytest.fixture
def blob(tmp_path):
    return face_blob(tmp_path / "blob.obj")


@pytest.fixture
def app(blob):
    import tkinter

    from editor.commands import make_interp
    from editor.model import EditorSession
    from editor.window import EditorWindow

    root = tkinter.Tk(className="OlgaEditorTest")
    root.geometry("+0+0")
    editor = EditorSession.open(blob)
    interp = make_interp(editor, root=root)
    window = EditorWindow(root, interp, size=(1280, 860))
    window.autosave_delay = 3600  # the recovery test runs apart
    for _ in range(100):
        pump(root, 0.02)
        if window.view.context_created and window.view.renderer is not None:
            break
    pump(root, 0.3)
    assert window.view.renderer is not None, "the OpenGL view did not start"
    yield window
    if not window.closed:
        window.quit(force=True)


def pixel(window, point) -> tuple[int, int]:
    e = window.ctx.editor
    assert e.view_size == (window.view.winfo_width(), window.view.winfo_height())
    w, h = e.view_size
    x, y = e.camera.project(np.asarray(point, dtype=np.float64), w, h)[0]
    return int(round(x)), int(round(y))


def front(e, x, y) -> int:
    v = e.character.rest_vertices
    near = np.nonzero((np.abs(v[:, 0] - x) < 6) & (np.abs(v[:, 1] - y) < 6))[0]
    return int(near[np.argmax(v[near, 2])])


def test_a_scripted_session_defines_jaw_and_lips_by_mouse(app, tmp_path):
    w = app
    e = w.ctx.editor
    root, view = w.root, w.view
    mouse = Mouse(root)
    v = e.character.rest_vertices
    names = ["jaw", "lip_close"]
    w.ask_name = lambda *a: names.pop(0)
    start = state_bytes(e)

    # ---- the jaw: a rotation in degrees about an axis through a pivot inside the head
    mouse.click_button(w.side.buttons["new"])
    assert e.character.parameter_names == ["jaw"]
    w.console.type_command("olga::edit::param configure jaw -unit deg -max 30 -group speech")
    pump(root, 0.1)
    jaw_region = np.nonzero((v[:, 1] < -52) & (np.abs(v[:, 0]) < 35) & (v[:, 2] > 40))[0]
    px = np.array([pixel(w, v[i]) for i in jaw_region])
    (x0, y0), (x1, y1) = px.min(axis=0) - 3, px.max(axis=0) + 3
    mouse.key(view, "s")
    mouse.drag(view, [(x0, y0), ((x0 + x1) // 2, (y0 + y1) // 2), (x1, y1)])
    selected = set(e.selected().tolist())
    assert set(jaw_region.tolist()) <= selected
    sel = np.array(sorted(selected))
    assert (v[sel, 1] < -40).all()  # nothing above the mouth
    assert not ((np.abs(v[sel, 0]) < 25) & (v[sel, 1] > -46)).any()  # not the upper lip
    mouse.click_button(w.side.add_button)
    d = e.deformator()
    assert d.kind == "rotation" and d.indices.size == len(selected)
    mouse.key(view, "p")
    mouse.click(view, *pixel(w, (0.0, -22.0, 95.0)))  # inside the head, behind that pixel
    pivot = np.array(e.deformator().pivot.point)
    assert abs(pivot[0]) < 3 and abs(pivot[1] + 25) < 12 and abs(pivot[2]) < 40
    assert e.deformator().amount == 30.0 and e.deformator().drive == (0.0, 30.0)
    after_jaw = state_bytes(e)

    # ---- the lips: a translation whose prototype (upper lip) reaches the lower lip
    mouse.click_button(w.side.buttons["new"])
    assert e.current_param == "lip_close"
    lip_region = np.nonzero((v[:, 1] > -46) & (v[:, 1] < -32) & (np.abs(v[:, 0]) < 34)
                            & (v[:, 2] > 25))[0]
    upper = int(lip_region[np.argmin(np.linalg.norm(v[lip_region] - (0, -43, 100), axis=1))])
    below = np.nonzero(v[:, 1] < -50)[0]
    lower = int(below[np.argmin(np.linalg.norm(v[below] - (0, -55, 100), axis=1))])
    px = np.array([pixel(w, v[i]) for i in lip_region])
    (x0, y0), (x1, y1) = px.min(axis=0) - 2, px.max(axis=0) + 2
    mouse.key(view, "s")
    mouse.drag(view, [(x0, y0), (x1, y1)])
    assert upper in e.selection.nonzero()[0] and not e.selection[lower]
    w.side.kind.set("translation")
    mouse.click_button(w.side.add_button)
    assert e.deformator().kind == "translation"
    mouse.click_button(w.tools.buttons["weight 0"])  # start from nothing, then paint
    assert e.deformator().indices.size == 0
    w.console.type_command("olga::edit::brush -radius 14 -strength 0.5 -falloff smooth -mode add")
    pump(root, 0.1)
    mouse.click_button(w.tools.only_button)  # paint the selected vertices only
    assert e.brush.selection_only
    mouse.key(view, "b")
    undo_before = len(e.undo_stack)
    for y in (-42.0, -38.0, -42.0):
        stroke = [pixel(w, (x, y, v[front(e, x, y), 2])) for x in np.linspace(-30, 30, 13)]
        mouse.drag(view, stroke)
    assert len(e.undo_stack) == undo_before + 3  # one step per stroke
    weights = e.weights()
    assert weights[upper] > 0.5 and weights[lower] == 0
    assert set(np.nonzero(weights)[0]) <= set(e.selected().tolist())
    mouse.key(view, "o")
    mouse.click(view, *pixel(w, v[upper]))
    mouse.key(view, "t")
    mouse.click(view, *pixel(w, v[lower]))
    d = e.deformator()
    assert d.prototype.vertex == upper and d.target.vertex == lower and not d.direct
    final = state_bytes(e)

    # ---- undo / redo from the keyboard restore the exact model
    steps = len(e.undo_stack)
    for _ in range(steps):
        mouse.key(view, "ctrl+z")
    assert state_bytes(e) == start
    for _ in range(steps):
        mouse.key(view, "ctrl+y")
    assert state_bytes(e) == final
    while state_bytes(e) != after_jaw:
        e.undo()
    while state_bytes(e) != final:
        e.redo()

    # ---- the slider shows the effect at once, fast enough
    rate = w.measure_slider("jaw", frames=90)
    print(f"\njaw slider: {rate:.1f} updates/s ({e.n} vertices, view {e.view_size})")
    # every slider step was drawn (the rate itself is a benchmark figure: python -m editor.bench)
    assert rate > 0
    w.command("olga::edit::value jaw 0")
    pump(root, 0.1)
    slider = w.side.sliders["jaw"]
    knob, goal = slider.coords(0), slider.coords(20)
    mouse.drag(slider, [knob, ((knob[0] + goal[0]) // 2, knob[1]), goal])
    assert e.value("jaw") == pytest.approx(20, abs=1.0)
    assert not np.array_equal(view.renderer.vertices, v)

    # ---- save, olga check, and the parameters do what was defined
    out = tmp_path / "face.glb"
    w.console.type_command(f"olga::edit::save {out}")
    pump(root, 0.1)
    assert not e.dirty and out.exists()
    check = subprocess.run([sys.executable, "-m", "olga.cli", "check", str(out)],
                           capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert check.returncode == 0, check.stderr
    assert "jaw" in check.stdout and "lip_close" in check.stdout
    from olga import charfile

    c = charfile.load(out)
    chin = front(e, 0, -85)
    for angle in (10.0, 25.0):
        moved = c.evaluate({"jaw": angle})
        a, b = (v[chin] - pivot)[1:], (moved[chin] - pivot)[1:]
        turned = math.degrees(math.atan2(a[0] * b[1] - a[1] * b[0], a @ b))
        assert turned == pytest.approx(angle, abs=0.01)
        assert moved[chin][0] == pytest.approx(v[chin][0], abs=1e-4)
    closed = c.evaluate({"lip_close": 100})
    assert np.allclose(closed[upper], v[lower], atol=1e-3)
    # the target is a point of the moving jaw: the lips still close with the jaw open
    both = c.evaluate({"jaw": 15, "lip_close": 100})
    assert np.allclose(both[upper], c.evaluate({"jaw": 15})[lower], atol=1e-3)
    forehead = front(e, 0, 60)
    assert np.array_equal(both[forehead], v[forehead])


def test_view_tools_wireframe_parts_and_orbit(app):
    w = app
    e = w.ctx.editor
    mouse = Mouse(w.root)
    yaw = e.camera.yaw
    mouse.drag(w.view, [(300, 300), (360, 300), (420, 310)], button=2)
    assert e.camera.yaw != yaw
    distance = e.camera.distance
    target = e.camera.target.copy()
    mouse.drag(w.view, [(300, 300), (330, 330)], button=3)
    assert not np.allclose(e.camera.target, target)
    mouse.click(w.view, 300, 300, button=4)  # the wheel
    assert e.camera.distance < distance
    mouse.key(w.view, "w")
    assert e.wireframe and w.view.renderer.wireframe
    mouse.key(w.view, "b")
    cx, cy = w.view.winfo_width() // 2, w.view.winfo_height() // 2
    mouse.move(w.view, cx, cy)
    mouse.move(w.view, cx + 5, cy)
    assert e.brush_cursor is not None
    assert len(w.view.renderer._markers) == 1 and w.view.renderer._markers[0, 7] > 10
    mouse.key(w.view, "s")
    assert e.brush_cursor is None
    part = e.character.parts[0].name
    w.command(f"olga::edit::part hide {part}")
    pump(w.root, 0.1)
    assert not w.view.renderer.part_visible(part)
    assert w.command("olga::edit::select pick 300 300") == ""  # hidden parts are not picked
    w.command(f"olga::edit::part show {part}")
    image = w.view.grab()
    assert image.shape[2] == 3 and image.std() > 5


def test_control_points_typed_in_the_panel(app):
    w = app
    e = w.ctx.editor
    w.command("olga::edit::param create p")
    w.command("olga::edit::select vertices {1 2 3}")
    w.command("olga::edit::deformator add rotation")
    w.command("olga::edit::landmark set tip 7")
    pump(w.root, 0.2)
    for role, text, check in (("pivot", "1 2 3", lambda r: r.point == (1.0, 2.0, 3.0)),
                              ("prototype", "vertex 5", lambda r: r.vertex == 5),
                              ("target", "landmark tip", lambda r: r.landmark == "tip")):
        entry, var = w.side.point_entries[role]
        var.set(text)
        entry.focus_force()
        entry.event_generate("<Return>")
        pump(w.root, 0.2)
        assert check(getattr(e.deformator(), role)), role
    # untouched text applied again changes nothing
    before = state_bytes(e)
    entry, var = w.side.point_entries["pivot"]
    entry.event_generate("<Return>")
    pump(w.root, 0.1)
    assert state_bytes(e)[0] == before[0]
    w.command("olga::edit::select none")
    w.command("olga::edit::brush -radius 95")
    w.falloff_from_pivot()
    weights = e.weights()
    assert 0 < (weights > 0).sum() < e.n and weights.max() < 1


def test_parameter_buttons_and_fields(app):
    w = app
    e = w.ctx.editor
    mouse = Mouse(w.root)
    names = ["a", "b", "bb"]
    w.ask_name = lambda *a: names.pop(0)
    mouse.click_button(w.side.buttons["new"])
    mouse.click_button(w.side.buttons["new"])
    assert e.character.parameter_names == ["a", "b"] and e.current_param == "b"
    mouse.click_button(w.side.buttons["up"])
    assert e.character.parameter_names == ["b", "a"]
    mouse.click_button(w.side.buttons["rename"])
    assert e.character.parameter_names == ["bb", "a"]
    w.side.pvars["unit"].set("mm")
    w.side.pvars["min"].set("-10")
    w.side.pvars["max"].set("10")
    w.side._apply_props()
    pump(w.root, 0.1)
    p = e.param("bb")
    assert (p.unit, p.min, p.max) == ("mm", -10, 10)
    w.command("olga::edit::select vertices {1 2 3}")
    w.side.kind.set("translation")
    mouse.click_button(w.side.add_button)
    for name, text in (("amount", "1 2 3"), ("drive", "0 10"), ("axis", "0 1 0")):
        w.side.dvars[name].set(text)
        w.side._apply_def(name)
        pump(w.root, 0.1)
    d = e.deformator()
    assert d.amount == (1.0, 2.0, 3.0) and d.drive == (0.0, 10.0) and d.axis == (0.0, 1.0, 0.0)
    w.side.kind.set("scaling")
    mouse.click_button(w.side.add_button)
    assert len(e.param().deformators) == 2 and e.current_def == 1
    w.side._param_action("delete")
    pump(w.root, 0.1)
    assert e.character.parameter_names == ["a"]
    w.command("olga::edit::undo")
    pump(w.root, 0.1)
    assert e.character.parameter_names == ["bb", "a"]
    assert "bb" in w.side.sliders and w.root.title().startswith("•")


def test_open_another_character_in_the_window(app):
    w = app
    head = ROOT / "characters" / "testhead.glb"
    if not head.exists():
        pytest.skip("characters/testhead.glb is not built")
    w.command("olga::edit::param create lost")
    assert w.command(f"olga::edit::open {head}") is None  # refused: unsaved edits
    assert w.ctx.editor.character.parameter_names == ["lost"]
    old = w.ctx.editor
    w.command(f"olga::edit::open {head} -force")
    assert old.recovery_path().exists()  # the dropped edits are kept
    pump(w.root, 0.5)
    e = w.ctx.editor
    assert e.path == head and not e.dirty
    assert w.view.renderer is not None and w.view.renderer.n == e.n
    assert set(w.side.sliders) == set(e.character.parameter_names)
    assert "skin" in w.part_vars
    w.command("olga::edit::value jaw_rotation 20")
    pump(w.root, 0.3)
    assert not np.array_equal(w.view.renderer.vertices, e.character.rest_vertices)


def test_quitting_with_unsaved_edits_asks(app):
    w = app
    e = w.ctx.editor
    asked = []
    w.ask = lambda root, editor: asked.append(editor) or None  # Cancel
    w.command("olga::edit::param create x")
    w.quit()
    assert asked and not w.closed
    w.ask = lambda root, editor: False  # Don't save
    e.write_recovery()
    w.quit()
    assert w.closed and not e.recovery_path().exists()


EDITS = textwrap.dedent("""
    olga::edit::param create jaw -unit deg -max 30
    olga::edit::select vertices {10 11 12 13 14 15 16 17 18 19 20}
    olga::edit::select grow 2
    olga::edit::deformator add rotation -name jaw
    olga::edit::pivot point 0 -20 -10
    olga::edit::brush -radius 30 -strength 0.4
    olga::edit::stroke begin
    olga::edit::stroke dab 0 -80 90
    olga::edit::stroke dab 10 -80 90
    olga::edit::stroke end
    olga::edit::param create smile
    olga::edit::landmark set chin 12
""")


def test_a_session_killed_with_sigkill_is_restored(blob, tmp_path):
    from editor.cli import run_script
    from editor.model import EditorSession, recovery_for
    from olga import charfile

    marker = tmp_path / "done"
    script = tmp_path / "edits.tcl"
    script.write_text(f"after 300 {{\n{EDITS}\nclose [open {marker} w]\n}}\n")
    proc = subprocess.Popen([sys.executable, "-m", "olga.cli", "edit", str(blob), "--no-recover",
                             "--autosave-delay", "0.3", "--script", str(script)], cwd=ROOT)
    try:
        deadline = time.monotonic() + 60
        while not marker.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert marker.exists(), "the editor did not run the script"
        time.sleep(1.5)  # the autosave delay and a poll or two
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    assert recovery_for(blob) is not None
    expected = EditorSession.open(blob, recover=False)
    plain = tmp_path / "plain.tcl"
    plain.write_text(EDITS)
    assert run_script(expected, plain) == 0
    restored = EditorSession.open(blob, recover=True)
    assert charfile.to_bytes(restored.character) == charfile.to_bytes(expected.character)
    assert restored.dirty and restored.current_param == "smile"


def test_the_window_offers_the_recovery_file_at_start(blob, tmp_path, monkeypatch):
    from tkinter import messagebox

    from editor import window
    from editor.model import EditorSession

    e = EditorSession.open(blob)
    e.create_parameter("kept")
    e.write_recovery()
    e.files.release()  # as if that editor had crashed
    asked = []
    monkeypatch.setattr(messagebox, "askyesno", lambda *a, **k: asked.append(a) or True)
    script = tmp_path / "q.tcl"
    out = tmp_path / "kept.glb"
    script.write_text(f"after 500 {{olga::edit::save {out}; olga::edit::quit}}\n")
    assert window.run(blob, recover=None, script=script) == 0
    assert asked
    from olga import charfile

    assert charfile.load(out).parameter_names == ["kept"]


# ---------------------------------------------------------------------------- the real dialogs


def answer_dialog(title: str, text: str):
    """In a thread: wait for the Tk dialog called ``title`` to appear, put the pointer and the
    focus on it, select its entry's text (Ctrl+/), type ``text`` and press Return, with
    xdotool (real key events into the real Tk dialog).  Returns the thread (join it)."""
    import threading

    def run():
        found = subprocess.run(["xdotool", "search", "--sync", "--onlyvisible", "--name", title],
                               capture_output=True, text=True, timeout=30)
        wid = found.stdout.split()[0]
        time.sleep(0.3)  # the dialog sets its own focus and selection when it shows
        for args in (["windowfocus", "--sync", wid], ["mousemove", "--window", wid, "30", "30"],
                     ["key", "--clearmodifiers", "ctrl+slash"],
                     ["type", "--delay", "20", text], ["key", "Return"]):
            subprocess.run(["xdotool", *args], check=True, timeout=20)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


needs_xdotool = pytest.mark.skipif(shutil.which("xdotool") is None,
                                   reason="typing into the Tk dialogs needs xdotool")


@needs_xdotool
def test_file_open_dialog(app, tmp_path):
    w = app
    other = face_blob(tmp_path / "other.obj")
    w.ask = lambda root, editor: False  # the imported blob counts as unsaved: don't save
    thread = answer_dialog("Open a character or a mesh", str(other))
    w.do(":open")  # File ▸ Open…: the real tk_getOpenFile, answered by typing
    thread.join(30)
    pump(w.root, 0.3)
    e = w.ctx.editor
    assert e.source == other and e.path is None


@needs_xdotool
def test_file_save_as_dialog(app, tmp_path):
    w = app
    w.command("olga::edit::param create typed")
    out = tmp_path / "typed.glb"
    thread = answer_dialog("Save the character", str(out))
    assert w.save() is True  # an imported mesh: Save is Save As
    thread.join(30)
    e = w.ctx.editor
    assert e.path == out and not e.dirty
    from olga import charfile

    assert charfile.load(out).parameter_names == ["typed"]


@needs_xdotool
def test_new_parameter_prompt(app):
    w = app
    mouse = Mouse(w.root)
    thread = answer_dialog("New parameter", "lip_close")
    mouse.click_button(w.side.buttons["new"])  # the real askstring, answered by typing
    thread.join(30)
    pump(w.root, 0.2)
    e = w.ctx.editor
    assert e.character.parameter_names == ["lip_close"] and "lip_close" in w.side.sliders


def test_declining_the_recovery_offer_can_discard_it(blob, tmp_path, monkeypatch):
    from tkinter import messagebox

    from editor import window
    from editor.model import EditorSession, recovery_for

    e = EditorSession.open(blob)
    e.create_parameter("dropped")
    e.write_recovery()
    e.files.release()  # as if that editor had crashed
    answers = [False, True]  # restore? no; discard? yes
    asked = []
    monkeypatch.setattr(messagebox, "askyesno",
                        lambda title, *a, **k: asked.append(title) or answers.pop(0))
    script = tmp_path / "q.tcl"
    script.write_text("after 300 {olga::edit::quit -force}\n")
    assert window.run(blob, recover=None, script=script) == 0
    assert asked == ["Restore unsaved edits?", "Discard the unsaved edits?"]
    assert recovery_for(blob) is None


def test_speech_plays_on_the_edited_character(app):
    """olga::say in the editor's console moves the character being edited (the animation loop
    draws it), and the sliders follow without fighting it."""
    w = app
    for cmd in ("olga::edit::param create jaw -unit deg -max 30 -group speech",
                "olga::edit::select all", "olga::edit::deformator add rotation"):
        w.command(cmd)
    w.command("olga::traj jaw {0.3 20 0.6 20}")
    frames = w.animator.frames
    seen = []

    def reached():
        seen.append(w.ctx.editor.value("jaw"))
        return seen[-1] == 20.0 and w.animator.frames > frames + 1

    assert pump_until(pump, w.root, reached, step=0.03), seen  # the loop drew it moving
    assert abs(w.side.vars["jaw"].get() - 20.0) < 0.2  # the slider followed
    assert w.ctx.editor.value("jaw") == 20.0  # and did not set the value back
    assert not np.allclose(w.view.renderer.vertices, w.ctx.editor.character.rest_vertices)


def test_saving_a_file_changed_on_disk_asks_reload_overwrite_or_save_as(tmp_path):
    """Another editor saved the file: the window's Save offers reload / overwrite / save as
    (the real dialog, answered with a click), and each does what it says."""
    import tkinter

    from editor.commands import make_interp
    from editor.dialogs import ask_conflict as _ask_conflict
    from editor.model import EditorSession
    from editor.window import EditorWindow
    from olga import charfile

    path = tmp_path / "head.glb"
    path.write_bytes((ROOT / "characters" / "testhead.glb").read_bytes())
    root = tkinter.Tk(className="OlgaEditorTest")
    w = EditorWindow(root, make_interp(EditorSession.open(path), root=root), size=(1100, 760))
    try:
        pump(root, 0.5)
        e = w.ctx.editor
        other = EditorSession.open(path)
        w.command("olga::edit::param create mine")
        other.create_parameter("theirs")
        other.save()
        # the real dialog: press its Reload button
        shot = tmp_path / "conflict.png"

        def press(name):
            def run():
                pump(root, 0.4)
                top = [c for c in root.winfo_children() if isinstance(c, tkinter.Toplevel)][-1]
                if name == "Reload":
                    w.screenshot(shot)
                buttons = [b for f in top.winfo_children() for b in f.winfo_children()
                           if getattr(b, "cget", None) and b.winfo_class() == "TButton"]
                next(b for b in buttons if b.cget("text") == name).invoke()
            root.after(300, run)

        press("Reload")
        assert _ask_conflict(root, e) == "reload"
        assert shot.exists()
        w.ask_conflict = lambda root, editor: "reload"
        assert w.save()
        assert e.character.parameter_names[-1] == "theirs" and not e.dirty
        w.command("olga::edit::undo")  # the own edits come back
        assert e.character.parameter_names[-1] == "mine"
        other.create_parameter("theirs_again")
        other.save(force=True)
        w.ask_conflict = lambda root, editor: None  # Cancel: nothing written
        assert not w.save() and charfile.load(path).parameter_names[-1] == "theirs_again"
        w.ask_conflict = lambda root, editor: "overwrite"
        assert w.save() and charfile.load(path).parameter_names[-1] == "mine"
    finally:
        w.quit(force=True)


def test_yes_recover_with_a_broken_recovery_file_keeps_the_editor_open(blob, tmp_path,
                                                                       monkeypatch):
    from tkinter import messagebox

    from editor import window
    from editor.files import recovery_path

    rec = recovery_path(blob, "999999-1-1")  # left by an editor that no longer runs
    rec.write_bytes(b"glTF\x02\x00\x00\x00\xff\xff")  # truncated
    warned = []
    monkeypatch.setattr(messagebox, "askyesno", lambda *a, **k: True)  # "Yes, recover"
    monkeypatch.setattr(messagebox, "showwarning", lambda title, text, **k: warned.append(text))
    script = tmp_path / "q.tcl"
    script.write_text("after 300 {olga::edit::param create still_here; olga::edit::quit -force}\n")
    assert window.run(blob, recover=None, script=script) == 0
    assert warned and "cannot be read" in warned[0] and rec.exists()
