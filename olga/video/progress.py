"""A one-line progress bar on stderr for long exports."""

from __future__ import annotations

import sys
import time

#: exports with at least this many frames show a progress bar on a TTY
PROGRESS_MIN_FRAMES = 90


class Progress:
    """A one-line progress bar on stderr: ``[#####-----]  48%  130/270 frames  95 fps  1.5 s``."""

    def __init__(self, total: int, label: str = "rendering", stream=None, width: int = 30,
                 unit: str = "frames"):
        self.total, self.label, self.width, self.unit = max(int(total), 1), label, width, unit
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()
        self._last = -1.0

    def update(self, done: int, force: bool = False) -> None:
        now = time.perf_counter()
        if not force and now - self._last < 0.1 and done < self.total:
            return
        self._last = now
        frac = done / self.total
        elapsed = now - self.t0
        rate = done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - done) / rate if rate > 0 else 0.0
        bar = "#" * int(round(frac * self.width))
        self.stream.write(f"\r{self.label} [{bar:<{self.width}}] {frac:4.0%} "
                          f"{done}/{self.total} {self.unit}  {rate:5.0f}/s  ETA {eta:4.1f} s ")
        self.stream.flush()

    def close(self) -> None:
        self.update(self.total, force=True)
        self.stream.write("\n")
        self.stream.flush()


def want_progress(progress, frames: int) -> bool:
    """``progress`` if given, else whether ``frames`` is many and stderr a terminal."""
    if progress is not None:
        return bool(progress)
    return frames >= PROGRESS_MIN_FRAMES and sys.stderr.isatty()
