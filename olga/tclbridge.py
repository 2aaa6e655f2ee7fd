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
"""

from __future__ import annotations

import inspect
import math
import re
import sys
import traceback
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from olga.errors import OlgaError

# ---------------------------------------------------------------------------- argument specs


@dataclass(frozen=True)
class Arg:
    """One word of an argument spec."""

    name: str  # Python keyword name
    kind: str  # "required" | "optional" | "rest" | "option" | "reqoption" | "flag"
    word: str  # as written in the usage: "name", "-interp"
    choices: tuple[str, ...] = ()
    metavar: str = ""


_SPEC_WORD = re.compile(r"\?[^?]*\?|\S+")


def _pyname(word: str) -> str:
    return word.lstrip("-").replace("-", "_")


def parse_spec(spec: str) -> tuple[Arg, ...]:
    """The :class:`Arg` words of a Tcl-style usage string."""
    out = []
    toks = _SPEC_WORD.findall(spec)
    i = 0
    while i < len(toks):
        tok = toks[i]
        i += 1
        if tok.startswith("-") and len(tok) > 1:  # a required option: "-o file"
            if i >= len(toks) or toks[i].startswith(("?", "-")):
                raise ValueError(f"bad spec word {tok!r}: a required option needs a value word")
            out.append(Arg(_pyname(tok), "reqoption", tok, (), toks[i]))
            i += 1
        elif tok.startswith("?") and tok.endswith("?") and len(tok) > 2:
            inner = tok[1:-1].split()
            if inner[0].startswith("-"):
                if len(inner) == 1:
                    out.append(Arg(_pyname(inner[0]), "flag", inner[0]))
                elif len(inner) == 2:
                    meta = inner[1]
                    choices = tuple(meta.split("|")) if "|" in meta else ()
                    out.append(Arg(_pyname(inner[0]), "option", inner[0], choices, meta))
                else:
                    raise ValueError(f"bad spec word {tok!r}: an option has one value")
            elif len(inner) == 2 and inner[1] == "...":
                out.append(Arg(_pyname(inner[0]), "rest", inner[0]))
            elif len(inner) == 1:
                out.append(Arg(_pyname(inner[0]), "optional", inner[0]))
            else:
                raise ValueError(f"bad spec word {tok!r}")
        elif tok == "args":
            out.append(Arg("args", "rest", "args"))
        elif tok.startswith("?") or tok.endswith("?"):
            raise ValueError(f"bad spec word {tok!r}")
        elif "|" in tok:  # one of some words: "face|body"
            out.append(Arg("choice", "required", tok, tuple(tok.split("|")), tok))
        else:
            out.append(Arg(_pyname(tok), "required", tok))
    positional = [a for a in out if a.kind in ("required", "optional", "rest")]
    kinds = [a.kind for a in positional]
    if "rest" in kinds and kinds.index("rest") != len(kinds) - 1:
        raise ValueError(f"spec {spec!r}: the rest of the arguments must come last")
    return tuple(out)


class TclArgError(OlgaError):
    """Arguments that do not fit a command's spec; the message is Tcl's wording."""

    errorcode = "TCL WRONGARGS"


class TclValueError(TclArgError):
    """An argument that is not a value of its type (a number, a finite one, within range)."""

    errorcode = "TCL VALUE"


# ---------------------------------------------------------------------------- the table


@dataclass
class Command:
    """One row of the table."""

    name: str  # "olga::param" or "olga::character load"
    spec: str
    help: str
    func: Callable | None = None  # None: a Tcl proc documented with olga::doc
    source: str = "python"
    args: tuple[Arg, ...] = field(default=(), init=False)

    def __post_init__(self):
        self.args = parse_spec(self.spec)
        self.help = inspect.cleandoc(self.help or "")

    @property
    def tcl_name(self) -> str:
        return self.name.split()[0]

    @property
    def sub(self) -> str | None:
        parts = self.name.split(maxsplit=1)
        return parts[1] if len(parts) > 1 else None

    @property
    def usage(self) -> str:
        return f"{self.name} {self.spec}".strip()

    @property
    def summary(self) -> str:
        """The first sentence of the help."""
        first = " ".join(self.help.split("\n\n")[0].split())
        end = first.find(". ")
        return first if end < 0 else first[: end + 1]


class CommandTable:
    """The Tcl commands, in the order they were added.  See the module docstring."""

    def __init__(self):
        self._rows: dict[str, Command] = {}
        _add_builtins(self)

    def copy(self) -> CommandTable:
        new = CommandTable.__new__(CommandTable)
        new._rows = dict(self._rows)
        return new

    def add(self, name: str, spec: str, func: Callable | None, help: str = "",
            source: str = "python") -> Command:
        name = " ".join(name.split())
        if not name.startswith("::") and "::" not in name.split()[0] and source == "python":
            raise ValueError(f"command {name!r}: toolkit commands live in a namespace (olga::...)")
        row = Command(name, spec, help or (func.__doc__ if func else "") or "", func, source)
        if func is not None:
            _check_signature(row)
        self._rows[name] = row
        return row

    def command(self, name: str, spec: str = "", help: str = ""):
        """Decorator: ``@table.command("olga::param", "name ?value?")``; help defaults to the
        function's docstring."""

        def deco(func):
            self.add(name, spec, func, help)
            return func

        return deco

    def __contains__(self, name: str) -> bool:
        return name in self._rows

    def __iter__(self):
        return iter(self._rows.values())

    def __len__(self) -> int:
        return len(self._rows)

    def get(self, name: str) -> Command:
        return self._rows[" ".join(name.split())]

    def find(self, name: str) -> list[Command]:
        """Rows for ``name``: exact (``olga::camera orbit``), a whole ensemble (``olga::camera``),
        or without the namespace (``param``, ``camera orbit``)."""
        name = " ".join(name.split())
        for candidate in (name, f"olga::{name}", f"::{name}"):
            if candidate in self._rows:
                return [self._rows[candidate]]
            rows = [r for r in self._rows.values() if r.tcl_name == candidate]
            if rows:
                return rows
        return []

    def tcl_commands(self) -> dict[str, list[Command]]:
        """Python rows grouped by Tcl command name (ensembles have several)."""
        out: dict[str, list[Command]] = {}
        for row in self._rows.values():
            if row.func is not None:
                out.setdefault(row.tcl_name, []).append(row)
        return out


