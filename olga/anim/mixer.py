"""The mixer: every parameter's value at time ``t``, from layers of channels.

The mixing model (also in docs/animation.md)
--------------------------------------------

Each parameter has a **held value** (``base``): the value set at once by ``olga::param``,
``olga::pose`` or a slider, and where a finished trajectory leaves it.  On top of it, **channels**
play curves in time.  A channel belongs to one **layer** and has a **mode**:

``set``
    the channel's value replaces what is below it (lower layers and the held value), blended by
    the channel's weight ``w(t)`` in [0, 1]: ``S <- S + w * (value - S)``.  Set channels are
    applied in the order of their layer's **priority** (then in the order they were added), so
    the highest one wins.
``add``
    the channel's value is an **offset** added after all set channels: ``O <- O + w * value``.
    Offsets from every layer add up, whatever the priorities.

The value shown is ``clamp(S + O)`` to the parameter's range ``[min, max]``: no parameter ever
leaves its range, whatever the layers do (joint parameters carry the joints' limits).

A layer may **own** parameters.  While an owning layer has an active channel on one of them,
its set channels on it come last (above any priority) and the offsets of *other* layers on it
are scaled by ``1 - w_owner``.  The speech layer owns the occlusions and the tongue
(``bilabial_occlusion``, ``labiodental_occlusion``, ``tongue_tip_elevation``): expressions add
offsets to mouth width, jaw and lip rounding, so a smile widens the mouth while speaking, but
nothing can stop a /p/ from closing (and the character applies the occlusions after the
parameters whose result they correct).

Default layers (name: priority): ``idle`` 5 (blinks, breathing), ``gesture`` 10 (``olga::traj``
by default), ``expression`` 20, ``speech`` 50.  Other layers are made on first use (priority 10
unless given).

How channels start and end
--------------------------

- A **trajectory** (``olga::traj``) starts now.  A new set trajectory on a parameter replaces the
  set trajectory of the same layer on it and starts from the value the parameter shows (without
  offsets); a new add trajectory replaces the layer's offset on it and starts from that offset
  (see :func:`olga.anim.trajectory.takeover`): no jump.
- When a **set trajectory ends**, its last value becomes the held value (if no lower set channel
  is still playing on that parameter, else it fades out over ``RELEASE`` seconds); an **add
  trajectory** that ends on a non-zero offset keeps holding it (a smile stays until something
  takes it back to 0), one that ends on 0 goes away.
- **Tracks** (sampled curves, speech's ``{param: Track}``) start at a given time, fade in before
  their first sample and out after their last one over ``fade`` seconds, and then go away.
- ``cancel(param)`` stops the trajectories on a parameter where they are (the value shown does not
  jump); ``set_base`` (``olga::param``) sets the held value and removes the parameter's
  trajectories so the value asked for is the value shown (speech tracks still play on top).
- ``stop(layer)`` fades a layer's channels out over ``RELEASE`` seconds.

``values(t)`` also retires the channels that ended by ``t``; time should not go backwards past
them.  Everything here is in seconds and in the parameters' own units.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from olga.anim.trajectory import INTERPOLATIONS, parse_keys, takeover
from olga.errors import OlgaError, ParameterError
from olga.maths import smoothstep

if TYPE_CHECKING:
    from olga.anim.track import Track

SET, ADD = "set", "add"
MODES = (SET, ADD)
#: seconds over which a released channel fades out
RELEASE = 0.15
#: seconds over which speech tracks fade in and out by default
TRACK_FADE = 0.1

# what a channel does at its end
COMMIT, HOLD, FADE = "commit", "hold", "fade"

SPEECH_OWNS = frozenset({"bilabial_occlusion", "labiodental_occlusion", "tongue_tip_elevation"})


@dataclass
class Layer:
    """A named group of channels.  ``owns``: parameters this layer has the last word on."""

    name: str
    priority: float = 10.0
    owns: frozenset[str] = field(default_factory=frozenset)

    def rank(self, param: str) -> float:
        return self.priority + (1e12 if param in self.owns else 0.0)


def default_layers() -> dict[str, Layer]:
    return {
        "idle": Layer("idle", 5.0),
        "gesture": Layer("gesture", 10.0),
        "expression": Layer("expression", 20.0),
        "speech": Layer("speech", 50.0, SPEECH_OWNS),
    }


class Constant:
    """A curve that is one value (``curve.at(t)`` of a channel): a held or scrubbed value."""

    def __init__(self, value: float):
        self.value = float(value)

    def at(self, t):
        return self.value


class Channel:
    """One curve playing on one parameter in one layer.

    ``curve.at(t - start)`` gives the value.  Full weight from ``t_full``; the weight ramps up
    over ``fade_in`` seconds before it, and down over ``fade_out`` seconds after ``t_end`` for a
    channel that fades at its end (or was stopped).
    """

    _ids = itertools.count(1)

    def __init__(self, param, layer, mode, curve, start, first, last, *, fade_in=0.0,
                 fade_out=RELEASE, on_end=COMMIT, kind="trajectory"):
        self.id = next(Channel._ids)
        self.param = param
        self.layer = layer
        self.mode = mode
        self.curve = curve
        self.start = float(start)
        self.t_full = self.start + float(first)
        self.t_end = self.start + float(last)
        self.fade_in = float(fade_in)
        self.fade_out = float(fade_out)
        self.on_end = on_end
        self.kind = kind
        self.held = False

    def __repr__(self) -> str:
        return (f"<Channel {self.id} {self.layer.name}:{self.param} {self.mode} {self.kind} "
                f"{self.t_full:g}..{self.t_end:g}>")

    def value(self, t: float) -> float:
        return float(self.curve.at(t - self.start))

    def weight(self, t: float) -> float:
        w = 1.0
        if self.fade_in > 0 and t < self.t_full:
            w = smoothstep(0.0, 1.0, (t - (self.t_full - self.fade_in)) / self.fade_in)
        elif t < self.t_full:
            w = 0.0
        if self.on_end == FADE and t > self.t_end:
            if self.fade_out <= 0:
                return 0.0
            w *= 1.0 - smoothstep(0.0, 1.0, (t - self.t_end) / self.fade_out)
        return w

    @property
    def finish(self) -> float:
        """The time after which this channel no longer changes anything by itself."""
        return self.t_end + (self.fade_out if self.on_end == FADE else 0.0)

    def freeze(self, t: float) -> None:
        """Stop moving: hold the value at ``t`` and end there."""
        self.curve = Constant(self.value(t))
        self.start = min(self.start, t)
        self.t_end = min(self.t_end, t)


class MixerError(OlgaError, ValueError):
    """A mode, layer or interpolation that the mixer does not know."""


class Mixer:
    """Parameter values over time for one character.  See the module docstring.

    ``parameters``: the character's ordered ``Parameter`` list (or the character itself).
    """

    def __init__(self, parameters):
        params = getattr(parameters, "parameters", parameters)
        self.owner = getattr(parameters, "name", None)
        self.parameters = {p.name: p for p in params}
        self.order = [p.name for p in params]
        self.base: dict[str, float] = {p.name: float(p.neutral) for p in params}
        self.layers: dict[str, Layer] = default_layers()
        self._channels: dict[str, list[Channel]] = {}

    def rebind(self, parameters) -> None:
        """Follow an edited parameter list (the deformation editor): parameters that still
        exist keep their held value (clamped to the new range) and their channels; new ones
        start at neutral; removed ones are dropped.  Layers stay as they are."""
        params = getattr(parameters, "parameters", parameters)
        old_base, old_channels = self.base, self._channels
        self.owner = getattr(parameters, "name", self.owner)
        self.parameters = {p.name: p for p in params}
        self.order = [p.name for p in params]
        self.base = {
            p.name: min(max(old_base.get(p.name, float(p.neutral)), p.min), p.max) for p in params
        }
        self._channels = {n: c for n, c in old_channels.items() if n in self.parameters and c}

    # ------------------------------------------------------------------ layers and look-ups

    def param(self, name: str):
        try:
            return self.parameters[name]
        except KeyError:
            who = f"character {self.owner!r} has" if self.owner else "there is"
            raise ParameterError(f"{who} no parameter {name!r}" + _suggest(name, self.parameters)) from None

    def layer(self, name: str, priority: float | None = None,
              owns: Iterable[str] | None = None) -> Layer:
        """The layer called ``name``, made if new; ``priority``/``owns`` change it if given."""
        if not name or not isinstance(name, str):
            raise MixerError(f"a layer needs a name, got {name!r}")
        lay = self.layers.get(name)
        if lay is None:
            lay = self.layers[name] = Layer(name, 10.0 if priority is None else float(priority))
        elif priority is not None:
            lay.priority = float(priority)
        if owns is not None:
            lay.owns = frozenset(owns)
        return lay

    def channels(self, param: str | None = None, layer: str | None = None) -> list[Channel]:
        chans = (self._channels.get(param, []) if param is not None
                 else [c for cs in self._channels.values() for c in cs])
        return [c for c in chans if layer is None or c.layer.name == layer]

    def _add(self, ch: Channel) -> Channel:
        self._channels.setdefault(ch.param, []).append(ch)
        return ch

    def _remove(self, ch: Channel) -> None:
        chans = self._channels.get(ch.param, [])
        if ch in chans:
            chans.remove(ch)
        if not chans:
            self._channels.pop(ch.param, None)

    # ------------------------------------------------------------------ held values

    def set_base(self, name: str, value: float) -> float:
        """Set the held value at once (checked against the range) and drop the parameter's
        trajectories, so the value shown is the value asked for."""
        p = self.param(name)
        v = p.check_value(value) if hasattr(p, "check_value") else _check(p, value)
        self.base[name] = v
        for ch in self.channels(name):
            if ch.kind == "trajectory":
                self._remove(ch)
        return v

    def reset(self) -> None:
        """Everything back to neutral, no channel left."""
        self._channels.clear()
        self.base = {n: float(p.neutral) for n, p in self.parameters.items()}

    # ------------------------------------------------------------------ adding curves

    def trajectory(self, name: str, keys, t: float, *, interp: str = "linear", mode: str = SET,
                   layer: str = "gesture", priority: float | None = None) -> Channel:
        """Start a trajectory of ``keys`` ``[t0, v0, t1, v1, ...]`` (times relative to ``t``)
        on parameter ``name``, taking over from its current value.  Returns its channel."""
        self.param(name)
        if interp not in INTERPOLATIONS:
            raise MixerError(f'bad interpolation "{interp}": must be {_either(INTERPOLATIONS)}')
        if mode not in MODES:
            raise MixerError(f'bad mode "{mode}": must be {_either(MODES)}')
        parse_keys(keys)  # bad keys are refused before the layer or any channel changes
        lay = self.layer(layer, priority)
        self._retire(t)
        mine = [c for c in self.channels(name) if c.layer is lay and c.mode == mode
                and c.kind == "trajectory"]
        if mode == SET:
            current, _ = self._resolve(name, t)
        else:
            current = sum(c.weight(t) * c.value(t) for c in mine)
        for c in mine:
            self._remove(c)
        traj = takeover(keys, current, interp)
        return self._add(Channel(name, lay, mode, traj, t, 0.0, traj.length,
                                 on_end=COMMIT if mode == SET else HOLD))

    def add_tracks(self, tracks: Mapping[str, Track], start: float, *, layer: str = "speech",
                   mode: str = SET, fade: float = TRACK_FADE,
                   priority: float | None = None, fade_in: float | None = None,
                   fade_out: float | None = None) -> list[Channel]:
        """Play sampled curves ``{param: Track}`` from ``start``: a track's time 0 is ``start``.

        Each fades in over ``fade`` seconds before its first sample and out after its last one
        (speech's ``model.tracks(utterance)`` output goes here, in layer ``speech``);
        ``fade_in``/``fade_out`` set one side alone (0: a sentence of a stream that continues
        the one before, or is continued: full weight on its own samples, none outside)."""
        if mode not in MODES:
            raise MixerError(f'bad mode "{mode}": must be {_either(MODES)}')
        for name in tracks:
            self.param(name)
        lay = self.layer(layer, priority)
        out = []
        f_in = fade if fade_in is None else fade_in
        f_out = fade if fade_out is None else fade_out
        for name, track in tracks.items():
            out.append(self._add(Channel(
                name, lay, mode, track, start, track.start, track.end,
                fade_in=f_in, fade_out=f_out, on_end=FADE, kind="track")))
        return out

    def add_channel(self, ch: Channel) -> Channel:
        """Add a channel made by hand (any ``curve`` with ``at(t)``)."""
        self.param(ch.param)
        return self._add(ch)

    # ------------------------------------------------------------------ stopping

    def cancel(self, name: str, t: float, layer: str | None = None) -> int:
        """Stop the trajectories on ``name`` (of ``layer``, or all) where they are at ``t``.
        Returns how many were stopped."""
        self.param(name)
        chans = [c for c in self.channels(name, layer) if c.kind == "trajectory" and not c.held]
        for c in chans:
            c.freeze(t)
        self._retire(t, force=chans)
        return len(chans)

    def stop(self, layer: str, t: float, fade: float = RELEASE) -> int:
        """Fade every channel of ``layer`` out from ``t`` over ``fade`` seconds."""
        chans = self.channels(layer=layer)
        for c in chans:
            c.t_end = min(c.t_end, t)
            c.on_end, c.fade_out, c.held = FADE, fade, False
        return len(chans)

    def stop_channels(self, chans: Sequence[Channel], t: float, fade: float = RELEASE) -> None:
        for c in chans:
            c.t_end = min(c.t_end, t)
            c.on_end, c.fade_out, c.held = FADE, fade, False

    # ------------------------------------------------------------------ evaluation

    def _resolve(self, name: str, t: float) -> tuple[float, float]:
        """``(S, O)``: the set value and the summed offsets of ``name`` at ``t``."""
        s = self.base[name]
        chans = self._channels.get(name)
        if not chans:
            return s, 0.0
        sets = sorted((c for c in chans if c.mode == SET), key=lambda c: (c.layer.rank(name), c.id))
        for c in sets:
            w = c.weight(t)
            if w > 0:
                s += w * (c.value(t) - s)
        owner_w, owner = 0.0, None
        for c in chans:
            if name in c.layer.owns:
                w = c.weight(t)
                if w > owner_w:
                    owner_w, owner = w, c.layer
        o = 0.0
        for c in chans:
            if c.mode == ADD:
                w = c.weight(t)
                if w > 0:
                    scale = 1.0 if owner is None or c.layer is owner else 1.0 - owner_w
                    o += scale * w * c.value(t)
        return s, o

    def value(self, name: str, t: float) -> float:
        """The value of one parameter at ``t``, clamped to its range (no retiring)."""
        p = self.param(name)
        s, o = self._resolve(name, t)
        return _clamp(s + o, p.min, p.max)

    def values(self, t: float) -> dict[str, float]:
        """Every parameter's value at ``t``, in the character's order, clamped to its range."""
        self._retire(t)
        out = {}
        for name in self.order:
            p = self.parameters[name]
            if name in self._channels:
                s, o = self._resolve(name, t)
                out[name] = _clamp(s + o, p.min, p.max)
            else:
                out[name] = self.base[name]
        return out

    def busy(self, t: float) -> bool:
        """Whether some channel still moves after ``t`` (held offsets do not count)."""
        return any(not c.held and c.finish > t for cs in self._channels.values() for c in cs)

    def next_change(self, t: float) -> float | None:
        """The earliest time after which nothing moves any more, or None if idle."""
        ends = [c.finish for cs in self._channels.values() for c in cs if not c.held and c.finish > t]
        return max(ends) if ends else None

    # ------------------------------------------------------------------ retiring

    def _retire(self, t: float, force: Sequence[Channel] = ()) -> None:
        forced = set(map(id, force))
        for name in list(self._channels):
            chans = sorted(self._channels[name], key=lambda c: (c.layer.rank(name), c.id))
            for c in chans:
                if c.held or (c.finish > t and id(c) not in forced):
                    continue
                if c.on_end == FADE:
                    if c.finish <= t:
                        self._remove(c)
                elif c.on_end == HOLD:
                    if abs(c.value(c.t_end)) < 1e-9:
                        self._remove(c)
                    else:
                        c.held = True
                else:  # COMMIT a set trajectory
                    below = [d for d in self._channels.get(name, []) if d is not c
                             and d.mode == SET and d.weight(t) > 0
                             and (d.layer.rank(name), d.id) < (c.layer.rank(name), c.id)]
                    if below:
                        c.on_end = FADE
                        if c.finish <= t:
                            self._remove(c)
                    else:
                        p = self.parameters[name]
                        self.base[name] = _clamp(c.value(c.t_end), p.min, p.max)
                        self._remove(c)


def _clamp(v: float, lo: float, hi: float) -> float:
    return float(lo) if v < lo else float(hi) if v > hi else float(v)


def _check(p, value) -> float:
    v = float(value)
    if not math.isfinite(v) or v < p.min or v > p.max:
        raise ParameterError(f"parameter {p.name}: {value!r} is outside its range [{p.min:g}, {p.max:g}] {p.unit}")
    return v


def _either(words: Sequence[str]) -> str:
    words = list(words)
    if len(words) <= 2:
        return " or ".join(words)
    return ", ".join(words[:-1]) + ", or " + words[-1]


def _suggest(name: str, names) -> str:
    import difflib

    close = [n for n in names if n.startswith(name) or name in n][:3]
    close = close or difflib.get_close_matches(name, list(names), n=3)
    return f" (did you mean {' or '.join(close)}?)" if close else ""
