"""PocketSphinx 5 (``pip install 'olga[pocketsphinx]'``): the model, the dictionary, decoders.

The one place Olga loads PocketSphinx; every part that listens (forced alignment and phone
decoding in :mod:`olga.speech.backends.recorded`, keyword or grammar recognition elsewhere)
asks this module for a decoder, so the model paths, the sample rate and the install hint are
in one place.  PocketSphinx is imported on first use, never at import.

- :func:`decoder` ``(mode, sample_rate=16000, **options)``: a new ``pocketsphinx.Decoder`` with
  the bundled en-US acoustic model and cmudict: ``"align"`` (no language model: give it
  ``set_align_text``), ``"phones"`` (phone decoding with the bundled phone language model),
  ``"keywords"`` (``keyphrase=...`` or ``kws=FILE``), ``"grammar"`` (``jsgf=FILE``) or
  ``"default"`` (the bundled en-US language model); ``options`` are further PocketSphinx
  settings (``beam=1e-48``, ``samprate=...``).  Logging is off unless ``loglevel`` is given.
- :func:`shared` ``(mode)``: a context manager lending the process's one decoder of that
  mode (made once; a thread at a time), for repeated work;
- :func:`model_paths`: the files (``hmm``, ``dict``, ``lm``, ``phone_lm``).
- :func:`pronounce` ``(decoder, word)``: the word's ARPAbet phones, from cmudict or, for a
  word cmudict does not list (names, numbers), from eSpeak NG's phonemes mapped back
  (``tables/arpabet.tsv``); adds it to the decoder's dictionary.
- :func:`add_variants` ``(decoder, word)``: eSpeak NG's pronunciations of the word (``en-us``
  and ``en``) as alternates (``word(2)``, ...) where cmudict has not got them, for forced
  alignment: cmudict says "papa" P AA P AH, a British voice P AH P AA;
- :func:`noise_floor` ``(samples)``: the copy of a recording PocketSphinx should hear: white
  noise at ``FLOOR_DB`` under the loud frames where the recording has digital silence
  (``SILENCE_DB``: a synthesizer's output, a noise gate), which PocketSphinx's features cannot
  take;
- :func:`process` ``(decoder, samples)``: one utterance of ``int16`` audio at the decoder's rate.

PocketSphinx works at 16 kHz mono (``SAMPLE_RATE``); :func:`olga.speech.backends.recorded.read`
resamples any input.  Frames are 10 ms (``FRAME_S``).
"""

from __future__ import annotations

import re
import threading
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path

import numpy as np

from olga.errors import MissingDependency, OlgaError

INSTALL = "pip install 'olga[pocketsphinx]'"
SAMPLE_RATE = 16000
FRAME_S = 0.01
FRAME_SAMPLES = 160
MODES = ("align", "phones", "keywords", "grammar", "default")

_LOCK = threading.Lock()
#: the forced alignment's beams: narrower than PocketSphinx's defaults (1e-48), which makes it
#: about 1.4x faster with the same word edges on the test recordings; where they lose the path
#: (no alignment found), :func:`olga.speech.backends.recorded.align` tries again with WIDE_BEAMS
ALIGN_BEAMS = {"beam": 1e-30, "pbeam": 1e-30, "wbeam": 1e-20}
WIDE_BEAMS = {"beam": 1e-48, "pbeam": 1e-48, "wbeam": 7e-29}
#: the forced alignment's other settings.  ``bestpath`` off: the word segmentation of the lattice
#: rescoring gives ``<s>`` and ``</s>`` one frame each, which the state-alignment pass cannot
#: place (it failed on 2 of 34 eSpeak takes that the word pass had aligned; with it off none,
#: and on the 5 LibriVox recordings every word edge within 10 ms of the published alignment,
#: against 141 of 142 within 50 ms with it on).  ``silprob`` 0.1 (default 0.005): a pause is
#: put where the waveform has one (at 0.005, the words before 150 ms comma pauses of eSpeak
#: kept the pause, 120-150 ms too long).
ALIGN_OPTIONS = {"bestpath": False, "silprob": 0.1}
#: the free phone loop a forced alignment's words are scored against (``shared("phones",
#: **LOOP_BEAMS)``; :func:`olga.speech.backends.recorded.word_fit`): narrower beams than the
#: phone decoding's 1e-20, 29x real time against 17x on the test recordings (CPU), the loop's
#: scores within a few % of the wide one's
LOOP_BEAMS = {"beam": 1e-10, "pbeam": 1e-10}
#: digital silence: frames this far (dB) below the loud ones (98th percentile of the 10 ms
#: frames' RMS) are no microphone's noise floor (the test recordings' quietest 1 %: -33 to
#: -49 dB; eSpeak NG: digital zeros; Piper: -85 dB)
SILENCE_DB = -60.0
#: the noise floor (dB under the loud frames) PocketSphinx hears instead of digital silence
FLOOR_DB = -45.0
#: eSpeak NG voices whose pronunciations are added as alternates (American, British)
VARIANT_VOICES = ("en-us", "en")


