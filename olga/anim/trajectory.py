"""Time-value trajectories: the paper's "list of time-value pairs, evaluated immediately".

A trajectory is a few keys ``times (k,) float64`` (seconds, relative to the moment it starts,
strictly increasing, the first >= 0) and ``values (k,) float64`` (in the parameter's unit), with
one of three interpolations:

``linear``
    straight lines between keys.
``smooth``
    a monotone cubic (Fritsch-Carlson): passes through every key, continuous velocity, never
    overshoots between two keys (so a curve between in-range keys stays in range), zero velocity
    at the first and last key (eases in and out).
``step``
    holds each key's value until the next key.

Before the first key a trajectory holds the first value, after the last key the last value.

**Taking over without a jump.**  :func:`takeover` turns the keys a user typed into the curve
that is played: if the first key is later than 0 the curve starts at the parameter's current
value at 0 and moves to the first key; if the first key is at 0 (and the interpolation is not
``step``, which asks for a jump) the curve blends from the current value into the keys over
``TAKEOVER`` seconds.
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence

import numpy as np

from olga.errors import OlgaError
from olga.maths import smoothstep

INTERPOLATIONS = ("linear", "smooth", "step")
#: seconds over which a trajectory whose first key is at 0 blends in from the current value
TAKEOVER = 0.1


class TrajectoryError(OlgaError, ValueError):
    """Keys that do not make a trajectory."""


def parse_keys(keys: Sequence[float] | Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """``[t0, v0, t1, v1, ...]`` -> ``times (k,), values (k,)``, checked."""
    flat: list[float | str] = list(keys)
    if not flat:
        raise TrajectoryError("a trajectory needs at least one time-value pair, got none")
    if len(flat) % 2:
        raise TrajectoryError(
            f"a trajectory is a list of time-value pairs, got an odd number of items ({len(flat)})"
        )
    try:
        arr = np.array([float(x) for x in flat], dtype=np.float64).reshape(-1, 2)
    except ValueError as exc:
        raise TrajectoryError(f"trajectory keys must be numbers: {exc}") from None
    times, values = arr[:, 0].copy(), arr[:, 1].copy()
    if not np.all(np.isfinite(arr)):
        raise TrajectoryError("trajectory times and values must be finite")
    if times[0] < 0:
        raise TrajectoryError(f"trajectory times are relative to now and cannot be negative: {times[0]:g}")
    bad = np.nonzero(np.diff(times) <= 0)[0]
    if bad.size:
        i = int(bad[0])
        raise TrajectoryError(
            f"trajectory times must increase: {times[i + 1]:g} after {times[i]:g} (pair {i + 2})"
        )
    return times, values


def _pchip_slopes(times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Fritsch-Carlson slopes at the keys, zero at both ends.  ``(k,) float64``."""
    k = times.size
    slopes = np.zeros(k)
    if k < 3:
        return slopes
    h = np.diff(times)
    delta = np.diff(values) / h
    d0, d1 = delta[:-1], delta[1:]
    h0, h1 = h[:-1], h[1:]
    same_sign = d0 * d1 > 0
    w1, w2 = 2 * h1 + h0, h1 + 2 * h0
    with np.errstate(divide="ignore", invalid="ignore"):
        harmonic = (w1 + w2) / (w1 / d0 + w2 / d1)
    slopes[1:-1] = np.where(same_sign, harmonic, 0.0)
    return slopes


