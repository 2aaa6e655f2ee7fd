"""Files and history: ``olga::edit::open``, ``save``, ``info``, ``undo``, ``redo``,
``history``, ``autosave``, ``quit``, ``character`` (the character's name and description).

A command that reads or writes files, or walks the undo history, goes here."""

from __future__ import annotations

from pathlib import Path

from olga.errors import OlgaError
from olga.tclbridge import CommandTable, Rows

ROWS = Rows()
command = ROWS.command


def register(table: CommandTable) -> None:
    """Add this module's rows to ``table``, in order."""
    ROWS.register(table)


@command("olga::edit::open", "path ?-recover? ?-force?")
def edit_open(ctx, path: str, recover: bool = False, force: bool = False) -> str:
    """Open a character file or import a mesh (OBJ, PLY, STL, OFF, glTF ...) for editing.

    With unsaved edits it refuses unless `-force` (the window asks first); `-force` keeps them
    in the recovery file.  With `-recover`, a recovery file left by a crash is restored (one
    that cannot be read is reported on stderr and kept; the file opens as saved).  Returns the
    file name."""
    from editor.model import EditorSession

    old = ctx.editor
    if old is not None and old.dirty and old.undo_stack and not force:
        raise OlgaError("there are unsaved edits: olga::edit::save first, or olga::edit::open "
                        "-force (they stay in the recovery file)")
    session = old.session if old is not None else None
    if old is not None:
        old.end_stroke()
        old.detach()
    try:
        new = EditorSession.open(Path(path), recover=recover, session=session)
    except Exception:
        if old is not None:  # the old character stays on stage
            old.attach()
        raise
    if old is not None:
        new.files.configure(old.files.delay, old.files.interval)
        if old.files.autosaving:
            new.files.start_autosave()
        if old.dirty and old.undo_stack:
            old.write_recovery()
    if new.recovery_problem and ctx.interp is not None:
        ctx.interp.write("stderr", f"warning: {new.recovery_problem}\n")
    ctx.editor = new
    for listener in list(ctx.open_listeners):
        listener(ctx.editor)
    return str(path)


@command("olga::edit::save", "?path? ?-force?")
def edit_save(ctx, path: str | None = None, force: bool = False) -> str:
    """Save the character (atomically) to its file, or to `path` (Save As; `.glb`).

    An imported mesh has no character file yet: give `path`.  If the file changed on disk
    since it was opened or saved (another editor or program), it refuses and names the choices:
    `-force` overwrites it, a `path` saves as another file, `olga::edit::reload` loads it.
    Saving removes this editor's recovery file.  Returns the path written."""
    return str(ctx.e.save(path, force))


@command("olga::edit::reload", "")
def edit_reload(ctx) -> str:
    """Load the character file again from disk (after another program changed it).

    It is one undoable edit: `olga::edit::undo` brings back what you had.  If its mesh
    changed, the file is opened again instead (your edits stay in the recovery file).
    Returns the file name."""
    from editor.checks import EditorError

    e = ctx.e
    try:
        e.reload()
    except EditorError:
        if e.path is None or not e.path.exists():
            raise
        return edit_open(ctx, str(e.path), force=True)
    return str(e.path)


@command("olga::edit::info", "")
def edit_info(ctx) -> dict:
    """A dict: file, source, dirty, vertices, selected, parameter, deformator, undo, redo."""
    return ctx.e.info()


@command("olga::edit::undo", "")
def edit_undo(ctx) -> str:
    """Undo the last edit (unlimited); returns what it was."""
    return ctx.e.undo()


@command("olga::edit::redo", "")
def edit_redo(ctx) -> str:
    """Redo the last undone edit; returns what it was."""
    return ctx.e.redo()


@command("olga::edit::history", "")
def edit_history(ctx) -> dict:
    """The undo and redo stacks, oldest first: `undo {...} redo {...}`."""
    return ctx.e.history()


@command("olga::edit::autosave", "?-delay seconds? ?-interval seconds?")
def edit_autosave(ctx, delay: float | None = None, interval: float | None = None):
    """Write the recovery file now; returns its path.  With `-delay` or `-interval`, set when
    the editor writes it instead and return both: `delay` seconds after the last edit (default
    2), and while edits keep coming at least every `interval` seconds (default 5)."""
    if delay is not None or interval is not None:
        return ctx.e.files.configure(delay, interval)
    return str(ctx.e.write_recovery())


@command("olga::edit::quit", "?-force?")
def edit_quit(ctx, force: bool = False) -> str:
    """Close the editor.  With unsaved edits it asks (the window), or refuses without
    `-force` (scripts); `-force` drops them and removes this editor's recovery file."""
    e = ctx.e
    if ctx.window is not None:
        ctx.window.quit(force=force)
        return ""
    if e.dirty and not force:
        raise OlgaError("there are unsaved edits: olga::edit::save, or olga::edit::quit -force")
    e.files.stop_autosave()
    e.discard_recovery()
    ctx.interp.exit_code = 0
    return ""


@command("olga::edit::character", "?-name text? ?-description text?")
def edit_character(ctx, name: str | None = None, description: str | None = None) -> dict:
    """Set or show the character's name and description (saved in its file; an undoable
    edit); returns them."""
    if name is None and description is None:
        return ctx.e.describe_character()
    return ctx.e.set_character_info(name, description)
