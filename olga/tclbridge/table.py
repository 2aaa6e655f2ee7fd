"""The one command table: :class:`Command` rows (name, argument spec, help, Python function),
the :class:`CommandTable` that holds them in order, :class:`Rows` (what one subsystem
contributes, registered by the composition root) and the two rows every table starts with,
``olga::help`` and ``olga::doc``."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass, field

from olga.errors import OlgaError
from olga.tclbridge.args import Arg, TclArgError, parse_spec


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
            _check_signature(row, func)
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


def _check_signature(row: Command, func: Callable) -> None:
    params = inspect.signature(func).parameters
    names = list(params)[1:]
    for a in row.args:
        if a.name not in names:
            raise ValueError(f"{row.name}: spec word {a.word!r} has no parameter {a.name!r} in "
                             f"{func.__qualname__}{inspect.signature(func)}")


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
    if not command:
        rows = list(table)
        width = min(48, max(len(r.usage) for r in rows))
        lines = [f"{r.usage:<{width}}  {r.summary}" if len(r.usage) <= width
                 else f"{r.usage}\n{'':<{width}}  {r.summary}" for r in rows]
        return "\n".join(lines)
    name = " ".join(command)
    rows = table.find(name)
    if not rows:
        raise OlgaError(f'no command "{name}": olga::help lists them')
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

