"""The editor's widget-free model and its Tcl commands (no display, no GL)."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from editor import meshops
from editor.model import EditorError, EditorSession, recovery_for, recovery_path
from olga import charfile
from olga.errors import OlgaError


def face_blob(path: Path) -> Path:
    """A face-like blob written by trimesh (not by hand): an icosphere stretched to a head,
    a nose and a chin pushed out, a mouth slit cut at y = -48 mm.  Millimetres, faces +Z."""
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    v = m.vertices * np.array([80.0, 105.0, 92.0])
    front = v[:, 2] > 0
    v[:, 2] += 22 * np.exp(-((v[:, 0] / 14) ** 2 + ((v[:, 1] + 5) / 18) ** 2)) * front
    v[:, 2] += 10 * np.exp(-((v[:, 0] / 30) ** 2 + ((v[:, 1] + 80) / 20) ** 2)) * front
    c = v[m.faces].mean(axis=1)
    mouth = (np.abs(c[:, 0]) < 28) & (np.abs(c[:, 1] + 48) < 3.5) & (c[:, 2] > 0)
    trimesh.Trimesh(v, m.faces[~mouth], process=False).export(path)
    return path


@pytest.fixture
def blob(tmp_path) -> Path:
    return face_blob(tmp_path / "blob.obj")


@pytest.fixture
def editor(blob) -> EditorSession:
    return EditorSession.open(blob)


def front_vertex(e: EditorSession, x: float, y: float) -> int:
    """The frontmost vertex near (x, y)."""
    v = e.character.rest_vertices
    near = np.nonzero((np.abs(v[:, 0] - x) < 6) & (np.abs(v[:, 1] - y) < 6))[0]
    return int(near[np.argmax(v[near, 2])])


def state_bytes(e: EditorSession) -> tuple[bytes, bytes, str | None, int | None]:
    return (charfile.to_bytes(e.character), e.selection.tobytes(), e.current_param, e.current_def)


def make_jaw(e: EditorSession) -> None:
    """Jaw rotation in degrees: lower face (y < -50, in front) turns about an axis through the
    jaw joints."""
    v = e.character.rest_vertices
    e.create_parameter("jaw", unit="deg", min=0, max=30)
    e.select_vertices(np.nonzero((v[:, 1] < -50) & (v[:, 2] > -20))[0])
    e.add_deformator("rotation", name="jaw")
    e.set_point("pivot", point=(0.0, -20.0, -10.0))
    e.set_axis([1.0, 0.0, 0.0])
    e.set_amount([30.0])


# ---------------------------------------------------------------------------- mesh maths


def test_falloffs_are_one_at_the_centre_and_zero_at_the_radius():
    t = np.array([0.0, 0.5, 1.0, 2.0])
    for kind in meshops.FALLOFFS:
        f = meshops.falloff(t, kind)
        assert f[0] == pytest.approx(1.0) and f[2] == 0.0 and f[3] == 0.0
        assert 0.0 <= f[1] <= 1.0
    with pytest.raises(ValueError, match="unknown falloff"):
        meshops.falloff(t, "cubic")


def test_pick_finds_the_front_surface(editor):
    v = editor.character.rest_vertices
    hit = meshops.pick((0, 0, 1000), (0, 0, -1), v, editor.character.triangles)
    assert hit is not None
    point, _, vertex = hit
    assert point[2] == pytest.approx(v[:, 2][np.abs(v[:, 0]) < 3].max(), abs=3)
    assert np.linalg.norm(v[vertex] - point) < 15
    inside = meshops.pick_inside((0, 0, 1000), (0, 0, -1), v, editor.character.triangles)
    assert abs(inside[2]) < 20  # half-way through the head
    assert meshops.pick((0, 0, 1000), (0, 0, 1), v, editor.character.triangles) is None


def test_grow_and_shrink_follow_the_mesh(editor):
    e = editor
    start = front_vertex(e, 0, 30)
    e.select_vertices([start])
    ring1 = e.grow_selection()
    assert 4 <= ring1 - 1 <= 7  # an icosphere vertex has 5 or 6 neighbours
    ring2 = e.grow_selection()
    assert ring2 > ring1
    assert e.shrink_selection() <= ring1
    assert e.selection[start]


def test_mirror_map_of_a_symmetric_mesh(editor):
    m = editor.mirror_map()
    v = editor.character.rest_vertices
    assert (m >= 0).all()
    assert np.allclose(v[m][:, 0], -v[:, 0], atol=0.01)
    assert np.array_equal(m[m], np.arange(len(v)))


# ---------------------------------------------------------------------------- the session


def test_imported_mesh_needs_save_as_and_is_dirty(editor, tmp_path):
    assert editor.path is None and editor.dirty
    with pytest.raises(EditorError, match="save it as a character file"):
        editor.save()
    with pytest.raises(EditorError, match=r"\.glb"):
        editor.save(tmp_path / "x.obj")
    out = editor.save(tmp_path / "face.glb")
    assert not editor.dirty and editor.path == out
    assert charfile.load(out).n_vertices == editor.n


def test_jaw_rotation_turns_the_chin_by_the_angle(editor):
    e = editor
    make_jaw(e)
    chin = front_vertex(e, 0, -85)
    rest = e.character.rest_vertices
    moved = e.character.evaluate({"jaw": 20})
    pivot = np.array([0.0, -20.0, -10.0])
    a, b = rest[chin] - pivot, moved[chin] - pivot
    angle = math.degrees(math.atan2(np.cross(a, b)[0], a @ b))
    assert angle == pytest.approx(20.0, abs=0.01)
    forehead = front_vertex(e, 0, 60)
    assert np.array_equal(moved[forehead], rest[forehead])


def test_lip_closing_translation_reaches_its_target(editor):
    e = editor
    upper, lower = front_vertex(e, 0, -44), front_vertex(e, 0, -53)
    e.create_parameter("lip_close", unit="%", group="speech")
    e.select_vertices([upper])
    e.grow_selection(2)
    e.add_deformator("translation")
    e.set_point("prototype", vertex=upper)
    e.set_point("target", vertex=lower)
    v = e.character.rest_vertices
    e.weights_falloff(v[upper], radius=25.0)
    closed = e.character.evaluate({"lip_close": 100})
    assert np.allclose(closed[upper], v[lower], atol=1e-3)
    half = e.character.evaluate({"lip_close": 50})
    assert np.allclose(half[upper], (v[upper] + v[lower]) / 2, atol=1e-3)


def test_undo_redo_restore_the_exact_model(editor, tmp_path):
    e = editor
    states = [state_bytes(e)]
    make_jaw(e)
    states.append(state_bytes(e))
    e.create_parameter("smile_left", group="face")
    e.select_vertices([front_vertex(e, 25, -40)])
    e.grow_selection(3)
    e.add_deformator("translation")
    e.set_amount([3.0, 4.0, 2.0])
    e.begin_stroke()
    for x in np.linspace(15, 35, 6):
        e.dab(e.character.rest_vertices[front_vertex(e, x, -40)])
    e.end_stroke()
    e.mirror_parameter("smile_right")
    e.set_landmark("chin", front_vertex(e, 0, -85))
    e.rename_parameter("jaw", "jaw_open")
    e.move_parameter("jaw_open", -1)
    states.append(state_bytes(e))
    steps = len(e.undo_stack)
    final = state_bytes(e)
    for _ in range(steps):
        e.undo()
    assert state_bytes(e) == states[0]
    with pytest.raises(EditorError, match="nothing to undo"):
        e.undo()
    for _ in range(steps):
        e.redo()
    assert state_bytes(e) == final
    # a new edit after undo drops the redo stack
    e.undo()
    e.delete_parameter("smile_right")
    with pytest.raises(EditorError, match="nothing to redo"):
        e.redo()


def test_a_brush_stroke_is_one_undo_step(editor):
    e = editor
    e.create_parameter("p")
    e.add_deformator("translation")
    before = state_bytes(e)
    n = len(e.undo_stack)
    e.configure_brush(radius=12, strength=0.3, mode="add")
    e.begin_stroke()
    centre = e.character.rest_vertices[front_vertex(e, 0, 20)]
    for k in range(5):
        e.dab(centre + (2 * k, 0, 0))
    e.end_stroke()
    w = e.weights()
    assert len(e.undo_stack) == n + 1
    assert 0 < w.max() <= 1.0 and (w > 0).sum() > 5
    e.configure_brush(mode="smooth", strength=1.0)
    e.dab(centre)
    assert len(e.undo_stack) == n + 2
    e.configure_brush(mode="subtract")
    e.dab(centre)
    assert e.weights()[front_vertex(e, 0, 20)] < w[front_vertex(e, 0, 20)]
    e.undo(), e.undo(), e.undo()
    assert state_bytes(e) == before


def test_dirty_follows_the_saved_state(editor, tmp_path):
    e = editor
    path = e.save(tmp_path / "f.glb")
    assert not e.dirty
    e.select_vertices([1, 2, 3])
    assert not e.dirty  # selection is not the document
    e.create_parameter("a")
    assert e.dirty
    e.undo()
    assert not e.dirty
    e.redo()
    e.save()
    assert not e.dirty and charfile.load(path).has_param("a")


def test_edits_that_fail_change_nothing(editor):
    e = editor
    e.create_parameter("a")
    before = state_bytes(e)
    n = len(e.undo_stack)
    with pytest.raises(EditorError, match="already a parameter"):
        e.create_parameter("a")
    with pytest.raises(EditorError, match="neutral value"):
        e.configure_parameter("a", neutral=500)
    e.add_deformator("rotation")
    with pytest.raises(EditorError, match="needs a pivot"):
        e.clear_point("pivot")
    with pytest.raises(EditorError, match="out of range"):
        e.set_point("prototype", vertex=10**6)
    with pytest.raises(EditorError, match="no landmark"):
        e.set_point("target", landmark="nowhere")
    e.undo()
    assert state_bytes(e) == before and len(e.undo_stack) == n


def test_parameters_and_deformators_create_rename_delete_reorder(editor):
    e = editor
    for name in ("a", "b", "c"):
        e.create_parameter(name)
    e.move_parameter("c", 0)
    assert e.character.parameter_names == ["c", "a", "b"]
    e.rename_parameter("a", "aa")
    e.delete_parameter("b")
    assert e.character.parameter_names == ["c", "aa"]
    e.set_current("c")
    e.add_deformator("translation", name="one")
    e.add_deformator("scaling", name="two")
    e.move_deformator(1, 0)
    assert [d.name for d in e.param().deformators] == ["two", "one"]
    e.set_current("c", 1)
    e.rename_deformator("uno")
    e.set_kind("rotation")
    assert e.deformator().kind == "rotation" and e.deformator().pivot is not None
    e.delete_deformator(0)
    assert [d.name for d in e.param().deformators] == ["uno"]
    e.configure_parameter("c", unit="mm", min=-5, max=5, neutral=0, group="face")
    p = e.param("c")
    assert (p.unit, p.min, p.max, p.neutral, p.group) == ("mm", -5, 5, 0, "face")


def test_target_and_direct_mode(editor):
    e = editor
    v = e.character.rest_vertices
    e.create_parameter("raise")
    tip = front_vertex(e, 0, 60)
    e.select_vertices([tip])
    e.add_deformator("translation")
    e.set_point("target", point=tuple(v[tip] + (0, 10, 0)))
    assert e.deformator().prototype.vertex == tip  # the central vertex of the influence
    e.clear_point("target")
    d = e.deformator()
    assert d.direct and np.allclose(d.amount, (0, 10, 0), atol=1e-4)
    assert np.allclose(e.character.evaluate({"raise": 100})[tip], v[tip] + (0, 10, 0), atol=1e-3)


def test_landmarks_move_the_control_points_that_name_them(editor):
    e = editor
    make_jaw(e)
    e.set_landmark("chin", front_vertex(e, 0, -85))
    e.set_point("target", landmark="chin")
    assert e.deformator().target.landmark == "chin"
    e.set_landmark("chin", front_vertex(e, 0, -90))
    assert e.deformator().target.vertex == front_vertex(e, 0, -90)
    e.delete_landmark("chin")
    assert e.deformator().target.landmark is None
    assert e.deformator().target.vertex == front_vertex(e, 0, -90)


def test_mirror_left_to_right(editor):
    e = editor
    v = e.character.rest_vertices
    e.create_parameter("smile_left", group="face")
    corner = front_vertex(e, 30, -48)
    e.select_vertices([corner])
    e.grow_selection(2)
    e.add_deformator("translation", name="corner_left")
    e.set_point("target", point=tuple(v[corner] + (6, 5, 0)))
    e.mirror_parameter("smile_right")
    d = e.deformator()
    assert d.name == "corner_right"
    left = e.character.evaluate({"smile_left": 100})
    right = e.character.evaluate({"smile_right": 100})
    m = e.mirror_map()
    assert np.allclose(right[m] * (-1, 1, 1), left, atol=0.05)
    # mirror weights makes one deformator symmetric
    e.set_current("smile_left")
    e.mirror_weights("left")
    w = e.weights()
    assert np.allclose(w, w[m])


def test_select_rect_and_pick_through_the_camera(editor):
    e = editor
    e.view_size = (400, 300)
    e.reset_camera("face")
    hit = e.select_pick(200, 150)
    assert hit is not None and e.selected().tolist() == [hit]
    assert e.character.rest_vertices[hit][2] > 50  # the front of the face
    n = e.select_rect(0, 0, 400, 300)
    v = e.character.rest_vertices
    assert 0 < n < e.n and (v[e.selected(), 2] > -30).all()  # only the side facing the camera
    assert e.select_rect(0, 0, 400, 300, through=True) == e.n
    assert e.select_rect(0, 0, 200, 300, mode="remove", through=True) < e.n // 2 + 100


def test_recovery_file_is_written_restored_and_removed(blob, tmp_path):
    e = EditorSession.open(blob)
    make_jaw(e)
    assert e.autosave_due(now=time.monotonic() + 10)
    rec = e.write_recovery()
    assert rec == e.recovery_path() == recovery_path(blob, e.files.instance) and rec.exists()
    assert rec.name.startswith("blob.obj.") and rec.name.endswith(".olga-recovery")
    assert not e.autosave_due(now=time.monotonic() + 10)
    assert recovery_for(blob) is None  # its editor still runs: not a crash's leftover
    e.files.release()  # as if that editor had crashed
    assert recovery_for(blob) == rec
    again = EditorSession.open(blob, recover=True)
    assert again.character.parameter_names == ["jaw"] and again.dirty
    assert charfile.to_bytes(again.character) == charfile.to_bytes(e.character)
    assert again.current_param == "jaw"
    # the restored edits moved into the new editor's own recovery file
    assert not rec.exists() and again.recovery_path().exists() and recovery_for(blob) is None
    again.files.release()
    fresh = EditorSession.open(blob, recover=False)
    assert fresh.character.parameter_names == []
    notice = EditorSession.open(blob, recover=None).messages[-1]
    assert notice.startswith("a recovery file exists") and "--recover" in notice
    again.files.hold()
    out = again.save(tmp_path / "face.glb")
    assert recovery_for(blob) is None and recovery_for(out) is None
    assert not again.recovery_path().exists()
    # edits undone back to the saved state: the stale recovery file goes
    again.create_parameter("x")
    later = time.monotonic() + 10
    assert again.autosave(now=later) == again.recovery_path() == recovery_path(out, again.files.instance)
    again.undo()
    assert again.autosave(now=later) is None and not again.recovery_path().exists()


# ---------------------------------------------------------------------------- saving is atomic


def test_a_failing_save_leaves_the_old_file(editor, tmp_path, monkeypatch):
    e = editor
    path = e.save(tmp_path / "f.glb")
    good = path.read_bytes()
    make_jaw(e)
    for where in ("write", "fsync", "replace"):
        with monkeypatch.context() as m:
            def boom(*a, **k):
                raise OSError(28, "No space left on device")

            if where == "write":
                m.setattr(charfile, "to_bytes", lambda c: (_ for _ in ()).throw(OSError(28, "full")))
            else:
                m.setattr(os, where, boom)
            with pytest.raises(Exception):  # noqa: B017
                e.save()
        assert path.read_bytes() == good
        assert e.dirty
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith("tmp")] == []


SAVER = textwrap.dedent("""
    import sys, time
    from editor.model import EditorSession
    e = EditorSession.open(sys.argv[1])
    if not e.character.has_param("p"):
        e.create_parameter("p")
        e.select_all()
        e.add_deformator("translation")
    k = 0
    print("ready", flush=True)
    while True:
        k += 1
        e.configure_parameter("p", max=100 + k % 7)
        e.save()
