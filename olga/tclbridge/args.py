"""Argument specs and conversions: how the Tcl words of a command become the Python arguments
of its row (see :mod:`olga.tclbridge` for the spec words and the annotation types).

``parse_spec(spec)`` reads a Tcl-style usage string into :class:`Arg` words; ``bind(row, argv,
interp)`` matches a command's words to them (Tcl's own wording in every error) and converts each
by the function's annotation (``tcl_float``, ``tcl_int``, ``tcl_bool``, lists, dicts, ``Range``);
``to_tcl`` turns a result back.
"""

from __future__ import annotations

import math
import re
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from olga.errors import OlgaError

if TYPE_CHECKING:
    from olga.tclbridge.table import Command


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
    for name, got in given.items():
        tp = _unwrap_optional(hints.get(name, str))
        if isinstance(got, bool):
            out[name] = got
        elif isinstance(got, list):  # the rest of the words
            args = typing.get_args(tp) if typing.get_origin(tp) is list else ()
            conv = _converter(args[0] if args else str, interp, name)
            out[name] = [conv(v) for v in _items(got)]
        else:
            out[name] = _converter(tp, interp, name)(str(got))
    return out


_HINTS: dict[Callable, dict] = {}


def _hints(func) -> dict:
    if func not in _HINTS:
        _HINTS[func] = typing.get_type_hints(func, include_extras=True)
    return _HINTS[func]

