"""Long texts, sentence by sentence: synthesis, tracks, and what the exporters are handed.

A text is cut into sentences (:mod:`olga.speech.sentences`); each is synthesised on its own
(:func:`utterances`), so a text of any length is held in memory a few sentences at a time, and
the first sound is ready as soon as the first sentence is.  :class:`TrackStream` turns the
sentences into :class:`Part` s: each part's articulation on the **whole text's** time line,
continuous across the joins.

Continuity.  The co-articulation models look around a segment: interpolation of undefined
targets to the nearest defined ones, the closure widening, a low-pass of up to ~1 s reach at
the largest smoothing, the landmark search on the waveform.  A part's tracks are therefore
computed on a *window*: the part with at least :data:`CONTEXT` seconds of the sentences before
and after it, joined into one utterance (``olga.speech.tts.concatenate``), on the whole text's
sample grid (``phase``: the window starts between two track samples).  Only the part's own
samples are kept.  So the tracks at a join are those of the sentences said as one utterance
(tested to the JSON's rounding), not two utterances that each return to rest.

Time.  Everything is counted in audio samples: part ``i`` starts on sample
``first_sample = sum of the earlier parts' samples``, its times are ``first_sample /
sample_rate`` plus its own; track sample ``k`` is at ``k / rate`` of the whole text and belongs
to the part whose audio holds that instant (the last part also the sample at its very end, as
``olga.speech.rules.grid`` of the whole would).  Parts join without gaps: a sentence after the
first gets a pause segment for its leading silence, and every sentence but the last the pause
the backend makes between sentences of one text (:func:`sentence_pause`, measured once per voice
and rate), so the speech keeps its rhythm.

Units: seconds, samples, Hz; tracks in the parameters' units.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from olga.errors import OlgaError
from olga.speech import tts
from olga.speech.sentences import MAX_CHARS, Piece, iter_split, split
from olga.speech.tts import Segment, Utterance

#: seconds of neighbouring speech a part's tracks are computed with, on each side
CONTEXT = 1.0
#: characters of text the streamed path takes (the whole-text path: ``ssml.MAX_TEXT``)
MAX_STREAM_TEXT = 5_000_000


def check_text(text: str, ssml: bool = False) -> str:
    """:func:`olga.speech.ssml.check_text` with the streamed path's limit."""
    from olga.speech import ssml as ssml_mod

    if isinstance(text, str) and len(text) > MAX_STREAM_TEXT:
        raise ssml_mod.SpeechInputError(f"the text has {len(text)} characters; at most "
                                        f"{MAX_STREAM_TEXT} are spoken in one stream")
    if isinstance(text, str) and len(text) > ssml_mod.MAX_TEXT:
        ssml_mod.check_text(text[:ssml_mod.MAX_TEXT], False)  # encoding, without the length
        tail = text[ssml_mod.MAX_TEXT:]
        try:
            tail.encode("utf-8")
        except UnicodeEncodeError as exc:
            raise ssml_mod.SpeechInputError(
                f"the text is not valid UTF-8 (at character {ssml_mod.MAX_TEXT + exc.start + 1})"
            ) from None
        if ssml:
            ssml_mod.check_ssml(text)
        return text
    return ssml_mod.check_text(text, ssml)


def pieces(text: str, ssml: bool = False, max_chars: int = MAX_CHARS) -> list[Piece]:
    """The sentences of ``text`` (checked first; :func:`olga.speech.sentences.split`)."""
    check_text(text, ssml)
    if not text.strip():
        raise OlgaError("nothing to say: the text is empty")
    return split(text, ssml=ssml, max_chars=max_chars)


@lru_cache(maxsize=32)
def sentence_pause(backend: str, voice: str, rate: int, pitch: int) -> int:
    """Samples of silence the backend puts between two sentences of one text, beyond the
    pause it ends a text with: ``len("No. No.") - 2 len("No.")`` (eSpeak NG: 0.86 s at 80 wpm,
    0.29 s at 175, 0.04 s at 450; 0 for a backend that joins sentences without a pause)."""
    be = tts.get_backend(backend)
    one = be.synthesize("No.", voice=voice, rate=rate, pitch=pitch)
    two = be.synthesize("No. No.", voice=voice, rate=rate, pitch=pitch)
    return max(0, int(two.samples.shape[0]) - 2 * int(one.samples.shape[0]))


