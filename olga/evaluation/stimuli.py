"""The stimulus set of the audio-visual intelligibility test: VCV tokens in white noise.

After Beskow et al. (1997), as reported in the paper: 17 English consonants in symmetric vowel
context, audio degraded by white noise to 3 dB SNR, presented audio only, audio-visual (the
synthetic face, a natural face) and visual only.  See docs/evaluation.md.

Conventions: seconds; audio ``(k,) float32`` in [-1, 1] (written as 16-bit mono WAV / AAC);
levels in dB re full scale (dBFS, a full-scale sine is -3 dBFS as RMS).

SNR
---
``SNR = L_speech - L_noise`` in dB, where ``L_noise = 20 log10(rms(noise))`` over the whole
stimulus (the noise runs from the first to the last sample) and ``L_speech`` is the **active
speech level** of ITU-T P.56 (method B; :func:`active_level`): the RMS over the samples where
speech is active, not over the whole token with its silences.  Every token is first scaled to
the same active level (``SPEECH_LEVEL`` = -26 dBFS), then noise is added at
``L_speech - SNR``.  The noise is Gaussian white noise from ``numpy.random.default_rng`` seeded
per token (``seed`` of the set + the token's index), scaled so that its *measured* RMS is exact.
"""

from __future__ import annotations

import csv
import io
import json
import math
import random
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from olga.errors import OlgaError

#: the 17 consonants, eSpeak NG mnemonics, in the order of the response buttons
CONSONANTS = ("p", "b", "m", "f", "v", "T", "D", "t", "d", "n", "s", "z", "S", "l", "r", "k", "g")
#: what a subject sees on the buttons: label and an example word
LABELS = {
    "p": ("p", "pea"), "b": ("b", "bee"), "m": ("m", "me"), "f": ("f", "fee"),
    "v": ("v", "vee"), "T": ("th", "thin"), "D": ("dh", "this"), "t": ("t", "tea"),
    "d": ("d", "dee"), "n": ("n", "knee"), "s": ("s", "see"), "z": ("z", "zee"),
    "S": ("sh", "she"), "l": ("l", "lee"), "r": ("r", "ree"), "k": ("k", "key"),
    "g": ("g", "gee"),
}
#: vowel context name -> eSpeak mnemonic (a as in "father", i as in "beet", u as in "boot")
VOWELS = {"a": "A:", "i": "i:", "u": "u:"}

#: condition -> (what is seen, whether the noisy audio is heard)
CONDITIONS = {
    "audio": ("black", True),  # audio only: a black picture
    "av_olga": ("olga", True),  # audio + the synthetic face
    "av_human": ("human", True),  # audio + the natural face (characters/human.glb)
    "visual": ("olga", False),  # the synthetic face, silent
}
DEFAULT_CONDITIONS = ("audio", "av_olga", "av_human", "visual")

DEFAULT_SNR = 3.0
DEFAULT_SEED = 1997
SPEECH_LEVEL = -26.0  # dBFS, active speech level of every token before noise
LEAD_IN = 0.5  # s of noise (and a still face) before the token
LEAD_OUT = 0.5  # s after it
DEFAULT_RATE = 140  # words per minute: clear, unhurried VCV tokens

# ITU-T P.56 method B constants
P56_TIME_CONSTANT = 0.03  # s, envelope smoothing
P56_HANGOVER = 0.2  # s
P56_MARGIN = 15.9  # dB between the active level and the activity threshold


def token_text(consonant: str, vowel: str) -> str:
    """The eSpeak phoneme input of one VCV token, e.g. ``[[A:'pA:]]`` (stress on the second
    syllable), so the consonant is exactly the one asked for, whatever the spelling rules."""
    if consonant not in CONSONANTS:
        raise OlgaError(f"unknown consonant {consonant!r}: expected one of {' '.join(CONSONANTS)}")
    if vowel not in VOWELS:
        raise OlgaError(f"unknown vowel context {vowel!r}: expected one of {', '.join(VOWELS)}")
    v = VOWELS[vowel]
    return f"[[{v}'{consonant}{v}]]"


# ---------------------------------------------------------------------------- levels


