"""Tcl commands of speech: ``olga::say`` and the speech side of ``olga::stop``.

Rows for the one command table, added by :func:`register` when the composition root
(``olga.toolkit.build_table``) calls it; importing this module adds nothing anywhere.

``olga::say text ?-voice v? ?-rate r? ?-pitch p? ?-model rules|cohen-massaro? ?-smoothing f?
?-command script? ?-mark script? ?-ssml? ?-interrupt?`` returns at once (an id).  The text is synthesised
sentence by sentence: the first sentence's tracks go on the session's ``speech`` layer at once
and its sound starts; each next sentence is fetched (already synthesised by eSpeak's worker
thread) shortly before the previous one ends and joins seamlessly.  (Live, the parts are
clauses rather than sentences: a long first sentence does not delay the first frame.)  ``-command`` runs when the
last sentence has ended; a second ``say`` waits for the first; ``-interrupt`` (or
``olga::stop``) cuts in.  With ``-ssml`` (or a text starting with ``<speak``), ``-mark script``
is called as ``script NAME`` at the time of each ``<mark name="NAME"/>``.

The last utterance.  Each request, once its turn comes, is recorded as a :class:`Spoken`: its
start on the session's clock and the parts (audio, phonemes, tracks) as they go on the time
line.  :func:`last_spoken` gives the latest; :func:`speech_listeners` is a per-session list of
callables ``listener(spoken)`` called when a request begins, when each part joins it and when
it ends (the window's timeline panel redraws on them).

Sound: on a session with a ``soundtrack`` (offline rendering: ``olga.video``) the audio is put
on it at the speech's start time; on a manual clock without one it is not played (offline, all
sentences are put on the time line at once); otherwise an
:class:`olga.speech.audio.Player` plays it and the session's clock becomes an
:class:`~olga.speech.audio.AudioClock` following the sound card, so the face follows the audio.
"""

from __future__ import annotations

import itertools
import weakref
from collections import deque
from dataclasses import dataclass, field, replace

from olga.errors import OlgaError
from olga.tclbridge import quote

#: fetch the next sentence this long before the current one ends (seconds)
LOOKAHEAD = 0.25

_ids = itertools.count(1)


@dataclass
class Spoken:
    """A request as it went on the session's time line (the "last utterance").

    ``start`` is the session time of its first sound; ``parts`` the ``(offset, utterance,
    tracks)`` of each sentence (or clause) so far, ``offset`` in seconds from ``start``;
    ``active`` is False once it has ended or was cut.  Parts join without gaps, so
    :meth:`utterance` and :meth:`tracks` are their concatenation on one time base (0 =
    ``start``)."""

    id: int
    text: str
    start: float
    parts: list = field(default_factory=list)
    active: bool = True
    _joined: tuple | None = field(default=None, repr=False, compare=False)

    @property
    def duration(self) -> float:
        """Seconds of sound so far (later parts may still come while it is active)."""
        if not self.parts:
            return 0.0
        offset, part, _ = self.parts[-1]
        return offset + part.duration

    def add(self, offset: float, utterance, tracks: dict) -> None:
        self.parts.append((float(offset), utterance, dict(tracks)))
        self._joined = None

    def _join(self) -> tuple:
        if self._joined is None:
            from olga.speech import tts

            if not self.parts:
                raise OlgaError(f"utterance {self.id} has no sound yet")
            # the request's text: clause parts may each carry their whole sentence
            utterance = replace(tts.concatenate([u for _, u, _ in self.parts]), text=self.text)
            self._joined = (utterance, join_tracks([(o, t) for o, _, t in self.parts]))
        return self._joined

    def utterance(self):
        """The parts joined into one :class:`olga.speech.tts.Utterance`."""
        return self._join()[0]

    def tracks(self) -> dict:
        """``{param: Track}`` of the parts joined, times from ``start``."""
        return self._join()[1]


def join_tracks(parts) -> dict:
    """``[(offset, {param: Track}), ...]`` -> ``{param: Track}`` with each part's times shifted
    by its offset (samples at or before the previous part's last time are dropped)."""
    import numpy as np

    from olga.anim.track import Track

    times: dict[str, list] = {}
    values: dict[str, list] = {}
    for offset, tracks in parts:
        for name, tr in tracks.items():
            t = tr.times + offset
            ts, vs = times.setdefault(name, []), values.setdefault(name, [])
            if ts:
                keep = t > ts[-1][-1]
                t = t[keep]
                v = tr.values[keep]
            else:
                v = tr.values
            if t.size:
                ts.append(t)
                vs.append(v)
    return {name: Track(np.concatenate(times[name]), np.concatenate(values[name]))
            for name in times}


