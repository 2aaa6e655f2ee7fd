"""eSpeak NG backend, through ctypes on the ``libespeak-ng`` shipped by PyPI ``espeakng-loader``.

eSpeak is one global state per process (one voice, one set of parameters, one callback), so
every synthesis runs under one module lock from "set voice" to "last sample"; a second thread
waits.  The library is loaded and initialised when first used, never at import.

Mode: ``AUDIO_OUTPUT_SYNCHRONOUS`` with phoneme events (option 0x0001).  The synth callback
receives audio chunks (int16, mono, 22050 Hz for the bundled voices) and events; events carry
``sample``, the sample index of the event from the start of the message, which is what we use
(``audio_position`` is the same in whole milliseconds).  Event types used: 1 word, 2 sentence,
3 mark, 7 phoneme.  A phoneme segment runs from its event to the next phoneme event.
"""

from __future__ import annotations

import ctypes
import os
import queue
import threading
from collections.abc import Iterator

import numpy as np

from olga.errors import MissingDependency, OlgaError
from olga.speech.tts import Boundary, Mark, Segment, Utterance, Voice, shared

# espeak_EVENT_TYPE
EV_LIST_TERMINATED, EV_WORD, EV_SENTENCE, EV_MARK, EV_PLAY, EV_END, EV_MSG_TERMINATED = range(7)
EV_PHONEME, EV_SAMPLERATE = 7, 8
AUDIO_OUTPUT_SYNCHRONOUS = 2
INITIALIZE_PHONEME_EVENTS = 0x0001
INITIALIZE_DONT_EXIT = 0x8000  # report a bad data folder instead of exit(1)
CHARS_UTF8, SSML = 0x01, 0x10
PHONEMES = 0x100  # accept eSpeak phoneme mnemonics in [[ ]] (the VCV stimuli of olga avtest)
POS_CHARACTER = 1
P_RATE, P_VOLUME, P_PITCH = 1, 2, 3
RATE_RANGE = (80, 450)
PITCH_RANGE = (0, 100)
STRESS_MARKS = {"'": 2, ",": 1, "=": 0, "%": 0}


class _EventId(ctypes.Union):
    _fields_ = [("number", ctypes.c_int), ("name", ctypes.c_char_p), ("string", ctypes.c_char * 8)]


class _Event(ctypes.Structure):
    _fields_ = [
        ("type", ctypes.c_int),
        ("unique_identifier", ctypes.c_uint),
        ("text_position", ctypes.c_int),
        ("length", ctypes.c_int),
        ("audio_position", ctypes.c_int),
        ("sample", ctypes.c_int),
        ("user_data", ctypes.c_void_p),
        ("id", _EventId),
    ]


class _Voice(ctypes.Structure):
    _fields_ = [
        ("name", ctypes.c_char_p),
        ("languages", ctypes.c_void_p),  # priority byte + NUL-terminated names, ends with 0
        ("identifier", ctypes.c_char_p),
        ("gender", ctypes.c_ubyte),
        ("age", ctypes.c_ubyte),
        ("variant", ctypes.c_ubyte),
        ("xx1", ctypes.c_ubyte),
        ("score", ctypes.c_int),
        ("spare", ctypes.c_void_p),
    ]


_CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_short), ctypes.c_int,
                             ctypes.POINTER(_Event))

_LOCK = threading.RLock()


