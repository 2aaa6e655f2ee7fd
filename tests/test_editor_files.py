"""Saving and recovery in the editor (``editor.files``): one recovery file per editor, a file
changed on disk since it was opened, broken recovery files, stale temporary files, the
headless notice, the autosave's settings.  Real files, real editor processes where it matters."""

from __future__ import annotations

import os
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest

from editor.files import FileChangedError, clean_stale_temporaries, recovery_path
from editor.model import EditorError, EditorSession, recovery_for
from olga import charfile

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def head(tmp_path) -> Path:
    path = tmp_path / "head.glb"
    path.write_bytes((ROOT / "characters" / "testhead.glb").read_bytes())
    return path


def glb_with_json(text: bytes) -> bytes:
    """A GLB container holding only a JSON chunk (padded to 4 bytes)."""
    text += b" " * (-len(text) % 4)
    return (b"glTF" + struct.pack("<II", 2, 12 + 8 + len(text)) + struct.pack("<I", len(text))
            + b"JSON" + text)


# ---------------------------------------------------------------------------- two editors


def test_two_editors_on_one_file_keep_their_own_recovery_files(head):
    a, b = EditorSession.open(head), EditorSession.open(head)
    a.create_parameter("from_a")
    b.create_parameter("from_b")
    ra, rb = a.write_recovery(), b.write_recovery()
    assert ra != rb and ra.exists() and rb.exists()
    assert recovery_for(head) is None  # both editors run: neither file is a leftover
    b.save()
    assert ra.exists() and not rb.exists()  # b's save removed only b's file
    b.discard_recovery()
    assert ra.exists()
    a.files.release()  # a crashes: its file is offered, with a's edits
    assert recovery_for(head) == ra
    assert "from_a" in EditorSession.open(head, recover=True).character.parameter_names


def test_saving_over_a_file_changed_on_disk_is_refused_with_the_choices(head, tmp_path):
    from editor.commands import make_interp

    a, b = EditorSession.open(head), EditorSession.open(head)
    a.create_parameter("mine")
    b.create_parameter("theirs")
    b.save()
    assert a.changed_on_disk()
    with pytest.raises(FileChangedError, match="changed on disk") as err:
        a.save()
    for choice in ("olga::edit::save -force", "olga::edit::save OTHER.glb", "olga::edit::reload"):
        assert choice in str(err.value)
    assert charfile.load(head).parameter_names[-1] == "theirs"  # nothing overwritten
    interp = make_interp(a, package=False)
    r = interp.evaluate("olga::edit::save")
    assert r.code == 1 and "changed on disk" in r.result and "Traceback" not in r.errorinfo
    # reload: one undoable edit; undo brings the own edits back
    interp.eval("olga::edit::reload")
    assert a.character.parameter_names[-1] == "theirs" and not a.dirty
    interp.eval("olga::edit::undo")
    assert a.character.parameter_names[-1] == "mine" and a.dirty
    # overwrite
    b.create_parameter("theirs_again")
    b.save()  # the file is as b left it (a only read it)
    assert interp.evaluate("olga::edit::save").code == 1
    assert interp.eval("olga::edit::save -force") == str(head)
    assert charfile.load(head).parameter_names[-1] == "mine"
    assert not a.changed_on_disk()
    # save as another file, whatever happened to the first
    with pytest.raises(FileChangedError):
        b.save()  # now b sees a's save
    b.save(force=True)
    other = tmp_path / "mine.glb"
    assert interp.eval(f"olga::edit::save {other}") == str(other)
    assert charfile.load(other).parameter_names[-1] == "mine" and a.path == other


# ---------------------------------------------------------------------------- broken recovery files


