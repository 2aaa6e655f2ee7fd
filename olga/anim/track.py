"""A sampled parameter curve.

Conventions: ``times (k,) float64`` in seconds, strictly increasing; ``values (k,) float64`` in
the parameter's unit (degrees or percent).  Before the first sample the curve holds its first
value, after the last sample its last value.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Track:
    times: np.ndarray
    values: np.ndarray

    def __post_init__(self):
        times = np.asarray(self.times, dtype=np.float64)
        values = np.asarray(self.values, dtype=np.float64)
        if times.ndim != 1 or times.shape != values.shape or times.size == 0:
            raise ValueError(
                f"a track needs equal-length 1-d times and values, got {times.shape} and {values.shape}"
            )
        if times.size > 1 and not np.all(np.diff(times) > 0):
            raise ValueError("track times must be strictly increasing")
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(values))):
            raise ValueError("track times and values must be finite")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)

    @property
    def start(self) -> float:
        return float(self.times[0])

    @property
    def end(self) -> float:
        return float(self.times[-1])

    def at(self, t):
        """Linear interpolation at time(s) ``t`` (scalar or array)."""
        out = np.interp(t, self.times, self.values)
        return float(out) if np.ndim(out) == 0 else out

    def shifted(self, dt: float) -> Track:
        return Track(self.times + dt, self.values)