""")


def test_a_save_killed_at_random_points_never_corrupts_the_file(editor, tmp_path):
    path = editor.save(tmp_path / "f.glb")
    rng = np.random.default_rng(7)
    for _ in range(12):
        proc = subprocess.Popen([sys.executable, "-c", SAVER, str(path)], stdout=subprocess.PIPE,
                                cwd=Path(__file__).parent.parent)
        assert proc.stdout.readline().strip() == b"ready"
        time.sleep(float(rng.uniform(0.0, 0.3)))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        c = charfile.load(path)  # raises if the file were corrupt
        assert c.n_vertices == editor.n
        assert not c.parameters or 100 <= c.param("p").max <= 106


# ---------------------------------------------------------------------------- Tcl commands


@pytest.fixture
def interp(editor):
    from editor.commands import make_interp

    return make_interp(editor)


def test_every_action_is_a_tcl_command(interp, editor, tmp_path):
    e = editor
    chin = front_vertex(e, 0, -85)
    script = f"""
        olga::edit::param create jaw -unit deg -max 30 -group speech
        olga::edit::select vertices {{{' '.join(map(str, range(10)))}}}
        olga::edit::select part [lindex [dict keys [olga::edit::part list]] 0]
        olga::edit::select vertices {chin}
        olga::edit::select grow 3
        olga::edit::deformator add rotation -name jaw
        olga::edit::pivot point 0 -20 -10
        olga::edit::axis 1 0 0
        olga::edit::amount 30
        olga::edit::weights set 1
        olga::edit::brush -radius 20 -strength 0.4 -falloff linear -mode smooth
        olga::edit::stroke begin
        olga::edit::stroke dab 0 -80 90
        olga::edit::stroke end
        olga::edit::landmark set chin {chin}
        olga::edit::value jaw 12
    """
    interp.eval(script)
    assert e.param("jaw").unit == "deg" and e.value("jaw") == 12
    info = interp.eval("olga::edit::deformator info")
    assert "rotation" in info and "direct" in info
    assert interp.eval("olga::edit::param list") == "jaw"
    assert interp.eval("olga::edit::landmark list") == f"chin {chin}"
    assert float(interp.eval(f"olga::edit::weights get {chin}")) > 0
    interp.eval(f"olga::edit::save {tmp_path / 'f.glb'}")
    assert interp.eval("dict get [olga::edit::info] dirty") == "0"
    assert "evaluation order" in interp.eval("olga::help {olga::edit::param create}")
    assert interp.eval("olga::edit::undo") == f"landmark chin = vertex {chin}"


def test_tcl_errors_read_like_tcl(interp):
    from olga.tclbridge import TclError

    with pytest.raises(TclError, match=r'wrong # args: should be "olga::edit::param create name'):
        interp.eval("olga::edit::param create")
    with pytest.raises(TclError, match=r'bad mode "toggle": must be replace, add, or remove'):
        interp.eval("olga::edit::select vertices {1 2} -mode toggle")
    with pytest.raises(TclError, match="no current parameter"):
        interp.eval("olga::edit::deformator add rotation")
    with pytest.raises(TclError, match="nothing to undo"):
        interp.eval("olga::edit::undo")


def test_olga_edit_headless_script_saves_and_olga_check_reads_it(blob, tmp_path):
    out = tmp_path / "face.glb"
    script = tmp_path / "s.tcl"
    script.write_text(textwrap.dedent(f"""
        olga::edit::param create jaw -unit deg -max 25
        olga::edit::select vertices {{1 2 3}}
        olga::edit::deformator add rotation
        olga::edit::save {out}
        puts [olga::edit::info]
    """))
    run = subprocess.run([sys.executable, "-m", "olga.cli", "edit", str(blob), "--headless",
                          "--script", str(script)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert "dirty 0" in run.stdout
    check = subprocess.run([sys.executable, "-m", "olga.cli", "check", str(out)],
                           capture_output=True, text=True, timeout=60)
    assert check.returncode == 0, check.stderr
    assert "jaw" in check.stdout and "rotation" in check.stdout


def test_importing_the_model_loads_neither_tk_nor_gl():
    code = ("import sys, editor.model, editor.commands, editor.meshops, editor.cli; "
            "print(any(m in sys.modules for m in ('tkinter', 'OpenGL', 'pyopengltk')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "False", out.stderr


def test_docs_list_every_editor_command():
    from editor.commands import markdown_table

    doc = (Path(__file__).parent.parent / "docs" / "editor.md").read_text(encoding="utf-8")
    assert markdown_table() in doc, "docs/editor.md: paste `python -m editor.commands` at its end"


# ---------------------------------------------------------------------------- property: undo


_OPS = ("param", "deformator", "select", "grow", "weights", "dab", "point", "rename", "move",
        "delete", "mirror", "landmark", "kind", "configure", "undo")


def _random_edit(e: EditorSession, op: str, k: int) -> None:
    rng = np.random.default_rng(k)
    names = e.character.parameter_names
    if op == "param":
        e.create_parameter(f"p{k % 97}", unit=str(rng.choice(["%", "deg", "mm"])))
    elif op == "deformator":
        e.add_deformator(str(rng.choice(["rotation", "scaling", "translation", "pull"])))
    elif op == "select":
        e.select_vertices(rng.integers(0, e.n, size=int(rng.integers(1, 30))),
                          mode=str(rng.choice(["replace", "add", "remove"])))
    elif op == "grow":
        e.grow_selection(int(rng.integers(1, 3)))
    elif op == "weights":
        e.set_weights(float(rng.uniform(0, 1)))
    elif op == "dab":
        e.configure_brush(mode=str(rng.choice(["add", "subtract", "smooth"])))
        e.dab(e.character.rest_vertices[int(rng.integers(e.n))])
    elif op == "point":
        role = str(rng.choice(["pivot", "prototype", "target"]))
        if rng.random() < 0.5:
            e.set_point(role, vertex=int(rng.integers(e.n)))
        else:
            e.set_point(role, point=tuple(rng.uniform(-50, 50, 3)))
    elif op == "rename" and names:
        e.rename_parameter(str(rng.choice(names)), f"r{k % 89}")
    elif op == "move" and names:
        e.move_parameter(str(rng.choice(names)), int(rng.integers(len(names))))
    elif op == "delete" and names:
        e.delete_parameter(str(rng.choice(names)))
    elif op == "mirror":
        e.mirror_deformator()
    elif op == "landmark":
        e.set_landmark(f"l{k % 5}", int(rng.integers(e.n)))
    elif op == "kind":
        e.set_kind(str(rng.choice(["rotation", "scaling", "translation", "pull"])))
    elif op == "configure" and names:
        e.configure_parameter(str(rng.choice(names)), max=float(rng.uniform(1, 200)))
    elif op == "undo":
        e.undo()


_BLOB: dict = {}


def _blob_character(tmp_path_factory):
    if "c" not in _BLOB:
        from olga.importer import import_mesh

        path = face_blob(tmp_path_factory.mktemp("blob") / "blob.obj")
        _BLOB["c"] = import_mesh(path)[0]
    return _BLOB["c"]


def test_any_sequence_of_edits_undoes_and_redoes_exactly(tmp_path_factory):
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    character = _blob_character(tmp_path_factory)

    @settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(st.lists(st.tuples(st.sampled_from(_OPS), st.integers(0, 10**6)), max_size=20))
    def run(ops):
        e = EditorSession(character)
        start = state_bytes(e)
        for op, k in ops:
            before = state_bytes(e)
            try:
                _random_edit(e, op, k)
            except (EditorError, OlgaError, ValueError):
                assert state_bytes(e) == before  # a failed edit changes nothing
        end = state_bytes(e)
        steps = len(e.undo_stack)
        for _ in range(steps):
            e.undo()
        assert state_bytes(e) == start
        for _ in range(steps):
            e.redo()
        assert state_bytes(e) == end
        charfile.from_gltf("x.glb", *charfile.parse_glb("x.glb", charfile.to_bytes(e.character)))

    run()


# ---------------------------------------------------------------------------- the session


def test_the_console_has_the_toolkit_commands_on_the_edited_character(interp, editor):
    """olga::param, olga::traj ... act on the character being edited, the sliders' values are
    the session's, and a new parameter can be tried at once."""
    from olga.anim.clock import ManualClock

    clock = ManualClock()
    editor.session.clock = clock
    make_jaw(editor)
    assert interp.eval("olga::param jaw 12") == "12.0"
    assert editor.value("jaw") == 12.0 and interp.eval("olga::edit::value jaw") == "12.0"
    chin = front_vertex(editor, 0, -85)
    assert not np.allclose(editor.vertices()[chin], editor.character.rest_vertices[chin])
    interp.eval("olga::edit::value jaw 3")
    assert interp.eval("olga::param jaw") == "3.0"
    interp.eval("olga::traj jaw {1 20}")
    clock.advance(0.5)
    editor.session.tick()
    assert 10.0 < editor.value("jaw") < 13.0  # half-way from 3 to 20
    # an edit keeps what plays: the trajectory goes on over the edited character
    interp.eval("olga::edit::param configure jaw -max 25")
    clock.advance(0.5)
    editor.session.tick()
    assert editor.value("jaw") == 20.0
    interp.eval("olga::edit::undo")  # back to max 30: the value is kept
    assert editor.value("jaw") == 20.0 and editor.session.character is editor.character
    assert "jaw" in interp.eval("olga::character info")
    interp.eval("olga::edit::values reset")
    assert interp.eval("olga::param jaw") == "0.0"


