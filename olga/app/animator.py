"""The animation loop of a window, without widgets (tested without a display).

The loop runs on Tk's event loop: each frame ticks the session against its clock, draws the
vertices and moves the sliders to the values shown; it schedules the next frame at the display
rate while something moves, sleeps until the next scheduled script when only those are pending,
and stops when nothing is left (it wakes up on the next change).  Idle life (``olga::idle``, on
by default in the window) is not scheduled work but moves: while it plays the loop keeps
drawing.  Times in seconds (``time.perf_counter``), figures in milliseconds.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from olga.anim.frameloop import PosePipeline

#: the display rate the loop aims at
FRAME_RATE = 60.0
#: frames over which the loop's per-stage figures are medians
STATS_FRAMES = 120


class Animator:
    """The animation loop, without widgets.

    ``schedule(ms, fn) -> token`` and ``unschedule(token)`` are Tk's ``after`` and
    ``after_cancel`` in the window (fakes in tests); ``draw(vertices, values)`` shows a frame.

    ``poses``: a :class:`~olga.anim.frameloop.PosePipeline` (the main window's).  Then each
    frame is posed for the time it will be shown (the frame's start plus the time from handing
    vertices to the view to their being on screen, as the view last reported it:
    ``shown_after_ms`` among the stages ``draw`` returns), ``draw(vertices, values, normals)``
    gets the normals too, and, pipelined, the next frame's values are taken before this frame
    is drawn and posed on the pipeline's thread while it is (``defer(fn)``, if given, is asked
    to call ``fn`` once the view has uploaded this frame's vertices, so that the two do not
    contend; it returns False if it cannot, and ``fn`` is called at once).  A pose made ahead
    is dropped when anything changed in the session meanwhile (``Session.changes``: a slider,
    a command, a live lip frame): that frame is posed at once, and the next is not posed
    ahead until a frame interval passes without a change, so live input is drawn as soon as
    in the serial loop.  Without ``poses``: ``session.tick()`` at the frame's start, as before.
    """

    def __init__(self, session, draw: Callable, schedule: Callable, unschedule: Callable,
                 rate: float = FRAME_RATE, keep_alive: Callable[[], bool] | None = None,
                 poses: PosePipeline | None = None,
                 defer: Callable[[Callable[[], None]], bool] | None = None):
        self.session = session
        self.poses = poses
        self.defer = defer
        #: something that moves without being scheduled work (idle life): keep drawing
        self.keep_alive = keep_alive or (lambda: False)
        self.draw = draw
        self.schedule = schedule
        self.unschedule = unschedule
        self.interval = 1.0 / rate
        self.token = None
        self.frames = 0
        self.frame_times: list[float] = []
        #: per frame: the start (s, perf_counter) and the stages (ms) of the frame
        self.starts: list[float] = []
        self.stages: list[dict] = []
        #: called when the loop goes idle (nothing moves any more)
        self.on_idle: Callable[[], object] | None = None
        self._due: float | None = None  # when the frame being drawn was due (perf_counter)
        #: seconds from a frame's start to its being on screen (what the view last reported)
        self.lead = 0.0
        self._changes_seen: int | None = None  # session.changes when the last frame ended
        session.change_listeners.append(self.wake)

    @property
    def running(self) -> bool:
        return self.token is not None

    def wake(self) -> None:
        """Something changed: draw a frame soon (if none is scheduled yet)."""
        if self.token is None:
            self.token = self.schedule(0, self.frame)

    def frame(self) -> None:
        self.token = None
        if self.poses is not None:
            self._posed_frame()
            return
        start = time.perf_counter()
        vertices = self.session.tick()
        ticked = time.perf_counter()
        stages = self.draw(vertices, self.session.values)
        self._record(start, {"tick_ms": 1000.0 * (ticked - start), **(stages or {})})
        self._next(start)

    def _record(self, start: float, stages: dict) -> None:
        self.frames += 1
        end = time.perf_counter()
        self.frame_times.append(end - start)
        self.starts.append(start)
        self.stages.append(stages)
        del self.frame_times[:-240]
        del self.starts[:-STATS_FRAMES - 1]
        del self.stages[:-STATS_FRAMES]

    def _next(self, start: float, ahead: Callable[[float], None] | None = None) -> None:
        """Schedule the next frame (or go idle); ``ahead(due)``: start posing it, for a
        frame due at ``due`` (perf_counter)."""
        t = self.session.time  # decide on the time drawn, not on after drawing
        nxt = self.session.next_event(t)
        if nxt is None:
            if not self.keep_alive():
                self.starts.append(float("nan"))  # no period across an idle gap
                self._due = None
                if self.on_idle is not None:
                    self.on_idle()
                return  # idle until the next change
            nxt = t
        # frames are due on a grid of the display interval, not an interval after the last one
        # ended (Tk's `after` counts whole ms and fires late: that alone held the loop at
        # 57 fps); a frame more than an interval late starts a new grid instead of a burst
        due = (self._due if self._due is not None else start) + self.interval
        if due < start:
            due = start + self.interval
        self._due = due
        moving = nxt <= t
        if ahead is not None and moving:
            ahead(max(due, time.perf_counter()))
        # at least 2 ms, so that Tk's event loop gets its turn between frames; with nothing
        # moving, not before the frame showing the next callback's work is due (frames are
        # posed ``lead`` ahead of the clock, so ``t`` itself may be ahead of it)
        wait = max(due - time.perf_counter(), 0.002)
        if not moving:
            wait = max(wait, nxt - self.lead - self.session.now())
        if self.token is not None:  # woken while drawing: one next frame, not two
            self.unschedule(self.token)  # (an orphan would also outlive stop())
        self.token = self.schedule(int(wait * 1000), self.frame)

    def _show_time(self, at: float) -> float:
        """The session time when a frame starting at ``at`` (perf_counter) will be shown."""
        return self.session.clock.time_at(at + self.lead)

    def _posed_frame(self) -> None:
        """A frame with :attr:`poses`: see the class docstring."""
        poses, session = self.poses, self.session
        assert poses is not None
        start = time.perf_counter()
        quiet = self._changes_seen == session.changes  # nothing changed since the last frame
        posed = poses.take((id(session.character), session.changes)) if quiet else None
        if posed is None and poses.in_flight:
            poses.take(None)  # a pose made for another state: dropped
        if posed is None:
            values = session.advance(max(self._show_time(start), session.time))
            if values is None:  # no character on stage
                stages = self.draw(None, {}, None)
                self._record(start, dict(stages or {}))
                self._changes_seen = session.changes
                self._next(start)
                return
            posed = poses.now(session.character, values, session.time)
        session.remember(posed.values, posed.vertices)
        posed_at = time.perf_counter()
        stages = dict(self.draw(posed.vertices, posed.values, posed.normals) or {})
        shown = stages.get("shown_after_ms")
        if isinstance(shown, (int, float)) and 0 < shown < 1000.0:
            # smoothed: one slow frame does not throw the next poses off by its whole delay
            lead = (posed_at - start) + shown / 1000.0
            self.lead = lead if self.lead == 0.0 else 0.8 * self.lead + 0.2 * lead
        stages.update(tick_ms=1000.0 * (posed_at - start), deform_ms=posed.deform_ms,
                      normals_ms=posed.normals_ms, pose_wait_ms=posed.wait_ms,
                      ahead=1.0 if posed.ahead else 0.0, lead_ms=1000.0 * self.lead)
        self._record(start, stages)

        def ahead(due: float) -> None:
            if not (quiet and poses.pipelined) or session.character is None:
                return  # posed at once next time: changes are coming in
            values = session.advance(max(self._show_time(due), session.time))
            if values is None:
                return
            character, token = session.character, (id(session.character), session.changes)

            def start_pose() -> None:
                poses.ahead(character, values, session.time, token)

            if self.defer is None or not self.defer(start_pose):
                start_pose()

        self._next(start, ahead)
        self._changes_seen = session.changes

    def frame_now(self) -> None:
        """A frame at once, in place of the one scheduled (a change that must reach the
        screen soon: a live lip frame posed while the view waits to draw older vertices)."""
        if self.token is not None:
            self.unschedule(self.token)
            self.token = None
        self.frame()

    def stop(self) -> None:
        if self.token is not None:
            self.unschedule(self.token)
            self.token = None

    def mean_frame_ms(self) -> float:
        return 1000.0 * sum(self.frame_times) / max(1, len(self.frame_times))

    def stats(self) -> dict:
        """Medians over the last frames (up to :data:`STATS_FRAMES`): ``fps`` and ``period_ms``
        (start to start of consecutive frames while moving), and each stage in ms as the
        ``draw`` callback reported it (``tick_ms`` = mixer + deformation)."""
        import numpy as np

        out: dict = {"frames": len(self.stages)}
        periods = np.diff(np.asarray(self.starts, dtype=float))
        periods = periods[np.isfinite(periods)]
        if len(periods):
            period = float(np.median(periods)) * 1000.0
            out["period_ms"] = round(period, 2)
            out["fps"] = round(1000.0 / period, 1) if period > 0 else 0.0
        keys = dict.fromkeys(k for st in self.stages for k, v in st.items()
                             if isinstance(v, (int, float)))
        for key in keys:
            values = [st[key] for st in self.stages if isinstance(st.get(key), (int, float))]
            out[key] = round(float(np.median(values)), 3)
        texts = [v for st in self.stages[-1:] for v in st.values() if isinstance(v, str)]
        if texts:
            out["path"] = texts[0]
        return out
