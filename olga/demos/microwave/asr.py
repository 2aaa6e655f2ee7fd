"""Speech recognition for the demo: PocketSphinx 5 restricted to the domain's JSGF grammar.

PocketSphinx is optional (``pip install 'olga[pocketsphinx]'``).  The decoder comes from the
project's one PocketSphinx helper, :mod:`olga.speech.backends.sphinx` (model paths, install
hint), where it is installed; until then from the same few lines here.  Audio of any rate is
resampled to 16 kHz mono.
"""

from __future__ import annotations

import tempfile
import threading
import wave
from pathlib import Path

import numpy as np

from olga.errors import OlgaError

RATE = 16000
INSTALL = "pip install 'olga[pocketsphinx]'"


def _decoder(jsgf_path: Path):
    try:
        from olga.speech.backends import sphinx
    except ImportError:
        pass
    else:
        return sphinx.decoder("grammar", jsgf=str(jsgf_path))
    try:
        import pocketsphinx
    except ImportError as exc:
        from olga.errors import MissingDependency

        raise MissingDependency("PocketSphinx (speech recognition)", INSTALL) from exc
    base = Path(pocketsphinx.get_model_path()) / "en-us"
    return pocketsphinx.Decoder(hmm=str(base / "en-us"), dict=str(base / "cmudict-en-us.dict"),
                                lm=None, jsgf=str(jsgf_path), samprate=RATE, loglevel="FATAL")


class Recognizer:
    """Grammar-restricted recognition of one utterance at a time (thread-safe)."""

    def __init__(self, grammar: str):
        self._dir = tempfile.TemporaryDirectory(prefix="olga-asr-")
        path = Path(self._dir.name) / "grammar.jsgf"
        path.write_text(grammar, encoding="utf-8")
        self.decoder = _decoder(path)
        self._lock = threading.Lock()

    def recognise(self, samples: np.ndarray, rate: int) -> str:
        """The words heard in ``samples`` (int16 or float, mono), "" if none."""
        x = condition(resample(samples, rate))
        with self._lock:
            d = self.decoder
            d.start_utt()
            d.process_raw(x.tobytes(), False, True)
            d.end_utt()
            hyp = d.hyp()
        return hyp.hypstr.strip() if hyp is not None else ""

    def recognise_file(self, path) -> str:
        samples, rate = read_wav(path)
        return self.recognise(samples, rate)


#: noise floor added to every utterance (standard deviation, 16-bit units: about -60 dB FS)
NOISE_FLOOR = 30.0
PAD = 0.25  # seconds of (noise-floor) silence before and after


def condition(x: np.ndarray) -> np.ndarray:
    """Pad with a quarter second of silence on each side and add a faint noise floor.

    Synthetic speech (eSpeak NG, which the tests feed in) has stretches of exact digital
    zeros; PocketSphinx's features (log energies, cepstral mean) go wrong on them and the
    grammar search falls off its path mid-sentence (about half of the questions were lost).
    A microphone's own noise floor is far above this, so live input is unchanged."""
    rng = np.random.default_rng(len(x))
    pad = np.zeros(int(PAD * RATE))
    y = np.concatenate([pad, x.astype(np.float64), pad])
    y += rng.normal(0.0, NOISE_FLOOR, y.size)
    return np.clip(y, -32768, 32767).astype(np.int16)


def resample(samples: np.ndarray, rate: int) -> np.ndarray:
    x = np.asarray(samples)
    if x.ndim > 1:
        x = x.mean(axis=1)
    if x.dtype.kind == "f":
        x = np.clip(x, -1.0, 1.0) * 32767.0
    x = x.astype(np.float64)
    if rate != RATE:
        from math import gcd

        from scipy.signal import resample_poly

        g = gcd(int(rate), RATE)
        x = resample_poly(x, RATE // g, int(rate) // g)
    return np.clip(x, -32768, 32767).astype(np.int16)


def read_wav(path) -> tuple[np.ndarray, int]:
    """``(samples int16, rate)`` of a 16-bit PCM WAV file (an error naming the file if not)."""
    try:
        with wave.open(str(path), "rb") as w:
            if w.getsampwidth() != 2:
                raise OlgaError(f"{path}: {8 * w.getsampwidth()}-bit WAV; the demo reads "
                                "16-bit PCM")
            data = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2")
            ch = w.getnchannels()
            rate = w.getframerate()
    except (OSError, EOFError, wave.Error) as exc:
        raise OlgaError(f"{path}: not a readable WAV file ({exc})") from None
    if ch > 1:
        data = data.reshape(-1, ch)
    return data, rate

