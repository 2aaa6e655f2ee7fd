"""The embedded Tcl interpreter: :class:`Interp` installs a table's rows as Tcl commands (a
small proc each, calling the Python dispatcher ``::olga::_py::<name>``), routes ``puts`` and
``exit`` to Python and evaluates scripts keeping ``errorInfo``.  tkinter is imported only when
an :class:`Interp` is made."""

from __future__ import annotations

import sys
import traceback
import types
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from olga.errors import OlgaError
from olga.tclbridge.args import TclArgError, _either, bind, to_tcl
from olga.tclbridge.table import Command, CommandTable, _indent

#: the ``puts`` of :func:`puts_proc`; ``@OTHER@`` is what it does with any other channel
PUTS = r"""
proc ::puts args {
    set nl 1
    if {[lindex $args 0] eq "-nonewline"} {
        set nl 0
        set args [lrange $args 1 end]
    }
    switch [llength $args] {
        1 {set chan stdout; set text [lindex $args 0]}
        2 {lassign $args chan text}
        default {
            return -code error -errorcode {TCL WRONGARGS} \
                {wrong # args: should be "puts ?-nonewline? ?channelId? string"}
        }
    }
    if {$chan in {stdout stderr}} {
        if {$nl} {append text \n}
        ::olga::_py::write $chan $text
        return
    }
@OTHER@
}
"""


def puts_proc(other_channel: str) -> str:
    """The Tcl ``puts`` of an interpreter whose stdout and stderr go to Python
    (``::olga::_py::write``), with Tcl's own argument checking and wording; ``other_channel`` is
    the Tcl run for any other channel (``$chan``, ``$text`` and ``$nl`` set): the real ``puts``
    of the main interpreter, or an error in a client's safe one."""
    return PUTS.replace("@OTHER@", other_channel.strip("\n"))


BOOT = r"""
namespace eval ::olga {
    namespace eval _py {}
    variable tcl_puts ::olga::TclPuts
}
if {[info commands ::olga::TclPuts] eq ""} {
    rename ::puts ::olga::TclPuts
}
if {[info commands ::exit] ne "" && [info commands ::olga::TclExit] eq ""} {
    rename ::exit ::olga::TclExit
}
@PUTS@
proc ::exit {{code 0}} {
    ::olga::_py::exit $code
    return -code error -errorcode [list OLGA EXIT $code] "exit $code"
}
proc ::olga::BgError {message options} {
    # errors of `after` scripts and widget callbacks: reported, except the stop asked by `exit`
    if {[lrange [dict get $options -errorcode] 0 1] eq {OLGA EXIT}} {
        return
    }
    ::olga::_py::bgerror [dict get $options -errorinfo]
}
interp bgerror {} ::olga::BgError
proc ::olga::Eval {script} {
    variable Result
    variable ErrorInfo {}
    variable ErrorCode {}
    set code [catch {uplevel #0 $script} Result opts]
    if {$code == 1} {
        set ErrorInfo [dict get $opts -errorinfo]
        set ErrorCode [dict get $opts -errorcode]
    }
    return $code
}
""".replace("@PUTS@", puts_proc(  # any other channel: Tcl's own puts
    "    if {$nl} {::olga::TclPuts $chan $text} else {::olga::TclPuts -nonewline $chan $text}"))

WRAPPER = r"""
proc {%(name)s} args {
    lassign [{::olga::_py::%(key)s} {*}$args] code result errorcode errorinfo
    if {$code} {
        if {$errorinfo ne ""} {
            return -code error -errorcode $errorcode -errorinfo $errorinfo $result
        }
        return -code error -errorcode $errorcode $result
    }
    return $result
}
"""


_EVAL_TAIL = '\n    ("uplevel" body line 1)\n    invoked from within\n"uplevel #0 $script"'


@dataclass
class Result:
    """What evaluating a script gave: Tcl return ``code`` (0 ok, 1 error, 2 return, 3 break,
    4 continue), the ``result`` string, and for errors ``errorinfo`` and ``errorcode``."""

    code: int
    result: str
    errorinfo: str = ""
    errorcode: str = ""

    @property
    def ok(self) -> bool:
        return self.code != 1


class TclError(OlgaError):
    """A Tcl script that ended with an error; ``errorinfo`` is Tcl's stack trace."""

    def __init__(self, message: str, errorinfo: str = "", errorcode: str = ""):
        super().__init__(message)
        self.errorinfo = errorinfo or message
        self.errorcode = errorcode