class _Collector:
    """Receives one message's chunks and events (in the synthesising thread).

    With ``on_part`` set, the message is cut at each sentence start (``unit="sentence"``) or
    after each clause end (``unit="clause"``: eSpeak's END events, at commas too) and every
    finished part is handed over as soon as its audio is complete.
    """

    def __init__(self, sample_rate: int, on_part=None, unit: str = "sentence"):
        self.sample_rate = sample_rate
        self.chunks: list[np.ndarray] = []
        self.n_samples = 0
        self.events: list[tuple] = []  # (type, sample, text_position, length, payload)
        self.cuts: list[tuple[int, int]] = []  # (first event, first sample) of the parts after the 1st
        self.on_part = on_part
        self.unit = unit
        self.part_start_event = 0
        self.part_start_sample = 0
        self.cancel = False
        self.error: BaseException | None = None

    def __call__(self, wav, n, events) -> int:
        try:
            if wav and n > 0:
                self.chunks.append(np.ctypeslib.as_array(wav, (n,)).astype(np.int16, copy=True))
                self.n_samples += n
            i = 0
            while events[i].type != EV_LIST_TERMINATED:
                e = events[i]
                kind = e.type
                if kind == EV_PHONEME:
                    payload = e.id.string.decode("utf-8", "replace")
                elif kind == EV_MARK:
                    payload = (e.id.name or b"").decode("utf-8", "replace")
                else:
                    payload = e.id.number
                self.events.append((kind, int(e.sample), int(e.text_position), int(e.length),
                                    payload))
                if self.on_part is not None and e.sample > 0:
                    if kind == EV_SENTENCE and self.unit == "sentence":
                        self.cuts.append((len(self.events) - 1, int(e.sample)))
                    elif kind == EV_END and self.unit == "clause":
                        self.cuts.append((len(self.events), int(e.sample)))
                i += 1
            if self.on_part is not None:
                while self.cuts and self.n_samples >= self.cuts[0][1]:
                    self._emit(*self.cuts.pop(0))
        except BaseException as exc:  # noqa: BLE001 - reported by the caller, never swallowed
            self.error = exc
            return 1
        return 1 if self.cancel else 0

    def audio(self, a: int, b: int) -> np.ndarray:
        whole = np.concatenate(self.chunks) if self.chunks else np.zeros(0, np.int16)
        self.chunks = [whole]
        return whole[a:b]

    def _emit(self, event_end: int, sample_end: int) -> None:
        part = (self.part_start_event, event_end, self.part_start_sample, sample_end)
        self.part_start_event, self.part_start_sample = event_end, sample_end
        self.on_part(part)

    def finish(self) -> None:
        if self.on_part is not None:
            for cut in self.cuts:
                self._emit(*cut)
            self.cuts = []
            self._emit(len(self.events), self.n_samples)


def _build(col: _Collector, part: tuple, text: str, voice: str, offset_samples: int,
           info: dict) -> Utterance:
    """An Utterance from events ``[e0, e1)`` and audio ``[a, b)`` of a collector."""
    e0, e1, a, b = part
    text_end = col.events[e1][2] if e1 < len(col.events) else len(text) + 1
    sr = col.sample_rate
    samples = col.audio(a, b)
    n = b - a
    events = col.events[e0:e1]
    ph: list[tuple[int, str, int]] = []  # (sample, raw, word)
    words: list[list] = []  # [start_sample, text]
    sentences: list[list] = []
    marks: list[Mark] = []
    word = -1
    for kind, sample, pos, length, payload in events:
        s = min(max(sample - a, 0), n)
        if kind == EV_PHONEME:
            ph.append((s, payload, word))
        elif kind == EV_WORD:
            word = len(words)
            words.append([s, text[pos - 1:pos - 1 + length] if pos > 0 else ""])
        elif kind == EV_SENTENCE:
            sentences.append([s, pos])
        elif kind == EV_MARK:
            marks.append(Mark(payload, s / sr))
    segments = []
    for i, (s, raw, w) in enumerate(ph):
        end = ph[i + 1][0] if i + 1 < len(ph) else n
        if end <= s:
            continue
        stripped = raw.lstrip("'\",=%")
        stress = max((STRESS_MARKS.get(c, 0) for c in raw if c in STRESS_MARKS), default=0)
        pause = stripped.startswith("_") or not stripped
        segments.append(Segment(stripped or "_", s / sr, end / sr, stress,
                                -1 if pause else max(w, 0), raw))
    word_bounds = []
    for i, (s, wtext) in enumerate(words):
        ends = [g.end for g in segments if g.word == i]
        word_bounds.append(Boundary(i, s / sr, max(ends) if ends else s / sr, wtext.strip()))
    if not sentences and n > 0:
        sentences = [[0, 1]]
    sent_bounds = []
    for i, (s, pos) in enumerate(sentences):
        end = sentences[i + 1][0] if i + 1 < len(sentences) else n
        nxt = sentences[i + 1][1] if i + 1 < len(sentences) else text_end
        sent_bounds.append(Boundary(i, s / sr, end / sr, text[max(pos - 1, 0):nxt - 1].strip()))
    return Utterance(
        samples=samples, sample_rate=sr, segments=tuple(segments), words=tuple(word_bounds),
        sentences=tuple(sent_bounds), marks=tuple(marks),
        text=" ".join(b.text for b in sent_bounds) if col.on_part else text,
        voice=voice, offset=offset_samples / sr, info=dict(info),
    )


