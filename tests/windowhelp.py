"""Shared helpers for the tests that open Olga's main window (Tk under Xvfb)."""

from __future__ import annotations

import time


def pump(root, seconds: float = 0.05) -> None:
    """Run Tk's event loop for ``seconds`` (one event at a time: ``update`` would not return
    while the animation loop always has a frame due)."""
    import _tkinter

    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if not root.tk.dooneevent(_tkinter.ALL_EVENTS | _tkinter.DONT_WAIT):
            time.sleep(0.002)


def open_main_window(size: tuple[int, int] | None = None, view: str | None = None,
                     first_frame_within: float = 15.0, settle: float = 0.3):
    """The main window as ``olga`` opens it (:func:`olga.app.window.run`: the default
    character, a real clock, ``interp.context.view`` the window), idle life off (still pictures:
    idle life is tested on its own), at the screen's top left.  Returns once the 3D view has
    drawn its first frame (or ``first_frame_within`` seconds passed; a view that is no GL
    widget draws no frames) and then ``settle`` seconds of Tk events have run.  ``size`` and
    ``view`` go to :class:`~olga.app.window.MainWindow` (its defaults when None); the caller
    quits it."""
    from olga import paths, toolkit
    from olga.anim.clock import RealClock
    from olga.app.window import MainWindow, open_root
    from olga.session import Session

    root = open_root()
    session = Session(clock=RealClock())
    session.load(paths.default_character())
    interp = toolkit.make_interp(session, root=root)
    options: dict = {}
    if size is not None:
        options["size"] = size
    if view is not None:
        options["view"] = view
    window = MainWindow(root, session, interp, **options)
    interp.context.view = window
    if "olga::idle" in interp.table:
        interp.eval("olga::idle off")
    root.geometry("+0+0")
    deadline = time.monotonic() + first_frame_within
    while time.monotonic() < deadline:
        pump(root, 0.05)
        gl_view = getattr(window.view, "view", None)
        if gl_view is None or getattr(gl_view, "frames_drawn", 0) > 0:
            break
    pump(root, settle)
    return window
