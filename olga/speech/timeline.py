"""The timeline of the last utterance, without widgets: what is shown, time <-> pixels,
playhead, scrubbing; and the ``olga::timeline`` Tcl commands.

The picture is ``olga.speech.export.plot_image`` -- the one plotter, the same as ``olga say
--plot`` -- drawn at the panel's size; time and pixel columns are mapped by the
:class:`~olga.speech.export.PlotLayout` that placed the drawing.  "The last utterance" is the
speech's own record (``olga.speech.speaker.last_spoken``): the request playing now, else the
one played last; a new ``olga::say`` replaces it when it starts.

:class:`TimelineModel`, one per session (:func:`model`): which utterance is shown, the time <-> x
mapping, whether it plays, where the playhead is, and scrubbing.  Scrubbing shows the
articulation at a time of the utterance without sound: the seven values are held on their own
mixer layer ``timeline`` (below ``speech``), so the next ``olga::say`` takes over from them and
the face does not return to the scrubbed pose when it ends; a slider, ``olga::param`` or
``olga::reset`` also replaces them.

The Tk panel that draws it is ``olga.app.timeline.TimelinePanel`` (the main window's); the
commands reach it only through the window's view (``ctx.view.show_timeline``,
``ctx.view.timeline``), so this module imports no Tk.

Tcl: ``olga::timeline info|show|hide|toggle|save|scrub`` (rows added by :func:`register`).
Times in seconds from the start of the utterance; pixels from the panel's top left.
"""

from __future__ import annotations

import weakref
from pathlib import Path

from olga.errors import OlgaError
from olga.speech.speaker import Speaker, SpeechEvent, Spoken, last_spoken

#: the mixer layer that holds scrubbed values (below speech, 50; above expressions, 20)
LAYER = "timeline"
LAYER_PRIORITY = 45.0


class TimelineModel:
    """What the timeline shows and does for one session, without widgets.  See the module
    docstring.  ``now`` arguments are session times (seconds); ``t`` times within the
    utterance."""

    def __init__(self, session):
        self._session = weakref.ref(session)
        #: ``(utterance id, t)`` of the last scrub, or None
        self.scrubbed: tuple[int, float] | None = None
        self._channels: list = []
        Speaker.of(session).subscribe(self._started, kinds={"start"})

    @property
    def session(self):
        return self._session()

    @property
    def spoken(self) -> Spoken | None:
        """The last utterance (``olga.speech.speaker.Spoken``) or None before any."""
        return last_spoken(self.session)

    def has_sound(self) -> bool:
        sp = self.spoken
        return sp is not None and bool(sp.parts)

    def key(self) -> tuple | None:
        """Changes whenever the picture must be redrawn (a new utterance, a new part)."""
        sp = self.spoken
        return None if sp is None else (sp.id, len(sp.parts))

    # ------------------------------------------------------------------ the picture

    def layout(self, width: int, height: int):
        """The plot's :class:`~olga.speech.export.PlotLayout` at this size (None before any
        sound)."""
        from olga.speech import export

        sp = self.spoken
        if sp is None or not sp.parts:
            return None
        return export.plot_layout(sp.utterance(), sp.tracks(), width, height)

    def image(self, width: int, height: int):
        """The plot as a PIL image of ``width`` x ``height`` (None before any sound)."""
        from olga.speech import export

        sp = self.spoken
        if sp is None or not sp.parts:
            return None
        return export.plot_image(sp.utterance(), sp.tracks(), width, height)

    def x_of(self, t: float, width: int, height: int) -> float | None:
        lay = self.layout(width, height)
        return None if lay is None else float(lay.x(t))

    def t_of(self, x: float, width: int, height: int) -> float | None:
        """The utterance time under pixel column ``x`` (clipped to the utterance)."""
        lay = self.layout(width, height)
        return None if lay is None else float(lay.t(x))

    # ------------------------------------------------------------------ time

    def playing(self) -> bool:
        """Whether the last utterance is being spoken now."""
        sp = self.spoken
        return sp is not None and sp.active

    def playhead(self, now: float | None = None) -> float | None:
        """Where the playhead stands (utterance time): the time spoken while it plays, else
        the last scrub of this utterance, else None."""
        sp = self.spoken
        if sp is None or not sp.parts:
            return None
        if sp.active:
            now = self.session.now() if now is None else now
            return min(max(now - sp.start, 0.0), sp.duration)
        if self.scrubbed is not None and self.scrubbed[0] == sp.id:
            return self.scrubbed[1]
        return None

    # ------------------------------------------------------------------ scrubbing

    def scrub_values(self, t: float) -> dict[str, float]:
        """The articulation at utterance time ``t``: ``{param: value}`` for the tracks' parameters
        the character has, clipped to their ranges."""
        sp = self.spoken
        if sp is None or not sp.parts:
            raise OlgaError("nothing to scrub: nothing has been said yet (olga::say TEXT)")
        mixer = self.session.mixer
        t = min(max(float(t), 0.0), sp.duration)
        out = {}
        for name, track in sp.tracks().items():
            if mixer is not None and name in mixer.parameters:
                p = mixer.parameters[name]
                out[name] = min(max(float(track.at(t)), float(p.min)), float(p.max))
        return out

    def scrub(self, t: float) -> dict[str, float]:
        """Show the articulation at utterance time ``t`` (no sound); returns the values."""
        from olga.anim.mixer import HOLD, SET, Channel, Constant

        if self.playing():
            raise OlgaError("cannot scrub while the utterance plays (olga::stop cuts it)")
        session = self.session
        session.require_character()
        values = self.scrub_values(t)
        mixer = session.mixer
        lay = mixer.layer(LAYER, LAYER_PRIORITY)
        live = {c.param: c for c in mixer.channels(layer=LAYER) if c in self._channels}
        now = session.now()
        self._channels = []
        for name, v in values.items():
            ch = live.get(name)
            if ch is None or not ch.held:
                ch = mixer.add_channel(Channel(name, lay, SET, Constant(v), now, 0.0, 0.0,
                                               on_end=HOLD))
                ch.held = True  # holds until replaced: not moving, so the loop may sleep
            ch.curve = Constant(v)
            self._channels.append(ch)
        sp = self.spoken
        if sp is not None:
            self.scrubbed = (sp.id, min(max(float(t), 0.0), sp.duration))
        session.changed()
        return values

    def release(self) -> None:
        """Let go of the scrubbed values (they fade out)."""
        session = self.session
        if session is not None and session.mixer is not None:
            now = session.now()
            for c in self._channels:
                c.t_end = max(c.t_end, now)  # fade from now, not from when it was scrubbed
            session.mixer.stop(LAYER, now)
            session.changed()
        self._channels = []

    def _started(self, event: SpeechEvent) -> None:
        """A new ``olga::say`` begins: the scrubbed values let go, the speech takes over."""
        self.scrubbed = None
        if self._channels:
            self.release()


