"""A session and a Tcl interpreter without Tk: what ``olga run --headless``, ``olga render``
and the video exporter drive.

:class:`Headless` makes a :class:`~olga.session.Session` (on a real clock, or a manual one
stepping ``1 / fps``) and the toolkit's interpreter on it (``olga.toolkit.make_interp``);
:meth:`Headless.source` runs a script, :meth:`Headless.animate` runs the loop until nothing is
scheduled.  ``exit ?code?`` ends it with that status; errors print Tcl's ``errorInfo``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from olga.errors import OlgaError

#: frames per second of the headless loop in real time
HEADLESS_RATE = 60.0
#: animation seconds after which a headless run stops waiting (a script that never ends)
DEFAULT_LIMIT = 3600.0


def character_path(name: str | None) -> Path:
    from olga import paths

    path = Path(name).expanduser() if name else paths.default_character()
    if not path.exists():
        raise OlgaError(f"{path}: no such character file")
    return path


class Headless:
    """A session and interpreter without Tk; :meth:`run` sources a script and animates."""

    def __init__(self, character: Path | None, fps: float | None = None, argv=()):
        from olga import toolkit
        from olga.anim.clock import ManualClock, RealClock
        from olga.session import Session

        self.clock = ManualClock(fps=fps) if fps else RealClock()
        self.session = Session(clock=self.clock)
        if character is not None:
            self.session.load(character)
        self.interp = toolkit.make_interp(self.session)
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
            if isinstance(self.clock, ManualClock) and self.session.busy():
                self.clock.advance()
            else:
                time.sleep(1.0 / HEADLESS_RATE)
        if self.interp.exit_code is not None:
            return self.interp.exit_code
        return 1 if self.interp.background_errors else 0