def joinable(u: Utterance, lead: bool, pad: int) -> Utterance:
    """``u`` made to join its neighbours without gaps: with ``lead``, a pause segment over
    the silence before its first segment; ``pad`` samples of silence at its end (the
    sentence pause), added to its last pause segment (or as a new one); the segments always
    end on its last sample."""
    segs = list(u.segments)
    samples = u.samples
    if pad > 0:
        samples = np.concatenate([samples, np.zeros(pad, dtype=samples.dtype)])
    duration = samples.shape[0] / float(u.sample_rate)
    if segs:
        if lead and segs[0].start > 0:
            segs.insert(0, Segment("_", 0.0, segs[0].start, raw="_"))
        last = segs[-1]
        if last.end < duration:
            if last.is_pause:
                segs[-1] = replace(last, end=duration)
            else:
                segs.append(Segment("_", last.end, duration, raw="_"))
    sentences = tuple(replace(b, end=duration) if i == len(u.sentences) - 1 else b
                      for i, b in enumerate(u.sentences))
    return replace(u, samples=samples, segments=tuple(segs), sentences=sentences)


def utterances(parts: Iterable[Piece], voice: str = "en", rate: int = 175, pitch: int = 50,
               ssml: bool = False, backend: str = tts.DEFAULT_BACKEND) -> Iterator[Utterance]:
    """Each piece (a list, or an iterator such as :func:`olga.speech.sentences.iter_split`)
    synthesised when it is asked for, made :func:`joinable`, with ``offset`` its start in the
    whole text (seconds, on its first sample).  Pieces that give no sound (only punctuation)
    are left out."""
    name, voice = tts.parse_voice(voice, backend)
    be = tts.get_backend(name)
    be.check(voice, rate, pitch)
    pause = None
    n_samples = 0
    first = True
    source = iter(parts)
    piece = next(source, None)
    while piece is not None:
        following = next(source, None)
        u = be.synthesize(piece.text, voice=voice, rate=rate, pitch=pitch, ssml=ssml)
        piece, last = following, following is None
        if u.samples.size == 0:
            continue
        if pause is None:
            pause = 0 if last and first else sentence_pause(name, voice, rate, pitch)
        u = joinable(u, lead=not first, pad=0 if last else pause)
        yield replace(u, offset=n_samples / float(u.sample_rate))
        n_samples += int(u.samples.shape[0])
        first = False


def _ceil_index(t: float, rate: float) -> int:
    """The first track sample ``k`` with ``k / rate >= t``."""
    return int(math.ceil(t * rate - 1e-9))


@dataclass(frozen=True)
class Part:
    """One sentence of a stream, on the whole text's time line.

    ``utterance``: its sound and segments on its own time base (from 0; ``offset`` = its start
    in seconds); ``first_sample``: its first sample's index in the whole text's audio;
    ``index`` of ``count`` pieces (``count`` 0: unknown); ``last``: no part follows.  Tracks
    at ``rate`` Hz: the whole text's samples ``k0 <= k < k1`` are this part's own;
    ``values (m, 7)`` (PARAMETERS order) hold samples ``lo .. lo + m - 1``, one more on each
    side where there is one (so a part's curve reaches into its neighbours' first samples and
    parts played one after another interpolate across the join)."""

    index: int
    count: int
    utterance: Utterance
    first_sample: int
    rate: float
    k0: int
    k1: int
    lo: int
    values: np.ndarray
    last: bool

    @property
    def sample_rate(self) -> int:
        return int(self.utterance.sample_rate)

    @property
    def start(self) -> float:
        """Seconds from the start of the text to this part's first sample."""
        return self.first_sample / float(self.sample_rate)

    @property
    def samples(self) -> int:
        return int(self.utterance.samples.shape[0])

    @property
    def end(self) -> float:
        return (self.first_sample + self.samples) / float(self.sample_rate)

    def own_times(self) -> np.ndarray:
        """``(k1 - k0,)``: the whole text's times ``k / rate`` of the part's own samples."""
        return np.arange(self.k0, self.k1) / self.rate

    def own_values(self) -> np.ndarray:
        """``(k1 - k0, 7)``: the values at :meth:`own_times`."""
        return self.values[self.k0 - self.lo:self.k1 - self.lo]

    def segments(self) -> list[Segment]:
        """The part's phoneme segments on the whole text's time line."""
        t0 = self.start
        return [replace(s, start=s.start + t0, end=s.end + t0) for s in self.utterance.segments]

    def tracks(self) -> dict:
        """``{param: Track}`` on the part's own time base (0 = its first sample), over every
        sample it holds (from one before its first own sample to one after its last)."""
        from olga.speech.rules import tracks_from_values

        times = np.arange(self.lo, self.lo + self.values.shape[0]) / self.rate - self.start
        return tracks_from_values(times, self.values)