def data_path() -> str:
    """eSpeak NG's data folder: ``ESPEAK_DATA_PATH`` when set (eSpeak NG's own variable: a folder
    holding ``espeak-ng-data``, or that folder itself), else the one espeakng-loader ships.
    Raises ``OlgaError`` naming the folder and the fix when it holds no eSpeak NG data."""
    from pathlib import Path

    chosen = os.environ.get("ESPEAK_DATA_PATH")
    if chosen:
        base = Path(chosen).expanduser()
        for folder in (base / "espeak-ng-data", base):
            if (folder / "phontab").is_file():
                return str(folder)
        raise OlgaError(f"no eSpeak NG data in ESPEAK_DATA_PATH={chosen} (no phontab in it or in "
                        f"its espeak-ng-data/): unset ESPEAK_DATA_PATH to use the bundled data, "
                        f"or point it to a folder holding espeak-ng-data")
    try:
        import espeakng_loader
    except ImportError as exc:  # pragma: no cover - a declared dependency
        raise MissingDependency("eSpeak NG", "pip install espeakng-loader") from exc
    try:
        folder = Path(espeakng_loader.get_data_path())
    except RuntimeError as exc:
        raise OlgaError(f"espeakng-loader has no data ({exc}): "
                        "pip install --force-reinstall espeakng-loader") from None
    if not (folder / "phontab").is_file():
        raise OlgaError(f"no eSpeak NG data in {folder}: pip install --force-reinstall espeakng-loader")
    return str(folder)