class Interp:
    """An embedded Tcl interpreter with the toolkit's commands.

    ``root``: an existing ``tkinter.Tk`` (with a display) to use; by default a ``tkinter.Tcl()``
    without Tk.  ``table`` and ``context``: install those commands (the table is copied, so
    ``olga::doc`` of this interpreter does not change it).
    """

    def __init__(self, table: CommandTable | None = None, context=None, *, root=None):
        import tkinter

        self.root = root if root is not None else tkinter.Tcl()
        self.tk = self.root.tk
        self.table = (table or CommandTable()).copy()
        #: what the rows are called with (``olga.context.Context``; a namespace with ``interp``)
        self.context: Any = context if context is not None else types.SimpleNamespace(interp=self)
        if getattr(self.context, "interp", None) is None:
            self.context.interp = self
        self.exit_code: int | None = None
        self.on_exit: list[Callable[[int], object]] = []
        self.write: Callable[[str, str], object] = _write_std
        self._installed: set[str] = set()
        self.tk.createcommand("::olga::_py::write", self._py_write)
        self.tk.createcommand("::olga::_py::exit", self._py_exit)
        self.tk.createcommand("::olga::_py::bgerror", self.background_error)
        #: errors of scripts run later (``after``, ``olga::at``, widget callbacks), reported
        self.background_errors = 0
        self.tk.eval(BOOT)
        self.install()

    # ------------------------------------------------------------------ commands

    def install(self) -> None:
        """Create (or refresh) a Tcl command for every Python row of the table, creating its
        namespace first (nested ones such as ``olga::edit`` included)."""
        for tcl_name in self.table.tcl_commands():
            namespace = _absolute(tcl_name).rsplit("::", 1)[0]
            if namespace:
                self.tk.eval(f"namespace eval {namespace} {{}}")
            key = tcl_name.replace("::", "_").strip("_")
            self.tk.createcommand(f"::olga::_py::{key}", self._dispatcher(tcl_name))
            if tcl_name not in self._installed:
                self.tk.eval(WRAPPER % {"name": _absolute(tcl_name), "key": key})
                self._installed.add(tcl_name)

    def _dispatcher(self, tcl_name: str) -> Callable:
        return dispatcher(self, tcl_name)

    # ------------------------------------------------------------------ output and exit

    def _py_write(self, chan: str, text: str) -> str:
        self.write(chan, text)
        return ""

    def background_error(self, errorinfo: str, what: str = "background error") -> str:
        """Report an error of a script run later (Tcl's ``bgerror``): on stderr, counted."""
        self.background_errors += 1
        self.write("stderr", f"{what}: {errorinfo.rstrip()}\n")
        return ""

    def _py_exit(self, code: str = "0") -> str:
        try:
            value = int(code)
        except ValueError:
            value = 1
        self.exit_code = value
        for listener in list(self.on_exit):
            listener(value)
        return ""

    # ------------------------------------------------------------------ evaluation

    def splitlist(self, s: str) -> list[str]:
        try:
            return [str(x) for x in self.tk.splitlist(s)]
        except Exception as exc:  # _tkinter.TclError
            raise TclArgError(str(exc)) from None

    def evaluate(self, script: str) -> Result:
        """Evaluate ``script`` at global level; never raises.  Keeps ``errorInfo``."""
        code = int(str(self.tk.call("::olga::Eval", script)))
        get = self.tk.eval
        if code == 1:
            info = get("set ::olga::ErrorInfo")
            if info.endswith(_EVAL_TAIL):
                info = info[: -len(_EVAL_TAIL)]
            return Result(1, get("set ::olga::Result"), info, get("set ::olga::ErrorCode"))
        return Result(code, get("set ::olga::Result"))

    def eval(self, script: str) -> str:
        """Evaluate ``script`` at global level and return its result; a Tcl error raises
        :class:`TclError` with ``errorinfo``."""
        r = self.evaluate(script)
        if r.code == 1:
            raise TclError(r.result, r.errorinfo, r.errorcode)
        return r.result

    def call(self, *words) -> str:
        """Call one command with these words (no substitution) and return its result."""
        return self.eval(" ".join(_quote(self, str(w)) for w in words))

    def source(self, path: str | Path) -> str:
        return self.eval(f"source {_quote(self, str(path))}")

    def complete(self, script: str) -> bool:
        """Tcl's ``info complete``: whether ``script`` is a whole command (braces closed)."""
        return bool(int(self.tk.call("info", "complete", script)))

    def load_package(self, tcl_dir: str | Path | None = None) -> str:
        """``package require olga`` from ``tcl/`` (the toolkit's Tcl side); returns its version."""
        from olga import paths

        d = Path(tcl_dir) if tcl_dir is not None else paths.TCL
        self.eval(f"lappend ::auto_path {_quote(self, str(d))}")
        return self.eval("package require olga")


