"""What is on stage: one character, its parameter values over time, a clock, scheduled work.

A :class:`Session` ties together the character (``olga.character.Character``), the
:class:`~olga.anim.mixer.Mixer` that gives every parameter's value at a time, a clock
(``olga.anim.clock``) and callbacks scheduled on that clock (``olga::at``).  It holds no GL and
no Tk: the window, ``olga run`` and the video exporter all drive it the same way::

    while session.busy():
        vertices = session.tick()        # or session.tick(k / fps) with a ManualClock
        ...draw vertices...

``tick(t)`` fires the callbacks due by ``t`` (in time order; while one runs, ``now()`` is its
due time, so what it starts begins exactly on time), evaluates the mixer at ``t``, deforms the
character (only when a value changed) and returns the vertices ``(n, 3) float32``.

Other subsystems add to it: speech adds track layers (``session.mixer.add_tracks``) and
callbacks (``session.at``); gestures add trajectories.  Listeners
(``change_listeners``, ``character_listeners``: plain callables) let a window know when to redraw
or rebuild.

Services.  What other subsystems keep per session lives in typed slots here, each made on first
use by its owner (the session imports none of them):

============== ==================================================== ==============================
slot           what                                                 made by
============== ==================================================== ==============================
``speaker``    the speech runtime (``olga.speech.speaker.Speaker``) ``Speaker.of(session)``
``soundtrack`` audio clips on the time line, offline (``olga.video``) the exporters, ``olga render``
``timeline``   the last utterance's timeline (``TimelineModel``)    ``olga.speech.timeline.model``
``idle``       idle life (``olga.anim.idle.IdleController``)        ``olga.anim.idle.attach``
``targets``    named points of the scene, mm (``olga::target``)     (an empty dict)
============== ==================================================== ==============================

They stay when another character is loaded (the speaker, idle life and targets go on with the
new character).
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from olga.anim.clock import Clock, RealClock
from olga.anim.mixer import SET, Mixer
from olga.errors import OlgaError, ParameterError

if TYPE_CHECKING:  # the services' types (not imported at run time: they sit above the session)
    from olga.anim.idle import IdleController
    from olga.speech.speaker import Speaker
    from olga.speech.timeline import TimelineModel
    from olga.video.soundtrack import Soundtrack


class Session:
    """The character on stage plus everything that moves it.  See the module docstring."""

    def __init__(self, character=None, clock: Clock | None = None, path: str | Path | None = None):
        self.clock: Clock = clock if clock is not None else RealClock()
        self.character = None
        self.path: Path | None = None
        self.mixer: Mixer | None = None
        self.camera = None
        self._values: dict[str, float] = {}
        self._vertices: np.ndarray | None = None
        self._evaluated: dict[str, float] | None = None
        self._queue: list[tuple[float, int, Callable[[], object]]] = []
        self._cancelled: set[int] = set()
        self._ids = itertools.count(1)
        self._firing_at: float | None = None
        self.time = 0.0
        self.dirty = True
        #: how many times :meth:`changed` was called: a pose made ahead for a frame is still
        #: the one wanted while this has not moved (``olga.app.animator``)
        self.changes = 0
        self.change_listeners: list[Callable[[], object]] = []
        self.character_listeners: list[Callable[[], object]] = []
        self.error_handler: Callable[[BaseException], object] | None = None
        # services (see the module docstring)
        self.speaker: Speaker | None = None
        self.soundtrack: Soundtrack | None = None
        self.timeline: TimelineModel | None = None
        self.idle: IdleController | None = None
        self.targets: dict[str, tuple[float, float, float]] = {}
        if character is not None:
            self.set_character(character, path)

    # ------------------------------------------------------------------ the character

    def load(self, path: str | Path):
        """Load a character file and put it on stage (replacing the one there)."""
        from olga import charfile

        character = charfile.load(path)
        self.set_character(character, Path(path))
        return character

    def set_character(self, character, path: str | Path | None = None) -> None:
        self.character = character
        self.path = Path(path) if path is not None else None
        self.mixer = Mixer(character)
        self._values = self.mixer.values(self.now())
        self._vertices = None
        self._evaluated = None
        self.camera = None
        self.dirty = True
        for listener in list(self.character_listeners):
            listener()
        self.changed()

    def update_character(self, character) -> None:
        """Put an edited version of the character on stage (the same mesh, its parameters
        changed: the deformation editor).  Unlike :meth:`set_character` nothing stops: held
        values (clamped to the new ranges), layers and channels of the parameters that still
        exist are kept; the camera and the scheduled callbacks stay."""
        self.character = character
        if self.mixer is None:
            self.mixer = Mixer(character)
        else:
            self.mixer.rebind(character)
        self._values = self.mixer.values(self.now())
        self._vertices = None
        self._evaluated = None
        self.changed()

    def require_character(self):
        if self.character is None:
            raise OlgaError("no character on stage: load one with olga::character load FILE")
        return self.character

    def require_mixer(self) -> Mixer:
        """The mixer of the character on stage; an error if there is none."""
        self.require_character()
        if self.mixer is None:  # made with the character: never, unless set by hand
            raise OlgaError("the character on stage has no mixer")
        return self.mixer

    # ------------------------------------------------------------------ time

    def now(self) -> float:
        """The animation time: the clock, or the due time of the callback being fired."""
        return self._firing_at if self._firing_at is not None else self.clock.now()

    def changed(self) -> None:
        """Something changed that needs a redraw: tell the listeners (the window's loop)."""
        self.dirty = True
        self.changes += 1
        for listener in list(self.change_listeners):
            listener()

    # ------------------------------------------------------------------ values

    @property
    def values(self) -> dict[str, float]:
        """The parameter values of the last tick (or of now, after a change)."""
        return dict(self._values)

    def value(self, name: str) -> float:
        """The value a parameter shows now."""
        return self.require_mixer().value(name, self.now())

    def set_value(self, name: str, value: float) -> float:
        """Set a parameter at once (its held value; its trajectories are dropped)."""
        v = self.require_mixer().set_base(name, value)
        self._refresh()
        return v

    def pose(self, values: Mapping[str, float]) -> None:
        """Set several parameters at once; all are checked before any is set."""
        mixer = self.require_mixer()
        checked = {name: mixer.param(name).check_value(v) for name, v in values.items()}
        for name, v in checked.items():
            mixer.set_base(name, v)
        self._refresh()

    def traj(self, name: str, keys, *, interp: str = "linear", mode: str = SET,
             layer: str = "gesture", priority: float | None = None):
        """Start a trajectory now (see ``Mixer.trajectory``); returns its channel."""
        ch = self.require_mixer().trajectory(name, keys, self.now(), interp=interp, mode=mode,
                                   layer=layer, priority=priority)
        self.changed()
        return ch

    def cancel(self, name: str, layer: str | None = None) -> int:
        n = self.require_mixer().cancel(name, self.now(), layer)
        self._refresh()
        return n

    def _refresh(self) -> None:
        self._values = self.require_mixer().values(self.now())
        self.changed()

    # ------------------------------------------------------------------ scheduling

    def at(self, delay: float, callback: Callable[[], object]) -> int:
        """Call ``callback()`` ``delay`` seconds from now on the animation clock.  Returns an id
        for :meth:`cancel_at`."""
        delay = float(delay)
        if not math.isfinite(delay) or delay < 0:
            raise OlgaError(f"a delay must be a finite number of seconds >= 0, got {delay!r}")
        ident = next(self._ids)
        heapq.heappush(self._queue, (self.now() + delay, ident, callback))
        self.changed()
        return ident

    def cancel_at(self, ident: int) -> bool:
        pending = any(i == ident for _, i, _ in self._queue)
        if pending:
            self._cancelled.add(ident)
        return pending

    def pending(self) -> list[tuple[float, int]]:
        """``(due time, id)`` of the callbacks still to fire."""
        return sorted((t, i) for t, i, _ in self._queue if i not in self._cancelled)

    def _fire_due(self, t: float) -> None:
        # callbacks scheduled while firing wait for the next tick, even with a delay of 0, so
        # a script that reschedules itself (``proc loop {} {olga::at 0 loop}``) cannot hang
        limit = next(self._ids)
        later = []
        while self._queue and self._queue[0][0] <= t:
            due, ident, callback = heapq.heappop(self._queue)
            if ident in self._cancelled:
                self._cancelled.discard(ident)
                continue
            if ident > limit:
                later.append((due, ident, callback))
                continue
            self._firing_at = due
            try:
                callback()
            except Exception as exc:  # reported, never swallowed silently
                if self.error_handler is None:
                    raise
                self.error_handler(exc)
            finally:
                self._firing_at = None
        for item in later:
            heapq.heappush(self._queue, item)

    # ------------------------------------------------------------------ the frame

    def busy(self, t: float | None = None) -> bool:
        """Whether scheduled work remains: moving channels or callbacks still to fire."""
        t = self.now() if t is None else t
        if any(i not in self._cancelled for _, i, _ in self._queue):
            return True
        return self.mixer is not None and self.mixer.busy(t)

    def next_event(self, t: float | None = None) -> float | None:
        """When something next needs a frame: ``t`` while channels move, else the due time of
        the next callback, else None (idle)."""
        t = self.now() if t is None else t
        if self.mixer is not None and self.mixer.busy(t):
            return t
        due = [d for d, i, _ in self._queue if i not in self._cancelled]
        return min(due) if due else None

    def advance(self, t: float | None = None) -> dict[str, float] | None:
        """Advance to ``t`` (default: the clock): fire due callbacks and evaluate the mixer;
        the parameter values at ``t`` (None with no character on stage).  :meth:`tick` also
        deforms; a loop that deforms elsewhere (``olga.anim.frameloop``) calls this and hands
        the vertices back with :meth:`remember`."""
        t = self.clock.now() if t is None else float(t)
        self._fire_due(t)
        self.time = t
        self.dirty = False
        if self.character is None:
            return None
        self._values = self.mixer.values(t)
        return dict(self._values)

    def remember(self, values: Mapping[str, float], vertices: np.ndarray) -> None:
        """``vertices`` are the character deformed by ``values`` (made elsewhere): what
        :attr:`vertices` returns, and what :meth:`tick` reuses while the values stay."""
        self._vertices = vertices
        self._evaluated = dict(values)

    def tick(self, t: float | None = None) -> np.ndarray | None:
        """Advance to ``t`` (default: the clock): fire due callbacks, evaluate the mixer, deform.

        Returns the deformed vertices ``(n, 3) float32`` (None with no character on stage).
        """
        values = self.advance(t)
        character = self.character  # (a callback fired by advance may have loaded another)
        if values is None or character is None:
            return None
        if self._vertices is None or self._values != self._evaluated:
            try:
                self._vertices = character.evaluate(self._values)
            except ParameterError as exc:  # a bug in the mixer if it happens: say where
                raise OlgaError(f"at t = {self.time:.3f} s: {exc}") from exc
            self._evaluated = dict(self._values)
        return self._vertices

    @property
    def vertices(self) -> np.ndarray | None:
        """The vertices of the last tick (deforming now if there was none)."""
        if self._vertices is None and self.character is not None:
            return self.tick(self.now())
        return self._vertices