def model(session) -> TimelineModel:
    """The session's :class:`TimelineModel` (``session.timeline``, made on first use)."""
    if session is None:
        raise OlgaError("no session: this interpreter only documents the commands")
    if session.timeline is None:
        session.timeline = TimelineModel(session)
    return session.timeline


# ---------------------------------------------------------------------------- Tcl commands


def _window(ctx, what: str):
    show = getattr(ctx.view, "show_timeline", None)
    if show is None:
        raise OlgaError(f"olga::timeline {what} needs the main window (olga, or olga run with a "
                        "display)")
    return show


def _shown(ctx) -> bool:
    return bool(getattr(ctx.view, "timeline_shown", False))


def timeline_info(ctx) -> dict:
    """The timeline as a dict: `shown id text start duration playing playhead` (the last
    utterance's id, text, start on the animation clock and length in seconds; `playhead` the
    time within it shown, empty when there is none)."""
    m = model(ctx.session)
    sp = m.spoken
    return {
        "shown": _shown(ctx),
        "id": "" if sp is None else sp.id,
        "text": "" if sp is None else sp.text,
        "start": "" if sp is None else sp.start,
        "duration": 0.0 if sp is None else sp.duration,
        "playing": m.playing(),
        "playhead": m.playhead(),
    }


def timeline_show(ctx) -> bool:
    """Show the timeline panel under the 3D view (the main window only): the last utterance's
    waveform, phoneme labels and the seven articulation curves, as `olga say --plot` draws
    them, with a playhead that follows the speech.  Click or drag on it to scrub."""
    return _window(ctx, "show")(True)


def timeline_hide(ctx) -> bool:
    """Hide the timeline panel."""
    return _window(ctx, "hide")(False)


def timeline_toggle(ctx) -> bool:
    """Show the timeline panel if hidden, else hide it; returns 1 if it is shown."""
    return _window(ctx, "toggle")(None)


def timeline_save(ctx, file: str, width: int | None = None, height: int | None = None) -> str:
    """Save the timeline of the last utterance as PNG; returns the file name.

    The size of the panel when it is shown (with its playhead), else 1600 pixels wide and as
    high as the rows need; `-width`/`-height` choose another."""
    path = Path(file).expanduser()
    if path.suffix.lower() != ".png":
        raise OlgaError(f"{file}: olga::timeline save writes PNG files (name ending in .png)")
    for name, v in (("width", width), ("height", height)):
        if v is not None and not 200 <= v <= 8192:
            raise OlgaError(f"-{name} {v}: must be within 200..8192 pixels")
    panel = getattr(ctx.view, "timeline", None)
    if width is None and height is None and panel is not None and _shown(ctx):
        return str(panel.save(path))
    m = model(ctx.session)
    sp = m.spoken
    if sp is None or not sp.parts:
        raise OlgaError("nothing to save: nothing has been said yet (olga::say TEXT)")
    from olga.speech import export

    export.plot(sp.utterance(), sp.tracks(), path, width=width or 1600, height=height)
    return str(path)


def timeline_scrub(ctx, seconds: float) -> dict:
    """Show the articulation of the last utterance at `seconds` from its start, without sound
    (not while it plays); returns the values set, a dict `param value ...`.

    The values hold (on the mixer layer `timeline`) until the next `olga::say`, a slider,
    `olga::param` or `olga::reset` replaces them."""
    ctx.require()
    return model(ctx.session).scrub(seconds)


def register(table) -> None:
    """Add the ``olga::timeline`` rows to ``table``."""
    table.add("olga::timeline info", "", timeline_info)
    table.add("olga::timeline show", "", timeline_show)
    table.add("olga::timeline hide", "", timeline_hide)
    table.add("olga::timeline toggle", "", timeline_toggle)
    table.add("olga::timeline save", "file ?-width pixels? ?-height pixels?", timeline_save)
    table.add("olga::timeline scrub", "seconds", timeline_scrub)