def dispatcher(interp, tcl_name: str) -> Callable:
    """The Python side of Tcl command ``tcl_name`` in ``interp`` (an :class:`Interp`, or an
    interpreter with its ``table``, ``context`` and ``splitlist``): ``dispatch(*argv) -> (code,
    result, errorcode, errorinfo)``, every exception turned into a Tcl error."""

    def dispatch(*argv):
        try:
            row, rest = select_row(interp.table, tcl_name, list(argv))
            kwargs = bind(row, rest, interp)
            value = row.func(interp.context, **kwargs)
            return (0, to_tcl(value), "", "")
        except TclArgError as exc:
            return (1, str(exc), exc.errorcode, "")
        except (OlgaError, ValueError) as exc:
            # ValueError: numpy/parsing complaints that carry a readable message
            kind = type(exc).__name__
            message = str(exc) if isinstance(exc, OlgaError) else f"{kind}: {exc}"
            code = getattr(exc, "errorcode", "") or f"OLGA {kind}"
            info = getattr(exc, "errorinfo", "") if isinstance(exc, TclError) else ""
            return (1, message, code, info)
        except OSError as exc:  # a file the user named: their error, in Tcl's words
            name = f'"{str(exc.filename)[:80]}": ' if exc.filename else ""
            reason = (exc.strerror or str(exc)).lower()
            import errno

            symbol = errno.errorcode.get(exc.errno or 0, "EIO")
            return (1, f"couldn't open {name}{reason}" if name else reason,
                    f"POSIX {symbol} {{{reason}}}", "")
        except Exception as exc:  # a bug: keep the Python traceback in errorInfo
            message = f"{type(exc).__name__}: {exc}"
            tb = "".join(traceback.format_exception(exc)).rstrip()
            info = f"{message}\n    (Python traceback of {tcl_name})\n{_indent(tb)}"
            return (1, message, f"PYTHON {type(exc).__name__}", info)

    return dispatch


def select_row(table: CommandTable, tcl_name: str, argv: list[str]) -> tuple[Command, list[str]]:
    """The row of ``table`` that Tcl words ``argv`` of command ``tcl_name`` call (a subcommand,
    or the command itself), and the words left for its arguments."""
    rows = table.tcl_commands().get(tcl_name, [])
    plain = [r for r in rows if r.sub is None]
    subs = {r.sub: r for r in rows if r.sub is not None}
    if subs and argv:
        word = argv[0]
        if word in subs:
            return subs[word], argv[1:]
        if not word.startswith("-") or not plain:
            matches = [s for s in subs if s.startswith(word) and not s.startswith("-")]
            if len(matches) == 1 and word:
                return subs[matches[0]], argv[1:]
            if not plain:
                names = sorted(s for s in subs if not s.startswith("-"))
                raise TclArgError(
                    f'unknown or ambiguous subcommand "{word}": must be {_either(names)}')
    if plain:
        return plain[0], argv
    raise TclArgError(f'wrong # args: should be "{tcl_name} subcommand ?arg ...?"')


def _absolute(name: str) -> str:
    return name if name.startswith("::") else "::" + name


def _quote(interp: Interp | None, s: str) -> str:
    """``s`` as one Tcl word (backslash-quoted)."""
    return quote(s)


_SPECIAL = {c: "\\" + c for c in '{}[]$"\\ ;#'} | {"\n": "\\n", "\t": "\\t", "\r": "\\r"}


def quote(s: str) -> str:
    """``s`` as one Tcl word, whatever it contains."""
    return "".join(_SPECIAL.get(c, c) for c in s) if s else "{}"


def _write_std(chan: str, text: str) -> None:
    stream = sys.stderr if chan == "stderr" else sys.stdout
    stream.write(text)
    stream.flush()