def test_olga_character_load_opens_for_editing(interp, editor, tmp_path):
    make_jaw(editor)
    out = tmp_path / "jaw.glb"
    editor.save(out)
    interp.eval(f"olga::character load {out}")
    e = interp.context.editor
    assert e is not editor and e.path == out and e.session is editor.session
    assert e.character.parameter_names == ["jaw"]
    interp.eval("olga::param jaw 5")
    assert e.value("jaw") == 5.0


def test_character_name_and_description_are_undoable_edits(interp, editor, tmp_path):
    before = state_bytes(editor)
    interp.eval("olga::edit::character -name blobby -description {a test blob}")
    assert editor.character.name == "blobby" and editor.dirty
    assert editor.character.metadata["description"] == "a test blob"
    out = tmp_path / "b.glb"
    editor.save(out)
    assert charfile.load(out).metadata["description"] == "a test blob"
    interp.eval("olga::edit::undo")
    assert state_bytes(editor) == before and "description" not in editor.character.metadata
    interp.eval("olga::edit::redo")
    assert interp.eval("olga::edit::character") == "name blobby description {a test blob}"


def test_discard_recovery_removes_it(blob):
    from editor.model import discard_recovery_for

    e = EditorSession.open(blob)
    e.create_parameter("kept")
    rec = e.write_recovery()
    e.files.release()  # as if that editor had crashed
    assert recovery_for(blob) == rec
    assert discard_recovery_for(blob) == [rec]
    assert recovery_for(blob) is None and not rec.exists()


