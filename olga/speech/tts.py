"""The TTS backend contract, the ``Utterance`` it returns, and the backend registry.

Conventions: times in **seconds** from the start of the utterance; ``samples (k,) int16`` mono
at ``sample_rate`` Hz.  A phoneme segment runs from its onset to the next segment's onset, as the
backend reports it (acoustic-to-visual alignment is the rules' business, see
``olga.speech.align``).

A backend is an object with

- ``name: str``
- ``voices() -> list[Voice]``
- ``check(voice, rate, pitch)``: raise the error a synthesis with these settings would raise
- ``synthesize(text, voice="en", rate=175, pitch=50, ssml=False) -> Utterance``
- ``stream(text, voice="en", rate=175, pitch=50, ssml=False) -> Iterator[Utterance]``: one
  Utterance per sentence, each with its own time base starting at 0 and ``offset`` = its start
  within the whole text, so playback can start as soon as the first sentence is ready
  (``unit="clause"``: one per clause).

Adding a backend is adding a module that calls :func:`register` (lazily: the registry stores a
module path and a factory name, so ``import olga.speech`` loads no TTS engine).  Backends:
``espeak`` (default), ``piper`` (``olga.speech.backends.piper``, extra ``olga[piper]``).  A
voice spec ``BACKEND:VOICE`` (:func:`parse_voice`) picks the backend wherever a voice is named.
An Utterance names the timing table its segments need in ``info["alignment"]`` (rules.json
``"alignment"`` ``"voices"``; eSpeak: the voice's own).  Recordings are the other kind of
source (``olga.speech.backends.recorded``); docs/speech.md, "Speech sources".
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Protocol, TypeVar

import numpy as np

from olga.errors import OlgaError


@dataclass(frozen=True)
class Segment:
    """One phoneme segment.

    ``phoneme`` is the backend's mnemonic with stress marks stripped (the ``/`` variant suffix is
    kept here; the inventory cuts it); ``raw`` the mnemonic as reported; ``stress`` 0 (none),
    1 (secondary) or 2 (primary); ``word`` the 0-based index of the word it belongs to, or -1
    for pauses.
    """

    phoneme: str
    start: float
    end: float
    stress: int = 0
    word: int = -1
    raw: str = ""

    @property
    def duration(self) -> float:
        return self.end - self.start

    @property
    def is_pause(self) -> bool:
        return self.phoneme.startswith("_")


@dataclass(frozen=True)
class Boundary:
    """A word or a sentence: ``index`` (0-based), ``start``/``end`` in seconds, ``text``."""

    index: int
    start: float
    end: float
    text: str = ""


@dataclass(frozen=True)
class Mark:
    """An SSML ``<mark name="…"/>`` reached at ``time`` seconds."""

    name: str
    time: float


@dataclass(frozen=True)
class Utterance:
    """What a backend returns: audio plus its phonetic time line."""

    samples: np.ndarray  # (k,) int16
    sample_rate: int
    segments: tuple[Segment, ...]
    words: tuple[Boundary, ...] = ()
    sentences: tuple[Boundary, ...] = ()
    marks: tuple[Mark, ...] = ()
    text: str = ""
    voice: str = ""
    offset: float = 0.0  # start within a longer text (streaming), seconds
    info: dict = field(default_factory=dict, compare=False)  # e.g. {"rate": 175, "pitch": 50}

    @property
    def duration(self) -> float:
        return self.samples.shape[0] / float(self.sample_rate)

    def float_samples(self) -> np.ndarray:
        """``(k,) float32`` in [-1, 1)."""
        return self.samples.astype(np.float32) / 32768.0

    def phoneme_table(self) -> list[tuple[str, float, float]]:
        return [(s.phoneme, s.start, s.end) for s in self.segments]


def concatenate(parts: list[Utterance]) -> Utterance:
    """Join streamed sentence Utterances into one (times shifted by each part's start)."""
    if not parts:
        raise OlgaError("concatenate needs at least one utterance")
    if len(parts) == 1:
        return parts[0]
    sr = parts[0].sample_rate
    segs, words, sents, marks, chunks = [], [], [], [], []
    t0 = 0.0
    n_words = n_samples = 0
    for i, p in enumerate(parts):
        if p.sample_rate != sr:
            raise OlgaError(f"cannot join utterances at {sr} Hz and {p.sample_rate} Hz")
        segs += [
            Segment(s.phoneme, s.start + t0, s.end + t0, s.stress,
                    s.word + n_words if s.word >= 0 else -1, s.raw)
            for s in p.segments
        ]
        words += [Boundary(w.index + n_words, w.start + t0, w.end + t0, w.text) for w in p.words]
        sents += [Boundary(i, b.start + t0, b.end + t0, b.text) for b in p.sentences]
        marks += [Mark(m.name, m.time + t0) for m in p.marks]
        n_words += len(p.words)
        chunks.append(p.samples)
        n_samples += p.samples.shape[0]
        t0 = n_samples / sr  # sample-exact: a part starts on its first sample
    return Utterance(
        np.concatenate(chunks), sr, tuple(segs), tuple(words), tuple(sents), tuple(marks),
        " ".join(p.text for p in parts), parts[0].voice, parts[0].offset, dict(parts[0].info),
    )


@dataclass(frozen=True)
class Voice:
    name: str  # human-readable
    language: str  # e.g. "sv", "en-us"
    identifier: str  # what synthesize(voice=...) accepts besides the language


class Backend(Protocol):
    name: str

    def voices(self) -> list[Voice]: ...

    def check(self, voice: str = "en", rate: int = 175, pitch: int = 50) -> None: ...

    def synthesize(self, text: str, voice: str = "en", rate: int = 175, pitch: int = 50,
                   ssml: bool = False) -> Utterance: ...

    def stream(self, text: str, voice: str = "en", rate: int = 175, pitch: int = 50,
               ssml: bool = False, unit: str = "sentence") -> Iterator[Utterance]: ...


#: backend name -> (module, factory); the factory returns the (shared) backend instance.
_REGISTRY: dict[str, tuple[str, str]] = {
    "espeak": ("olga.speech.espeak", "backend"),
    "piper": ("olga.speech.backends.piper", "backend"),
}
DEFAULT_BACKEND = "espeak"
#: the voice a backend speaks with when a voice names only the backend (``"piper"``)
DEFAULT_VOICES = {"espeak": "en", "piper": "en_US-joe-medium"}


_B = TypeVar("_B")


def shared(make: Callable[[], _B], lock) -> Callable[[], _B]:
    """A backend's factory for the registry: ``factory()`` returns the one ``make()`` of the
    process, made on the first call while holding ``lock`` (the backend's engine lock)."""
    made: list[_B] = []

    def factory() -> _B:
        with lock:
            if not made:
                made.append(make())
            return made[0]

    return factory


def register(name: str, module: str, factory: str) -> None:
    """Make a backend available under ``name`` (loaded when first asked for)."""
    _REGISTRY[name] = (module, factory)


def backends() -> list[str]:
    return sorted(_REGISTRY)


def get_backend(name: str = DEFAULT_BACKEND) -> Backend:
    try:
        module, factory = _REGISTRY[name]
    except KeyError:
        raise OlgaError(
            f"unknown TTS backend {name!r}: available are {', '.join(backends())}"
        ) from None
    return getattr(importlib.import_module(module), factory)()


def parse_voice(voice: str, backend: str | None = None) -> tuple[str, str]:
    """``(backend, voice)`` of a voice spec: ``"BACKEND:VOICE"`` names the backend
    (``"piper:en_US-joe-medium"``, ``"piper:/voices/x.onnx"``, ``"espeak:sv"``); a bare
    backend name (``"piper"``) its default voice; anything else is a voice of ``backend``
    (default eSpeak NG: ``"en"``, ``"sv+f3"``)."""
    if not isinstance(voice, str):
        raise OlgaError(f"voice must be a string such as 'en' or 'piper:en_US-joe-medium', "
                        f"got {voice!r}")
    head, sep, rest = voice.partition(":")
    if sep and head in _REGISTRY and (backend is None or backend == DEFAULT_BACKEND
                                      or backend == head):
        if not rest.strip():
            raise OlgaError(f"voice {voice!r} names the backend {head!r} but no voice: "
                            f"e.g. {head}:{DEFAULT_VOICES.get(head, '...')}")
        return head, rest.strip()
    if sep and head.isalpha() and len(head) > 1 and head not in _REGISTRY:
        raise OlgaError(f"unknown speech backend {head!r} in voice {voice!r}: available are "
                        f"{', '.join(backends())}")
    if voice in _REGISTRY and voice not in DEFAULT_VOICES.values():
        return voice, DEFAULT_VOICES.get(voice, "")
    return (backend or DEFAULT_BACKEND), voice


def check(voice: str = "en", rate: int = 175, pitch: int = 50,
          backend: str = DEFAULT_BACKEND) -> None:
    """Raise the error a synthesis with these settings would raise (the backend that
    ``voice`` names, :func:`parse_voice`), without speaking."""
    backend, voice = parse_voice(voice, backend)
    get_backend(backend).check(voice, rate, pitch)


def check_reads_ssml(voice: str = "en", backend: str = DEFAULT_BACKEND) -> None:
    """Raise the error a synthesis of SSML with ``voice`` would raise where its backend reads
    no SSML (``reads_ssml = False``: Piper), without loading the voice."""
    name, _ = parse_voice(voice, backend)
    b = get_backend(name)
    if not getattr(b, "reads_ssml", True):
        raise OlgaError(f"the {name.capitalize()} backend does not read SSML: give plain text "
                        f"(or an eSpeak NG voice)")


def synthesize(text: str, voice: str = "en", rate: int = 175, pitch: int = 50,
               ssml: bool = False, backend: str = DEFAULT_BACKEND) -> Utterance:
    """Speak ``text`` with the named backend (or the one ``voice`` names: see
    :func:`parse_voice`); see the module docstring.  The text (and SSML) is checked first
    (``olga.speech.ssml.check_text``)."""
    from olga.speech.ssml import check_text

    check_text(text, ssml)
    backend, voice = parse_voice(voice, backend)
    return get_backend(backend).synthesize(text, voice=voice, rate=rate, pitch=pitch, ssml=ssml)


def stream(text: str, voice: str = "en", rate: int = 175, pitch: int = 50,
           ssml: bool = False, backend: str = DEFAULT_BACKEND,
           unit: str = "sentence") -> Iterator[Utterance]:
    """Per-sentence Utterances as they are ready (see the module docstring); ``unit="clause"``
    cuts at every clause end (commas too), for a shorter wait before the first part."""
    from olga.speech.ssml import check_text

    check_text(text, ssml)
    backend, voice = parse_voice(voice, backend)
    return get_backend(backend).stream(text, voice=voice, rate=rate, pitch=pitch, ssml=ssml,
                                       unit=unit)