def _padded_front(u: Utterance, pad: int) -> Utterance:
    """``u`` after ``pad`` samples of silence (a pause segment over them)."""
    dt = pad / float(u.sample_rate)
    segs = tuple(replace(s, start=s.start + dt, end=s.end + dt) for s in u.segments)
    return replace(u, samples=np.concatenate([np.zeros(pad, u.samples.dtype), u.samples]),
                   segments=(Segment("_", 0.0, dt, raw="_"), *segs),
                   words=tuple(replace(w, start=w.start + dt, end=w.end + dt) for w in u.words),
                   sentences=(), marks=())


def _crop(u: Utterance, a: int, b: int) -> Utterance:
    """Samples ``a:b`` of ``u`` with the segments and words over them (cut at the ends)."""
    n = int(u.samples.shape[0])
    if a <= 0 and b >= n:
        return u
    sr = float(u.sample_rate)
    t0, t1 = a / sr, b / sr

    def cut(items):
        return tuple(replace(x, start=max(x.start, t0) - t0, end=min(x.end, t1) - t0)
                     for x in items if x.end > t0 and x.start < t1)

    return replace(u, samples=u.samples[a:b], segments=cut(u.segments), words=cut(u.words),
                   sentences=(), marks=())


def _reach(model, smoothing) -> float:
    """Seconds of context the model needs on each side (its longest smoothing kernel)."""
    from olga.speech import rules

    cfg = getattr(model, "cfg", None) or rules.config()
    factor = rules.smoothing_factor(cfg, smoothing)
    tau = max(cfg["smoothing_ms"].values()) / 1000.0 * factor
    return 7.0 * tau + 0.2


class TrackStream:
    """Parts with tracks continuous across the joins (see the module docstring).

    ``model``: a co-articulation model's name (``olga.speech.models``); ``rate``: track
    samples per second; ``smoothing``: the co-articulation control; ``context``: seconds of
    neighbouring speech each part is computed with (at least the model's reach)."""

    def __init__(self, model: str = "rules", rate: float = 200.0, smoothing=None,
                 context: float = CONTEXT):
        from olga.speech.models import get_model

        self.model = get_model(model)
        self.rate = float(rate)
        self.smoothing = smoothing
        self.context = max(float(context), _reach(self.model, smoothing))

    def parts(self, utterances: Iterable[Utterance], count: int = 0) -> Iterator[Part]:
        """A :class:`Part` for each utterance, in order; it waits for :attr:`context`
        seconds of the next ones before it gives a part."""
        source = iter(utterances)
        left: deque[tuple[int, Utterance]] = deque()
        ahead: deque[tuple[int, Utterance]] = deque()
        n_samples = 0
        exhausted = False

        def pull() -> bool:
            nonlocal n_samples, exhausted
            try:
                u = next(source)
            except StopIteration:
                exhausted = True
                return False
            ahead.append((n_samples, u))
            n_samples += int(u.samples.shape[0])
            return True

        def seconds(items) -> float:
            return sum(u.duration for _, u in items)

        index = 0
        pull()
        while ahead:
            while not exhausted and seconds(list(ahead)[1:]) < self.context:
                pull()
            last = exhausted and len(ahead) == 1
            yield self._part(list(left), list(ahead), index, count, last)
            left.append(ahead.popleft())
            while len(left) > 1 and seconds(list(left)[1:]) >= self.context:
                left.popleft()
            index += 1

    def _part(self, left, ahead, index: int, count: int, last: bool) -> Part:
        window = left + ahead
        sr = float(window[0][1].sample_rate)
        rate = self.rate
        first, cur = ahead[0]
        base = window[0][0]  # the window's first sample in the whole text
        joined = tts.concatenate([u for _, u in window]) if len(window) > 1 else window[0][1]
        # only `context` seconds of the neighbours are needed: crop the window to them, its
        # start on the landmark finder's 1 ms frames of the whole text (it reads the waveform
        # in frames from the utterance's first sample), silence before it where it cannot be
        hop = max(1, int(round(0.001 * sr)))
        reach = int(math.ceil(self.context * sr))
        a = max(0, first - base - reach)
        a -= (base + a) % hop
        b = min(int(joined.samples.shape[0]), first - base + int(cur.samples.shape[0]) + reach)
        if a < 0:
            joined = _padded_front(joined, -a)
            b -= a
            a = 0
        joined = _crop(joined, a, b)
        base += a
        w0 = base / sr
        k_first = _ceil_index(w0, rate)
        phase = min(max(k_first / rate - w0, 0.0), (1.0 - 1e-9) / rate)
        kw = {} if self.smoothing is None else {"smoothing": self.smoothing}
        _times, values = self.model.values(joined, rate, phase=phase, **kw)
        start, end = first / sr, (first + cur.samples.shape[0]) / sr
        k0 = _ceil_index(start, rate)
        k1 = int(math.floor(end * rate + 1e-9)) + 1 if last else _ceil_index(end, rate)
        lo = max(k0 - 1, 0)
        hi = k1 - 1 if last else k1  # inclusive
        hi = min(hi, k_first + values.shape[0] - 1)
        rows = np.ascontiguousarray(values[lo - k_first:hi - k_first + 1])
        return Part(index, count, cur, first, rate, k0, k1, lo, rows, last)


