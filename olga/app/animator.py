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

#: the display rate the loop aims at
FRAME_RATE = 60.0
#: frames over which the loop's per-stage figures are medians
STATS_FRAMES = 120


class Animator:
    """The animation loop, without widgets.

    ``schedule(ms, fn) -> token`` and ``unschedule(token)`` are Tk's ``after`` and
    ``after_cancel`` in the window (fakes in tests); ``draw(vertices, values)`` shows a frame.
    """

    def __init__(self, session, draw: Callable, schedule: Callable, unschedule: Callable,
                 rate: float = FRAME_RATE, keep_alive: Callable[[], bool] | None = None):
        self.session = session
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
        start = time.perf_counter()
        vertices = self.session.tick()
        ticked = time.perf_counter()
        stages = self.draw(vertices, self.session.values)
        self.frames += 1
        end = time.perf_counter()
        self.frame_times.append(end - start)
        self.starts.append(start)
        self.stages.append({"tick_ms": 1000.0 * (ticked - start), **(stages or {})})
        del self.frame_times[:-240]
        del self.starts[:-STATS_FRAMES - 1]
        del self.stages[:-STATS_FRAMES]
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
        # at least 2 ms, so that Tk's event loop gets its turn between frames
        wait = max(due - time.perf_counter(), nxt - self.session.now(), 0.002)
        if self.token is not None:  # woken while drawing: one next frame, not two
            self.unschedule(self.token)  # (an orphan would also outlive stop())
        self.token = self.schedule(int(wait * 1000), self.frame)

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