@pytest.mark.parametrize("damage", ["truncated", "nested", "garbage", "other mesh"])
def test_a_broken_recovery_file_is_reported_and_kept(head, tmp_path, damage):
    rec = recovery_path(head, "999999-1-1")  # an editor that no longer runs
    good = EditorSession.open(head)
    good.create_parameter("x")
    data = charfile.to_bytes(good.character)
    if damage == "truncated":
        rec.write_bytes(data[: len(data) // 2])
    elif damage == "nested":
        rec.write_bytes(glb_with_json(b"[" * 200_000 + b"]" * 200_000))
    elif damage == "garbage":
        rec.write_bytes(os.urandom(5000))
    else:
        from editor.model import EditorSession as E

        blob = tmp_path / "blob.obj"
        blob.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
        rec.write_bytes(charfile.to_bytes(E.open(blob).character))
    before = rec.read_bytes()
    e = EditorSession.open(head, recover=True)  # never raises
    assert e.recovery_problem and str(rec) in e.recovery_problem and "kept" in e.recovery_problem
    assert e.character.parameter_names == charfile.load(head).parameter_names  # as saved
    assert rec.read_bytes() == before  # the original is kept
    assert "Traceback" not in e.recovery_problem


def test_a_broken_recovery_file_does_not_stop_the_headless_editor(head, tmp_path):
    rec = recovery_path(head, "999999-1-1")
    rec.write_bytes(b"glTF\x02\x00\x00\x00\x10")
    script = tmp_path / "s.tcl"
    script.write_text("puts [olga::edit::info]\n")
    r = subprocess.run([sys.executable, "-m", "olga.cli", "edit", str(head), "--headless",
                        "--recover", "--script", str(script)], cwd=ROOT, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "cannot be read" in r.stderr and "Traceback" not in r.stderr
    assert "dirty 0" in r.stdout and rec.exists()


# ---------------------------------------------------------------------------- temporary files


def test_stale_temporary_files_of_killed_editors_are_removed_and_only_those(head):
    live = EditorSession.open(head)
    folder = head.parent
    dead = folder / ".head.glb.a1b2c3d4.999999-1-1.olga-tmp"  # its editor is gone
    dead_rec = folder / ".head.glb.999999-1-1.olga-recovery.x9y8z7w6.999999-1-1.olga-tmp"
    running = folder / f".head.glb.a1b2c3d4.{live.files.instance}.olga-tmp"
    foreign = folder / ".head.glb.k3j4h5g6.tmp"  # someone else's writer: not ours
    other = folder / ".other.glb.a1b2c3d4.999999-1-1.olga-tmp"  # another file's
    for p in (dead, dead_rec, running, foreign, other):
        p.write_bytes(b"half written")
    removed = clean_stale_temporaries(head)
    assert sorted(removed) == sorted([dead, dead_rec])
    assert running.exists() and foreign.exists() and other.exists()
    dead.write_bytes(b"again")
    e = EditorSession.open(head)
    assert not dead.exists() and any(dead.name in m for m in e.messages)


def test_a_save_writes_through_a_temporary_file_named_for_the_editor(head, monkeypatch):
    e = EditorSession.open(head)
    e.create_parameter("p")
    seen = []
    real = os.replace

    def spy(src, dst):
        seen.append(Path(src).name)
        return real(src, dst)

    monkeypatch.setattr(os, "replace", spy)
    e.save()
    e.create_parameter("q")
    e.write_recovery()
    assert all(n.endswith(f".{e.files.instance}.olga-tmp") for n in seen) and len(seen) == 2


# ---------------------------------------------------------------------------- notices and settings


def test_reopening_headless_prints_a_notice_of_the_recovery_file(head, tmp_path):
    rec = recovery_path(head, "999999-1-1")
    e = EditorSession.open(head)
    e.create_parameter("left")
    rec.write_bytes(charfile.to_bytes(e.character))
    script = tmp_path / "s.tcl"
    script.write_text("puts [olga::edit::param list]\n")
    r = subprocess.run([sys.executable, "-m", "olga.cli", "edit", str(head), "--headless",
                        "--script", str(script)], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert f"a recovery file exists: {rec}" in r.stderr and "--recover" in r.stderr
    assert "left" not in r.stdout.split()  # not restored without --recover
    assert rec.exists()


def test_autosave_timing_is_configurable_and_checked(head):
    from editor.commands import make_interp

    e = EditorSession.open(head)
    interp = make_interp(e, package=False)
    assert interp.eval("olga::edit::autosave -delay 1 -interval 3") == "delay 1.0 interval 3.0"
    assert (e.files.delay, e.files.interval) == (1.0, 3.0)
    for bad in ("nan", "-1", "1e9", "inf"):
        r = interp.evaluate(f"olga::edit::autosave -interval {bad}")
        # NaN and Inf stop at the Tcl boundary, the others at the editor's range check
        assert r.code == 1 and ("seconds from 0 to 3600" in r.result or "finite" in r.result)
    assert e.files.interval == 3.0
    with pytest.raises(EditorError):
        e.files.configure(delay=float("nan"))


def test_the_autosave_thread_keeps_a_long_stroke(head):
    """A brush stroke that goes on (dabs every 0.05 s for 2.5 s, no pause): the recovery file
    is written while it lasts, with the dabs made up to about an interval before."""
    e = EditorSession.open(head)
    e.files.configure(delay=10.0, interval=1.0)
    e.files.start_autosave()
    e.create_parameter("paint")
    e.select_all()
    e.add_deformator("translation")
    e.set_weights(0.0)
    v = e.character.rest_vertices
    e.begin_stroke()
    t0 = time.monotonic()
    written = set()
    while time.monotonic() - t0 < 2.5:
        e.dab(v[int((time.monotonic() - t0) * 2000) % e.n])
        if e.files.last_recovery is not None:
            written.add(e.files.last_recovery.stat().st_mtime_ns)
        time.sleep(0.05)
    e.end_stroke()
    e.files.stop_autosave()
    assert len(written) >= 2, "a long stroke was not autosaved while it lasted"
    kept = charfile.load(e.files.last_recovery)
    assert kept.param("paint").deformators[0].indices.size > 0