def active_level(x: np.ndarray, sample_rate: int) -> tuple[float, float]:
    """ITU-T P.56 method B active speech level of ``x (k,) float``: ``(level_dB, activity)``.

    The envelope is ``|x|`` smoothed twice by a first-order filter (time constant 30 ms); a
    sample is active for threshold ``c`` if the envelope reached ``c`` within the last 200 ms
    (hangover).  For thresholds ``c_j = 2^-j`` the active level is ``A_j = 10 log10(sum x^2 /
    n_active_j)``; the result is where ``A_j - 20 log10(c_j)`` crosses the 15.9 dB margin
    (interpolated in dB).  ``activity`` is the active fraction of the samples.
    """
    from scipy.ndimage import maximum_filter1d
    from scipy.signal import lfilter

    x = np.asarray(x, dtype=np.float64).reshape(-1)
    if x.size == 0 or not np.any(x):
        raise OlgaError("cannot measure the active level of silence")
    g = math.exp(-1.0 / (P56_TIME_CONSTANT * sample_rate))
    env = lfilter([1 - g], [1, -g], lfilter([1 - g], [1, -g], np.abs(x)))
    hang = max(1, int(round(P56_HANGOVER * sample_rate)))
    # envelope maximum over the trailing window [i - hang, i]
    held = maximum_filter1d(env, size=hang + 1, origin=hang // 2, mode="constant", cval=0.0)
    energy = float(np.sum(x * x))
    thresholds = 2.0 ** -np.arange(0, 25, dtype=np.float64)[::-1]  # 2^-24 .. 1, increasing
    held_sorted = np.sort(held)
    counts = held.size - np.searchsorted(held_sorted, thresholds, side="left")
    valid = counts > 0
    a_db = np.full(thresholds.shape, np.inf)
    a_db[valid] = 10 * np.log10(energy / counts[valid])
    c_db = 20 * np.log10(thresholds)
    diff = a_db - c_db  # falls as the threshold rises
    idx = np.flatnonzero(valid & (diff <= P56_MARGIN))
    if idx.size == 0 or idx[0] == 0:
        level = 10 * math.log10(energy / x.size)  # no crossing: everything is "active"
        return level, 1.0
    j = idx[0]  # first threshold at or under the margin; j - 1 is above it
    d0, d1 = diff[j - 1], diff[j]
    f = (d0 - P56_MARGIN) / (d0 - d1) if d0 != d1 else 0.0
    level = a_db[j - 1] + f * (a_db[j] - a_db[j - 1])
    n_active = counts[j - 1] + f * (counts[j] - counts[j - 1])
    return float(level), float(n_active / x.size)


def rms_db(x: np.ndarray) -> float:
    x = np.asarray(x, dtype=np.float64)
    return 10 * math.log10(float(np.mean(x * x)) + 1e-30)


def white_noise(n: int, level_db: float, seed: int) -> np.ndarray:
    """``(n,) float64`` Gaussian white noise whose measured RMS is exactly ``level_db`` dBFS."""
    noise = np.random.default_rng(seed).standard_normal(n)
    return noise * (10 ** (level_db / 20) / math.sqrt(float(np.mean(noise * noise))))


def degrade(speech: np.ndarray, sample_rate: int, snr_db: float, seed: int,
            lead_in: float = LEAD_IN, lead_out: float = LEAD_OUT,
            level_db: float = SPEECH_LEVEL) -> dict:
    """Scale ``speech`` to ``level_db`` active level, pad it, add white noise at ``snr_db``.

    Returns ``{"clean", "noise", "mix"}`` (each ``(k,) float64``, the same length, the speech
    starting at ``lead_in`` s) and the measured ``speech_db``, ``noise_db``, ``snr_db``.  If the
    mix would clip, all three are scaled down together (the SNR does not change).
    """
    pad0, pad1 = int(round(lead_in * sample_rate)), int(round(lead_out * sample_rate))
    clean = np.concatenate([np.zeros(pad0), np.asarray(speech, np.float64), np.zeros(pad1)])
    level, _ = active_level(clean, sample_rate)  # measured as presented, silences included
    clean = clean * 10 ** ((level_db - level) / 20)
    level, _ = active_level(clean, sample_rate)  # P.56 thresholds are fixed: refine once
    clean = clean * 10 ** ((level_db - level) / 20)
    noise = white_noise(clean.size, level_db - snr_db, seed)
    mix = clean + noise
    peak = float(np.max(np.abs(mix)))
    if peak > 0.99:
        k = 0.99 / peak
        clean, noise, mix = clean * k, noise * k, mix * k
    speech_db = active_level(clean, sample_rate)[0]
    return {"clean": clean, "noise": noise, "mix": mix, "speech_db": speech_db,
            "noise_db": rms_db(noise), "snr_db": speech_db - rms_db(noise)}


def measured_snr(mix: np.ndarray, clean: np.ndarray, sample_rate: int) -> float:
    """SNR in dB of a produced stimulus: active level of ``clean`` minus the RMS level of
    ``mix - clean`` (both as written, e.g. int16 samples / 32768)."""
    mix = np.asarray(mix, np.float64)
    clean = np.asarray(clean, np.float64)
    return active_level(clean, sample_rate)[0] - rms_db(mix - clean)


# ---------------------------------------------------------------------------- the set


@dataclass
class Stimulus:
    """One row of the manifest."""

    file: str  # the video, relative to the set's folder
    consonant: str
    vowel: str
    condition: str
    snr: float | None  # None: no audio (visual only)
    seed: int
    repetition: int
    character: str  # character file name, or "" (audio only)
    duration: float  # s
    wav: str = ""  # the noisy audio, relative ("" for visual only)
    clean: str = ""  # the clean (scaled) speech that went into it
    measured_snr: float | None = None
    speech_start: float = LEAD_IN
    speech_end: float = 0.0

    @property
    def token(self) -> str:
        return f"{self.vowel}{self.consonant}{self.vowel}"


MANIFEST_FIELDS = [f for f in Stimulus.__dataclass_fields__]


def available_conditions(conditions, characters: dict) -> tuple[list[str], list[str]]:
    """``(usable, skipped-with-reason)``: ``av_human`` needs ``characters/human.glb``."""
    usable, skipped = [], []
    for c in conditions:
        if c not in CONDITIONS:
            raise OlgaError(f"unknown condition {c!r}: expected {', '.join(CONDITIONS)}")
        face = CONDITIONS[c][0]
        if face in ("olga", "human") and characters.get(face) is None:
            skipped.append(f"{c} (no characters/{face}.glb)")
            continue
        usable.append(c)
    return usable, skipped


def default_characters() -> dict:
    """``{"olga": path, "human": path or None}``: Olga, else the default character."""
    from olga import paths

    human = paths.CHARACTERS / "human.glb"
    return {"olga": paths.default_character(), "human": human if human.exists() else None}


def plan(consonants=CONSONANTS, vowels=tuple(VOWELS), conditions=DEFAULT_CONDITIONS,
         repetitions: int = 1, snr: float = DEFAULT_SNR, seed: int = DEFAULT_SEED,
         characters: dict | None = None) -> tuple[list[Stimulus], list[str]]:
    """The manifest rows (not yet rendered) and the conditions skipped.  Token ``n`` (in the
    order consonant, vowel, repetition) has noise seed ``seed + n``; the same token gets the
    same noise in every audio condition, so conditions differ only in the picture."""
    characters = default_characters() if characters is None else characters
    for c in consonants:
        if c not in CONSONANTS:
            raise OlgaError(f"unknown consonant {c!r}: expected one of {' '.join(CONSONANTS)}")
    for v in vowels:
        if v not in VOWELS:
            raise OlgaError(f"unknown vowel context {v!r}: expected one of {', '.join(VOWELS)}")
    if repetitions < 1:
        raise OlgaError(f"repetitions must be at least 1, got {repetitions}")
    usable, skipped = available_conditions(conditions, characters)
    if not usable:
        raise OlgaError("no condition can be made: " + "; ".join(skipped))
    rows = []
    n = 0
    for cons in consonants:
        for vow in vowels:
            for rep in range(1, repetitions + 1):
                for cond in usable:
                    face, audible = CONDITIONS[cond]
                    char = characters.get(face)
                    stem = f"{vow}{_safe(cons)}{vow}_{cond}_r{rep}"
                    rows.append(Stimulus(
                        file=f"video/{stem}.mp4", consonant=cons, vowel=vow, condition=cond,
                        snr=float(snr) if audible else None, seed=seed + n, repetition=rep,
                        character=Path(char).name if char is not None else "",
                        duration=0.0,
                        wav=f"audio/{vow}{_safe(cons)}{vow}_r{rep}_snr{snr:g}.wav" if audible else "",
                        clean=f"audio/{vow}{_safe(cons)}{vow}_r{rep}_clean.wav" if audible else "",
                    ))
                n += 1
    return rows, skipped


def _safe(consonant: str) -> str:
    """File-name form of a mnemonic (T, D, S are capitals: keep them apart from t, d, s on
    case-insensitive file systems)."""
    return {"T": "th", "D": "dh", "S": "sh"}.get(consonant, consonant)


def presentation_order(rows: list[Stimulus], subject: str, seed: int = DEFAULT_SEED) -> list[int]:
    """A random order of the row indices for ``subject``, reproducible from ``(seed, subject)``
    (and the same on every machine: ``random.Random`` seeded with a string)."""
    order = list(range(len(rows)))
    random.Random(f"{seed}:{subject}").shuffle(order)
    return order


# ---------------------------------------------------------------------------- files


def read_wav(path: Path) -> tuple[np.ndarray, int]:
    """``(k,) float64`` in [-1, 1) (``int16 / 32768``) and the sample rate."""
    from olga import wav

    x, sr = wav.read_wav(path)
    return x.astype(np.float64) / wav.SCALE, sr


def manifest_csv(rows: list[Stimulus]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=MANIFEST_FIELDS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        d = asdict(r)
        d["snr"] = "" if r.snr is None else f"{r.snr:g}"
        d["measured_snr"] = "" if r.measured_snr is None else f"{r.measured_snr:.3f}"
        d["duration"] = f"{r.duration:.3f}"
        d["speech_start"], d["speech_end"] = f"{r.speech_start:.3f}", f"{r.speech_end:.3f}"
        w.writerow(d)
    return buf.getvalue()


def load_manifest(folder) -> tuple[dict, list[Stimulus]]:
    """``(settings, rows)`` from ``folder/manifest.json``."""
    path = Path(folder) / "manifest.json"
    if not path.exists():
        raise OlgaError(f"{folder}: no manifest.json here (make the set with 'olga avtest make')")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        rows = [Stimulus(**r) for r in doc["stimuli"]]
    except (ValueError, KeyError, TypeError) as exc:
        raise OlgaError(f"{path}: not a stimulus manifest ({exc})") from None
    return doc.get("settings", {}), rows