class Rows:
    """The rows one subsystem contributes, in the order its module lists them.

    A module writes ``ROWS = Rows()`` and decorates its functions with ``@ROWS.command(name,
    spec)``; that only records them in the module's own list.  Nothing reaches a table until the
    composition root (``olga.toolkit.build_table``) calls the module's ``register(table)``,
    usually ``ROWS.register``, so no table depends on which module was imported first."""

    def __init__(self):
        self._rows: list[tuple[str, str, Callable, str]] = []

    def command(self, name: str, spec: str = "", help: str = ""):
        """Decorator: record ``func`` as the row ``name``/``spec`` (help: its docstring)."""

        def deco(func):
            self._rows.append((name, spec, func, help))
            return func

        return deco

    def register(self, table: CommandTable) -> None:
        """Add the rows to ``table``, in order."""
        for name, spec, func, help in self._rows:
            table.add(name, spec, func, help)


def _check_signature(row: Command) -> None:
    params = inspect.signature(row.func).parameters
    names = list(params)[1:]
    for a in row.args:
        if a.name not in names:
            raise ValueError(f"{row.name}: spec word {a.word!r} has no parameter {a.name!r} in "
                             f"{row.func.__qualname__}{inspect.signature(row.func)}")


# ---------------------------------------------------------------------------- conversions

# Every number that enters through a Tcl argument is checked here, once for all commands: NaN
# and infinities are refused (Tcl reads "Inf" and "NaN" as doubles; nothing in the toolkit
# means them), and so are magnitudes beyond MAX_NUMBER (1e308 mm, degrees or seconds is a typo
# or an attack, and it overflows later).  Per-argument ranges: annotate the parameter
# ``Annotated[float, Range(lo, hi)]``.  Lists hold at most MAX_ITEMS words.

#: the largest magnitude of a number argument
MAX_NUMBER = 1.0e12
#: the largest magnitude of an integer argument (exact in a double)
MAX_INTEGER = 2**53
#: the most items in a list argument
MAX_ITEMS = 100_000

_FLOAT = re.compile(r"\s*[-+]?(\d+\.?\d*([eE][-+]?\d+)?|\.\d+([eE][-+]?\d+)?|inf|infinity|nan)\s*",
                    re.IGNORECASE | re.ASCII)  # ASCII: Tcl reads no other digits (nor "\u0663")