def _module():
    try:
        import pocketsphinx
    except ImportError as exc:
        raise MissingDependency("PocketSphinx (speech recognition and alignment)",
                                INSTALL) from exc
    return pocketsphinx


def available() -> bool:
    """Whether PocketSphinx can be imported (without raising)."""
    try:
        _module()
    except MissingDependency:
        return False
    return True


@lru_cache(maxsize=1)
def model_paths() -> dict[str, Path]:
    """``{"hmm", "dict", "lm", "phone_lm"}``: the en-US model shipped with PocketSphinx."""
    ps = _module()
    base = Path(ps.get_model_path()) / "en-us"
    paths = {"hmm": base / "en-us", "dict": base / "cmudict-en-us.dict",
             "lm": base / "en-us.lm.bin", "phone_lm": base / "en-us-phone.lm.bin"}
    for what in ("hmm", "dict", "phone_lm"):
        if not paths[what].exists():
            raise OlgaError(f"PocketSphinx's en-US model is incomplete: {paths[what]} is missing "
                            f"(reinstall: {INSTALL})")
    return paths


def decoder(mode: str = "align", sample_rate: int = SAMPLE_RATE, **options):
    """A new decoder for ``mode`` (see the module docstring)."""
    if mode not in MODES:
        raise OlgaError(f"PocketSphinx mode must be one of {', '.join(MODES)}, got {mode!r}")
    if isinstance(sample_rate, bool) or not isinstance(sample_rate, int) or \
            not 8000 <= sample_rate <= 48000:
        raise OlgaError(f"PocketSphinx sample rate must be 8000-48000 Hz, got {sample_rate!r}")
    ps = _module()
    paths = model_paths()
    config = {"hmm": str(paths["hmm"]), "dict": str(paths["dict"]), "samprate": sample_rate,
              "loglevel": "FATAL"}
    if mode == "align":
        config.update(lm=None, **ALIGN_BEAMS, **ALIGN_OPTIONS)
    elif mode == "phones":
        config.update(lm=None, allphone=str(paths["phone_lm"]), lw=2.0, beam=1e-20,
                      pbeam=1e-20, bestpath=False)
    elif mode == "default":
        config["lm"] = str(paths["lm"])
    else:
        config["lm"] = None
    config.update(options)
    try:
        return ps.Decoder(**config)
    except (RuntimeError, ValueError, KeyError) as exc:
        raise OlgaError(f"PocketSphinx could not start ({mode}): {exc}") from exc


_SHARED: dict[tuple, tuple] = {}


@contextmanager
def shared(mode: str = "align", sample_rate: int = SAMPLE_RATE, **options: float):
    """``with shared("align") as dec:`` one decoder per mode, rate and options for the whole
    process (loading the model and cmudict takes most of a second), used by one thread at a
    time."""
    key = (mode, sample_rate, tuple(sorted(options.items())))
    with _LOCK:
        if key not in _SHARED:
            _SHARED[key] = (decoder(mode, sample_rate, **options), threading.Lock())
        dec, lock = _SHARED[key]
    with lock:
        yield dec


