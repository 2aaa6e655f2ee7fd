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
import time
from pathlib import Path

from olga.errors import OlgaError

#: frames per second of the headless loop in real time
HEADLESS_RATE = 60.0
#: animation seconds after which a headless run stops waiting (a script that never ends)
DEFAULT_LIMIT = 3600.0


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("script", nargs="?", help="Tcl script to run (none: open the window)")
    parser.add_argument("script_args", nargs="*", metavar="ARG",
                        help="arguments for the script (Tcl's argv)")
    parser.add_argument("--example", metavar="NAME", nargs="?", const="", default=None,
                        help="run the shipped example NAME (e.g. showcase); alone: list them")
    parser.add_argument("--character", metavar="FILE", default=None,
                        help="character file (default: Olga, or the test head before she exists)")
    parser.add_argument("--headless", action="store_true",
                        help="never open a window, even where a display exists")
    parser.add_argument("--fps", type=float, default=None, metavar="N",
                        help="headless: step the animation clock by 1/N s, without waiting")
    parser.add_argument("--limit", type=float, default=DEFAULT_LIMIT, metavar="SECONDS",
                        help="headless: stop after this much animation time (default %(default)s)")


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY"))


def character_path(name: str | None) -> Path:
    from olga import paths

    path = Path(name).expanduser() if name else paths.default_character()
    if not path.exists():
        raise OlgaError(f"{path}: no such character file")
    return path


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
    if has_display() and not args.headless:
        from olga.app import window

        try:
            return window.run(character, script, args.script_args)
        except window.NoDisplay as exc:
            if script is None:
                raise OlgaError(f"cannot open the main window: {exc}") from None
            print(f"olga run: {exc}; running headless", file=sys.stderr)
    if script is None:
        raise OlgaError("no display to open the main window on: give a SCRIPT.tcl to run "
                        "headless (or run under xvfb-run)")
    return run_headless(script, character, args.script_args, fps=args.fps, limit=args.limit)


# ---------------------------------------------------------------------------- headless


class Headless:
    """A session and interpreter without Tk; :meth:`run` sources a script and animates."""

    def __init__(self, character: Path | None, fps: float | None = None, argv=()):
        from olga import commands
        from olga.anim.clock import ManualClock, RealClock
        from olga.session import Session

        self.clock = ManualClock(fps=fps) if fps else RealClock()
        self.session = Session(clock=self.clock)
        if character is not None:
            self.session.load(character)
        self.interp = commands.make_interp(self.session)
        self.set_argv(None, argv)

    def set_argv(self, script: Path | None, argv) -> None:
        from olga.tclbridge import quote

        words = " ".join(quote(str(a)) for a in argv)
        self.interp.eval(f"set ::argv [list {words}]; set ::argc {len(list(argv))}")
        if script is not None:
            self.interp.eval(f"set ::argv0 {quote(str(script))}")

    def source(self, script: Path) -> int | None:
        """Source the script; an exit status if it asked to stop (or failed), else None."""
        from olga.tclbridge import quote

        r = self.interp.evaluate(f"source {quote(str(script))}")
        if self.interp.exit_code is not None:
            return self.interp.exit_code
        if r.code == 1:
            sys.stderr.write(r.errorinfo.rstrip() + "\n")
            return 1
        return None

    def tcl_pending(self) -> bool:
        """Whether Tcl's own event queue has ``after`` events to wait for."""
        return bool(self.interp.tk.eval("after info"))

    def process_tcl_events(self) -> None:
        import _tkinter

        while self.interp.tk.dooneevent(_tkinter.ALL_EVENTS | _tkinter.DONT_WAIT):
            if self.interp.exit_code is not None:
                return

    def animate(self, limit: float = DEFAULT_LIMIT, on_frame=None) -> int:
        """Run the loop until nothing is scheduled (or ``exit``); returns the exit status."""
        from olga.anim.clock import ManualClock

        manual = isinstance(self.clock, ManualClock)
        start = self.session.now()
        while self.interp.exit_code is None:
            self.process_tcl_events()
            if self.interp.exit_code is not None:
                break
            self.session.tick()
            if on_frame is not None:
                on_frame(self.session)
            if not (self.session.busy() or self.tcl_pending()):
                break
            if self.session.now() - start > limit:
                sys.stderr.write(f"olga run: still busy after {limit:g} s of animation; stopping\n")
                return 3
            if manual and self.session.busy():
                self.clock.advance()
            else:
                time.sleep(1.0 / HEADLESS_RATE)
        if self.interp.exit_code is not None:
            return self.interp.exit_code
        return 1 if self.interp.background_errors else 0


def run_headless(script: Path, character: Path | None, argv=(), fps: float | None = None,
                 limit: float = DEFAULT_LIMIT) -> int:
    h = Headless(character, fps, argv)
    h.set_argv(script, argv)
    status = h.source(script)
    if status is not None:
        return status
    return h.animate(limit)