_INT = re.compile(r"\s*[-+]?(0x[0-9a-f]+|\d+)\s*", re.IGNORECASE | re.ASCII)
_TRUE = {"1", "true", "yes", "on"}
_FALSE = {"0", "false", "no", "off"}


def _shown(s: str) -> str:
    """An argument as quoted in an error message (long ones cut)."""
    return s if len(s) <= 60 else s[:57] + "..."


def tcl_float(s: str) -> float:
    if len(s) > 400 or not _FLOAT.fullmatch(s):
        raise TclValueError(f'expected floating-point number but got "{_shown(s)}"')
    x = float(s)
    if not math.isfinite(x):
        raise TclValueError(f'expected a finite number but got "{_shown(s)}"')
    if abs(x) > MAX_NUMBER:
        raise TclValueError(f'number "{_shown(s)}" is too large: at most {MAX_NUMBER:g} either way')
    return x


def tcl_int(s: str) -> int:
    if not _INT.fullmatch(s[:400]) or len(s) > 400:
        raise TclValueError(f'expected integer but got "{_shown(s)}"')
    digits = s.strip().lower().lstrip("+-")
    if len(digits) > 20:
        raise TclValueError(f'integer "{_shown(s)}" is too large: at most {MAX_INTEGER} either way')
    n = int(s, 0) if digits.startswith("0x") else int(s)
    if abs(n) > MAX_INTEGER:
        raise TclValueError(f'integer "{_shown(s)}" is too large: at most {MAX_INTEGER} either way')
    return n


@dataclass(frozen=True)
class Range:
    """A per-argument range, ``Annotated[float, Range(0, 1)]`` (or ``int``): refused outside
    ``[lo, hi]`` with the argument's name in the message."""

    lo: float
    hi: float
    what: str = ""

    def check(self, name: str, value):
        if not self.lo <= value <= self.hi:
            what = self.what or name
            raise TclValueError(f"{what} must be within {self.lo:g}..{self.hi:g}, got {value:g}")
        return value


def tcl_bool(s: str) -> bool:
    low = s.strip().lower()
    if low in _TRUE:
        return True
    if low in _FALSE:
        return False
    raise TclArgError(f'expected boolean value but got "{s}"')


def _unwrap_optional(tp):
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        rest = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(rest) == 1:
            return rest[0]
    return tp


def _converter(tp, interp, name: str = "") -> Callable[[str], object]:
    tp = _unwrap_optional(tp)
    if typing.get_origin(tp) is typing.Annotated:
        base, *extra = typing.get_args(tp)
        conv = _converter(base, interp, name)
        ranges = [x for x in extra if isinstance(x, Range)]
        if not ranges:
            return conv
        return lambda s: ranges[0].check(name, conv(s))
    if tp is float:
        return tcl_float
    if tp is int:
        return tcl_int
    if tp is bool:
        return tcl_bool
    if tp is dict:
        def as_dict(s):
            items = interp.splitlist(s)
            if len(items) % 2:
                raise TclArgError(f'missing value to go with key "{items[-1]}"')
            return dict(zip(items[::2], items[1::2], strict=True))
        return as_dict
    if tp is list or typing.get_origin(tp) is list:
        item = (typing.get_args(tp) or (str,))[0]
        conv = _converter(item, interp, name)
        return lambda s: [conv(x) for x in _items(interp.splitlist(s))]
    return str


def _items(words: list) -> list:
    if len(words) > MAX_ITEMS:
        raise TclArgError(f"a list of {len(words)} items is too long: at most {MAX_ITEMS}")
    return words


