"""The second pass of phone decoding (audio alone): lip closures heard in the spectrum, by a
labial-vs-not classifier of 10 ms frames.

PocketSphinx's phone decoder (:func:`olga.speech.backends.recorded.recognize`, first pass)
hears many stop closures as silence (eSpeak's and Piper's /p/ above all), eSpeak's weak /m b/
murmurs as silence too, and often gives a /b/ or /m/ the wrong place (/d/, /g/, /n/, /v/, /w/).
The lips must close on every /p b m/.  The acoustics of a bilabial closure are simple and
speaker-independent enough for a small network to see them:

- a low-frequency murmur (nasal, or the voice bar of /b/) or a silence, with little energy
  above 1 kHz;
- formant transitions into and out of the closure that *fall* (the lips lengthen the vocal
  tract: F2 and F3 drop towards a low locus), where alveolars and velars rise or pinch;
- a weak release burst with a flat or falling spectrum (alveolar bursts rise to 4-6 kHz,
  velar bursts are compact at 1.5-3 kHz).

The decoder usually gets the *manner* right where it gets the place wrong, so a closure is put
in only where it heard a stop, a nasal, a silence, /v/, /dh/ or /uw/ (``CLOSURE_LIKE``: a
murmur sounds like /uw/ to it), and a labial it heard over part of a closure is stretched over
the whole.  Two rules where the waveform and the classifier together outweigh the decoder
(24 Dec, chosen on the development set of ``tools/labial_dev.py``): a **stop gap** (a short
near-silence, or the end of a pause, before a burst) with a frame at the threshold is a closure
whatever the decoder made of it, unless it heard /t d k g/ there (:func:`stop_gaps`: the
decoder hears the silent closure of /b p/ after a pause or after /s/ as part of the silence or
of the fricative); and a decoded labial in which the classifier hears nothing (probability
under ``VETO_BELOW``) is not one (:func:`veto`: the decoder's context-independent phones take
eSpeak's /v/ and /dh/ for /b m/).  (An
earlier second pass found closures as energy dips on the waveform and re-scored each by a
short forced alignment; on held-out speech it reached fewer closures (56 of 94 against 74)
and closed the lips in error on more frames (2.3 % against 2.0 %); docs/speech.md.)

:func:`features` describes every 10 ms frame (PocketSphinx's frames: frame ``k`` is the 25 ms
Hann window starting at sample ``160 k`` of the 16 kHz audio) by 16 log band energies
(mel-spaced, 80-7600 Hz) relative to the loudest sound of the recording, at seven offsets
from -80 to +80 ms (so the transitions and the burst on both sides are seen), 112 numbers.
:func:`probability` is a small network over those (one hidden layer of 16 tanh units, 1,825
numbers in ``tables/labial_model.json``,
written by ``tools/train_labial.py`` from synthetic speech of many eSpeak NG voices and Piper
and from the aligned LibriVox recordings; the texts of ``olga bench speech``'s held-out
figures and of ``tools/labial_dev.py`` are not among them).  :func:`closures` turns the frame probabilities into closure intervals,
and :func:`add_closures` puts them into a decoded phone list where it has no labial.

Times in seconds; audio ``int16`` mono at 16 kHz.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from olga.errors import OlgaError
from olga.maths import runs

SR = 16000
HOP = 160  # 10 ms: PocketSphinx's frame
WIN = 400  # 25 ms
NFFT = 512
N_BANDS = 16
OFFSETS = (-8, -4, -2, 0, 2, 4, 8)  # frames (10 ms) of context
FLOOR_DB = -60.0  # band levels relative to the recording's loud frames are clipped here
TABLE = Path(__file__).resolve().parent.parent / "tables" / "labial_model.json"
LABIAL = frozenset({"P", "B", "M"})
#: what the phone decoder calls a bilabial closure it misplaces (a stop, a nasal, a silence,
#: the weak /v/ and /dh/, and /uw/: a nasal murmur or voice bar, low F1 and no energy in the
#: upper formants, is the spectrum of a high back rounded vowel, and the context-independent
#: phones take eSpeak's /m/ and /mb/ murmurs for UW); a closure is put only where these
#: cover MIN_CLOSURE_LIKE of it
CLOSURE_LIKE = frozenset({"P", "T", "K", "B", "D", "G", "M", "N", "NG", "V", "DH", "UW"})
MIN_CLOSURE_LIKE = 0.5
_SILENCE = ("SIL", "<sil>", "<s>", "</s>")
#: a frame is near-silent (a stop's closure, a pause) this far (dB) under the loud frames
GAP_DB = -50.0
#: of a silence, only its last GAP_LOOK frames (100 ms) and the burst frame after it are looked
#: at for a stop's closure (a pause before /b/ is not all closure)
GAP_LOOK = 10
#: a decoded stop that names a place: a stop gap over it gets no closure
PLACED = frozenset({"T", "D", "K", "G"})
#: a decoded /p b m/ whose probability stays under VETO_BELOW over its frames and one frame each
#: side is taken for the alveolar of the same manner
VETO_BELOW = 0.1
NOT_LABIAL = {"P": "T", "B": "D", "M": "N"}


def frame_times(n: int) -> np.ndarray:
    """``(n,)`` the centre (s) of each of ``n`` frames."""
    return (np.arange(n) * HOP + WIN / 2) / SR


def _mel_filters() -> np.ndarray:
    """``(N_BANDS, NFFT // 2 + 1)`` triangular filters, mel-spaced over 80-7600 Hz."""
    def mel(f):
        return 2595.0 * np.log10(1.0 + np.asarray(f) / 700.0)

    def hz(m):
        return 700.0 * (10.0 ** (np.asarray(m) / 2595.0) - 1.0)

    edges = hz(np.linspace(mel(80.0), mel(7600.0), N_BANDS + 2))
    f = np.fft.rfftfreq(NFFT, 1.0 / SR)
    lo, mid, hi = edges[:-2, None], edges[1:-1, None], edges[2:, None]
    return np.maximum(0.0, np.minimum((f - lo) / (mid - lo), (hi - f) / (hi - mid)))


def band_levels(x16: np.ndarray) -> np.ndarray:
    """``(n, N_BANDS) float32``: log band energies (dB) of each frame, relative to the 98th
    percentile of the recording's frame energies, clipped below at ``FLOOR_DB``."""
    x = np.asarray(x16, np.float32)
    if x.size < WIN:
        x = np.pad(x, (0, WIN - x.size))
    n = 1 + (x.size - WIN) // HOP
    idx = np.arange(WIN)[None, :] + HOP * np.arange(n)[:, None]
    frames = x[idx] * np.hanning(WIN).astype(np.float32)
    power = np.abs(np.fft.rfft(frames, NFFT, axis=1)) ** 2
    bands = 10.0 * np.log10(power @ _mel_filters().T + 1.0)
    total = 10.0 * np.log10(power.sum(axis=1) + 1.0)
    top = float(np.percentile(total, 98))
    return np.maximum(bands - top, FLOOR_DB).astype(np.float32)


def features(x16: np.ndarray) -> np.ndarray:
    """``(n, len(OFFSETS) * N_BANDS) float32``: each frame's band levels and its neighbours'
    (see the module docstring); beyond the ends the floor level."""
    b = band_levels(x16)
    n = b.shape[0]
    far = max(abs(o) for o in OFFSETS)
    pad = np.concatenate([np.full((far, N_BANDS), FLOOR_DB, np.float32), b,
                          np.full((far, N_BANDS), FLOOR_DB, np.float32)])
    return np.concatenate([pad[far + o:far + o + n] for o in OFFSETS], axis=1)


@dataclass(frozen=True)
class Model:
    """The classifier, a network with one hidden layer: ``z = (features - mean) / scale``,
    ``hidden = tanh(z @ w1 + b1)``, log-odds ``hidden @ w2 + b2`` (``mean, scale (d,)``,
    ``w1 (d, h)``, ``b1, w2 (h,)`` float32); closures are runs of frames at ``threshold`` or
    more, ``shortest_s`` to ``longest_s`` long."""

    mean: np.ndarray
    scale: np.ndarray
    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: float
    threshold: float
    shortest_s: float
    longest_s: float


@lru_cache(maxsize=1)
def model() -> Model:
    """The trained model of ``tables/labial_model.json``."""
    try:
        doc = json.loads(TABLE.read_text())
        mean, scale, w1, b1, w2 = (np.array(doc[k], np.float32)
                                   for k in ("mean", "scale", "w1", "b1", "w2"))
        m = Model(mean, scale, w1, b1, w2, float(doc["b2"]), float(doc["threshold"]),
                  float(doc["shortest_s"]), float(doc["longest_s"]))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise OlgaError(f"{TABLE}: the labial model cannot be read ({exc}); "
                        f"python tools/train_labial.py writes it") from exc
    d = len(OFFSETS) * N_BANDS
    h = m.b1.shape[0] if m.b1.ndim == 1 else -1
    if not (m.mean.shape == m.scale.shape == (d,) and m.w1.shape == (d, h)
            and m.w2.shape == (h,)):
        raise OlgaError(f"{TABLE}: the labial model's arrays have shapes {m.mean.shape}, "
                        f"{m.w1.shape}, {m.w2.shape}; expected ({d},), ({d}, h), (h,)")
    return m


def logit(feats: np.ndarray, m: Model | None = None) -> np.ndarray:
    """``(n,)`` the model's log-odds of a labial closure at each frame of ``feats``."""
    m = m if m is not None else model()
    hidden = np.tanh(((feats - m.mean) / m.scale) @ m.w1 + m.b1)
    return hidden @ m.w2 + m.b2


def probability(x16: np.ndarray, m: Model | None = None) -> np.ndarray:
    """``(n,)`` the probability of a labial closure at each 10 ms frame of ``x16``."""
    return 1.0 / (1.0 + np.exp(-logit(features(x16), m)))


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    firsts, ends = runs(mask)
    return list(zip(firsts.tolist(), ends.tolist(), strict=True))


def closures(x16: np.ndarray, m: Model | None = None) -> list[tuple[float, float, float]]:
    """``[(start, end, mean probability)]``: runs of frames whose probability (smoothed over
    three frames) is at least the model's threshold, ``shortest_s`` to ``longest_s`` long."""
    m = m if m is not None else model()
    return _closures(probability(x16, m), m)


def _closures(p: np.ndarray, m: Model) -> list[tuple[float, float, float]]:
    """:func:`closures` of the frame probabilities ``p (n,)``."""
    if p.size >= 3:
        p = np.convolve(np.pad(p, 1, mode="edge"), np.ones(3) / 3.0, mode="valid")
    out = []
    t = frame_times(p.size)
    half = HOP / SR / 2
    for a, z in _runs(p >= m.threshold):
        length = (z - a) * HOP / SR
        if m.shortest_s - 1e-9 <= length <= m.longest_s + 1e-9:
            out.append((float(t[a] - half), float(t[z - 1] + half), float(p[a:z].mean())))
    return out


def _is_silence(phone: str) -> bool:
    return phone in _SILENCE or phone.startswith(("+", "["))


def frame_levels(x16: np.ndarray, n: int) -> np.ndarray:
    """``(n,) float64``: the level (dB) of the 10 ms around the centre of each of the ``n``
    frames, relative to the 98th percentile of those levels; frame 0 takes the quieter of its
    own and the recording's first 10 ms (so a recording that starts on a closure starts
    near-silent)."""
    x = np.asarray(x16, np.float64)
    if x.size == 0 or n == 0:
        return np.zeros(n)
    centre = np.arange(n) * HOP + WIN // 2
    idx = np.clip(centre[:, None] + np.arange(-HOP // 2, HOP // 2)[None, :], 0, x.size - 1)
    level = 10.0 * np.log10((x[idx] ** 2).mean(axis=1) + 1e-3)
    level[0] = min(level[0], 10.0 * np.log10((x[:HOP] ** 2).mean() + 1e-3))
    return level - np.percentile(level, 98)


def stop_gaps(x16: np.ndarray, p: np.ndarray, phones: list[tuple[str, float, float]],
              m: Model) -> list[tuple[float, float]]:
    """``[(start, end)]`` s: the lip closures of stops the waveform shows, whatever the decoder
    heard there.  A gap is a run of near-silent frames (``GAP_DB``) with sound after it; of
    its last ``GAP_LOOK`` frames and the burst frame after it, those from the first to the last
    whose probability ``p`` (``(n,)``, unsmoothed) is at the model's threshold are the
    closure (the burst frame counts as the gap's last).  Where the decoded ``phones`` have a
    /t d k g/ over it, the decoder's place wins and there is none."""
    levels = frame_levels(x16, p.size)
    t = frame_times(p.size)
    half = HOP / SR / 2
    out = []
    for a, z in _runs(levels <= GAP_DB):
        if z >= p.size:  # silence to the end: no burst
            continue
        look = max(a, z - GAP_LOOK)
        high = np.flatnonzero(p[look:z + 1] >= m.threshold)
        if high.size == 0:
            continue
        last = min(look + int(high[-1]), z - 1)
        first = min(look + int(high[0]), last)
        start, end = float(t[first] - half), float(t[last] + half)
        if any(ph in PLACED and s < end and e > start for ph, s, e in phones):
            continue
        out.append((start, end))
    return out


def veto(p: np.ndarray, phones: list[tuple[str, float, float]]) -> list[tuple[str, float, float]]:
    """``phones`` with each decoded /p b m/ in which the classifier hears no closure (the
    probability ``p (n,)`` under ``VETO_BELOW`` over its frames and one frame each side) taken
    for /t d n/ (``NOT_LABIAL``)."""
    out = []
    for ph, s, e in phones:
        if ph in NOT_LABIAL:
            a, z = max(0, round(s * SR / HOP) - 1), round(e * SR / HOP) + 1
            if float(p[a:z].max(initial=0.0)) < VETO_BELOW:
                ph = NOT_LABIAL[ph]
        out.append((ph, s, e))
    return out


def add_closures(x16: np.ndarray, phones: list[tuple[str, float, float]],
                 m: Model | None = None) -> list[tuple[str, float, float]]:
    """``phones`` (decoded ``[(ARPAbet or SIL, start, end)]``) with the lip closures the
    classifier hears, in three steps: (1) a decoded /p b m/ in which it hears none is not one
    (:func:`veto`); (2) a labial over every closure :func:`closures` finds that no decoded
    /P B M/ overlaps, only where the decoder heard a closure-like sound there (``CLOSURE_LIKE``
    or a silence over ``MIN_CLOSURE_LIKE`` of it): "M" where it heard a nasal, else "B"; a
    decoded labial that overlaps a closure but covers only part of it is stretched over the
    whole of it: a closure is one lip closure (the decoder often hears the /m/ of /mb mp/ and
    gives the stop's closure silence or voice bar to the next phone); (3) a "B" over every stop
    gap (:func:`stop_gaps`) where there is no labial yet."""
    m = m if m is not None else model()
    prob = probability(x16, m)
    phones = veto(prob, phones)
    out = list(phones)
    for a, b, _ in _closures(prob, m):
        over = [p for p, s, e in phones if s < b and e > a]
        heard = [(p, s, e) for p, s, e in out if s < b and e > a and p in LABIAL]
        if heard:  # stretched: the first back to the closure's start, the last on to its end
            (p0, s0, e0), (p1, s1, e1) = heard[0], heard[-1]
            if len(heard) == 1:
                out = put(out, p0, min(a, s0), max(b, e0))
            else:
                out = put(put(out, p0, min(a, s0), e0), p1, s1, max(b, e1))
            continue
        like = sum(min(b, e) - max(a, s) for p, s, e in phones
                   if s < b and e > a and (p in CLOSURE_LIKE or _is_silence(p)))
        if like < MIN_CLOSURE_LIKE * (b - a):  # the decoder heard a vowel, a glide, a
            continue  # fricative there: its manner of articulation wins
        name = "M" if any(p in ("N", "NG") for p in over) else "B"
        out = put(out, name, a, b)
    for a, b in stop_gaps(x16, prob, phones, m):
        if not any(ph in LABIAL and s < b and e > a for ph, s, e in out):
            out = put(out, "B", a, b)
    return out


def put(phones: list[tuple[str, float, float]], phone: str, a: float,
        b: float) -> list[tuple[str, float, float]]:
    """``phone`` over ``[a, b]``: what overlaps is cut back."""
    new = []
    for p, s, e in phones:
        if e <= a or s >= b:
            new.append((p, s, e))
            continue
        if s < a:
            new.append((p, s, a))
        if e > b:
            new.append((p, b, e))
    new.append((phone, a, b))
    return sorted(new, key=lambda t: t[1])
