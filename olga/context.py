"""What a Tcl command acts on: the :class:`Context` given to every row's function.

``olga.tclbridge`` calls each row as ``func(ctx, **arguments)``; ``ctx`` is a :class:`Context`
made by the composition root (``olga.toolkit.make_interp``) or a subclass (the editor's
``EditContext``).  It holds no state of its own beyond what it points at: the per-session
services (speaker, timeline, idle life, named targets) live on the session
(``olga.session.Session``), so two interpreters on one session see the same speech.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from olga.errors import OlgaError

if TYPE_CHECKING:
    from olga.session import Session
    from olga.tclbridge import Interp


class Context:
    """What a command acts on.  ``view``: the window's view (None headless); the window gives
    ``render_image``, ``show_timeline``, ``frame_stats`` that some commands use if present."""

    def __init__(self, session: Session | None, interp: Interp | None = None, view: Any = None):
        self.session = session
        self.interp = interp
        self.view = view

    def require(self):
        """The character on stage; an error if there is none."""
        return self.require_session().require_character()

    def require_session(self) -> Session:
        """The session; an error in an interpreter made only to document the commands."""
        if self.session is None:
            raise OlgaError("no session: this interpreter only documents the commands")
        return self.session

    @property
    def character(self):
        return self.require()

    def camera(self):
        """The session's camera, made from the "face" preset on first use."""
        self.require()
        session = self.require_session()
        if session.camera is None:
            from olga.render.camera import Camera

            session.camera = Camera.preset("face", session.character, session.vertices)
        return session.camera

    def run_script(self, script: str) -> None:
        """Evaluate ``script`` at global level now; an error is reported on stderr with its
        ``errorInfo`` (as Tcl's ``bgerror`` would), not raised into the animation loop."""
        interp = self.interp
        if interp is None:
            raise OlgaError("this context has no interpreter to run a script in")
        r = interp.evaluate(script)
        if r.code == 1 and interp.exit_code is None:
            interp.background_error(r.errorinfo, "error in scheduled script")
