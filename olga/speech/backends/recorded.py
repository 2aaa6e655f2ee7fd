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

def align(audio, text: str, info: dict | None = None) -> Utterance:
    """The recording aligned with its transcript (see the module docstring)."""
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
    base = {"backend": "sphinx-align", "alignment": "sphinx", "rate": 175,
            "source": where}
    return _utterance(samples, sr, found, text, dict(base, **(info or {})))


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


def _align_items(x16: np.ndarray, words: list[str], text: str, beams: dict) -> list | _Lost:
    """PocketSphinx's word pass, then its phone (state) pass, on the 16 kHz audio:
    ``[(word or None, [(arpabet, start_s, end_s)])]``, or where the path was lost
    (:class:`_Lost`).  The word pass counts only when it found every word of the transcript
    in order: where it loses its way PocketSphinx still gives the path it had (the words up to
    there), which would be an alignment of part of the text."""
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
        segs = [(s.word.split("(")[0], s.end_frame) for s in (dec.seg() or [])
                if not s.word.startswith(("<", "[", "+"))]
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
    return items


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
