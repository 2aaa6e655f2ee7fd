"""Files of an editor session: opening, saving, and the recovery file that keeps unsaved edits.

Nothing is lost:

- :meth:`Files.save` is atomic (a temporary file, fsync, rename: ``olga.fileio``).  It refuses
  to overwrite a file that changed on disk since it was opened or last saved (another editor,
  another program): :class:`FileChangedError` names the choices (save ``-force``, save as,
  reload).
- The *recovery file* keeps the unsaved state: :meth:`Files.autosave` writes it (atomically) a
  short pause after the last edit (``delay``, 2 s), and while edits keep coming at least every
  ``interval`` seconds (5 s): no edit stays out of it longer than that.  It is removed by a save
  and by a clean quit; :meth:`Files.restore_recovery` restores one left by a crash.
- One recovery file per editor instance (where they are and whose: :mod:`editor.recovery`):
  ``FILE.<instance>.olga-recovery`` next to the file
  (``~/.cache/olga/recovery/`` where that folder cannot be written), ``<instance>`` being the
  process id, its start time and a session number.  Two editors on one file never touch each
  other's; a recovery file whose editor still runs is not offered as a crash's leftover.
- The temporary files of the editor's writes carry the instance too
  (``.FILE.XXXXXXXX.<instance>.olga-tmp``): when a file is opened, those its editor left when
  it was killed during a write (its process is gone) are removed; nobody else's are touched.

The recovery file is a character file whose metadata holds ``olga_editor``: the source and
save path, the current parameter and deformator, the time it was written.  Times: seconds
(``time.monotonic`` for the autosave clock).
"""

from __future__ import annotations

import os
import threading
import time
import weakref
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from editor import recovery
from editor.checks import EditorError
from editor.recovery import (
    RECOVERY_SUFFIX,
    TMP_SUFFIX,
    _unlink,
    cache_recovery_path,
    clean_stale_temporaries,
    discard_recovery_for,
    instance_alive,
    is_instance,
    new_instance,
    recovery_files,
    recovery_for,
    recovery_path,
)
from olga.character import Character
from olga.fileio import AtomicOutput

if TYPE_CHECKING:
    from editor.model import EditorSession

__all__ = ["Files", "FileChangedError", "QuickOutput", "open_character", "AUTOSAVE_DELAY",
           "AUTOSAVE_INTERVAL", "AUTOSAVE_POLL",
           # from editor.recovery, where they live
           "RECOVERY_SUFFIX", "TMP_SUFFIX", "recovery_path", "cache_recovery_path",
           "recovery_files", "recovery_for", "discard_recovery_for", "clean_stale_temporaries",
           "new_instance", "instance_alive", "is_instance"]

#: seconds of pause after the last edit at which the recovery file is written
AUTOSAVE_DELAY = 2.0
#: at most this many seconds between an edit and the recovery file that holds it
AUTOSAVE_INTERVAL = 5.0
#: how often the window (and a headless script's event loop) checks whether a write is due
AUTOSAVE_POLL = 0.25

#: the sessions the autosave thread looks after
_AUTOSAVING: weakref.WeakSet = weakref.WeakSet()
_THREAD: threading.Thread | None = None


class FileChangedError(EditorError):
    """The file changed on disk since the editor opened or last saved it."""


# ---------------------------------------------------------------------------- the autosave thread


def _start_thread() -> None:
    global _THREAD
    if _THREAD is None or not _THREAD.is_alive():
        _THREAD = threading.Thread(target=_autosave_loop, name="olga-autosave", daemon=True)
        _THREAD.start()


def _autosave_loop() -> None:
    """The autosave thread: every ``AUTOSAVE_POLL`` seconds, each session that autosaves."""
    while True:
        time.sleep(AUTOSAVE_POLL)
        for files in list(_AUTOSAVING):
            try:
                files._tick()
            except Exception as exc:  # never let the thread die: the window shows it
                files.last_error = f"{type(exc).__name__}: {exc}"


def _stat(path: Path | None) -> tuple | None:
    """What tells whether a file changed: ``(inode, size, mtime ns)``, None when missing."""
    if path is None:
        return None
    try:
        st = path.stat()
    except OSError:
        return None
    return (st.st_ino, st.st_size, st.st_mtime_ns)


# ---------------------------------------------------------------------------- the part


