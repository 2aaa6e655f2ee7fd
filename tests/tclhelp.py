"""Shared helpers for tests that drive the toolkit's Tcl commands headless."""

from __future__ import annotations

from olga import toolkit
from olga.anim.clock import ManualClock
from olga.session import Session


def headless_interp(character, fps: int = 100, path=None, soundtrack: bool = False):
    """A fresh session on ``character`` with a manual clock and its interpreter; what scripts
    ``puts`` collects in ``interp.out``; the session is ``interp.session``."""
    s = Session(character, clock=ManualClock(fps=fps), path=path)
    if soundtrack:
        from olga.video import Soundtrack

        s.soundtrack = Soundtrack()
    interp = toolkit.make_interp(s)
    out: list[str] = []
    interp.write = lambda chan, text: out.append(text)
    interp.out, interp.session = out, s
    return interp


def run_frames(interp, seconds: float, each=None) -> list:
    """Advance the manual clock frame by frame for ``seconds``, ticking the session; with
    ``each(session)``, return its value at every frame."""
    s = interp.session
    seen = []
    for _ in range(int(round(seconds * s.clock.fps))):
        s.clock.advance()
        s.tick()
        if each is not None:
            seen.append(each(s))
    return seen


def pump_until(pump, root, condition, timeout: float = 30.0, step: float = 0.05) -> bool:
    """Run ``pump(root, step)`` until ``condition()`` holds or ``timeout`` seconds pass; return
    whether it held.  GUI tests wait for what they check instead of for a fixed time, so a
    loaded machine (software GL shares the CPUs with everything else) makes them slower, never
    wrong.  Speed itself is measured by the benchmarks, not by tests."""
    import time

    end = time.monotonic() + timeout
    while True:
        if condition():
            return True
        if time.monotonic() >= end:
            return bool(condition())
        pump(root, step)
