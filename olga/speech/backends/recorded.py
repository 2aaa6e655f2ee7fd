"""A recording as an :class:`~olga.speech.tts.Utterance`: with its transcript (forced
alignment), alone (phone decoding), or with a Praat TextGrid (a hand alignment).

- :func:`read` ``(path)``: any audio file PyAV reads (WAV, FLAC, MP3, OGG, ...; raw 16-bit
  16 kHz PCM for ``.raw``/``.pcm``), mixed down to mono ``int16``; its own sample rate is kept
  (the recording is the clock: the Utterance plays it as it is);
- :func:`align` ``(audio, text)``: PocketSphinx 5 forced alignment (the bundled en-US model;
  cmudict, eSpeak NG for words it does not list): words -> ARPAbet phones with times ->
  the inventory (``tables/arpabet.tsv``);
- :func:`recognize` ``(audio)``: PocketSphinx phone decoding (the bundled phone language
  model), no transcript needed: phones -> the inventory; no words;
- :func:`from_textgrid` ``(audio, textgrid)``: the phones (and words) of a TextGrid
  (``olga.speech.textgrid``).

``audio`` is a path or ``(samples, sample_rate)``.  PocketSphinx hears a 16 kHz copy
(:func:`resample`).  Times: seconds from the start of the recording; phone times come in
10 ms frames.  ``info["alignment"] = "sphinx"`` picks the ``sphinx`` table of ``rules.json``
and lets the closures find their edges on the waveform, as for every source.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from olga.errors import OlgaError
from olga.speech.tts import Boundary, Segment, Utterance

RAW_SUFFIXES = (".raw", ".pcm")
MAX_SECONDS = 3600.0


def read(path) -> tuple[np.ndarray, int]:
    """``(samples (k,) int16 mono, sample_rate)`` of an audio file (see the module docstring)."""
    p = Path(path)
    if not p.is_file():
        raise OlgaError(f"{p}: no such audio file")
    if p.suffix.lower() in RAW_SUFFIXES:
        data = p.read_bytes()
        if len(data) % 2:
            raise OlgaError(f"{p}: raw audio must be 16-bit samples (an even number of bytes)")
        return np.frombuffer(data, "<i2").copy(), 16000
    if p.suffix.lower() == ".wav":
        try:
            return _read_wav(p)
        except (OlgaError, EOFError, ValueError):
            pass  # not plain PCM: let PyAV try (float WAV, A-law, ...)
    return _read_av(p)


def _read_wav(p: Path) -> tuple[np.ndarray, int]:
    import wave

    try:
        with wave.open(str(p), "rb") as w:
            sr, ch, width, n = w.getframerate(), w.getnchannels(), w.getsampwidth(), w.getnframes()
            data = w.readframes(n)
    except wave.Error as exc:
        raise OlgaError(f"{p}: not a PCM WAV file ({exc})") from exc
    if width == 2:
        x = np.frombuffer(data, "<i2").astype(np.float32)
    elif width == 1:
        x = (np.frombuffer(data, np.uint8).astype(np.float32) - 128.0) * 256.0
    elif width == 4:
        x = np.frombuffer(data, "<i4").astype(np.float32) / 65536.0
    elif width == 3:
        b = np.frombuffer(data, np.uint8).reshape(-1, 3).astype(np.int32)
        v = (b[:, 0] | (b[:, 1] << 8) | (b[:, 2] << 16))
        x = (np.where(v >= 1 << 23, v - (1 << 24), v) / 256.0).astype(np.float32)
    else:
        raise OlgaError(f"{p}: {8 * width}-bit WAV is not supported")
    return _mono16(x.reshape(-1, ch), sr, p)


def _read_av(p: Path) -> tuple[np.ndarray, int]:
    import av

    try:
        with av.open(str(p)) as container:
            streams = container.streams.audio
            if not streams:
                raise OlgaError(f"{p}: no audio stream in the file")
            stream = streams[0]
            sr = int(stream.rate or stream.codec_context.sample_rate)
            chunks = []
            for frame in container.decode(stream):
                a = frame.to_ndarray()
                if a.dtype.kind == "f":
                    a = a * 32768.0
                elif a.dtype == np.int32:
                    a = a / 65536.0
                if frame.format.is_planar:
                    a = a.T  # (samples, channels)
                else:
                    a = a.reshape(-1, len(frame.layout.channels))
                chunks.append(a.astype(np.float32))
    except av.error.FFmpegError as exc:
        raise OlgaError(f"{p}: cannot read this audio file ({exc})") from exc
    if not chunks:
        raise OlgaError(f"{p}: the audio stream is empty")
    return _mono16(np.concatenate(chunks), sr, p)


def _mono16(x: np.ndarray, sr: int, where) -> tuple[np.ndarray, int]:
    if not 4000 <= sr <= 192000:
        raise OlgaError(f"{where}: sample rate {sr} Hz is out of range (4000-192000)")
    mono = x.mean(axis=1) if x.ndim == 2 else x
    if not np.all(np.isfinite(mono)):
        raise OlgaError(f"{where}: the audio holds NaN or infinite samples")
    if mono.size / sr > MAX_SECONDS:
        raise OlgaError(f"{where}: {mono.size / sr:.0f} s of audio; at most {MAX_SECONDS:.0f} s")
    return np.clip(np.round(mono), -32768, 32767).astype(np.int16), int(sr)


def resample(samples: np.ndarray, sample_rate: int, target: int) -> np.ndarray:
    """``int16`` audio at ``target`` Hz (polyphase, anti-aliased)."""
    if sample_rate == target:
        return np.ascontiguousarray(samples, np.int16)
    from math import gcd

    from scipy.signal import resample_poly

    g = gcd(int(sample_rate), int(target))
    y = resample_poly(samples.astype(np.float32), target // g, sample_rate // g)
    return np.clip(np.round(y), -32768, 32767).astype(np.int16)


def _audio(audio) -> tuple[np.ndarray, int, str]:
    if isinstance(audio, (str, Path)):
        samples, sr = read(audio)
        return samples, sr, str(audio)
    try:
        samples, sr = audio
    except (TypeError, ValueError):
        raise OlgaError("audio must be a file path or (samples, sample_rate)") from None
    x = np.asarray(samples)
    if x.ndim != 1 or x.size == 0:
        raise OlgaError(f"audio samples must be a non-empty 1-D array, got shape {x.shape}")
    if x.dtype.kind == "f":
        if not np.all(np.isfinite(x)):
            raise OlgaError("audio samples hold NaN or infinite values")
        x = np.clip(np.round(x * 32768.0 if np.abs(x).max() <= 1.0 else x), -32768, 32767)
    return x.astype(np.int16), int(sr), ""


def _check_audio(samples: np.ndarray, sr: int, where: str) -> None:
    if samples.size < sr * 0.05:
        raise OlgaError(f"{where or 'audio'}: {samples.size / sr * 1000:.0f} ms of audio is too "
                        f"short to hear speech in")


# -- forced alignment ------------------------------------------------------------------------

def align(audio, text: str, info: dict | None = None, check: bool = True) -> Utterance:
    """The recording aligned with its transcript (see the module docstring).  ``check``:
    refuse a transcript whose words the recording does not say where the alignment had to put
    them (:func:`misfits`: a wrong or shuffled transcript that PocketSphinx still forced
    through); the Utterance's ``info["word_fit"]`` holds each word's score either way."""
    from olga.speech.backends import sphinx

    samples, sr, where = _audio(audio)
    _check_audio(samples, sr, where)
    if not np.any(samples):
        raise OlgaError(f"{where or 'the audio'}: the recording is silent (every sample is 0): "
                        f"there is no speech to align the transcript with")
    words = sphinx.words_of(text)
    if not words:
        raise OlgaError(f"nothing to align with{' ' + where if where else ''}: the transcript "
                        f"{text!r} has no words")
    x16 = sphinx.noise_floor(resample(samples, sr, sphinx.SAMPLE_RATE))
    found = _align_items(x16, words, text, {})
    if isinstance(found, _Lost):  # the narrow beams lost the path: the wide ones
        found = _align_items(x16, words, text, sphinx.WIDE_BEAMS)
    if isinstance(found, _Lost):
        raise OlgaError(found.message(where or "the audio", words, samples.size / sr))
    items, scores = found
    fit = word_fit(x16, scores)
    bad = misfits(fit)
    if bad and check:
        raise OlgaError(_misfit_message(where or "the audio", bad))
    base = {"backend": "sphinx-align", "alignment": "sphinx", "rate": 175,
            "source": where, "word_fit": [round(f.score, 1) for f in fit]}
    u = _utterance(samples, sr, items, text, dict(base, **(info or {})))
    segs, words_ = stops_after_pauses(samples, sr, u.segments, u.words)
    return replace(u, segments=segs, words=words_)


class _Lost:
    """Where a forced alignment lost its way: the transcript's words it had followed (from the
    start) and the time it had reached, and which pass lost it."""

    def __init__(self, reached: list[str], until_s: float, phones: bool = False):
        self.reached, self.until_s, self.phones = reached, until_s, phones

    def message(self, where: str, words: list[str], duration: float) -> str:
        head = f"{where}: PocketSphinx found no alignment of the transcript with the audio"
        if self.phones:
            return (f"{head}: the words were found, but not the phones inside them (the "
                    f"recording is {duration:.2f} s long; is it cut inside a word?)")
        k = len(self.reached)
        def some(ws: list[str]) -> str:
            return " ".join(ws[:4]) + (" ..." if len(ws) > 4 else "")

        if k == 0:
            return (f"{head}: no path through the words {some(words)!r} fits the "
                    f"{duration:.2f} s of the recording; is the transcript what is said in it?")
        rest = some(words[k:])
        return (f"{head}: it followed the words up to {words[k - 1]!r} (word {k} of "
                f"{len(words)}, until {self.until_s:.2f} s of {duration:.2f} s) and then "
                f"lost them at {rest!r}; is the transcript what is said in the recording?")


def _align_items(x16: np.ndarray, words: list[str], text: str,
                 beams: dict) -> tuple[list, list] | _Lost:
    """PocketSphinx's word pass, then its phone (state) pass, on the 16 kHz audio:
    ``([(word or None, [(arpabet, start_s, end_s)])], [(word, first_frame, last_frame,
    acoustic_score)])`` (the items, and the word pass's words with their acoustic log scores
    in PocketSphinx's log base), or where the path was lost (:class:`_Lost`).  The word pass
    counts only when it found every word of the transcript in order: where it loses its way
    PocketSphinx still gives the path it had (the words up to there), which would be an
    alignment of part of the text."""
    from olga.speech.backends import sphinx

    with sphinx.shared("align", sphinx.SAMPLE_RATE, **beams) as dec:
        for w in dict.fromkeys(words):
            sphinx.pronounce(dec, w)
            sphinx.add_variants(dec, w)
        try:
            dec.set_align_text(" ".join(words))
        except (RuntimeError, ValueError) as exc:
            raise OlgaError(f"PocketSphinx cannot align {text!r}: {exc}") from exc
        try:
            sphinx.process(dec, x16)
        except RuntimeError:  # "Failed to stop utterance processing": the path was lost
            return _Lost([], 0.0)
        found = [(s.word.split("(")[0], s.start_frame, s.end_frame, dec.logmath.log(s.ascore))
                 for s in (dec.seg() or []) if not s.word.startswith(("<", "[", "+"))]
        segs = [(w, b) for w, _, b, _ in found]
        got = [w for w, _ in segs]
        if dec.hyp() is None or got != words:
            k = 0
            while k < min(len(got), len(words)) and got[k] == words[k]:
                k += 1
            return _Lost(words[:k], (segs[k - 1][1] + 1) * sphinx.FRAME_S if k else 0.0)
        try:
            dec.set_alignment()
            sphinx.process(dec, x16)
        except RuntimeError:
            return _Lost(words, x16.size / sphinx.SAMPLE_RATE, phones=True)
        alignment = dec.get_alignment()
        if alignment is None:
            return _Lost(words, x16.size / sphinx.SAMPLE_RATE, phones=True)
        items = []
        for w in alignment:
            phones = [(p.name, p.start * sphinx.FRAME_S,
                       (p.start + p.duration) * sphinx.FRAME_S) for p in w]
            name = w.name.split("(")[0]
            items.append((None if name.startswith(("<", "[", "+")) else name, phones))
    return items, found


def _utterance(samples, sr, items, text, info) -> Utterance:
    """An Utterance from ``[(word or None, [(arpabet, start, end)])]`` (None: silence)."""
    from olga.speech.backends.phonesets import arpabet

    duration = samples.size / sr
    segs: list[Segment] = []
    words: list[Boundary] = []
    t = 0.0

    def add(name, a, b, word, raw):
        nonlocal t
        a, b = max(a, t), min(b, duration)
        if b - a <= 1e-6:
            return
        if a > t + 1e-6:  # a hole: silence
            _pause(segs, t, a)
        if name.startswith("_"):
            _pause(segs, a, b)
        else:
            segs.append(Segment(name, a, b, 0, word, raw))
        t = b

    for word, phones in items:
        k = len(words) if word is not None else -1
        first = len(segs)
        for raw, a, b in phones:
            add(arpabet(raw) if word is not None else "_", a, b, k, raw)
        if word is not None:
            mine = [s for s in segs[first:] if s.word == k]
            if mine:
                words.append(Boundary(k, mine[0].start, mine[-1].end, word))
    if t < duration - 1e-6:
        _pause(segs, t, duration)
    return Utterance(samples, sr, tuple(segs), tuple(words),
                     (Boundary(0, 0.0, duration, text),), (), text, _voice(info), 0.0, info)


def _voice(info: dict) -> str:
    """What the Utterance's ``voice`` says for a recording: its file's name (or "recording")."""
    src = info.get("source") or ""
    return Path(src).name if src else "recording"


def _pause(segs: list, a: float, b: float) -> None:
    if segs and segs[-1].is_pause:
        last = segs.pop()
        segs.append(Segment("_", last.start, b, 0, -1, last.raw))
    else:
        segs.append(Segment("_", a, b, 0, -1, "SIL"))


# -- does the transcript fit? ------------------------------------------------------------------

#: a transcript fits badly when a word's acoustic score per 10 ms frame lies more than
#: WORD_MISFIT of PocketSphinx's log units under the free phone loop's over the same frames,
#: or the words' mean more than MEAN_MISFIT, or the mean of the worst third of them more than
#: THIRD_MISFIT.  Chosen on tools/align_check_dev.py (24 Dec): over 189 correct transcripts
#: (the test recordings and 178 TTS takes) the lowest were -78.7, -21.8 and -42.9; these leave
#: a margin of 8-12 and catch 83 of the 155 wrong (reversed, shuffled) transcripts that
#: PocketSphinx forced through (785 more found no path: an error already); docs/speech.md
WORD_MISFIT, MEAN_MISFIT, THIRD_MISFIT = -90.0, -30.0, -55.0


@dataclass(frozen=True)
class WordFit:
    """One transcript word's fit: ``word``, ``start``/``end`` s where the alignment put it,
    ``score`` (its acoustic log score per 10 ms frame minus the free phone loop's over the same
    frames: 0 where the word explains its sound as well as any phone sequence, more negative
    the worse)."""

    word: str
    start: float
    end: float
    score: float


def word_fit(x16: np.ndarray, scores: list) -> list[WordFit]:
    """Each aligned word's :class:`WordFit`: its score in the alignment's word pass against the
    free phone loop's (PocketSphinx's phone decoding with ``sphinx.LOOP_BEAMS``) on the same
    16 kHz audio ``x16 (k,) int16``.  A transcript that is not what is said can still be forced
    through the recording (a shuffled one was aligned from end to end); then the words put on
    the sound of others score far under the loop that is free to follow the sound."""
    from olga.speech.backends import sphinx

    with sphinx.shared("phones", sphinx.SAMPLE_RATE, **sphinx.LOOP_BEAMS) as dec:
        sphinx.process(dec, x16)
        loop = [(s.start_frame, s.end_frame, dec.logmath.log(s.ascore)) for s in dec.seg()]
    n = max([b for _, _, b, _ in scores] + [b for _, b, _ in loop] + [0]) + 1
    per_frame = np.zeros(n)
    for a, b, score in loop:
        per_frame[a:b + 1] = score / (b - a + 1)
    out = []
    for word, a, b, score in scores:
        frames = b - a + 1
        out.append(WordFit(word, a * sphinx.FRAME_S, (b + 1) * sphinx.FRAME_S,
                           (score - float(per_frame[a:b + 1].sum())) / max(frames, 1)))
    return out


def misfits(fit: list[WordFit]) -> list[WordFit]:
    """The words that show the transcript is not what the recording says (see WORD_MISFIT):
    those under ``WORD_MISFIT``, or where the mean or the worst third is too low, the worst
    third; none for a transcript that fits.  In the order of the recording."""
    if not fit:
        return []
    scores = np.array([f.score for f in fit])
    third = sorted(fit, key=lambda f: f.score)[:max(1, len(fit) // 3)]
    bad = [f for f in fit if f.score < WORD_MISFIT]
    if not bad and (float(scores.mean()) < MEAN_MISFIT
                    or float(np.mean([f.score for f in third])) < THIRD_MISFIT):
        bad = sorted(third, key=lambda f: f.start)
    return bad


def _misfit_message(where: str, bad: list[WordFit]) -> str:
    some = ", ".join(f"{f.word!r} at {f.start:.2f}-{f.end:.2f} s" for f in bad[:5])
    more = f" and {len(bad) - 5} more words" if len(bad) > 5 else ""
    verb = "does" if len(bad) == 1 else "do"
    return (f"{where}: the transcript does not fit the recording: PocketSphinx forced its "
            f"words through, but {some}{more} {verb} not sound like what is said there; is "
            f"the transcript what is said in the recording, in this order? (If it is, "
            f"--no-fit-check, or -nofitcheck in olga::say, aligns it anyway.)")


# -- word-initial stops after a pause ------------------------------------------------------------

#: the stops whose closure is a silence before their burst
STOPS = frozenset({"p", "b", "t", "d", "k", "g"})
#: the closure given to a stop whose silence runs on from a pause, where the recording has too
#: few closures of its own to measure (s), and the range a measured one is kept in
CLOSURE_S, CLOSURE_RANGE_S = 0.060, (0.030, 0.100)
#: a silence before a word-initial stop counts as a pause (and is not the stop's) when it is
#: this much longer (s) than the closure
PAUSE_MARGIN_S = 0.030
#: a frame is silent under the larger of (the sound after the burst - QUIET_DB) and (the
#: recording's floor + FLOOR_MARGIN_DB); with less than CONTRAST_DB between sound and floor no
#: silence is read
QUIET_DB, FLOOR_MARGIN_DB, CONTRAST_DB = 35.0, 8.0, 25.0


def stops_after_pauses(samples: np.ndarray, sample_rate: int, segments, words):
    """``(segments, words)`` with every word-initial stop whose silence runs on from a pause
    starting a closure's length before its burst, the rest of the silence a pause.

    A stop's closure after a pause is as silent as the pause, so nothing in the features tells
    PocketSphinx where the one ends and the other begins: it gave the stop (and the word) most
    of the pause ("calm: bubbles", "up, Pam": 130-230 ms early against the TTS's own word
    times), and the lips closed that long before the burst.  Here the burst is found on the
    waveform (the end of the silent run inside the stop's segment) and the stop starts the
    recording's own typical closure (:func:`typical_closure`) before it, where the silence is
    longer than that by ``PAUSE_MARGIN_S``.  Starts only ever move later.  ``samples (k,)``
    int16 at ``sample_rate``; times in seconds."""
    from olga.speech import align
    from olga.speech.tts import Boundary, Segment

    segs = list(segments)
    starts = {}
    for w in words:
        i = next((k for k, s in enumerate(segs) if s.word == w.index), None)
        if i is not None and segs[i].phoneme in STOPS and segs[i].start == w.start:
            starts[w.index] = i
    if not starts:
        return tuple(segs), tuple(words)
    times, db = align.energy_db(samples, sample_rate, window=0.005)
    floor = float(np.percentile(db, 5))
    closure = typical_closure(samples, sample_rate, segs)
    moved: dict[int, tuple[float, float]] = {}
    for i in starts.values():
        seg = segs[i]
        after = segs[i + 1] if i + 1 < len(segs) else None
        if after is None or after.is_pause:
            continue
        lo, hi = (int(np.searchsorted(times, t)) for t in (seg.start, after.start + 0.030))
        sound = db[hi:int(np.searchsorted(times, after.end))]
        if hi - lo < 3 or sound.size < 3:
            continue
        level = float(np.percentile(sound, 90))
        if level - floor < CONTRAST_DB:
            continue
        quiet = db[lo:hi] < max(level - QUIET_DB, floor + FLOOR_MARGIN_DB)
        run = _longest_run(quiet)
        if run is None or run[1] >= quiet.size:
            continue  # no silence, or no burst after it
        silent, burst = float(times[lo + run[0]]), float(times[lo + run[1]])
        start = burst - closure
        if start - silent > PAUSE_MARGIN_S and start < seg.end - 0.010:
            moved[i] = (silent, start)
    if not moved:
        return tuple(segs), tuple(words)
    out: list = []
    for i, s in enumerate(segs):
        if i in moved:
            silent, start = moved[i]
            if out and out[-1].is_pause:
                last = out.pop()
                out.append(Segment("_", last.start, start, 0, -1, last.raw))
            else:
                # the sound before the silence is the previous phone's (a stop's burst, a
                # vowel's end), the silence a pause
                if out and silent > s.start:
                    out[-1] = replace(out[-1], end=silent)
                out.append(Segment("_", max(silent, s.start), start, 0, -1, "SIL"))
            s = replace(s, start=start)
        out.append(s)
    ends = {s.word: s.end for s in out if s.word >= 0}
    new_words = tuple(Boundary(w.index, moved[starts[w.index]][1] if starts.get(w.index) in moved
                               else w.start, ends.get(w.index, w.end), w.text) for w in words)
    return tuple(out), new_words


def _longest_run(mask: np.ndarray) -> tuple[int, int] | None:
    """``(first, end)`` (end exclusive) of the longest run of True in ``mask (n,) bool``."""
    from olga.maths import runs

    firsts, ends = runs(mask)
    if not firsts.size:
        return None
    k = int(np.argmax(ends - firsts))
    return int(firsts[k]), int(ends[k])


def typical_closure(samples: np.ndarray, sample_rate: int, segments) -> float:
    """The median closure (s) of the recording's stops whose silence is seen at both edges
    (:func:`olga.speech.align.acoustic_landmarks`: after and before a sound), in
    ``CLOSURE_RANGE_S``; ``CLOSURE_S`` where fewer than 3 are seen.  It follows the speaking
    rate: eSpeak NG's /p t k b d g/ close for 42-46 ms at 175 wpm, 32-38 at 250, 52-63 at 130,
    and its word-initial stops after a pause start 46 / 34 / 58 ms before their burst."""
    from olga.speech import align

    seen = [m.release - m.onset for m in align.acoustic_landmarks(
        samples, sample_rate, segments, names=tuple(STOPS)) if m.onset_seen and m.release_seen]
    if len(seen) < 3:
        return CLOSURE_S
    lo, hi = CLOSURE_RANGE_S
    return float(np.clip(np.median(seen), lo, hi))


# -- phone decoding ----------------------------------------------------------------------------

def recognize(audio, info: dict | None = None, second_pass: bool = True) -> Utterance:
    """The recording's phones, decoded without a transcript (see the module docstring).
    Each run of phones between silences counts as one word (for the word-initial rules).
    ``second_pass``: look for the lip closures the phone decoder missed (the spectral
    classifier of :mod:`olga.speech.backends.labial_model`)."""
    from olga.speech.backends import labial_model, sphinx

    samples, sr, where = _audio(audio)
    _check_audio(samples, sr, where)
    x16 = resample(samples, sr, sphinx.SAMPLE_RATE)
    with sphinx.shared("phones") as dec:
        sphinx.process(dec, x16)
        found = [(s.word, s.start_frame * sphinx.FRAME_S, (s.end_frame + 1) * sphinx.FRAME_S)
                 for s in dec.seg()]
    if second_pass:
        found = labial_model.add_closures(x16, found)
    items = phone_items(found)
    base = {"backend": "sphinx-phones", "alignment": "sphinx", "rate": 175, "source": where}
    u = _utterance(samples, sr, items, "", dict(base, **(info or {})))
    return Utterance(u.samples, u.sample_rate, u.segments, (), u.sentences, (), "", u.voice, 0.0,
                     u.info)


def phone_items(found: list[tuple[str, float, float]]) -> list:
    """Decoded ``[(phone, start, end)]`` as ``_utterance`` items: each run of phones between
    silences one word."""
    items: list = []
    run: list = []
    for word, a, b in found:
        if word in ("SIL", "<sil>", "<s>", "</s>") or word.startswith(("+", "[")):
            if run:
                items.append(("phones", run))
                run = []
            items.append((None, [("SIL", a, b)]))
        else:
            run.append((word, a, b))
    if run:
        items.append(("phones", run))
    return items


# -- TextGrid ----------------------------------------------------------------------------------

def from_textgrid(audio, textgrid, info: dict | None = None) -> Utterance:
    """The recording with the phones (and words) of a Praat TextGrid
    (:func:`olga.speech.textgrid.read`)."""
    from olga.speech import textgrid as tg

    samples, sr, where = _audio(audio)
    grid = tg.read(textgrid)
    duration = samples.size / sr
    if grid.end > duration + 0.05:
        raise OlgaError(f"{textgrid}: the TextGrid ends at {grid.end:.3f} s but the audio "
                        f"{where or ''} lasts {duration:.3f} s")
    segs = tuple(Segment(s.phoneme, s.start, min(s.end, duration), 0, s.word, s.raw)
                 for s in grid.segments if s.start < duration)
    base = {"backend": "textgrid", "alignment": "textgrid", "rate": 175, "source": where}
    text = " ".join(w.text for w in grid.words)
    info = dict(base, **(info or {}))
    return Utterance(samples, sr, segs, grid.words, (Boundary(0, 0.0, duration, text),), (),
                     text, _voice(info), 0.0, info)