# ---------------------------------------------------------------------------- brush distance


def test_surface_distance_is_at_least_the_straight_one_and_exact_along_a_line():
    # a strip of squares: surface distance from one end along the edges equals x
    x = np.arange(6, dtype=np.float32)
    v = np.c_[np.r_[x, x], np.r_[0 * x, 0 * x + 1], np.zeros(12)].astype(np.float32)
    tris = [[i, i + 1, 6 + i] for i in range(5)] + [[i + 1, 7 + i, 6 + i] for i in range(5)]
    edges = meshops.edges(np.array(tris))
    d = meshops.surface_distance(v, edges, v[0], [0], 3.5)
    assert np.allclose(d[:4], [0, 1, 2, 3], atol=1e-6) and np.isinf(d[4:6]).all()
    straight = np.linalg.norm(v - v[0], axis=1)
    finite = np.isfinite(d)
    assert (d[finite] >= straight[finite] - 1e-6).all()


def test_the_brush_does_not_paint_across_a_closed_mouth(editor):
    """The blob's mouth is a slit 7 mm high: paint on the upper lip with a 20 mm brush reaches
    the lower lip (13 mm away) in a straight line, not over the surface (the default: the way
    round the mouth corners is longer than 40 mm)."""
    editor.create_parameter("upper_lip")
    editor.select_vertices([int(np.argmin(editor.character.rest_vertices[:, 2]))])  # the back
    editor.add_deformator("translation")
    editor.select_none()
    v = editor.character.rest_vertices
    lower = (np.abs(v[:, 0]) < 15) & (v[:, 1] < -50) & (v[:, 1] > -62) & (v[:, 2] > 60)
    lip = front_vertex(editor, 0, -43)
    editor.configure_brush(radius=20, strength=1.0, mode="add")
    assert editor.brush.distance == "surface"
    editor.dab(v[lip])
    w = editor.weights()
    assert w[lip] > 0.9 and (w > 0).sum() > 5 and not (w[lower] > 0).any()
    editor.undo()
    editor.configure_brush(distance="straight")
    editor.dab(v[lip])
    assert (editor.weights()[lower] > 0).any()