def to_tcl(value):
    """A Python result as something tkinter turns into the right Tcl value."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, int | str):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):  # only a bug makes one (arguments are finite): Tcl's words
            return "NaN" if value != value else ("Inf" if value > 0 else "-Inf")
        return repr(value) if abs(value) >= 1e16 or value != int(value) else f"{value:.1f}"
    if isinstance(value, dict):
        out = []
        for k, v in value.items():
            out += [str(k), to_tcl(v)]
        return tuple(out)
    if isinstance(value, list | tuple):
        return tuple(to_tcl(v) for v in value)
    if hasattr(value, "tolist"):  # numpy
        return to_tcl(value.tolist())
    return str(value)


# ---------------------------------------------------------------------------- builtins


def _add_builtins(table: CommandTable) -> None:
    table.add("olga::help", "?command ...?", _help, """
        List the commands with their usage, or show one command's usage and help.

        `command` may omit the `olga::` namespace and may name a subcommand, as one word or
        several (`olga::help camera orbit`, `olga::help edit::weights falloff`).
    """)
    table.add("olga::doc", "name usage help", _doc, """
        Document a command written in Tcl so that `olga::help` and the docs show it.

        `usage` is the argument spec as in Tcl's usage messages, e.g.
        `?-intensity value? ?-duration seconds?`.
    """)


def _help(ctx, command: list[str] | None = None) -> str:
    table = ctx.interp.table
    command = " ".join(command) if command else None
    if command is None:
        rows = list(table)
        width = min(48, max(len(r.usage) for r in rows))
        lines = [f"{r.usage:<{width}}  {r.summary}" if len(r.usage) <= width
                 else f"{r.usage}\n{'':<{width}}  {r.summary}" for r in rows]
        return "\n".join(lines)
    rows = table.find(command)
    if not rows:
        raise OlgaError(f'no command "{command}": olga::help lists them')
    return "\n\n".join(f"{r.usage}\n{_indent(r.help)}" if r.help else r.usage for r in rows)


def _doc(ctx, name: str, usage: str, help: str) -> None:
    name = " ".join(name.split())
    if not name:
        raise TclArgError('olga::doc: the command name must not be empty')
    if len(name) > 200 or len(usage) > 2000 or len(help) > 100_000:
        raise TclArgError("olga::doc: name, usage or help too long")
    table = ctx.interp.table
    if name in table and table.get(name).source != "tcl":
        raise OlgaError(f'olga::doc: "{name}" is a built-in command; its documentation comes '
                        "from the command table and cannot be replaced")
    if any(r.tcl_name == name.split()[0] and r.source != "tcl" for r in table):
        raise OlgaError(f'olga::doc: "{name.split()[0]}" is a built-in command; Tcl procedures '
                        "cannot document subcommands of it")
    try:
        table.add(name, usage, None, help, source="tcl")
    except ValueError as exc:
        raise TclArgError(f'olga::doc: bad usage "{usage}": {exc}') from None


def _indent(text: str, pad: str = "    ") -> str:
    return "\n".join(pad + line if line else "" for line in text.splitlines())


# ---------------------------------------------------------------------------- argument parsing


def _either(words) -> str:
    """Tcl's way of listing choices: ``a``, ``a or b``, ``a, b, or c``."""
    words = list(words)
    if len(words) <= 2:
        return " or ".join(words)
    return ", ".join(words[:-1]) + ", or " + words[-1]


def bind(row: Command, argv: list[str], interp) -> dict[str, object]:
    """Match Tcl words ``argv`` (after the command and subcommand names) to ``row``'s spec."""
    options = {a.word: a for a in row.args if a.kind in ("option", "reqoption", "flag")}
    positional = [a for a in row.args if a.kind in ("required", "optional", "rest")]
    wrong = TclArgError(f'wrong # args: should be "{row.usage}"')
    words: list[str] = []
    given: dict[str, object] = {}
    i = 0
    options_done = False
    while i < len(argv):
        w = argv[i]
        if options and not options_done and w.startswith("-") and len(w) > 1 and not _FLOAT.fullmatch(w):
            if w == "--":
                options_done = True
                i += 1
                continue
            matches = [o for o in options if o == w] or [o for o in options if o.startswith(w)]
            if len(matches) != 1:
                raise TclArgError(f'bad option "{w}": must be {_either(options)}')
            a = options[matches[0]]
            if a.kind == "flag":
                given[a.name] = True
                i += 1
                continue
            if i + 1 >= len(argv):
                raise TclArgError(f'value for "{a.word}" missing')
            value = argv[i + 1]
            if a.choices and value not in a.choices:
                raise TclArgError(f'bad {a.word[1:]} "{value}": must be {_either(a.choices)}')
            given[a.name] = value
            i += 2
            continue
        words.append(w)
        i += 1
    for a in options.values():
        if a.kind == "reqoption" and a.name not in given:
            raise wrong
    n_required = sum(a.kind == "required" for a in positional)
    has_rest = any(a.kind == "rest" for a in positional)
    n_max = len([a for a in positional if a.kind != "rest"])
    if len(words) < n_required or (not has_rest and len(words) > n_max):
        raise wrong
    j = 0
    optional_free = len(words) - n_required
    for a in positional:
        if a.kind == "required":
            given[a.name] = words[j]
            j += 1
        elif a.kind == "optional":
            if optional_free > 0:
                given[a.name] = words[j]
                j += 1
                optional_free -= 1
        else:
            given[a.name] = words[j:]
            j = len(words)
    for a in positional:
        if a.choices and a.name in given and given[a.name] not in a.choices:
            noun = row.sub or "value"
            raise TclArgError(f'bad {noun} "{given[a.name]}": must be {_either(a.choices)}')
    hints = _hints(row.func)
    out: dict[str, object] = {}
    for name, value in given.items():
        tp = _unwrap_optional(hints.get(name, str))
        if isinstance(value, bool):
            out[name] = value
        elif isinstance(value, list):  # the rest of the words
            args = typing.get_args(tp) if typing.get_origin(tp) is list else ()
            conv = _converter(args[0] if args else str, interp, name)
            out[name] = [conv(v) for v in _items(value)]
        else:
            out[name] = _converter(tp, interp, name)(value)
    return out


