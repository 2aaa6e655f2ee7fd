"""Idle life: what a character does when nobody tells it anything.

Blinks at natural, irregular intervals, small drifting movements of the head, small jumps of
the eyes (saccades) and breathing.  Each is a **procedural curve** of absolute time (seconds on
the session's clock), played as an additive channel of the ``idle`` layer (priority 5, below
gestures, expressions and speech), so it adds to whatever else moves the same parameter and
everything stays clamped to the parameters' ranges.

Idle is not scheduled work: its channels are *held* (like an offset that stays), so
``Mixer.busy`` and ``Session.busy`` ignore them, and ``olga run`` finishes when the script's
own animation has.  A window that wants to show idle life redraws while :func:`active` is true.

Curves (all deterministic for a given ``seed``; generated lazily as time goes on):

- **blinks**: the start times form groups whose spacing is log-normal (median 3.4 s) truncated to
  [``blink_min``, ``blink_max``] = [2, 6] s; one group in eight is a double blink (a second blink
  0.35 s after the first).  A blink closes the lids in 0.08 s, keeps them closed 0.04 s and opens
  them in 0.16 s.  Parameter ``eyelid_closure`` (or ``eyelid_closure_left`` and ``_right``).
- **head**: ``neck_yaw``/``neck_pitch``/``neck_roll`` drift as sums of three slow sines
  (0.04-0.25 Hz) of about 1.2, 0.8 and 0.6 degrees.
- **eyes**: ``gaze_yaw``/``gaze_pitch`` hold a small offset (within 2.5 and 1.5 degrees) for
  0.6-2.5 s, then jump to another in 0.05 s.
- **breathing**: 14 breaths a minute (inhale shorter than exhale) on ``breathing`` if the
  character has it, else as a subtle rise of the shoulders and head (``shoulder_*_roll`` of 0.5
  degree and ``neck_pitch`` of 0.3 degree).

Parameters the character lacks are skipped.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from olga.anim.mixer import ADD, HOLD, Channel, Mixer
from olga.maths import smoothstep

LAYER = "idle"
BLINK_CLOSE, BLINK_SHUT, BLINK_OPEN = 0.08, 0.04, 0.16
BLINK_LENGTH = BLINK_CLOSE + BLINK_SHUT + BLINK_OPEN
DOUBLE_BLINK_GAP = 0.35
BREATHS_PER_MINUTE = 14.0
#: seconds over which idle fades in when switched on and out when switched off
FADE = 0.5


def blink_shape(s) -> np.ndarray:
    """Lid closure 0..1 at ``s`` seconds after a blink starts (array in, array out)."""
    s = np.asarray(s, dtype=np.float64)
    close = smoothstep(0.0, 1.0, s / BLINK_CLOSE)
    opening = 1.0 - smoothstep(0.0, 1.0, (s - BLINK_CLOSE - BLINK_SHUT) / BLINK_OPEN)
    return np.where(s < 0, 0.0, np.where(s < BLINK_CLOSE + BLINK_SHUT, close, np.maximum(opening, 0.0)))


class _Lazy:
    """A sorted list of event times, extended on demand by ``more(last) -> next times``."""

    def __init__(self, more: Callable[[float], list[float]], first: float):
        self._more = more
        self.times = [first]

    def until(self, t: float) -> np.ndarray:
        while self.times[-1] <= t:
            self.times.extend(self._more(self.times[-1]))
        return np.asarray(self.times)


class Blinks:
    """Blink start times and the closure curve they make (0..1)."""

    def __init__(self, rng: np.random.Generator, start: float = 0.0, blink_min: float = 2.0,
                 blink_max: float = 6.0, median: float = 3.4, double: float = 0.125):
        self.rng = rng
        self.blink_min, self.blink_max = float(blink_min), float(blink_max)
        self.median, self.double = float(median), float(double)
        self._groups = [start + float(rng.uniform(0.5, 2.5))]
        self._doubles = [bool(rng.random() < self.double)]

    def _extend(self, until: float) -> None:
        while self._groups[-1] <= until:
            gap = self._gap()
            self._groups.append(self._groups[-1] + gap)
            self._doubles.append(bool(self.rng.random() < self.double))

    def _gap(self) -> float:
        """A log-normal spacing truncated to [blink_min, blink_max] (drawn again when outside,
        so no spacing piles up on the limits)."""
        for _ in range(100):
            gap = float(self.rng.lognormal(math.log(self.median), 0.35))
            if self.blink_min <= gap <= self.blink_max:
                return gap
        return float(self.rng.uniform(self.blink_min, self.blink_max))

    def group_starts(self, until: float) -> np.ndarray:
        """Start times of the blink groups up to ``until``: spaced within
        [``blink_min``, ``blink_max``]."""
        self._extend(until)
        g = np.asarray(self._groups)
        return g[g <= until]

    def starts(self, until: float) -> np.ndarray:
        """Start times of every blink up to ``until`` (second blinks of doubles included)."""
        self._extend(until)
        g, d = np.asarray(self._groups), np.asarray(self._doubles)
        out = np.concatenate([g, g[d] + DOUBLE_BLINK_GAP])
        return np.sort(out[out <= until])

    def at(self, t):
        t = float(t)
        self._extend(t)
        g = self._groups
        k = int(np.searchsorted(g, t, side="right"))
        value = 0.0
        for i in range(max(k - 2, 0), k):  # only the last groups can still be blinking
            value = max(value, float(blink_shape(t - g[i])))
            if self._doubles[i]:
                value = max(value, float(blink_shape(t - g[i] - DOUBLE_BLINK_GAP)))
        return value


class Drift:
    """A sum of slow sines: ``sum a_i sin(2 pi f_i t + phi_i)``, amplitude about ``amplitude``."""

    def __init__(self, rng: np.random.Generator, amplitude: float, fmin=0.04, fmax=0.25, n=3):
        self.f = rng.uniform(fmin, fmax, n)
        self.phase = rng.uniform(0, 2 * math.pi, n)
        w = rng.uniform(0.5, 1.0, n)
        self.a = amplitude * w / w.sum() * 1.6

    def at(self, t):
        return float(np.sum(self.a * np.sin(2 * math.pi * self.f * float(t) + self.phase)))


class Saccades:
    """Small offsets held for a while, with quick jumps between them (``(2,)`` per hold)."""

    JUMP = 0.05

    def __init__(self, rng: np.random.Generator, yaw: float, pitch: float):
        self.rng = rng
        self.amp = np.array([yaw, pitch])
        self.times = _Lazy(self._next, float(rng.uniform(0.3, 1.5)))
        self.targets = [np.zeros(2)]

    def _next(self, last: float) -> list[float]:
        return [last + float(self.rng.uniform(0.6, 2.5))]

    def _target(self, k: int) -> np.ndarray:
        while len(self.targets) <= k:
            self.targets.append(self.rng.uniform(-1, 1, 2) * self.amp)
        return self.targets[k]

    def at(self, t, axis: int) -> float:
        t = float(t)
        times = self.times.until(t)
        k = int(np.searchsorted(times, t, side="right"))  # jumps done so far
        if k == 0:
            return 0.0
        prev, cur = self._target(k - 1), self._target(k)
        w = float(smoothstep(0.0, 1.0, (t - times[k - 1]) / self.JUMP))
        return float(prev[axis] + w * (cur[axis] - prev[axis]))


class Breathing:
    """0..1: inhale over 40 % of the cycle, exhale over the rest."""

    def __init__(self, rng: np.random.Generator, per_minute: float = BREATHS_PER_MINUTE):
        self.period = 60.0 / per_minute * float(rng.uniform(0.92, 1.08))
        self.phase = float(rng.uniform(0, 1))

    def at(self, t):
        x = (float(t) / self.period + self.phase) % 1.0
        return float(smoothstep(0.0, 1.0, x / 0.4) if x < 0.4 else 1.0 - smoothstep(0.0, 1.0, (x - 0.4) / 0.6))


@dataclass
class _Curve:
    """``at(t)`` of a scaled function of absolute time (what a mixer channel plays)."""

    func: Callable[[float], float]
    scale: float = 1.0

    def at(self, t):
        if np.ndim(t):
            return np.array([self.scale * self.func(x) for x in np.asarray(t).reshape(-1)])
        return self.scale * self.func(float(t))


def _still(t: float) -> float:
    return 0.0


class Idle:
    """The idle curves of one character (see the module docstring).  ``seed``: None for a new
    random life each time, an integer to repeat one."""

    def __init__(self, seed: int | None = None, blink_min: float = 2.0, blink_max: float = 6.0):
        self.rng = np.random.default_rng(seed)
        self.blinks = Blinks(self.rng, 0.0, blink_min, blink_max)
        self.head = [Drift(self.rng, a) for a in (1.2, 0.8, 0.6)]
        self.eyes = Saccades(self.rng, 2.5, 1.5)
        self.breath = Breathing(self.rng)

    def _eye_at(self, axis: int, t: float) -> float:
        return self.eyes.at(t, axis)

    def _breathing_over(self, base: Callable[[float], float], t: float) -> float:
        """``base`` (the head's pitch drift) with the breath's nod on top (no shoulders)."""
        return base(t) + 0.3 * self.breath.at(t)

    def curves(self, parameters) -> dict[str, _Curve]:
        """``{param: curve}`` for the parameters (names -> ``Parameter``) a character has."""
        have = dict(parameters)
        out: dict[str, _Curve] = {}
        lids = ["eyelid_closure"] if "eyelid_closure" in have else [
            n for n in ("eyelid_closure_left", "eyelid_closure_right") if n in have]
        for n in lids:
            p = have[n]
            out[n] = _Curve(self.blinks.at, float(p.max - p.min))
        for n, drift in zip(("neck_yaw", "neck_pitch", "neck_roll"), self.head, strict=True):
            if n in have:
                out[n] = _Curve(drift.at)
        for axis, n in enumerate(("gaze_yaw", "gaze_pitch")):
            if n in have:
                out[n] = _Curve(functools.partial(self._eye_at, axis))
        if "breathing" in have:
            p = have["breathing"]
            out["breathing"] = _Curve(self.breath.at, float(p.max - p.neutral))
        else:
            for n in ("shoulder_left_roll", "shoulder_right_roll"):
                if n in have:
                    out[n] = _Curve(self.breath.at, 0.5)
            if "neck_pitch" in have:
                turn = out.get("neck_pitch")
                base = turn.func if turn is not None else _still
                out["neck_pitch"] = _Curve(functools.partial(self._breathing_over, base))
        return out


def controller(session) -> IdleController | None:
    """The idle controller attached to ``session`` (``session.idle``), if any."""
    return session.idle


def active(session) -> bool:
    """Whether idle life is playing on ``session`` (a window keeps redrawing while it is)."""
    ctl = session.idle
    return bool(ctl is not None and ctl.enabled and session.character is not None)


class IdleController:
    """Idle life on one session: on by default once attached, re-installed when the character
    or the mixer changes (``olga::character load``, ``olga::reset``), off with :meth:`off`."""

    def __init__(self, session, seed: int | None = None):
        self.session = session
        self.seed = seed
        self.enabled = False
        self.idle: Idle | None = None
        self._mixer: Mixer | None = None
        self._channels: list[Channel] = []
        session.change_listeners.append(self._check)

    def on(self, seed: int | None = None) -> None:
        if seed is not None:
            self.seed = seed
        if self.enabled and seed is None:
            return
        self._remove(self.session.now(), FADE)
        self.enabled = True
        self.idle = None
        self._install(fade=FADE)

    def off(self, fade: float = FADE) -> None:
        self.enabled = False
        self._remove(self.session.now(), fade)
        self.session.changed()

    def _remove(self, t: float, fade: float) -> None:
        if self._mixer is not None and self._channels:
            self._mixer.stop_channels(self._channels, t, fade)
        self._channels = []

    def _check(self) -> None:
        """A change listener: put the idle channels back if the mixer lost them."""
        if not self.enabled or self.session.mixer is None:
            return
        mixer = self.session.mixer
        present = {id(c) for c in mixer.channels(layer=LAYER)}
        if mixer is not self._mixer or not any(id(c) in present for c in self._channels):
            self._install(fade=FADE)

    def _install(self, fade: float) -> None:
        session = self.session
        if session.mixer is None:
            return
        mixer, t = session.mixer, session.now()
        if self.idle is None or mixer is not self._mixer:
            self.idle = Idle(self.seed)
        lay = mixer.layer(LAYER)
        chans = []
        for name, curve in self.idle.curves(mixer.parameters).items():
            ch = Channel(name, lay, ADD, curve, 0.0, t + fade, math.inf, fade_in=fade,
                         on_end=HOLD, kind="idle")
            ch.held = True  # not scheduled work: busy() ignores it, nothing retires it
            chans.append(mixer.add_channel(ch))
        self._mixer, self._channels = mixer, chans


def attach(session, seed: int | None = None, enabled: bool = True) -> IdleController:
    """The session's idle controller (``session.idle``, made on first use); switched on if
    ``enabled``."""
    ctl = session.idle
    if ctl is None:
        ctl = session.idle = IdleController(session, seed)
    if enabled and not ctl.enabled:
        ctl.on()
    return ctl
