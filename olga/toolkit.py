"""The composition root: the toolkit's one command table and the interpreters made from it.

Every subsystem with Tcl commands exposes ``register(table)`` and adds nothing anywhere when it
is imported.  :func:`build_table` calls them here, in this fixed order, so the table (and
``olga::help``, ``docs/tcl-commands.md``, a command server's list) is the same whichever module
a program imports first:

1. ``olga.tclbridge``     ``olga::help``, ``olga::doc`` (every ``CommandTable`` starts with them)
2. ``olga.commands``      the stage: character, parameters, trajectories, time, camera, images
3. ``olga.anim.commands`` gestures: targets, arm and gaze poses, idle life, held values
4. ``olga.speech.commands``  ``olga::say``, ``olga::saying``
5. ``olga.speech.timeline``  ``olga::timeline ...`` (the window's panel draws through the view)

A program that adds commands of its own (the deformation editor: ``editor.commands.full_table``)
starts from :func:`build_table` and adds its rows after these.

Nothing here imports Tk, GL or eSpeak: an :class:`~olga.tclbridge.Interp` loads tkinter when it
is made, and each command loads what it needs when it runs.
"""

from __future__ import annotations

import importlib

from olga.context import Context
from olga.tclbridge import CommandTable, Interp

#: the modules whose ``register(table)`` :func:`build_table` calls, in this order
SUBSYSTEMS: tuple[str, ...] = (
    "olga.commands",
    "olga.anim.commands",
    "olga.speech.commands",
    "olga.speech.timeline",
)

_STANDARD: CommandTable | None = None


def build_table() -> CommandTable:
    """A new table with the toolkit's commands: the builtins, then each of :data:`SUBSYSTEMS`
    in order.  Each call builds a fresh table (callers may add to it)."""
    table = CommandTable()
    for name in SUBSYSTEMS:
        importlib.import_module(name).register(table)
    return table


def standard_table() -> CommandTable:
    """The table of :func:`build_table`, built once and shared: do not add to it (an
    :class:`~olga.tclbridge.Interp` copies the table it is given)."""
    global _STANDARD
    if _STANDARD is None:
        _STANDARD = build_table()
    return _STANDARD


def make_interp(session, root=None, view=None, package: bool = True) -> Interp:
    """An interpreter with the toolkit's commands acting on ``session`` (None: one that only
    documents them), the Tcl package ``olga`` loaded (``tcl/olga.tcl``).  ``root``: a
    ``tkinter.Tk`` to use (with a display); ``view``: the window's view, if any."""
    ctx = Context(session, None, view)
    interp = Interp(standard_table(), ctx, root=root)
    ctx.interp = interp
    if session is not None:
        session.error_handler = lambda exc: interp.write("stderr", f"error: {exc}\n")
    if package:
        interp.load_package()
    return interp
