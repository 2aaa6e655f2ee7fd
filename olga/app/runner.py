"""``olga run [SCRIPT.tcl]``: run a Tcl script, with the main window where a display exists.

Without a display (or with ``--headless``) the script runs in a Tcl interpreter without Tk:
``puts`` goes to stdout, and after the script the animation loop runs until the scheduled work
(trajectories, ``olga::at`` scripts, Tcl ``after`` events, later speech) is done, then the
command exits with status 0.  ``exit ?code?`` ends it at once with that status; an error in the
script prints Tcl's ``errorInfo`` on stderr and exits with status 1; an error in a script run
later (``olga::at``, ``after``) is printed the same way, the animation goes on, and the status
at the end is 1.

With no script, ``olga`` opens the main window with the default character
(``olga.paths.default_character()``).

``--fps N`` (headless) steps the animation clock by ``1/N`` s per frame without waiting, so a
script whose animation lasts a minute finishes in well under a second; by default headless runs
in real time, as the window does.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from olga import cliargs
from olga.errors import OlgaError
from olga.headless import DEFAULT_LIMIT, Headless, character_path


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("script", nargs="?", help="Tcl script to run (none: open the window)")
    parser.add_argument("script_args", nargs="*", metavar="ARG",
                        help="arguments for the script (Tcl's argv)")
    parser.add_argument("--example", metavar="NAME", nargs="?", const="", default=None,
                        help="run the shipped example NAME (e.g. showcase); alone: list them")
    cliargs.add_character(parser, "character file (default: Olga, or the test head before she "
                                  "exists)")
    cliargs.add_headless(parser, "never open a window, even where a display exists")
    parser.add_argument("--fps", type=float, default=None, metavar="N",
                        help="headless: step the animation clock by 1/N s, without waiting")
    parser.add_argument("--limit", type=float, default=DEFAULT_LIMIT, metavar="SECONDS",
                        help="headless: stop after this much animation time (default %(default)s)")


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY"))


def window_or_none(prog: str, character: Path | None, script: Path | None = None,
                   argv: Sequence[str] = (), *, headless: bool = False, required: bool = False,
                   setup: Callable | None = None) -> int | None:
    """Run the main window (``olga.app.window.run``: ``character``, ``script`` with ``argv``,
    ``setup(window)``) where a display exists and ``headless`` is not asked for, and return its
    exit status; None where no window opens, then the caller runs headless (Tk's reason is said
    on stderr as ``PROG: reason; running headless``).  ``required``: no window is an error."""
    if headless or not has_display():
        return None
    from olga.app import window

    try:
        return window.run(character, script, argv, setup=setup)
    except window.NoDisplay as exc:
        if required:
            raise OlgaError(f"cannot open the main window: {exc}") from None
        print(f"{prog}: {exc}; running headless", file=sys.stderr)
        return None


def example_script(name: str) -> Path:
    """The shipped example ``name`` (``tcl/examples/NAME.tcl``, in a checkout or the wheel)."""
    from olga import paths

    found = paths.examples()
    path = found.get(name[:-4] if name.endswith(".tcl") else name)
    if path is None:
        have = ", ".join(found) or f"none in {paths.EXAMPLES}"
        raise OlgaError(f"no example {name!r}; the examples are: {have}")
    return path


def list_examples() -> int:
    from olga import paths

    found = paths.examples()
    if not found:
        raise OlgaError(f"no examples found in {paths.EXAMPLES}")
    for name, path in found.items():
        first = path.read_text(encoding="utf-8").splitlines()[:1]
        summary = first[0].lstrip("# ").split("--", 1)[-1].strip() if first else ""
        print(f"{name:<14} {summary}")
    print(f"\nrun one with: olga run --example NAME   (the files are in {paths.EXAMPLES})")
    return 0


def main(args) -> int:
    if getattr(args, "example", None) is not None:
        if args.example == "":
            if args.script:
                raise OlgaError("give either a SCRIPT or --example NAME, not both")
            return list_examples()
        if args.script:
            # `olga run --example showcase arg1 ...`: the positional words are the script's argv
            args.script_args = [args.script, *args.script_args]
        args.script = str(example_script(args.example))
    script = Path(args.script) if args.script else None
    if script is not None and not script.is_file():
        raise OlgaError(f"{script}: no such script")
    character = character_path(args.character)
    status = window_or_none("olga run", character, script, args.script_args,
                            headless=args.headless, required=script is None)
    if status is not None:
        return status
    if script is None:
        raise OlgaError("no display to open the main window on: give a SCRIPT.tcl to run "
                        "headless (or run under xvfb-run)")
    return run_headless(script, character, args.script_args, fps=args.fps, limit=args.limit)


def run_headless(script: Path, character: Path | None, argv=(), fps: float | None = None,
                 limit: float = DEFAULT_LIMIT) -> int:
    h = Headless(character, fps, argv)
    h.set_argv(script, argv)
    status = h.source(script)
    if status is not None:
        return status
    return h.animate(limit)
