"""Files of an editor session: opening, saving, and the recovery file that keeps unsaved edits.

Nothing is lost: :meth:`Files.save` is atomic (``olga.charfile.save``); :meth:`Files.autosave`
keeps a recovery file (``FILE.olga-recovery`` next to the file, or under
``~/.cache/olga/recovery/`` where that folder cannot be written), written atomically a short
time after edits, removed by a save and by a clean quit; :meth:`Files.restore_recovery`
restores it (``EditorSession.open(path, recover=True)``).

The recovery file is a character file whose metadata holds ``olga_editor``: the source and
save path, the current parameter and deformator, the time it was written.
"""

from __future__ import annotations

import hashlib
import os
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from editor.checks import EditorError
from olga.character import Character

if TYPE_CHECKING:
    from editor.model import EditorSession

RECOVERY_SUFFIX = ".olga-recovery"
#: seconds after the last edit at which the recovery file is written
AUTOSAVE_DELAY = 2.0


class Files:
    """Saving an editor session's character and keeping its recovery file."""

    def __init__(self, editor: EditorSession):
        self.editor = editor
        #: the document id the recovery file holds (or the saved one: nothing to keep)
        self.recovered_doc_id = editor.edits.doc_id

    @property
    def _key_path(self) -> Path:
        e = self.editor
        path = e.path if e.path is not None else e.source
        assert path is not None
        return path

    # ------------------------------------------------------------------ saving

    def save(self, path: str | Path | None = None) -> Path:
        """Save to ``path`` (or the file it came from), atomically; the recovery file goes."""
        from olga import charfile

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
        old_recovery = self.recovery_path()
        charfile.save(e.character, path)
        e.path = path
        e.edits.mark_saved()
        for rec in {old_recovery, self.recovery_path()}:
            _unlink(rec)
        self.recovered_doc_id = e.edits.doc_id
        e.notify("file")
        return path

    # ------------------------------------------------------------------ the recovery file

    def recovery_path(self) -> Path:
        return recovery_path(self._key_path)

    def autosave_due(self, now: float | None = None, delay: float = AUTOSAVE_DELAY) -> bool:
        """Whether the recovery file should be written now: unsaved edits not yet in it, the
        last one at least ``delay`` seconds ago (no stroke under way)."""
        h = self.editor.edits
        if h.stroke is not None or self.recovered_doc_id == h.doc_id:
            return False
        if not h.dirty:
            return False
        now = time.monotonic() if now is None else now
        return h.last_edit is None or now - h.last_edit >= delay

    def autosave(self, now: float | None = None, delay: float = AUTOSAVE_DELAY) -> Path | None:
        """What the window's timer calls: write the recovery file when due (returns its path);
        when the edits were undone back to the saved state, remove the stale one instead."""
        h = self.editor.edits
        if h.stroke is not None or self.recovered_doc_id == h.doc_id:
            return None
        now = time.monotonic() if now is None else now
        if h.last_edit is not None and now - h.last_edit < delay:
            return None
        if not h.dirty:
            self.discard_recovery()
            self.recovered_doc_id = h.doc_id
            return None
        return self.write_recovery()

    def write_recovery(self) -> Path:
        """Write the unsaved state to the recovery file (atomically)."""
        from olga import charfile

        e = self.editor
        c = e.character
        meta = dict(c.metadata)
        meta["olga_editor"] = {"source": str(e.source) if e.source else None,
                               "path": str(e.path) if e.path else None,
                               "current_param": e.current_param, "current_def": e.current_def,
                               "time": time.time()}
        data = charfile.to_bytes(c.replace(metadata=meta))
        rec = self.recovery_path()
        try:
            charfile.atomic_write(rec, data)
        except OSError:
            rec = cache_recovery_path(self._key_path)
            rec.parent.mkdir(parents=True, exist_ok=True)
            charfile.atomic_write(rec, data)
        self.recovered_doc_id = e.edits.doc_id
        return rec

    def discard_recovery(self) -> None:
        """Remove the recovery file (a clean quit: the user chose not to keep the edits)."""
        _unlink(self.recovery_path())
        _unlink(cache_recovery_path(self._key_path))

    def restore_recovery(self, rec: Path) -> None:
        """Replace the character by the recovery file's (an undoable edit; dirty)."""
        from olga import charfile

        e = self.editor
        recovered = charfile.load(rec)
        if (recovered.n_vertices != e.character.n_vertices
                or not np.array_equal(recovered.triangles, e.character.triangles)):
            raise EditorError(f"{rec}: its mesh is not the mesh of {e.source}; not restored")
        meta = dict(recovered.metadata)
        info = meta.pop("olga_editor", {})
        with e.edits.edit("restore recovery file"):
            e.put_character(e.character.replace(
                parameters=recovered.parameters, landmarks=recovered.landmarks,
                name=recovered.name, metadata=meta))
            e.current_param = info.get("current_param")
            if e.current_param is not None and not e.character.has_param(e.current_param):
                e.current_param = None
            e.current_def = None
            if e.current_param is not None:
                k = len(e.character.param(e.current_param).deformators)
                cd = info.get("current_def")
                e.current_def = cd if isinstance(cd, int) and 0 <= cd < k else (0 if k else None)
        save_path = info.get("path")
        if e.path is None and save_path:
            e.path = Path(save_path)
        e.messages.append(f"restored unsaved edits from {rec}")


# ---------------------------------------------------------------------------- helpers


def recovery_path(path) -> Path:
    """Where the recovery file of ``path`` lives: next to it."""
    path = Path(path).expanduser().absolute()
    return path.with_name(path.name + RECOVERY_SUFFIX)


def cache_recovery_path(path) -> Path:
    """The fallback place of the recovery file: ``~/.cache/olga/recovery/``."""
    path = Path(path).expanduser().absolute()
    key = hashlib.sha1(str(path).encode()).hexdigest()[:16]
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "olga" / "recovery"
    return base / f"{path.name}.{key}{RECOVERY_SUFFIX}"


def discard_recovery_for(path) -> list[Path]:
    """Remove the recovery files left for ``path`` (the user declined to restore them);
    returns those removed."""
    removed = []
    for rec in (recovery_path(path), cache_recovery_path(path)):
        if rec.exists():
            _unlink(rec)
            removed.append(rec)
    return removed


def recovery_for(path) -> Path | None:
    """The recovery file left for ``path`` (next to it, or in the cache), or None."""
    for rec in (recovery_path(path), cache_recovery_path(path)):
        if rec.exists():
            return rec
    return None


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


def _unlink(path: Path) -> None:
    try:
        path.unlink()
    except FileNotFoundError:
        pass
