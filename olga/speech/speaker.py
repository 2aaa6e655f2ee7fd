"""The speech runtime: one :class:`Speaker` per session puts utterances on stage.

Everything that makes a character speak goes through here: ``olga::say`` (the Tcl command,
``olga.speech.commands``), ``olga say -o x.mp4`` and the exporters (``olga.video.export_mp4``,
``olga.export.take.of_speech``).  There is one path from an utterance to the stage,
:func:`put_on_stage`: its articulation tracks go on the session's ``speech`` mixer layer at a
start time, its audio on the session's soundtrack (offline) or to the sound card (live).

The parts
---------

- A **source** (:class:`SpeechSource`) says where the sound comes from: it yields
  :class:`~olga.speech.tts.Utterance` parts (audio plus phoneme segments, words, marks), each on
  its own time base starting at 0.  :class:`TextSource` synthesises text with a TTS backend of
  the registry (``olga.speech.tts``: eSpeak NG, or any backend registered there) sentence by
  sentence (live, the first two cut at clauses when long; ``olga.speech.streaming``, tracks
  continuous across the joins); :class:`UtteranceSource` plays a ready utterance (one
  synthesised whole, or recorded audio with its alignment).  A new kind of speech is a new
  source (or a new TTS backend); the speaker does not change.
- A :class:`Request` is one thing to say: a source, the co-articulation model that turns each
  part into ``{param: Track}`` (or ready ``tracks``), and what to call at its marks and end.
- The :class:`Speaker` of a session (``session.speaker``, made by :meth:`Speaker.of`) plays
  requests one after another: the first part goes on the time line at once, each next part is
  fetched shortly before the previous one ends (:data:`LOOKAHEAD`; offline, all at once) and
  joins it without a gap.  ``stop()`` cuts in.  It records the request being said as a
  :class:`Spoken` (``speaker.last``: the "last utterance" the timeline shows).

Clock and sound.  On a session with a ``soundtrack`` (offline rendering: ``olga.video``) the
audio goes on it at the speech's start time; on a manual clock without one nothing is played;
otherwise an :class:`olga.speech.audio.Player` plays it and the session's clock becomes an
:class:`~olga.speech.audio.AudioClock` that follows the sound card, so the face follows the
audio.  Session time is therefore the audio clock while speech plays.

Events.  ``speaker.subscribe(listener, kinds)`` calls ``listener(event)`` with a
:class:`SpeechEvent` for each of ``kinds`` (default: all):

========== =============================================== ===================================
kind       when the listener is called                     ``event.time`` (session seconds)
========== =============================================== ===================================
start      when a request begins                           its first sound
part       when a part (sentence, clause) joins it          the part's first sound
phoneme    when the phoneme sounds (on the clock)           its onset; ``name`` the phoneme
mark       when the SSML mark is reached (on the clock)     its time; ``name`` the mark
end        when the last sound has ended (on the clock)     the end
cut        when ``stop()`` cuts it                          now
========== =============================================== ===================================

Events "on the clock" are callbacks of the session (``session.at``), fired by ``tick`` at their
time; phoneme events are scheduled only while some listener asks for them.  Units: seconds.
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Protocol

from olga.errors import OlgaError

if TYPE_CHECKING:
    from olga.session import Session
    from olga.speech.audio import AudioClock, Player
    from olga.speech.tts import Utterance

#: fetch the next part this long before the current one ends (seconds)
LOOKAHEAD = 0.25
#: live, the first two sentences are cut at a clause or word to at most this many characters
LIVE_FIRST_CHARS = 120
#: a source whose next part is not ready (yields None) is asked again after this (seconds)
WAIT = 0.02
#: the mixer layer speech plays on
LAYER = "speech"
EVENT_KINDS = frozenset({"start", "part", "phoneme", "mark", "end", "cut"})

_ids = itertools.count(1)


# ---------------------------------------------------------------------------- one path to the stage


def put_on_stage(session: Session, utterance: Utterance, tracks: dict, start: float, *,
                 joins_previous: bool = False, joins_next: bool = False) -> list:
    """Put ``utterance`` on the session's time line at ``start`` (session seconds): its
    ``{param: Track}`` as channels of the ``speech`` layer (parameters the character lacks are
    left out: a character need not have all seven), its audio on ``session.soundtrack`` if the
    session has one.  Returns the channels.  (Live playback is the :class:`Speaker`'s.)

    ``joins_previous``/``joins_next``: the tracks continue the part before / are continued by
    the next (a sentence of a stream, ``olga.speech.streaming.Part``: its tracks reach one
    sample into each neighbour), so they do not fade in / out on that side."""
    channels = []
    mixer = session.mixer
    if mixer is not None:
        known = set(mixer.parameters)
        channels = mixer.add_tracks({k: v for k, v in tracks.items() if k in known}, start,
                                    layer=LAYER, fade_in=0.0 if joins_previous else None,
                                    fade_out=0.0 if joins_next else None)
        session.changed()
    if session.soundtrack is not None:
        session.soundtrack.add_utterance(utterance, start)
    return channels


def say_utterance(session: Session, utterance: Utterance, tracks: dict | None = None,
                  model: str = "rules") -> int:
    """Say a ready ``utterance`` now through the session's speaker, with its ``tracks`` (None:
    ``model`` makes them); offline its audio goes on ``session.soundtrack``.  What the exporters
    use (``olga.video.export_mp4``, ``olga.export.take.of_speech``).  Returns the request id."""
    return Speaker.of(session).say(Request(UtteranceSource(utterance), model, tracks=tracks))


# ---------------------------------------------------------------------------- sources


class SpeechSource(Protocol):
    """Where a request's sound comes from.

    ``text``: what is said (for the record and the timeline).  ``check()`` raises the error
    saying it would raise (bad voice, empty text), so ``olga::say`` fails at once rather than
    when its turn comes.  ``parts(live)`` yields the Utterances in order, each on its own time
    base from 0 (``live``: a player waits for the first part, so shorter parts are better; a
    live source may yield None for "not ready yet": the speaker asks again after :data:`WAIT`
    without blocking the loop);
    the speaker closes the iterator when the request is cut."""

    @property
    def text(self) -> str: ...

    def check(self) -> None: ...

    def parts(self, live: bool) -> Iterator[Utterance | None]: ...


@dataclass
class TextSource:
    """Text synthesised by a TTS backend (``olga.speech.tts``), sentence by sentence offline
    and clause by clause live.  With ``ssml`` (or text starting with ``<speak``) the text is
    SSML (marks, breaks)."""

    text: str
    voice: str = "en"
    rate: int = 175
    pitch: int = 50
    ssml: bool = False
    backend: str = "espeak"

    def check(self) -> None:
        from olga.speech import tts

        tts.check(self.voice, self.rate, self.pitch, backend=self.backend)
        if not self.text.strip():
            raise OlgaError("nothing to say: the text is empty")

    def parts(self, live: bool) -> Iterator[Utterance]:
        from olga.speech import tts

        ssml = self.ssml or self.text.lstrip().startswith("<speak")
        return tts.stream(self.text, voice=self.voice, rate=self.rate, pitch=self.pitch,
                          ssml=ssml, backend=self.backend, unit="clause" if live else "sentence")

    def stream_parts(self, live: bool, model: str, smoothing=None) -> Iterator:
        """The text sentence by sentence with tracks continuous across the joins
        (:class:`olga.speech.streaming.Part`; live the first two sentences are cut at a
        clause if they are long, so the first sound comes sooner)."""
        from olga.speech import sentences, streaming

        ssml = self.ssml or self.text.lstrip().startswith("<speak")
        streaming.check_text(self.text, ssml)

        def pieces() -> Iterator:
            cut = sentences.iter_split(self.text, ssml)
            if live and not ssml:  # the first two (what the first sound waits for) short
                for piece in itertools.islice(cut, 2):
                    for p in sentences.split(piece.text, max_chars=LIVE_FIRST_CHARS):
                        yield sentences.Piece(p.text, p.start + piece.start, p.end + piece.start)
            yield from cut

        utterances = streaming.utterances(pieces(), self.voice, self.rate, self.pitch, ssml,
                                          self.backend)
        return streaming.TrackStream(model, smoothing=smoothing).parts(utterances)


@dataclass
class UtteranceSource:
    """A ready utterance said as one part: synthesised whole, or recorded audio with its
    phoneme alignment."""

    utterance: Utterance

    @property
    def text(self) -> str:
        return self.utterance.text

    def check(self) -> None:
        if self.utterance.samples.size == 0:
            raise OlgaError("nothing to say: the utterance has no samples")

    def parts(self, live: bool) -> Iterator[Utterance]:
        yield self.utterance


# ---------------------------------------------------------------------------- requests and records


@dataclass
class Request:
    """One thing to say.  ``model``: the co-articulation model (``olga.speech.models``) that
    makes each part's tracks, with ``smoothing`` (None: the tables' default); ``tracks``: ready
    ``{param: Track}`` instead (only for a source of one part).  ``on_mark(name)`` runs at each
    SSML mark, ``on_end()`` when the last sound has ended (not when cut)."""

    source: SpeechSource
    model: str = "rules"
    smoothing: float | None = None
    tracks: dict | None = None
    on_mark: Callable[[str], object] | None = None
    on_end: Callable[[], object] | None = None
    id: int = field(default_factory=lambda: next(_ids))

    @property
    def text(self) -> str:
        return self.source.text

    def check(self) -> None:
        """Raise now what saying it would raise later (bad model, control, voice, text)."""
        from olga.speech import rules
        from olga.speech.models import get_model

        get_model(self.model)
        rules.smoothing_factor(rules.config(), self.smoothing)
        self.source.check()

    def parts(self, live: bool) -> Iterator:
        """What the speaker plays: the source's sentences with tracks continuous across the
        joins (``olga.speech.streaming.Part``) where the source can give them (text, no ready
        tracks), else its Utterances."""
        stream = getattr(self.source, "stream_parts", None)
        if stream is not None and self.tracks is None:
            return stream(live, self.model, self.smoothing)
        return self.source.parts(live)

    def tracks_of(self, part: Utterance) -> dict:
        if self.tracks is not None:
            return self.tracks
        from olga.speech.models import get_model

        # (a model without the control still works when no smoothing is asked for)
        kw = {} if self.smoothing is None else {"smoothing": self.smoothing}
        return get_model(self.model).tracks(part, **kw)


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
    by its offset (samples at or before the previous part's last time, to 1 ns, are dropped)."""
    import numpy as np

    from olga.anim.track import Track

    times: dict[str, list] = {}
    values: dict[str, list] = {}
    for offset, tracks in parts:
        for name, tr in tracks.items():
            t = tr.times + offset
            ts, vs = times.setdefault(name, []), values.setdefault(name, [])
            if ts:
                # a grid point at the join comes in both parts, computed from two offsets: the
                # same time to rounding (1e-12 s), kept once
                keep = t > ts[-1][-1] + 1e-9
                t = t[keep]
                v = tr.values[keep]
            else:
                v = tr.values
            if t.size:
                ts.append(t)
                vs.append(v)
    return {name: Track(np.concatenate(times[name]), np.concatenate(values[name]))
            for name in times}


