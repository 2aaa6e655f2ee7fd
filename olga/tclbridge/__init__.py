"""The embedded Tcl interpreter and the one command table.

Every Tcl command of the toolkit is a row of a :class:`CommandTable`: its name (``olga::param``,
or ``olga::character load`` for a subcommand), an argument spec written the way Tcl writes
usage (``name ?value?``), a help text and the Python function.  From that one row come the
argument checking (with Tcl's own wording: ``wrong # args: should be "olga::param name
?value?"``), ``olga::help``, and ``docs/tcl-commands.md`` (:func:`render_markdown`).

Argument spec words
    ``name``               a required positional argument (``a|b``: one of those words)
    ``?name?``             an optional one (the Python default applies when absent)
    ``?name ...?``/``args`` the rest of the arguments, as a list
    ``?-opt value?``       an option with a value; ``?-opt a|b|c?`` allows only those words
    ``?-flag?``            an option without value (``True`` when given)
    ``-opt value``         an option that must be given

The Python function is called as ``func(ctx, **arguments)``; ``ctx`` is the context given to
:meth:`Interp.install` (it has ``.interp``).  Arguments are converted by the function's
annotations: ``str``, ``float``, ``int``, ``bool``, ``list`` / ``list[str]`` / ``list[float]``
(Tcl lists), optionally ``| None``.  The result is converted back: ``dict`` becomes a Tcl dict
(``key value ...``), ``list``/``tuple`` a Tcl list, ``None`` the empty string, ``bool`` 0/1.

Errors.  A Python exception inside a command becomes a Tcl error: ``OlgaError`` and ``TclError``
with their message (error code ``OLGA <ClassName>``), ``OSError`` (a file the user named) as
Tcl words it (``couldn't open "x": no such file or directory``, error code ``POSIX ...``),
anything else (a bug) as ``ClassName: message`` with the Python traceback in ``errorInfo``.  Nothing is swallowed.

Each Tcl command is a small Tcl proc that calls the Python dispatcher ``::olga::_py::<name>``
and turns its answer into a result or ``return -code error``, so ``errorInfo`` reads exactly as
for a command written in C.  ``puts`` to stdout/stderr goes to :attr:`Interp.write` (by default
Python's ``sys.stdout``/``sys.stderr``; the console captures it); ``exit`` asks the host to stop
(:attr:`Interp.exit_code`, ``on_exit``) instead of killing the process.

tkinter is imported only when an :class:`Interp` is made.

The parts: :mod:`~olga.tclbridge.args` (specs, conversions, binding words to arguments),
:mod:`~olga.tclbridge.table` (rows, the table, ``olga::help``/``olga::doc``),
:mod:`~olga.tclbridge.interp` (the interpreter), :mod:`~olga.tclbridge.docs` (the generated
reference); this module re-exports their public names.
"""

from __future__ import annotations

from olga.tclbridge.args import (
    MAX_INTEGER,
    MAX_ITEMS,
    MAX_NUMBER,
    Arg,
    Range,
    TclArgError,
    TclValueError,
    _hints,
    _unwrap_optional,
    bind,
    parse_spec,
    tcl_bool,
    tcl_float,
    tcl_int,
    to_tcl,
)
from olga.tclbridge.docs import render_markdown, standard_markdown, write_docs
from olga.tclbridge.interp import BOOT, WRAPPER, Interp, Result, TclError, puts_proc, quote
from olga.tclbridge.table import Command, CommandTable, Rows

__all__ = [
    "Arg", "BOOT", "Command", "CommandTable", "Interp", "MAX_INTEGER", "MAX_ITEMS", "MAX_NUMBER",
    "Range", "Result", "Rows", "TclArgError", "TclError", "TclValueError", "WRAPPER", "bind",
    "parse_spec", "puts_proc", "quote", "render_markdown", "standard_markdown", "tcl_bool", "tcl_float",
    "tcl_int", "to_tcl", "write_docs", "_hints", "_unwrap_optional",
]
