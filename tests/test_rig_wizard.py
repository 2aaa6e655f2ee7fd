"""The editor's Rig wizard under Xvfb: re-rigging a head from scratch takes at most 15 clicks
(counted: every press of a real mouse button on a widget, and the menu entry), and the result
passes the rig checks."""

from __future__ import annotations

import heads
import numpy as np
import pytest
from test_editor_gui import Mouse, pump

pytestmark = pytest.mark.gui


class CountingMouse(Mouse):
    def __init__(self, root):
        super().__init__(root)
        self.clicks = 0

    def drag(self, widget, points, modifier=None, button=1):
        self.clicks += 1
        super().drag(widget, points, modifier, button)


@pytest.fixture
def window(tmp_path):
    import tkinter

    from editor.commands import make_interp
    from editor.model import EditorSession
    from editor.window import EditorWindow

    scene, marks = heads.ico_head()
    path = tmp_path / "head.obj"
    scene.export(path)
    root = tkinter.Tk(className="OlgaRigWizardTest")
    root.geometry("+0+0")
    editor = EditorSession.open(path)
    interp = make_interp(editor, root=root)
    w = EditorWindow(root, interp, size=(1280, 860))
    w.autosave_delay = 3600
    for _ in range(100):
        pump(root, 0.02)
        if w.view.context_created and w.view.renderer is not None:
            break
    pump(root, 0.3)
    assert w.view.renderer is not None, "the OpenGL view did not start"
    yield w, marks, tmp_path
    if not w.closed:
        w.quit(force=True)


def _pixel(w, point):
    e = w.ctx.editor
    width, height = e.view_size
    x, y = e.camera.project(np.asarray(point, dtype=np.float64), width, height)[0]
    return int(round(x)), int(round(y))


def test_rerigging_from_scratch_takes_at_most_15_clicks(window):
    from olga.rig import checks

    w, marks, tmp = window
    mouse = CountingMouse(w.root)
    # 1: Rig > Rig wizard (the menu entry: one click)
    w.do(":open_rig_wizard")
    mouse.clicks += 1
    pump(w.root, 0.3)
    wiz = w.rig_wizard
    assert wiz is not None and wiz.hint.cget("text").startswith("upper_lip_center")
    # 2: find what the surface and proportions give
    mouse.click_button(wiz.buttons["auto"])
    placed = wiz.placed()
    assert len(placed) == len(wiz.names)
    # correct what proportions got wrong on this head: the eyes, one click to choose each in
    # the list and one on the model
    for name in ("eye_left", "eye_right"):
        i = wiz.names.index(name)
        x0, y0, bw, bh = wiz.listbox.bbox(i)
        mouse.click(wiz.listbox, x0 + bw // 2, y0 + bh // 2)
        assert wiz.current == name
        target = np.array(marks[name]) - (0, 0, 12.0) + (0, 0, 12.0)
        mouse.click(w.view, *_pixel(w, target))
        assert wiz.placed()[name].source == "click"
        assert np.linalg.norm(wiz.placed()[name].point[:2] - target[:2]) < 4.0
    # and rig
    mouse.click_button(wiz.buttons["rig"])
    pump(w.root, 0.5)
    assert mouse.clicks <= 15, mouse.clicks
    e = w.ctx.editor
    names = set(e.character.parameter_names)
    assert {"jaw_rotation", "bilabial_occlusion", "labiodental_occlusion", "tongue_tip_elevation",
            "mouth_width", "lip_rounding", "lip_protrusion", "smile", "gaze_yaw",
            "eyelid_closure"} <= names, names
    result = checks.run(e.character)
    assert all(c.ok for c in result), checks.report(result)
    assert (tmp / "head.rigged.glb").exists()
    assert w.rig_wizard is None  # closed after rigging
    print(f"re-rigged with {mouse.clicks} clicks")
