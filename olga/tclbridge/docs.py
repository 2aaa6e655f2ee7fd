"""``docs/tcl-commands.md``, generated from the command table (``python -m olga.tclbridge
--write-docs``; a test checks it is current)."""

from __future__ import annotations

from pathlib import Path

from olga.tclbridge.table import Command, CommandTable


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