def test_a_surface_dab_on_olga_paints_what_the_brush_reaches():
    """A dab of a 15 mm brush on Olga's nose (12,867 vertices) gives each vertex strength x
    falloff(surface distance / radius) and nothing beyond the radius.  How fast it is:
    ``python -m editor.bench`` (speed is measured by benchmarks, not asserted here)."""
    path = Path(__file__).resolve().parents[1] / "characters" / "olga.glb"
    e = EditorSession(charfile.load(path), path)
    v = e.character.rest_vertices
    centre = v[int(np.argmax(v[:, 2]))]  # the tip of the nose: a dense region
    e.create_parameter("paint")
    e.select_all()
    e.add_deformator("translation")
    e.set_weights(0.0)
    e.configure_brush(radius=15, strength=0.2)
    dist = e.brush_distance(centre)
    touched = e.dab(centre)
    w = e.weights()
    expect = meshops.falloff(np.minimum(dist / 15.0, 1.0), "smooth") * np.float32(0.2)
    expect[expect < 1e-4] = 0.0
    assert touched == int((dist < 15.0).sum()) > 50
    assert np.allclose(w, expect, atol=1e-6)
    assert (w[dist >= 15.0] == 0).all() and w.max() == pytest.approx(0.2, abs=1e-3)
    assert e.history()["undo"][-1] == "brush stroke"


def test_weight_colours_are_viridis_and_zero_is_uncoloured():
    from editor.colors import legend_hex, weight_colors

    rgba = weight_colors(np.array([0.0, 0.01, 0.5, 1.0]), np.array([False, False, False, True]))
    assert rgba[0, 3] == 0.0 and rgba[1, 3] > 0.25 and rgba[2, 3] == np.float32(0.85)
    lum = weight_colors(np.linspace(0.01, 1, 20))[:, :3] @ np.array([0.2126, 0.7152, 0.0722])
    assert (np.diff(lum) > 0).all()  # lightness grows with the weight
    assert rgba[2, 2] > rgba[2, 0]  # low and middle weights are blue-green, not red
    assert legend_hex(3)[0] == "#440154" and legend_hex(3)[-1] == "#fde725"