@dataclass
class Request:
    id: int
    text: str
    voice: str = "en"
    rate: int = 175
    pitch: int = 50
    model: str = "rules"
    command: str | None = None
    mark: str | None = None
    ssml: bool = False
    marks: dict[str, str] | None = None  # mark name -> script (-marks)
    smoothing: float | None = None  # the co-articulation control (None: the tables' default)


class Speaker:
    """The speech of one session: what is said now, what waits, the player."""

    def __init__(self, ctx):
        from olga.anim.clock import ManualClock

        self.ctx = ctx
        self.session = ctx.session
        self.queue: deque[Request] = deque()
        self.current: Request | None = None
        self._stream = None
        self._scheduled: list[int] = []
        self._next_start = 0.0  # session time at which the next sentence starts
        self.player = None
        self.clock = None
        #: the request playing now or the one played last (:class:`Spoken`), None before any
        self.last: Spoken | None = None
        if getattr(self.session, "soundtrack", None) is None and not isinstance(
                self.session.clock, ManualClock):
            from olga.speech.audio import AudioClock, Player

            self.player = Player()
            clock = self.session.clock
            if not isinstance(clock, AudioClock):
                clock = AudioClock(clock)
                self.session.clock = clock
            self.clock = clock

    # -- requests ------------------------------------------------------------------------------
    def say(self, req: Request, interrupt: bool = False) -> int:
        from olga.speech import rules, tts
        from olga.speech.models import get_model

        get_model(req.model)  # bad names fail now, not when the request's turn comes
        rules.smoothing_factor(rules.config(), req.smoothing)
        tts.get_backend().check(req.voice, req.rate, req.pitch)
        if not req.text.strip():
            raise OlgaError("nothing to say: the text is empty")
        if interrupt:
            self.stop()
        if self.current is None:
            self._begin(req)
        else:
            self.queue.append(req)
        return req.id

    def stop(self) -> int:
        """Cut the speech: the current utterance fades out, the queue is emptied."""
        n = len(self.queue) + (self.current is not None)
        for ident in self._scheduled:
            self.session.cancel_at(ident)
        self._scheduled = []
        self.queue.clear()
        if self._stream is not None:
            self._stream.close()
            self._stream = None
        if self.current is not None and self.session.mixer is not None:
            self.session.mixer.stop("speech", self.session.now())
            self.session.changed()
        self.current = None
        self._ended()
        if self.player is not None:
            self.player.stop()
            if self.clock is not None and self.clock.following:
                self.clock.release()
        return n

    @property
    def busy(self) -> bool:
        return self.current is not None

    # -- the time line -------------------------------------------------------------------------
    def _at(self, t: float, fn) -> None:
        self._scheduled.append(self.session.at(max(0.0, t - self.session.now()), fn))

    def _begin(self, req: Request) -> None:
        from olga.speech import tts

        self.current = req
        ssml = req.ssml or req.text.lstrip().startswith("<speak")
        unit = "clause" if self.player is not None else "sentence"  # live: start sooner
        self._stream = tts.stream(req.text, voice=req.voice, rate=req.rate, pitch=req.pitch,
                                  ssml=ssml, unit=unit)
        self._next_start = self.session.now()
        self._scheduled = []
        self._ended()
        self.last = Spoken(req.id, req.text, self._next_start)
        self._notify()
        self._play_next(first=True)

    def _play_next(self, first: bool = False) -> None:
        from olga.speech.models import get_model

        req = self.current
        if req is None or self._stream is None:
            return
        try:
            part = next(self._stream)
        except StopIteration:
            self._stream = None
            self._at(self._next_start, self._finish)
            return
        start = self._next_start
        # (a model without the control still works when -smoothing is not given)
        kw = {} if req.smoothing is None else {"smoothing": req.smoothing}
        tracks = get_model(req.model).tracks(part, **kw)
        mixer = self.session.mixer
        if mixer is not None:
            known = set(mixer.parameters)
            mixer.add_tracks({k: v for k, v in tracks.items() if k in known}, start,
                             layer="speech")
            self.session.changed()
        soundtrack = getattr(self.session, "soundtrack", None)
        if soundtrack is not None:
            soundtrack.add_utterance(part, start)
        elif self.player is not None:
            if first:
                self.player.start(part)
                self.clock.follow(self.player, start)
            else:
                self.player.enqueue(part)
        if self.last is not None and self.last.id == req.id:
            self.last.add(start - self.last.start, part, tracks)
            self._notify()
        for m in part.marks:
            if req.marks and m.name in req.marks:  # -marks: the mark's own script
                self._at(start + m.time, lambda s=req.marks[m.name]: self.ctx.run_script(s))
            if req.mark:
                script = f"{req.mark} {quote(m.name)}"
                self._at(start + m.time, lambda s=script: self.ctx.run_script(s))
        self._next_start = start + part.duration
        if self.player is None:  # offline: the whole text goes on the time line at once
            self._play_next()
        else:
            self._at(max(start, self._next_start - LOOKAHEAD), self._play_next)

    def _finish(self) -> None:
        req = self.current
        self.current = None
        self._scheduled = []
        self._ended()
        if req is not None and req.command:
            self.ctx.run_script(req.command)
        if self.current is None and self.queue:
            self._begin(self.queue.popleft())


    def _ended(self) -> None:
        if self.last is not None and self.last.active:
            self.last.active = False
            self._notify()

    def _notify(self) -> None:
        for listener in list(speech_listeners(self.session)):
            listener(self.last)