def preload(mode: str = "align", sample_rate: int = SAMPLE_RATE) -> None:
    """Make the shared decoder of ``mode`` now (a service starting up; the bench)."""
    with shared(mode, sample_rate):
        pass


_WORD = re.compile(r"[a-z0-9']+")


def words_of(text: str) -> list[str]:
    """The words of a transcript as the dictionary spells them (lower case, letters, digits and
    apostrophes; punctuation dropped)."""
    if not isinstance(text, str):
        raise OlgaError(f"a transcript must be a string, got {type(text).__name__}")
    return _WORD.findall(text.lower().replace("’", "'"))


def pronounce(dec, word: str) -> list[str]:
    """ARPAbet phones of ``word`` (see the module docstring); added to ``dec`` if new."""
    found = dec.lookup_word(word)
    if found:
        return found.split()
    phones = list(_espeak_phones(word))
    if not phones:
        raise OlgaError(f"cannot pronounce {word!r}: not in cmudict, and eSpeak NG gives no "
                        f"phonemes for it")
    dec.add_word(word, " ".join(phones), True)
    return phones


def add_variants(dec, word: str) -> None:
    """Add eSpeak NG's pronunciations of ``word`` (``VARIANT_VOICES``) to ``dec`` as alternates
    (``word(2)``, ``word(3)``, ...) where the dictionary has not got them yet.  The word must be
    in the dictionary (:func:`pronounce` first).  Forced alignment then takes whichever the
    recording says: cmudict's "papa" is P AA P AH, a British speaker's P AH P AA; cmudict's
    "bought" B AA T, eSpeak's B AO T."""
    have = []
    n = 1
    while (found := dec.lookup_word(word if n == 1 else f"{word}({n})")) is not None:
        have.append(found)
        n += 1
    for voice in VARIANT_VOICES:
        phones = " ".join(_espeak_phones(word, voice))
        if phones and phones not in have:
            dec.add_word(f"{word}({n})", phones, True)
            have.append(phones)
            n += 1


@lru_cache(maxsize=20000)
def _espeak_phones(word: str, voice: str = "en-us") -> tuple[str, ...]:
    from olga.speech import tts
    from olga.speech.backends.phonesets import to_arpabet

    u = tts.synthesize(word, voice=voice)
    out: list[str] = []
    for s in u.segments:
        out += to_arpabet(s.phoneme)
    return tuple(out)


def noise_floor(samples: np.ndarray, seed: int = 0) -> np.ndarray:
    """``samples`` (int16) as PocketSphinx should hear them: where the quietest 1 % of the 10 ms
    frames lie more than ``-SILENCE_DB`` dB under the loud ones (98th percentile), white noise
    ``-FLOOR_DB`` dB under the loud frames is added (seeded: the same input gives the same
    copy); else the samples as they are.  Digital silence has no spectrum: its features
    (the log of zero energy, then normalised over the utterance with the speech) are unlike
    anything the acoustic model heard, and eSpeak NG's takes, whose pauses and stop closures
    are exact zeros, were not aligned at all (29 of 34 takes failed)."""
    x = np.asarray(samples)
    n = x.size // FRAME_SAMPLES
    if n == 0:
        return x
    frames = x[: n * FRAME_SAMPLES].reshape(n, FRAME_SAMPLES).astype(np.float64)
    rms = np.sqrt((frames * frames).mean(axis=1))
    loud = float(np.percentile(rms, 98))
    if loud <= 0.0 or float(np.percentile(rms, 1)) > loud * 10 ** (SILENCE_DB / 20):
        return x
    noise = np.random.default_rng(seed).normal(0.0, loud * 10 ** (FLOOR_DB / 20), x.size)
    return np.clip(np.round(x + noise), -32768, 32767).astype(np.int16)


def process(dec, samples: np.ndarray) -> None:
    """Decode one utterance: ``samples (k,) int16`` mono at the decoder's sample rate."""
    x = np.ascontiguousarray(samples, dtype=np.int16)
    dec.start_utt()
    dec.process_raw(x.tobytes(), False, True)
    dec.end_utt()