class EspeakBackend:
    """The eSpeak NG backend (one per process: eSpeak itself is global)."""

    name = "espeak"

    def __init__(self):
        self._lib = None
        self._sample_rate = 0
        self._collector: _Collector | None = None
        self._callback = _CALLBACK(self._dispatch)  # kept alive as long as the backend
        self._voices: list[Voice] | None = None
        self._known_voices: set[str] = set()

    # -- library -------------------------------------------------------------------------------
    def _load(self):
        if self._lib is not None:
            return self._lib
        try:
            import espeakng_loader
        except ImportError as exc:  # pragma: no cover - a declared dependency
            raise MissingDependency("eSpeak NG", "pip install espeakng-loader") from exc
        lib = ctypes.CDLL(str(espeakng_loader.get_library_path()))
        lib.espeak_Initialize.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_char_p, ctypes.c_int]
        lib.espeak_Initialize.restype = ctypes.c_int
        lib.espeak_SetSynthCallback.argtypes = [_CALLBACK]
        lib.espeak_SetSynthCallback.restype = None
        lib.espeak_SetVoiceByName.argtypes = [ctypes.c_char_p]
        lib.espeak_SetVoiceByName.restype = ctypes.c_int
        lib.espeak_SetParameter.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_int]
        lib.espeak_SetParameter.restype = ctypes.c_int
        lib.espeak_Synth.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.c_uint, ctypes.c_int,
                                     ctypes.c_uint, ctypes.c_uint, ctypes.c_void_p, ctypes.c_void_p]
        lib.espeak_Synth.restype = ctypes.c_int
        lib.espeak_Synchronize.restype = ctypes.c_int
        lib.espeak_ListVoices.argtypes = [ctypes.c_void_p]
        lib.espeak_ListVoices.restype = ctypes.POINTER(ctypes.POINTER(_Voice))
        data = data_path().encode()
        sr = lib.espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 20, data,
                                   INITIALIZE_PHONEME_EVENTS | INITIALIZE_DONT_EXIT)
        if sr <= 0:
            raise OlgaError(f"eSpeak NG failed to initialise with data at {data.decode()!r}")
        lib.espeak_SetSynthCallback(self._callback)
        self._lib, self._sample_rate = lib, sr
        return lib

    def _dispatch(self, wav, n, events):
        col = self._collector
        return 1 if col is None else col(wav, n, events)

    # -- voices --------------------------------------------------------------------------------
    def voices(self) -> list[Voice]:
        with _LOCK:
            if self._voices is None:
                lib = self._load()
                table = lib.espeak_ListVoices(None)
                out, i = [], 0
                while table[i]:
                    v = table[i].contents
                    lang = ctypes.string_at(v.languages + 1).decode() if v.languages else ""
                    out.append(Voice((v.name or b"").decode(), lang, (v.identifier or b"").decode()))
                    i += 1
                self._voices = sorted(out, key=lambda v: v.language)
            return list(self._voices)

    def _set_voice(self, voice: str) -> None:
        if not isinstance(voice, str) or not voice.strip():
            raise OlgaError(f"voice must be a language code such as 'en' or 'sv', got {voice!r}")
        if self._lib.espeak_SetVoiceByName(voice.encode()) != 0:
            langs = ", ".join(v.language for v in self.voices())
            raise OlgaError(f"unknown voice {voice!r} for eSpeak NG; available voices: {langs}")
        self._known_voices.add(voice)

    def _configure(self, voice: str, rate, pitch) -> None:
        for what, value, (lo, hi) in (("rate", rate, RATE_RANGE), ("pitch", pitch, PITCH_RANGE)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
                unit = " words per minute" if what == "rate" else ""
                raise OlgaError(f"{what} must be a number from {lo} to {hi}{unit}, got {value!r}")
        self._set_voice(voice)
        self._lib.espeak_SetParameter(P_RATE, int(round(rate)), 0)
        self._lib.espeak_SetParameter(P_PITCH, int(round(pitch)), 0)

    def _run(self, col: _Collector, text: str, ssml: bool) -> None:
        data = text.encode("utf-8")
        flags = CHARS_UTF8 | PHONEMES | (SSML if ssml else 0)
        self._collector = col
        try:
            err = self._lib.espeak_Synth(data, len(data) + 1, 0, POS_CHARACTER, 0, flags, None, None)
            self._lib.espeak_Synchronize()
        finally:
            self._collector = None
        if col.error is not None:
            raise col.error
        if err != 0 and not col.cancel:
            raise OlgaError(f"eSpeak NG could not synthesise {text[:40]!r} (error {err})")

    def check(self, voice: str = "en", rate: int = 175, pitch: int = 50) -> None:
        """Raise the error :meth:`synthesize` would raise for these settings, without speaking."""
        with _LOCK:
            self._load()
            self._configure(voice, rate, pitch)

    # -- synthesis -----------------------------------------------------------------------------
    def synthesize(self, text: str, voice: str = "en", rate: int = 175, pitch: int = 50,
                   ssml: bool = False) -> Utterance:
        _check_text(text)
        with _LOCK:
            self._load()
            self._configure(voice, rate, pitch)
            col = _Collector(self._sample_rate)
            self._run(col, text, ssml)
            info = {"rate": rate, "pitch": pitch, "backend": self.name}
            return _build(col, (0, len(col.events), 0, col.n_samples), text, voice, 0, info)

    def stream(self, text: str, voice: str = "en", rate: int = 175, pitch: int = 50,
               ssml: bool = False, unit: str = "sentence") -> Iterator[Utterance]:
        """Per-sentence (or, with ``unit="clause"``, per-clause) Utterances as they are ready."""
        _check_text(text)
        if unit not in ("sentence", "clause"):
            raise OlgaError(f"stream unit must be 'sentence' or 'clause', got {unit!r}")
        with _LOCK:  # fail early (bad voice or rate) in the caller's thread
            self._load()
            self._configure(voice, rate, pitch)
        info = {"rate": rate, "pitch": pitch, "backend": self.name}
        out: queue.Queue = queue.Queue()
        done = object()
        holder: dict = {}

        def on_part(part):
            col = holder["col"]
            if part[3] > part[2]:
                out.put(_build(col, part, text, voice, part[2], info))

        def work():
            try:
                with _LOCK:
                    self._configure(voice, rate, pitch)
                    col = holder["col"] = _Collector(self._sample_rate, on_part, unit)
                    self._run(col, text, ssml)
                    if not col.cancel:
                        col.finish()
            except BaseException as exc:  # noqa: BLE001 - handed to the consumer
                out.put(exc)
            out.put(done)

        worker = threading.Thread(target=work, name="olga-espeak-stream", daemon=True)
        worker.start()
        try:
            while True:
                item = out.get()
                if item is done:
                    return
                if isinstance(item, BaseException):
                    raise item
                yield item
        finally:
            col = holder.get("col")
            if col is not None:
                col.cancel = True


def _check_text(text) -> None:
    if not isinstance(text, str):
        raise OlgaError(f"text to speak must be a string, got {type(text).__name__}")
    if not text.strip():
        raise OlgaError("nothing to say: the text is empty")


#: the process-wide eSpeak backend
backend = shared(EspeakBackend, _LOCK)