_HINTS: dict[Callable, dict] = {}


def _hints(func) -> dict:
    if func not in _HINTS:
        _HINTS[func] = typing.get_type_hints(func, include_extras=True)
    return _HINTS[func]


# ---------------------------------------------------------------------------- the interpreter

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
    if {$nl} {::olga::TclPuts $chan $text} else {::olga::TclPuts -nonewline $chan $text}
}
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
"""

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
        self.context = context if context is not None else types.SimpleNamespace(interp=self)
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
        def dispatch(*argv):
            try:
                row, rest = self._select(tcl_name, list(argv))
                kwargs = bind(row, rest, self)
                value = row.func(self.context, **kwargs)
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

    def _select(self, tcl_name: str, argv: list[str]) -> tuple[Command, list[str]]:
        rows = self.table.tcl_commands().get(tcl_name, [])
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


# ---------------------------------------------------------------------------- the docs


def render_markdown(table: CommandTable) -> str:
    """``docs/tcl-commands.md`` from a table: usage and help of every command."""
    lines = [
        "# Tcl commands",
        "",
        "Generated from the command table by `python -m olga.tclbridge --write-docs`; do not",
        "edit by hand (a test checks that this file is up to date).  In the console,",
        "`olga::help ?command?` shows the same text.",
        "",
        "Argument words: `name` required, `?name?` optional, `?name ...?` any number,",
        "`?-option value?` an option with a value (`a|b|c`: one of those words).",
        "",
    ]
    python = [r for r in table if r.source == "python"]
    tcl = [r for r in table if r.source != "python"]
    lines += ["## Commands", "", "| command | what it does |", "|---|---|"]
    lines += [_row(r) for r in python]
    lines.append("")
    for r in python:
        lines += [f"### `{r.usage}`", "", r.help or "(no help yet)", ""]
    if tcl:
        lines += ["## Procedures written in Tcl", "", "| command | what it does |", "|---|---|"]
        lines += [_row(r) for r in tcl]
        lines.append("")
        for r in tcl:
            lines += [f"### `{r.usage}`", "", r.help or "(no help yet)", ""]
    return "\n".join(lines).rstrip() + "\n"


def _row(r: Command) -> str:
    usage = r.usage.replace("|", "\\|")
    summary = r.summary.replace("|", "\\|")
    return f"| `{usage}` | {summary} |"


def standard_markdown() -> str:
    """The docs of the toolkit's own table with the Tcl package loaded (no character)."""
    from olga import toolkit

    interp = toolkit.make_interp(session=None)
    return render_markdown(interp.table)


def write_docs(path: str | Path | None = None) -> Path:
    from olga import paths
    from olga.fileio import atomic_write

    path = Path(path) if path is not None else paths.DOCS / "tcl-commands.md"
    atomic_write(path, standard_markdown().encode("utf-8"))
    return path


def _main(argv: list[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m olga.tclbridge")
    parser.add_argument("--write-docs", action="store_true", help="regenerate docs/tcl-commands.md")
    args = parser.parse_args(argv)
    if args.write_docs:
        print(write_docs())
    else:
        print(standard_markdown(), end="")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(_main())
