"""Clocks of the animation: where "now" comes from.

Time is in seconds (float).  A clock's ``now()`` starts near 0 when the clock is made and never
goes backwards.  The window and ``olga run`` use :class:`RealClock`; offline rendering (images,
video) uses :class:`ManualClock`, where frame ``k`` at ``fps`` frames per second is at
``t = k / fps`` whatever the time the frame takes to draw.  The speech engineer adds an audio
clock (the play-back position of the sound card) with the same interface.

Every clock also says what it will read at a moment ahead: ``time_at(perf)``, ``perf`` a
``time.perf_counter()`` value (now or later), so the window can pose a frame for the time it
will be shown at (``olga.app.animator.Animator``) whatever the clock's speed or pause.
"""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    """``now() -> float`` seconds, and ``time_at(perf) -> float``: the time it will read when
    ``time.perf_counter()`` reaches ``perf`` (no earlier than ``now()``)."""

    def now(self) -> float: ...

    def time_at(self, perf: float) -> float: ...


class RealClock:
    """Wall-clock seconds since the clock was made (``time.monotonic``).

    ``speed`` scales time (2.0 plays twice as fast); ``pause()``/``resume()`` freeze it.
    """

    def __init__(self, speed: float = 1.0):
        self.speed = float(speed)
        self._origin = time.monotonic()
        self._offset = 0.0
        self._paused_at: float | None = None

    def now(self) -> float:
        if self._paused_at is not None:
            return self._paused_at
        return self._offset + (time.monotonic() - self._origin) * self.speed

    def time_at(self, perf: float) -> float:
        """The time at ``perf`` (``time.perf_counter()``): frozen while paused, else on at
        ``speed``."""
        if self._paused_at is not None:
            return self._paused_at
        return self.now() + max(0.0, perf - time.perf_counter()) * self.speed

    def pause(self) -> None:
        if self._paused_at is None:
            self._paused_at = self.now()

    def resume(self) -> None:
        if self._paused_at is not None:
            self._offset = self._paused_at
            self._origin = time.monotonic()
            self._paused_at = None

    @property
    def paused(self) -> bool:
        return self._paused_at is not None


class ManualClock:
    """A clock that moves only when told: ``set(t)``, ``advance(dt)`` or ``frame(k)``."""

    def __init__(self, t: float = 0.0, fps: float = 30.0):
        if fps <= 0:
            raise ValueError(f"fps must be positive, got {fps}")
        self.t = float(t)
        self.fps = float(fps)

    def now(self) -> float:
        return self.t

    def time_at(self, perf: float) -> float:
        """The time until it is moved: ``now()`` (wall time does not move it)."""
        return self.t

    def set(self, t: float) -> float:
        if t < self.t:
            raise ValueError(f"a clock does not go backwards: {t} < {self.t}")
        self.t = float(t)
        return self.t

    def advance(self, dt: float | None = None) -> float:
        """Move on by ``dt`` seconds, or by one frame (``1 / fps``)."""
        return self.set(self.t + (1.0 / self.fps if dt is None else float(dt)))

    def frame(self, k: int) -> float:
        """Jump to frame ``k``: ``t = k / fps`` exactly (no accumulated rounding)."""
        return self.set(k / self.fps)
