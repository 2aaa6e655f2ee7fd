"""Tcl scripts filmed headless: ``olga render SCRIPT.tcl -o out.mp4`` and the animation
exporters' script runs.

:func:`script_session` sources a script on a manual clock at 0 (``olga.headless.Headless``)
with a soundtrack on the session; :func:`render_script` films it with ``render_session``,
pumping Tcl's event queue before each frame.  Seconds, frames per second.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from olga.errors import OlgaError
from olga.video.frames import DEFAULT_FPS, DEFAULT_LIMIT, check_fps
from olga.video.render import DEFAULT_SIZE, VideoInfo, check_output, check_size, render_session
from olga.video.soundtrack import Soundtrack


def render_script(script, path, *, character=None, fps: float = DEFAULT_FPS,
                  width: int = DEFAULT_SIZE[0], height: int = DEFAULT_SIZE[1],
                  duration: float | None = None, argv=(), progress: bool | None = None,
                  limit: float = DEFAULT_LIMIT) -> VideoInfo | int:
    """Run a Tcl script headless on a manual clock and film it into an MP4 at ``path``.

    The script is sourced at ``t = 0``; then frame ``k`` is ``session.tick(k / fps)`` (Tcl's
    event queue is pumped before each frame) until the session is idle and its soundtrack has
    ended (or for ``duration`` seconds).  Speech said by the script is heard in the video when
    the speech commands put their audio on ``session.soundtrack`` (a :class:`Soundtrack`; see
    docs/video.md).  Returns a :class:`VideoInfo`, or the exit status (an int) when the script
    failed or called ``exit`` (nothing is written then).
    """
    path = check_output(path)
    fps = check_fps(fps)
    check_size(width, height)
    run = script_session(script, character=character, fps=fps, argv=argv)
    if isinstance(run, int):
        return run
    try:
        return render_session(run.session, path, soundtrack=run.session.soundtrack,
                              duration=duration, fps=fps, width=width, height=height,
                              progress=progress, limit=limit, before_frame=run.before_frame)
    except ScriptExit as stop:
        return stop.code


@dataclass
class ScriptRun:
    """A Tcl script sourced headless at ``t = 0`` (:func:`script_session`): its ``session``
    (on a ManualClock, with a ``soundtrack``) and the ``before_frame(session, k)`` that pumps
    Tcl's event queue before each frame and raises :class:`ScriptExit` when the script called
    ``exit``."""

    session: Any
    before_frame: Any
    headless: Any


def script_session(script, *, character=None, fps: float = DEFAULT_FPS, argv=(),
                   soundtrack: Soundtrack | None = None) -> ScriptRun | int:
    """Source ``script`` (a path, or None for none) headless on a manual clock at 0, with
    ``soundtrack`` (default: a new :class:`Soundtrack`) as ``session.soundtrack``.  Returns a
    :class:`ScriptRun` to drive with :class:`SessionFrames`, or the exit status (an int) when
    the script failed or called ``exit`` while being sourced."""
    from olga.render import offscreen

    offscreen.prepare_platform()
    from olga.headless import Headless, character_path

    fps = check_fps(fps)
    script = Path(script) if script is not None else None
    if script is not None and not script.is_file():
        raise OlgaError(f"{script}: no such script")
    h = Headless(character_path(str(character) if character is not None else None), fps=fps,
                 argv=argv)
    h.session.soundtrack = soundtrack if soundtrack is not None else Soundtrack()
    if script is not None:
        h.set_argv(script, argv)
        status = h.source(script)
        if status is not None:
            return status

    def pump(session, k):
        h.process_tcl_events()
        if h.interp.exit_code is not None:
            raise ScriptExit(h.interp.exit_code)

    return ScriptRun(h.session, pump, h)


class ScriptExit(Exception):
    """The script called ``exit`` while its frames were being taken: ``code`` is the status."""

    def __init__(self, code: int):
        super().__init__(code)
        self.code = int(code)