class Files:
    """Saving an editor session's character and keeping its recovery file.

    ``delay`` and ``interval``: the autosave's pause and longest wait, seconds."""

    def __init__(self, editor: EditorSession, delay: float = AUTOSAVE_DELAY,
                 interval: float = AUTOSAVE_INTERVAL):
        self.editor = editor
        self.instance = new_instance()
        self.delay = delay
        self.interval = interval
        #: changes of the character so far (edits, dabs, undo, redo), and how many of them
        #: the recovery file (or the saved file) holds
        self.version = 0
        self.recovered_version = 0
        #: ``time.monotonic()`` of the oldest change not in the recovery file (None: none)
        self.pending_since: float | None = None
        #: seconds the last recovery write took (the autosave starts that much earlier)
        self.write_seconds = 0.0
        #: where the last recovery file went, and the last autosave failure (None: none)
        self.last_recovery: Path | None = None
        self.last_error: str | None = None
        self.disk = _stat(editor.path)
        self._lock = threading.RLock()
        self._running = False

    @property
    def _key_path(self) -> Path:
        e = self.editor
        path = e.path if e.path is not None else e.source
        assert path is not None
        return path

    def configure(self, delay: float | None = None, interval: float | None = None) -> dict:
        """Set the autosave's pause (``delay``) and longest wait (``interval``), seconds."""
        for name, value in (("delay", delay), ("interval", interval)):
            if value is None:
                continue
            x = float(value)
            if not (0.0 <= x <= 3600.0):
                raise EditorError(f"autosave {name} {value!r}: seconds from 0 to 3600")
            setattr(self, name, x)
        return {"delay": self.delay, "interval": self.interval}

    # ------------------------------------------------------------------ the autosave thread

    def start_autosave(self) -> None:
        """Autosave from now on: a background thread checks every ``AUTOSAVE_POLL`` seconds
        and writes the recovery file when due (:meth:`autosave_due`), so it is written even
        while the editor's own thread is busy (a slow redraw, a script that sleeps)."""
        if self.editor.path is None and self.editor.source is None:
            return  # nowhere to keep it
        self._running = True
        _AUTOSAVING.add(self)
        _start_thread()

    @property
    def autosaving(self) -> bool:
        """Whether :meth:`start_autosave` was called (and not stopped)."""
        return self._running

    def stop_autosave(self) -> None:
        self._running = False
        _AUTOSAVING.discard(self)

    def release(self) -> None:
        """This session is no longer open (another took its place): its recovery file is
        now a leftover that may be offered; its autosave stops."""
        recovery.LIVE.discard(self.instance)
        _AUTOSAVING.discard(self)

    def hold(self) -> None:
        """This session is open again (:meth:`release` undone)."""
        recovery.LIVE.add(self.instance)
        if self._running:
            _AUTOSAVING.add(self)

    def _tick(self) -> None:
        """One check of the autosave thread."""
        if not self._running:
            return
        now = time.monotonic()
        if self.version == self.recovered_version:
            return
        if not self.editor.edits.dirty:
            with self._lock:  # undone back to the saved state: nothing to keep
                self.discard_recovery()
            return
        if self.autosave_due(now):
            try:
                self.write_recovery(background=True)
            except EditorError as exc:
                self.last_error = str(exc)

    # ------------------------------------------------------------------ saving

    def changed_on_disk(self) -> bool:
        """Whether the character file changed on disk since it was opened or last saved."""
        e = self.editor
        if e.path is None or self.disk is None:
            return False
        now = _stat(e.path)
        return now is not None and now != self.disk

    def save(self, path: str | Path | None = None, force: bool = False) -> Path:
        """Save to ``path`` (or the file it came from), atomically; this editor's recovery
        file goes.  Saving over a file that changed on disk since it was opened needs ``force``."""
        from olga import charfile
        from olga.errors import OlgaError

        e = self.editor
        e.edits.end_stroke()
        if path is None:
            if e.path is None:
                raise EditorError(f"{e.source} was imported: save it as a character file "
                                  "(olga::edit::save FILE.glb)")
            path = e.path
        path = Path(path).expanduser()
        if path.suffix.lower() != ".glb":
            raise EditorError(f"{path}: a character file is glTF binary: use the .glb suffix")
        same = e.path is not None and path.absolute() == e.path.absolute()
        if same and not force and self.changed_on_disk():
            raise FileChangedError(
                f"{path} changed on disk since it was opened (another editor or program saved "
                "it): olga::edit::save -force overwrites it, olga::edit::save OTHER.glb saves "
                "as another file, olga::edit::reload loads it (your edits stay undoable)")
        data = charfile.to_bytes(e.character)
        with self._lock:
            old_recovery = self.recovery_paths()
            try:
                with AtomicOutput(path, suffix=f".{self.instance}{TMP_SUFFIX}") as out:
                    with open(out.tmp, "wb") as f:
                        f.write(data)
            except (OSError, OlgaError) as exc:
                reason = getattr(exc, "strerror", None) or exc
                raise EditorError(f"{path}: cannot write: {reason}") from None
            e.path = path
            self.disk = _stat(path)
            e.edits.mark_saved()
            for rec in {*old_recovery, *self.recovery_paths()}:
                _unlink(rec)
            self.recovered_version = self.version
            self.pending_since = None
        e.notify("file")
        return path

    def reloaded(self) -> None:
        """The file on disk was loaded again: it is the saved state now."""
        self.disk = _stat(self.editor.path)

    # ------------------------------------------------------------------ the recovery file

    def recovery_path(self) -> Path:
        """This editor's recovery file next to the file."""
        return recovery_path(self._key_path, self.instance)

    def recovery_paths(self) -> tuple[Path, Path]:
        """This editor's recovery file next to the file and in the cache."""
        return (recovery_path(self._key_path, self.instance),
                cache_recovery_path(self._key_path, self.instance))

    def up_to_date(self) -> bool:
        """Whether the recovery file (or the saved file) holds every change."""
        return self.recovered_version == self.version

    def changed(self, now: float | None = None) -> None:
        """The character changed (an edit, a dab, undo, redo): the autosave clock starts if it
        was not running."""
        self.version += 1
        if self.pending_since is None:
            self.pending_since = time.monotonic() if now is None else now

    def _overdue(self, now: float) -> bool:
        # start early enough that the write is done within the interval
        margin = min(AUTOSAVE_POLL + self.write_seconds, 0.5 * self.interval)
        since = self.pending_since
        return since is not None and now - since >= self.interval - margin

    def autosave_due(self, now: float | None = None, delay: float | None = None) -> bool:
        """Whether the recovery file should be written now: unsaved changes not yet in it, and
        either the last one ``delay`` seconds ago (a pause; default :attr:`delay`) or the
        oldest one about to wait longer than :attr:`interval`."""
        h = self.editor.edits
        if self.up_to_date() or not h.dirty:
            return False
        now = time.monotonic() if now is None else now
        if self._overdue(now):
            return True
        if h.stroke is not None:
            return False  # a stroke under way is a pause only when it is overdue
        delay = self.delay if delay is None else delay
        return h.last_edit is None or now - h.last_edit >= delay

    def autosave(self, now: float | None = None, delay: float | None = None) -> Path | None:
        """Write the recovery file when due (returns its path); when the edits were undone
        back to the saved state, remove the stale one instead.  (The autosave thread does
        this by itself: :meth:`start_autosave`.)"""
        if self.up_to_date():
            return None
        if not self.editor.edits.dirty:
            with self._lock:
                self.discard_recovery()
            return None
        if not self.autosave_due(now, delay):
            return None
        return self.write_recovery()

    def write_recovery(self, background: bool = False) -> Path:
        """Write the unsaved state to this editor's recovery file (atomically).
        ``background``: called from the autosave thread (the character is written from a copy
        without its derived data, and not if a save or a newer write came first)."""
        from olga import charfile
        from olga.errors import OlgaError

        t0 = time.monotonic()
        version = self.version  # read before the character: never claims more than it has
        e = self.editor
        c = e.character
        meta = dict(c.metadata)
        meta["olga_editor"] = {"source": str(e.source) if e.source else None,
                               "path": str(e.path) if e.path else None,
                               "current_param": e.current_param, "current_def": e.current_def,
                               "instance": self.instance, "time": time.time()}
        kept = c.detached().replace(metadata=meta) if background else c.replace(metadata=meta)
        data = charfile.to_bytes(kept)
        suffix = f".{self.instance}{TMP_SUFFIX}"
        with self._lock:
            rec, cached = self.recovery_paths()
            if background and (version <= self.recovered_version or not self._running):
                return rec  # a save or a newer write came first
            try:
                try:
                    _write_quick(rec, data, suffix)
                except (OSError, OlgaError):
                    rec = cached
                    rec.parent.mkdir(parents=True, exist_ok=True)
                    _write_quick(rec, data, suffix)
            except (OSError, OlgaError) as exc:
                reason = getattr(exc, "strerror", None) or exc
                raise EditorError(f"cannot write the recovery file {rec}: {reason}") from None
            self.recovered_version = max(self.recovered_version, version)
            self.pending_since = None if self.version == version else t0
            self.last_recovery = rec
            self.last_error = None
            self.write_seconds = time.monotonic() - t0
        return rec

    def discard_recovery(self) -> None:
        """Remove this editor's recovery file (a clean quit, or the edits undone back to the
        saved state); other editors' stay."""
        with self._lock:
            for rec in self.recovery_paths():
                _unlink(rec)
            self.recovered_version = self.version
            self.pending_since = None

    def recover_leftovers(self, path) -> Path | None:
        """Restore the newest recovery file crashed editors left for ``path`` that can be
        read; returns it (None: none could).  The restored edits go into this editor's own
        recovery file at once, then the leftover is removed (so they are never in no file, and
        leftovers do not pile up); one that cannot be read is kept and reported in
        ``EditorSession.recovery_problem`` and ``messages``."""
        e = self.editor
        problems = []
        for r in recovery_files(path):
            if r.alive:
                continue
            try:
                self.restore_recovery(r.path)
            except EditorError as exc:
                problems.append(str(exc))
                continue
            self.write_recovery()
            _unlink(r.path)
            break
        else:
            r = None
        if problems:
            e.recovery_problem = "\n".join(problems)
            e.messages.extend(problems)
        return r.path if r is not None else None

    def restore_recovery(self, rec: Path) -> None:
        """Replace the character by the recovery file's (an undoable edit; dirty).  A recovery
        file that cannot be read (truncated, hostile, of another mesh) raises
        :class:`EditorError` and is left where it is."""
        from olga import charfile

        e = self.editor
        try:
            recovered = charfile.load(rec)
        except Exception as exc:  # any failure of a damaged file: reported, never fatal
            raise EditorError(f"the recovery file {rec} cannot be read ({_short(exc)}): not "
                              "restored; it is kept as it was") from None
        if (recovered.n_vertices != e.character.n_vertices
                or not np.array_equal(recovered.triangles, e.character.triangles)):
            raise EditorError(f"{rec}: its mesh is not the mesh of {e.source}; not restored "
                              "(the file is kept as it was)")
        meta = dict(recovered.metadata)
        info = meta.pop("olga_editor", {})
        if not isinstance(info, dict):
            info = {}
        with e.edits.edit("restore recovery file"):
            e.put_character(e.character.replace(
                parameters=recovered.parameters, landmarks=recovered.landmarks,
                name=recovered.name, metadata=meta))
            current = info.get("current_param")
            e.current_param = current if isinstance(current, str) and e.character.has_param(
                current) else None
            e.current_def = None
            if e.current_param is not None:
                k = len(e.character.param(e.current_param).deformators)
                cd = info.get("current_def")
                e.current_def = cd if isinstance(cd, int) and 0 <= cd < k else (0 if k else None)
        save_path = info.get("path")
        if e.path is None and isinstance(save_path, str) and save_path:
            e.path = Path(save_path)
            self.disk = _stat(e.path)
        e.messages.append(f"restored unsaved edits from {rec}")


