"""Audio clips placed on a session's time line, mixed into one mono track when a video or an
animation file is written (``session.soundtrack``; see docs/video.md, "Sound in scripts").

Units: seconds on the session clock, samples at ``sample_rate`` Hz; float samples in [-1, 1].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from olga.errors import OlgaError


@dataclass
class Soundtrack:
    """Mono audio clips placed on the session's time line; mixed into one track on export.

    ``add(samples, sample_rate, start)`` puts a clip (``(k,) int16`` or float in [-1, 1]) at
    ``start`` seconds; clips at other sample rates than the first are an error (resampling is
    not this module's job).
    """

    sample_rate: int | None = None
    clips: list[tuple[float, np.ndarray]] = field(default_factory=list)

    def add(self, samples, sample_rate: int, start: float = 0.0) -> None:
        sample_rate = int(sample_rate)
        if self.sample_rate is None:
            self.sample_rate = sample_rate
        elif sample_rate != self.sample_rate:
            raise OlgaError(f"soundtrack at {self.sample_rate} Hz cannot take a clip at "
                            f"{sample_rate} Hz")
        if not (math.isfinite(start) and start >= 0):
            raise OlgaError(f"a clip must start at a time >= 0 s, got {start!r}")
        x = np.asarray(samples)
        x = x.astype(np.float32) / 32768.0 if x.dtype == np.int16 else x.astype(np.float32)
        if x.ndim != 1:
            raise OlgaError(f"a soundtrack clip must be mono (k,) samples, got shape {x.shape}")
        self.clips.append((float(start), x))

    def add_utterance(self, utterance, start: float = 0.0) -> None:
        self.add(utterance.samples, utterance.sample_rate, start)

    @property
    def end(self) -> float:
        """When the last clip ends (0 for no clips), seconds."""
        if not self.clips or not self.sample_rate:
            return 0.0
        return max(s + len(x) / self.sample_rate for s, x in self.clips)

    def mix(self, duration: float) -> np.ndarray:
        """``(round(duration * sample_rate),) float32``: every clip at its place (summed,
        clipped to [-1, 1]), silence elsewhere."""
        sr = self.sample_rate or 22050
        n = int(round(duration * sr))
        out = np.zeros(n, np.float32)
        for start, x in self.clips:
            i0 = int(round(start * sr))
            if i0 >= n:
                continue
            k = min(len(x), n - i0)
            out[i0:i0 + k] += x[:k]
        return np.clip(out, -1.0, 1.0)
