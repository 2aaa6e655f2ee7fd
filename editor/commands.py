"""The editor's Tcl commands (``olga::edit::...``) and the interpreter that runs them on an
editor session.  The rows live in the modules of ``editor.cmds`` (one per area: files,
parameters, deformators, selection, weights, view; its docstring says where a new command
goes); :func:`full_table` adds them after the toolkit's (``olga.toolkit.build_table``), so
nothing is registered by importing a module.

The window adds nothing of its own: clicks, drags, menus, sliders and the console all run these
commands, so whatever the mouse does can be scripted.  Each function takes the
:class:`EditContext` first and its Tcl arguments as keywords (see ``olga.tclbridge``).

Units: millimetres, degrees, each parameter's own unit; pixels are the view's (Tk's: (0, 0) top
left), in a view of ``olga::edit::view size`` pixels.
"""

from __future__ import annotations

from editor import cmds
from editor.cmds.files import edit_open
from editor.cmds.view import apply_view_state, markers, overlay_colors
from olga import toolkit
from olga.context import Context
from olga.errors import OlgaError
from olga.tclbridge import CommandTable, Interp

__all__ = ["EditContext", "apply_view_state", "editor_table", "full_table", "make_interp",
           "markdown_table", "markers", "overlay_colors"]


class EditContext(Context):
    """What a command acts on: the editor session, the interpreter, the window (None
    headless).  ``editor`` may be replaced (``olga::edit::open``).

    It is also the toolkit's :class:`olga.context.Context`: ``session`` is the editor's
    session on the character being edited, so ``olga::param``, ``olga::traj``, ``olga::say``,
    gestures ... act on the live edited character."""

    def __init__(self, editor, interp: Interp | None = None, window=None):
        super().__init__(None, interp, None)
        self.editor = editor
        self.window = window
        self.open_listeners: list = []

    @property
    def session(self):
        return self.editor.session if self.editor is not None else None

    @session.setter
    def session(self, value) -> None:  # Context.__init__ sets it; the editor owns it
        pass

    @property
    def e(self):
        if self.editor is None:
            raise OlgaError("no character open: olga::edit::open FILE")
        return self.editor


def editor_table() -> CommandTable:
    """A new table with the editor's commands only (after the builtins), module by module in
    the order of ``editor.cmds.MODULES``."""
    table = CommandTable()
    cmds.register(table)
    return table


def full_table() -> CommandTable:
    """The toolkit's commands (``olga.toolkit.build_table``) plus the editor's after them
    (``editor.cmds.register``); the toolkit's ``olga::character load`` opens the file for
    editing (``olga::edit::open``)."""
    table = toolkit.build_table()
    cmds.register(table)
    load = table.get("olga::character load")
    table.add(load.name, load.spec, character_load,
              "Open a character file for editing (as `olga::edit::open path`); returns the "
              "character's name.")
    return table


def character_load(ctx, path: str) -> str:
    edit_open(ctx, path)
    return ctx.e.character.name


def make_interp(editor, root=None, window=None, package: bool = True) -> Interp:
    """An interpreter with the toolkit's commands and the editor's acting on ``editor`` (and
    its session), the Tcl package ``olga`` loaded (gestures, expressions)."""
    ctx = EditContext(editor, None, window)
    interp = Interp(full_table(), ctx, root=root)
    ctx.interp = interp
    if editor is not None:
        editor.session.error_handler = lambda exc: interp.write("stderr", f"error: {exc}\n")
    if package:
        interp.load_package()
    return interp


def markdown_table() -> str:
    """The command list of ``docs/editor.md`` (a test checks that the doc has every command)."""
    lines = ["| command | what it does |", "|---|---|"]
    for r in editor_table():
        if r.source == "python" and r.name.startswith("olga::edit"):
            usage = r.usage.replace("|", "\\|")
            lines.append(f"| `{usage}` | {r.summary.replace('|', chr(92) + '|')} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":  # pragma: no cover
    print(markdown_table(), end="")