class QuickOutput(AtomicOutput):
    """An ``olga.fileio.AtomicOutput`` whose commit renames without waiting for the disk (no
    fsync): for recovery files.  A killed editor loses nothing that was renamed into place (the
    system still writes it), and autosaving never stalls the editor while other programs keep
    the disk busy (an fsync took 4 s on a loaded machine).  Saves of the character file do wait
    (``olga.fileio`` as it is)."""

    def commit(self) -> Path:
        try:
            mask = os.umask(0)
            os.umask(mask)
            os.chmod(self.tmp, 0o666 & ~mask)
            os.replace(self.tmp, self.path)
        except BaseException:
            self.discard()
            raise
        self.done = True
        return self.path


def _write_quick(path: Path, data: bytes, suffix: str) -> None:
    """Write a recovery file atomically (never half-written), without fsync."""
    with QuickOutput(path, suffix=suffix) as out:
        with open(out.tmp, "wb") as f:
            f.write(data)


def _short(exc: BaseException) -> str:
    text = str(exc) or type(exc).__name__
    return text if len(text) <= 200 else text[:197] + "..."


def open_character(path: Path, scale: float | None = None) -> tuple[Character, bool, list[str]]:
    """Read ``path``: ``(character, is_character_file, messages)``; a .glb that is an Olga
    character is loaded, anything else imported as a mesh (``olga.importer``) at ``scale`` to
    mm (default: the unit guessed from the width, with a warning when it is not mm)."""
    from olga import charfile

    if path.suffix.lower() == ".glb" and _is_olga_file(path):
        if scale not in (None, 1.0):
            raise EditorError(f"{path}: --scale is for importing meshes; a character file is "
                              "in mm already")
        return charfile.load(path), True, []
    from olga.importer import import_guessing_scale

    character, report = import_guessing_scale(path, scale=scale)
    return character, False, report.lines()


def _is_olga_file(path: Path) -> bool:
    """Whether a .glb is an Olga character (else it is imported as a plain glTF mesh)."""
    from olga import charfile

    try:
        doc, _ = charfile.parse_glb(path, path.read_bytes())
    except Exception:
        return False
    return "olga" in (doc.get("extras") or {})