def stream(text: str, voice: str = "en", rate: int = 175, pitch: int = 50, ssml: bool = False,
           backend: str = tts.DEFAULT_BACKEND, model: str = "rules", track_rate: float = 200.0,
           smoothing=None, max_chars: int = MAX_CHARS,
           count: bool = True) -> tuple[int, Iterator[Part]]:
    """``(number of sentences, parts)`` of ``text``: the whole path from text to
    :class:`Part` s, sentence by sentence.  Errors of the input (text, voice, rate, model)
    are raised here, before the first sentence is synthesised.  ``count`` False: the text is
    cut as it is read (:func:`olga.speech.sentences.iter_split`; the first sentence comes
    sooner) and the number is 0 (unknown)."""
    if ssml is False and isinstance(text, str) and text.lstrip().startswith("<speak"):
        ssml = True
    check_text(text, ssml)
    if not text.strip():
        raise OlgaError("nothing to say: the text is empty")
    name, v = tts.parse_voice(voice, backend)
    tts.get_backend(name).check(v, rate, pitch)
    tracks = TrackStream(model, track_rate, smoothing)
    if count:
        cut: Iterable[Piece] = split(text, ssml=ssml, max_chars=max_chars)
        n = len(cut)  # type: ignore[arg-type]
    else:
        cut, n = iter_split(text, ssml=ssml, max_chars=max_chars), 0
    return n, tracks.parts(utterances(cut, voice, rate, pitch, ssml, backend), n)


def sentence_count(text: str, ssml: bool = False, max_chars: int = MAX_CHARS) -> int:
    """How many pieces :func:`stream` cuts ``text`` into (a pass over the whole text: what a
    progress bar asks for once the first sentence is out, not before)."""
    if ssml is False and isinstance(text, str) and text.lstrip().startswith("<speak"):
        ssml = True
    return len(split(text, ssml=ssml, max_chars=max_chars))


def collect(parts: Iterable[Part]) -> tuple[Utterance, dict]:
    """The parts joined: one Utterance and ``{param: Track}`` on the whole text's grid (what
    the exporters that need the whole take, a glb or a TextGrid, are given)."""
    from olga.speech.rules import tracks_from_values

    utts, times, values = [], [], []
    for p in parts:
        utts.append(p.utterance)
        times.append(p.own_times())
        values.append(p.own_values())
    if not utts:
        raise OlgaError("nothing was said")
    u = replace(tts.concatenate(utts), offset=0.0)
    return u, tracks_from_values(np.concatenate(times), np.concatenate(values))