@dataclass(frozen=True)
class SpeechEvent:
    """What a listener is told (see the module docstring): ``kind``, the request's ``id``,
    ``time`` on the session clock (seconds), ``name`` (the phoneme or mark; "" otherwise) and
    the request's :class:`Spoken` record."""

    kind: str
    id: int
    time: float
    name: str = ""
    spoken: Spoken | None = None


# ---------------------------------------------------------------------------- the speaker


class Speaker:
    """The speech of one session: what is said now, what waits, the player.  Made on first use
    by :meth:`of`; lives in ``session.speaker``."""

    def __init__(self, session: Session):
        self.session = session
        self.queue: deque[Request] = deque()
        self.current: Request | None = None
        # Utterances (None: not ready yet), or a text's streamed Parts
        self._parts: Iterator | None = None
        self._scheduled: list[int] = []
        self._next_start = 0.0  # session time at which the next part starts
        self._listeners: list[tuple[Callable[[SpeechEvent], object], frozenset]] = []
        self.player: Player | None = None
        self.clock: AudioClock | None = None
        self._output_ready = False
        #: the request playing now or the one played last (:class:`Spoken`), None before any
        self.last: Spoken | None = None

    def _prepare_output(self) -> None:
        """At the first request: decide where the sound goes (see the module docstring).  Live,
        the session's clock becomes an AudioClock that follows the player."""
        if self._output_ready:
            return
        self._output_ready = True
        from olga.anim.clock import ManualClock

        session = self.session
        if session.soundtrack is None and not isinstance(session.clock, ManualClock):
            from olga.speech.audio import AudioClock, Player

            self.player = Player()
            clock = session.clock
            if not isinstance(clock, AudioClock):
                clock = AudioClock(clock)
                session.clock = clock
            self.clock = clock

    @classmethod
    def of(cls, session: Session) -> Speaker:
        """The session's speaker, made on first use (making it changes nothing: the clock and
        the player are chosen at the first request)."""
        if session.speaker is None:
            session.speaker = cls(session)
        return session.speaker

    # -- listeners -----------------------------------------------------------------------------
    def subscribe(self, listener: Callable[[SpeechEvent], object],
                  kinds=EVENT_KINDS) -> Callable[[], None]:
        """Call ``listener(event)`` for events of ``kinds``; returns a function that stops it."""
        kinds = frozenset(kinds)
        if not kinds <= EVENT_KINDS:
            raise OlgaError(f"unknown speech event kinds {sorted(kinds - EVENT_KINDS)}: "
                            f"must be among {', '.join(sorted(EVENT_KINDS))}")
        entry = (listener, kinds)
        self._listeners.append(entry)

        def unsubscribe() -> None:
            if entry in self._listeners:
                self._listeners.remove(entry)

        return unsubscribe

    def _wants(self, kind: str) -> bool:
        return any(kind in kinds for _, kinds in self._listeners)

    def _emit(self, kind: str, req: Request, time: float, name: str = "") -> None:
        if not self._listeners:
            return
        spoken = self.last if self.last is not None and self.last.id == req.id else None
        event = SpeechEvent(kind, req.id, float(time), name, spoken)
        for listener, kinds in list(self._listeners):
            if kind in kinds:
                listener(event)

    # -- requests ------------------------------------------------------------------------------
    def say(self, req: Request, interrupt: bool = False) -> int:
        """Say ``req`` after what is being said (``interrupt``: instead of it); returns its id.
        Errors of the request (bad voice, empty text, unknown model) are raised now."""
        req.check()
        self._prepare_output()
        if interrupt:
            self.stop()
        if self.current is None:
            self._begin(req)
        else:
            self.queue.append(req)
        return req.id

    def stop(self) -> int:
        """Cut the speech: the current utterance fades out, the queue is emptied.  Returns how
        many requests were cut."""
        n = len(self.queue) + (self.current is not None)
        for ident in self._scheduled:
            self.session.cancel_at(ident)
        self._scheduled = []
        self.queue.clear()
        if self._parts is not None:
            close = getattr(self._parts, "close", None)
            if close is not None:
                close()
            self._parts = None
        cut = self.current
        if cut is not None and self.session.mixer is not None:
            self.session.mixer.stop(LAYER, self.session.now())
            self.session.changed()
        self.current = None
        self._ended()
        if cut is not None:
            self._emit("cut", cut, self.session.now())
        if self.player is not None:
            self.player.stop()
            if self.clock is not None and self.clock.following:
                self.clock.release()
        return n

    @property
    def busy(self) -> bool:
        """Whether a request is being said."""
        return self.current is not None

    @property
    def saying(self) -> bool:
        """Whether speech is playing or waiting."""
        return self.busy or bool(self.queue)

    # -- the time line -------------------------------------------------------------------------
    def _at(self, t: float, fn) -> None:
        self._scheduled.append(self.session.at(max(0.0, t - self.session.now()), fn))

    def _begin(self, req: Request) -> None:
        self.current = req
        self._parts = req.parts(live=self.player is not None)
        self._next_start = self.session.now()
        self._scheduled = []
        self._ended()
        self.last = Spoken(req.id, req.text, self._next_start)
        self._emit("start", req, self._next_start)
        self._play_next(first=True)

    def _play_next(self, first: bool = False, waited: bool = False) -> None:
        # offline every part goes on the time line now, one after another (a loop: a text of
        # a thousand sentences recursed a thousand deep, a RecursionError inside olga::say)
        while self._play_one(first, waited):
            first = waited = False

    def _play_one(self, first: bool, waited: bool) -> bool:
        """Put the source's next part on the time line; True if the next one is to follow at
        once (offline), False when it is scheduled, waited for, or there is none."""
        req = self.current
        if req is None or self._parts is None:
            return False
        try:
            part = next(self._parts)
        except StopIteration:
            self._parts = None
            end = self._next_start
            self._at(end, lambda: self._finish(end))
            return False
        # (the clock itself: inside a callback session.now() is its due time, which lags)
        if part is None:  # not ready yet (a recording being aligned): ask again shortly
            self._at(self.session.clock.now() + WAIT, lambda: self._play_next(first, True))
            return False
        # a first part that kept us waiting starts now; one that was ready starts where it was
        # planned (a BML block's sync points were computed from that start)
        if first and waited and self.session.clock.now() > self._next_start:
            self._next_start = self.session.clock.now()
            if self.last is not None and not self.last.parts:
                self.last.start = self._next_start
        start = self._next_start
        from olga.speech.streaming import Part

        after = before = False
        if isinstance(part, Part):  # a streamed sentence: its tracks continue its neighbours'
            after, before = part.index > 0, not part.last
            tracks = part.tracks()
            part = part.utterance
        else:
            tracks = req.tracks_of(part)
        put_on_stage(self.session, part, tracks, start, joins_previous=after, joins_next=before)
        if self.session.soundtrack is None and self.player is not None:
            if first:
                self.player.start(part)
                if self.clock is not None:
                    self.clock.follow(self.player, start)
            else:
                self.player.enqueue(part)
        if self.last is not None and self.last.id == req.id:
            self.last.add(start - self.last.start, part, tracks)
        self._emit("part", req, start, part.text)
        if self._wants("phoneme"):
            for seg in part.segments:
                self._at(start + seg.start,
                         lambda t=start + seg.start, p=seg.phoneme: self._emit("phoneme", req, t, p))
        for m in part.marks:
            self._at(start + m.time, lambda t=start + m.time, n=m.name: self._mark(req, t, n))
        self._next_start = start + part.duration
        if self.player is None:  # offline: the whole text goes on the time line at once
            return True
        self._at(max(start, self._next_start - LOOKAHEAD), self._play_next)
        return False

    def _mark(self, req: Request, t: float, name: str) -> None:
        self._emit("mark", req, t, name)
        if req.on_mark is not None:
            req.on_mark(name)

    def _finish(self, end: float) -> None:
        req = self.current
        self.current = None
        self._scheduled = []
        self._ended()
        if req is not None:
            self._emit("end", req, end)
            if req.on_end is not None:
                req.on_end()
        if self.current is None and self.queue:
            self._begin(self.queue.popleft())

    def _ended(self) -> None:
        if self.last is not None and self.last.active:
            self.last.active = False


def last_spoken(session: Session | None) -> Spoken | None:
    """The session's last utterance: the one playing now, else the one played last (None
    before the first request)."""
    if session is None or session.speaker is None:
        return None
    return session.speaker.last