class Trajectory:
    """Keys plus an interpolation; ``at(t)`` for ``t`` relative to the start (scalar or array)."""

    def __init__(self, times, values, interp: str = "linear"):
        if interp not in INTERPOLATIONS:
            raise TrajectoryError(
                f"bad interpolation {interp!r}: must be {', '.join(INTERPOLATIONS)}"
            )
        self.times = np.asarray(times, dtype=np.float64).reshape(-1)
        self.values = np.asarray(values, dtype=np.float64).reshape(-1)
        if self.times.shape != self.values.shape or self.times.size == 0:
            raise TrajectoryError("a trajectory needs as many times as values, at least one")
        self.interp = interp
        self._slopes = _pchip_slopes(self.times, self.values) if interp == "smooth" else None
        # the same keys as Python lists: the animation loop evaluates one time at a time
        self._t = self.times.tolist()
        self._v = self.values.tolist()
        self._m = self._slopes.tolist() if self._slopes is not None else None
        # takeover blend, set by takeover(): (value blended from, seconds)
        self.blend_from: float | None = None
        self.blend_time = 0.0

    @classmethod
    def from_keys(cls, keys, interp: str = "linear") -> Trajectory:
        times, values = parse_keys(keys)
        return cls(times, values, interp)

    @property
    def duration(self) -> float:
        """Time of the last key (seconds after the start)."""
        return float(self.times[-1])

    @property
    def length(self) -> float:
        """Seconds after the start until the curve no longer changes (keys and blend-in)."""
        blend = self.blend_time if self.blend_from is not None else 0.0
        return max(self.duration, blend)

    @property
    def last_value(self) -> float:
        return float(self.values[-1])

    def _curve(self, t: np.ndarray) -> np.ndarray:
        times, values = self.times, self.values
        if times.size == 1:
            return np.full_like(t, values[0])
        if self.interp == "linear":
            return np.interp(t, times, values)
        i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, times.size - 2)
        if self.interp == "step":
            out = values[i]
            return np.where(t >= times[-1], values[-1], out)
        # smooth: cubic Hermite on [times[i], times[i+1]]
        tc = np.clip(t, times[0], times[-1])
        h = times[i + 1] - times[i]
        s = (tc - times[i]) / h
        s2, s3 = s * s, s * s * s
        h00 = 2 * s3 - 3 * s2 + 1
        h10 = s3 - 2 * s2 + s
        h01 = -2 * s3 + 3 * s2
        h11 = s3 - s2
        m = self._slopes
        assert m is not None  # a smooth trajectory has its slopes
        return h00 * values[i] + h10 * h * m[i] + h01 * values[i + 1] + h11 * h * m[i + 1]

    def _scalar(self, t: float) -> float:
        """``_curve`` for one time, without numpy (the same formulas)."""
        ts, vs = self._t, self._v
        if t <= ts[0] or len(ts) == 1:
            return vs[0]
        if t >= ts[-1]:
            return vs[-1]
        i = bisect.bisect_right(ts, t) - 1
        if self.interp == "step":
            return vs[i]
        h = ts[i + 1] - ts[i]
        s = (t - ts[i]) / h
        if self.interp == "linear":
            return vs[i] + s * (vs[i + 1] - vs[i])
        s2, s3 = s * s, s * s * s
        m = self._m
        assert m is not None  # a smooth trajectory has its slopes
        return ((2 * s3 - 3 * s2 + 1) * vs[i] + (s3 - 2 * s2 + s) * h * m[i]
                + (-2 * s3 + 3 * s2) * vs[i + 1] + (s3 - s2) * h * m[i + 1])

    def at(self, t):
        """Value(s) at ``t`` seconds after the start: ``float`` or ``(len(t),) float64``."""
        if isinstance(t, float | int):
            v = self._scalar(float(t))
            if self.blend_from is not None and self.blend_time > 0:
                v = self.blend_from + (v - self.blend_from) * smoothstep(0.0, 1.0, t / self.blend_time)
            return float(v)
        ta = np.asarray(t, dtype=np.float64)
        out = self._curve(np.atleast_1d(ta))
        if self.blend_from is not None and self.blend_time > 0:
            w = smoothstep(0.0, 1.0, np.atleast_1d(ta) / self.blend_time)
            out = self.blend_from + (out - self.blend_from) * w
        return float(out[0]) if ta.ndim == 0 else out


def takeover(keys, current: float, interp: str = "linear") -> Trajectory:
    """The trajectory played for ``keys`` on a parameter now at ``current``: no jump at 0.

    See the module docstring: a first key after 0 gets a key ``(0, current)`` before it; a first
    key at 0 is blended into from ``current`` over :data:`TAKEOVER` seconds (not for ``step``).
    """
    times, values = parse_keys(keys)
    if times[0] > 0:
        times = np.concatenate([[0.0], times])
        values = np.concatenate([[float(current)], values])
        return Trajectory(times, values, interp)
    traj = Trajectory(times, values, interp)
    if interp != "step" and abs(float(values[0]) - float(current)) > 1e-12:
        traj.blend_from = float(current)
        traj.blend_time = TAKEOVER
    return traj