_speakers: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_listeners: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def speech_listeners(session) -> list:
    """The session's list of ``listener(spoken)`` callables (see the module docstring); add to
    it before or after the first ``olga::say``."""
    try:
        return _listeners[session]
    except KeyError:
        return _listeners.setdefault(session, [])


def last_spoken(session) -> Spoken | None:
    """The session's last utterance: the one playing now, else the one played last (None
    before the first ``olga::say``)."""
    sp = _speakers.get(session) if session is not None else None
    return sp.last if sp is not None else None


def speaker(ctx) -> Speaker:
    """The :class:`Speaker` of the context's session (made on first use)."""
    session = ctx.session
    if session is None:
        raise OlgaError("no session: this interpreter only documents the commands")
    sp = _speakers.get(session)
    if sp is None:
        sp = _speakers[session] = Speaker(ctx)
    sp.ctx = ctx
    return sp


def say(ctx, text: str, voice: str = "en", rate: int = 175, pitch: int = 50,
        model: str = "rules", command: str | None = None, mark: str | None = None,
        marks: list | None = None, ssml: bool = False, interrupt: bool = False,
        smoothing: float | None = None) -> int:
    """Say `text`: returns at once (an id); the sound plays and the face follows.

    `-voice` an eSpeak NG voice or language (`en`, `en-us`, `sv`, ...), `-rate` words per
    minute (80-450), `-pitch` 0-100, `-model` the co-articulation model.  `-command` runs when
    the speech has ended.  A second `olga::say` waits for the first; `-interrupt` cuts in
    (as does `olga::stop`).  With `-ssml` (or text starting with `<speak`), `-mark script` is
    called as `script NAME` at each `<mark name="NAME"/>`.

    `-marks {NAME script ...}` runs each mark's own script when its word is spoken (and implies
    `-ssml`): `olga::say "Look at <mark name='m1'/>this oven" -marks {m1 {point right}}`.

    `-smoothing f` is the co-articulation control (0.25-4, default 1 from
    `olga/speech/tables/rules.json`): it scales the time constants of jaw, lip shape and
    tongue (above 1: smoother, fewer short movements); lip and labiodental closures keep their
    timing and always close.
    """
    ctx.require()
    table = None
    if marks is not None:
        if len(marks) % 2:
            raise OlgaError(f"-marks is a list of mark-name and script pairs, got {len(marks)} words")
        table = {str(marks[i]): str(marks[i + 1]) for i in range(0, len(marks), 2)}
        ssml = True
    req = Request(next(_ids), text, voice, rate, pitch, model, command, mark, ssml, table,
                  smoothing)
    return speaker(ctx).say(req, interrupt=interrupt)


def saying(ctx) -> bool:
    """Whether speech is playing or waiting."""
    sp = _speakers.get(ctx.session) if ctx.session is not None else None
    return bool(sp is not None and (sp.busy or sp.queue))


SAY_SPEC = ("text ?-voice v? ?-rate r? ?-pitch p? ?-model rules|cohen-massaro? "
            "?-smoothing f? ?-command script? ?-mark script? ?-marks dict? ?-ssml? ?-interrupt?")


def register(table) -> None:
    """Add ``olga::say`` and ``olga::saying`` to ``table`` and make its ``olga::stop`` also cut
    the speech (idempotent)."""
    table.add("olga::say", SAY_SPEC, say)
    table.add("olga::saying", "", saying)
    row = table.get("olga::stop")
    if getattr(row.func, "speech_aware", False):
        return
    layer_stop = row.func

    def stop(ctx, layer: str | None = None) -> int:
        n = 0
        if layer in (None, "speech") and ctx.session is not None and ctx.session in _speakers:
            n = _speakers[ctx.session].stop()
        return layer_stop(ctx, layer) + n

    stop.speech_aware = True
    table.add("olga::stop", row.spec, stop,
              row.help + "\n\nWithout a layer, or with `speech`, it also cuts the speech "
              "(`olga::say`): the sound stops and waiting utterances are dropped.")
