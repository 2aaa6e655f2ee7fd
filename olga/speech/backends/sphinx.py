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
MODES = ("align", "phones", "keywords", "grammar", "default")

_LOCK = threading.Lock()
#: the forced alignment's beams: narrower than PocketSphinx's defaults (1e-48), which makes it
#: about 1.4x faster with the same word edges on the test recordings; where they lose the path
#: (no alignment found), :func:`olga.speech.backends.recorded.align` tries again with WIDE_BEAMS
ALIGN_BEAMS = {"beam": 1e-30, "pbeam": 1e-30, "wbeam": 1e-20}
WIDE_BEAMS = {"beam": 1e-48, "pbeam": 1e-48, "wbeam": 7e-29}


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
        config.update(lm=None, **ALIGN_BEAMS)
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
    phones = _espeak_phones(word)
    if not phones:
        raise OlgaError(f"cannot pronounce {word!r}: not in cmudict, and eSpeak NG gives no "
                        f"phonemes for it")
    dec.add_word(word, " ".join(phones), True)
    return phones


def _espeak_phones(word: str) -> list[str]:
    from olga.speech import tts
    from olga.speech.backends.phonesets import to_arpabet

    u = tts.synthesize(word, voice="en-us")
    out = []
    for s in u.segments:
        out += to_arpabet(s.phoneme)
    return out


def process(dec, samples: np.ndarray) -> None:
    """Decode one utterance: ``samples (k,) int16`` mono at the decoder's sample rate."""
    x = np.ascontiguousarray(samples, dtype=np.int16)
    dec.start_utt()
    dec.process_raw(x.tobytes(), False, True)
    dec.end_utt()
