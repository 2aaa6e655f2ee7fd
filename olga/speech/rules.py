"""The paper's visual speech rules: targets by under-specification, interpolation, smoothing.

Three steps per articulation parameter (Beskow 1995, as in the paper):

1. each (visual) segment gets a target from its phoneme class (``tables/targets.tsv``) or is
   left undefined (NaN);
2. undefined targets are linearly interpolated (at segment centres) between the nearest defined
   segments, so a consonant's lips take the shape of the vowels around it;
3. the step function is smoothed by a zero-phase low-pass (first order run forwards and
   backwards, i.e. the two-sided exponential kernel), one time constant per parameter.

Closures survive smoothing: before smoothing each closure step (target >= 95 % on an occlusion)
is widened by ``tau * ln 10`` into its neighbours (so the smoothed curve crosses 95 % at the
segment's edges), and after smoothing the curve is raised to the closure target on every sample
that brackets the segment (the last sample at or before its start to the first at or after its
end), so that ``track.at(t)`` reaches the target for every t inside it, however short it is.

Visual segments are not eSpeak's events: see :mod:`olga.speech.align` and ``"alignment"`` in
``tables/rules.json``; where the utterance's waveform shows a /p b m f v/ closure edge, the
edge is put there (:func:`acoustic_boundaries`, ``"acoustic_alignment"``).  Diphthongs are split into sub-segments (``"diphthong_split"``).

Units: seconds; ``jaw_rotation`` in degrees, every other parameter in percent.  Output:
``{name: Track}`` sampled at ``rate`` Hz (default 200) over ``[0, utterance.duration]``.
All work is array maths over segments and samples; the only Python loops are over the seven
parameters and the class look-up of each segment.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from olga.anim.track import Track
from olga.errors import OlgaError
from olga.speech.phonemes import TABLES, _read_tsv, lookup
from olga.speech.tts import Utterance

DEFAULT_RATE = 200.0
#: seconds: how close a track sample may come to a segment edge and count as past it
TIE = 1e-9


@lru_cache(maxsize=1)
def config() -> dict:
    return json.loads((TABLES / "rules.json").read_text(encoding="utf-8"))


PARAMETERS: tuple[str, ...] = tuple(config()["parameters"])
UNITS: dict[str, str] = dict(config()["units"])


@lru_cache(maxsize=1)
def target_table() -> dict[str, np.ndarray]:
    """class -> ``(7,) float64`` targets in PARAMETERS order, NaN where undefined."""
    path = TABLES / "targets.tsv"
    out = {}
    for row in _read_tsv(path):
        if len(row) != 1 + len(PARAMETERS):
            raise OlgaError(f"{path}: class {row[0]!r} needs {len(PARAMETERS)} targets, "
                            f"got {len(row) - 1}")
        out[row[0]] = np.array([np.nan if v.strip() == "-" else float(v) for v in row[1:]])
    return out


@lru_cache(maxsize=1)
def _target_matrix() -> tuple[dict[str, int], np.ndarray]:
    """class -> row, and the ``(n_classes, 7)`` targets (the ``consonant`` row for unknown)."""
    table = target_table()
    names = list(table)
    return {n: i for i, n in enumerate(names)}, np.stack([table[n] for n in names])


@dataclass(frozen=True)
class VisualSegments:
    """``starts, ends (n,) float64`` s; ``classes`` n class names; ``targets (n, 7)`` (NaN =
    undefined); ``source (n,) int`` index of the utterance segment each came from (-1 for the
    rest segments added at the edges)."""

    starts: np.ndarray
    ends: np.ndarray
    classes: tuple[str, ...]
    targets: np.ndarray
    source: np.ndarray


def _class_of(seg, ph, long_pause: float) -> tuple[str, ...]:
    if ph.kind == "pause":
        return ("rest",) if seg.duration >= long_pause else ("pause",)
    return ph.classes


def _at_rate(value, al: dict, rate: float) -> float:
    """A scalar, or a list with one value per ``al["rates"]`` interpolated at ``rate``."""
    if isinstance(value, (int, float)):
        return float(value)
    return float(np.interp(rate, al["rates"], value))


def voice_alignment(al: dict, voice: str) -> dict:
    """The measured table of ``voice`` in ``al["voices"]``: the voice itself, else its
    language (``en-us`` -> ``en``, ``sv+f3`` -> ``sv``), else ``en``."""
    tables = al["voices"]
    v = (voice or "en").lower()
    for key in (v, v.split("+")[0], v.split("+")[0].split("-")[0], "en"):
        if key in tables:
            return tables[key]
    return next(iter(tables.values()))


def align_boundaries(b: np.ndarray, names: list[str], kinds: list[str], cfg: dict,
                     rate: float = 175.0, voice: str = "en",
                     word_initial: np.ndarray | None = None) -> np.ndarray:
    """Move segment boundaries ``b (n+1,)`` from the acoustic events to the visual gestures.

    ``names``/``kinds`` per segment.  ``cfg["alignment"]`` names the phonemes of each rule and
    holds, per voice (:func:`voice_alignment`) and speaking rate (interpolated at ``rate``,
    words per minute), the offsets measured from the waveform (:mod:`olga.speech.align`):

    - a segment of a rule starts ``onset_ms`` from its event after a vowel (or a pause),
      ``onset_after_consonant_ms`` after a consonant and ``onset_word_initial_ms`` when it
      begins a word after a vowel (``word_initial (n,) bool``; where measured), at most
      ``max_share_of_previous`` into the previous segment;
    - a voiceless stop ends at its event (eSpeak's event is the burst: the aspiration belongs
      to the next segment's gesture) unless its table gives ``release_before_next_ms`` (Piper,
      whose /p/ segment holds closure, burst and aspiration); the others release ``release_before_next_ms`` before a following
      vowel's event (``release_before_consonant_ms`` before a consonant), keeping
      ``min_share`` of their duration from the moved onset, and never ending before their
      event (so the closure still covers the event, however short).

    Boundaries only move earlier; when two rules move one boundary the earlier position wins.
    """
    al = cfg["alignment"]
    table = voice_alignment(al, voice)
    n = len(names)
    out = b.copy()
    if n == 0:
        return out
    name_arr = np.array(names, dtype=object)
    vowel = np.array([k == "vowel" for k in kinds], bool)
    cons = np.array([k == "consonant" for k in kinds], bool)
    dur = np.diff(b)
    for rule, phonemes in al["phonemes"].items():
        values = table.get(rule)
        if not values:
            continue
        j = np.flatnonzero(np.isin(name_arr, phonemes))
        i = j[j > 0]  # the first segment has no onset to move
        if i.size:
            onset = np.full(i.size, _at_rate(values.get("onset_ms", 0.0), al, rate) / 1000.0)
            if "onset_word_initial_ms" in values and word_initial is not None:
                onset[word_initial[i] & vowel[i - 1]] = _at_rate(
                    values["onset_word_initial_ms"], al, rate) / 1000.0
            if "onset_after_consonant_ms" in values:
                onset[cons[i - 1]] = _at_rate(values["onset_after_consonant_ms"], al,
                                              rate) / 1000.0
            floor = b[i - 1] + (1.0 - al["max_share_of_previous"]) * dur[i - 1]
            np.minimum.at(out, i, np.maximum(b[i] + onset, floor))
    starts = np.minimum(out[:-1], b[:-1])  # the moved onsets
    for rule, phonemes in al["phonemes"].items():
        values = table.get(rule)
        if not values:
            continue
        j = np.flatnonzero(np.isin(name_arr, phonemes))
        if rule == "voiceless_stop" and "release_before_next_ms" not in values:
            np.minimum.at(out, j + 1, b[j])  # released at the burst (eSpeak: the event)
            continue
        j = j[j + 1 < n]
        for key, ctx in (("release_before_next_ms", vowel), ("release_before_consonant_ms", cons)):
            if key not in values:
                continue
            k = j[ctx[j + 1]]
            release = _at_rate(values[key], al, rate) / 1000.0
            share = al["min_share"]
            keep = np.maximum(starts[k] + share * (b[k + 1] - starts[k]), b[k])
            np.minimum.at(out, k + 1, np.maximum(b[k + 1] - release, keep))
    out[0] = b[0]
    return np.maximum.accumulate(out)


#: the landmarks of the last few utterances (derived data: the same utterance is evaluated
#: again when the smoothing changes, or by the other model): ``[(samples, segments, rate,
#: phonemes, marks)]``, newest last
_LANDMARKS: list[tuple] = []


def _landmarks(utterance: Utterance, phonemes: tuple[str, ...]) -> list:
    """:func:`olga.speech.align.acoustic_landmarks` of ``utterance``, cached by identity of
    its samples (and equality of its segments)."""
    from olga.speech.align import acoustic_landmarks

    for samples, segs, sr, names, marks in _LANDMARKS:
        if samples is utterance.samples and sr == utterance.sample_rate and names == phonemes \
                and segs == utterance.segments:
            return marks
    marks = acoustic_landmarks(utterance.samples, utterance.sample_rate, utterance.segments,
                               phonemes)
    _LANDMARKS.append((utterance.samples, utterance.segments, utterance.sample_rate, phonemes,
                       marks))
    del _LANDMARKS[:-4]
    return marks


def acoustic_boundaries(utterance: Utterance, b: np.ndarray, cfg: dict,
                        events: np.ndarray | None = None) -> np.ndarray:
    """Boundaries ``b (n+1,)`` (after :func:`align_boundaries`) with the closure edges of
    ``cfg["acoustic_alignment"]["phonemes"]`` put on the utterance's own waveform.

    eSpeak NG's timing drifts from one synthesis to the next (a few ms, from internal state),
    so offsets measured once cannot follow it; the landmarks of
    :func:`olga.speech.align.acoustic_landmarks` can.  An edge moves to its landmark only
    where the waveform shows it (``onset_seen``/``release_seen``), it faces a segment outside
    the set (in /mp/ the lips close once: the shared edge stays), it lies within
    ``max_shift_ms`` of the table's edge and leaves each neighbour ``min_neighbour_ms``, and
    the closure still covers the middle of its event segment (``events (n+1,)``, the event
    boundaries; default ``b``), so it closes however short the segment; every other edge
    keeps the table offsets.  Without samples, ``b`` is returned as it is.
    """
    ac = cfg.get("acoustic_alignment")
    segs = utterance.segments
    if not ac or not segs or utterance.samples.size == 0:
        return b
    phonemes = tuple(ac["phonemes"])
    raw = np.array([s.phoneme for s in segs], dtype=object)
    labial = np.isin(raw, phonemes)
    if not labial.any():
        return b
    marks = _landmarks(utterance, phonemes)
    if not marks:
        return b
    i = np.array([m.index for m in marks])
    on = np.array([m.onset for m in marks])
    off = np.array([m.release for m in marks])
    seen_on = np.array([m.onset_seen for m in marks])
    seen_off = np.array([m.release_seen for m in marks])
    # a source whose timing is looser than eSpeak's (Piper's durations, a recognizer's 10 ms
    # frames) lets its edges go further to the waveform
    timing = utterance.info.get("alignment", "")
    shift = ac.get("max_shift_ms_by_timing", {}).get(timing, ac["max_shift_ms"]) / 1000.0
    keep = ac["min_neighbour_ms"] / 1000.0
    n = len(segs)
    prev_in = np.concatenate([[True], labial[:-1]])[i]
    next_in = np.concatenate([labial[1:], [True]])[i]
    ok_on = seen_on & ~prev_in & (np.abs(on - b[i]) <= shift)
    ok_on &= on >= b[np.maximum(i - 1, 0)] + keep
    ok_off = seen_off & ~next_in & (np.abs(off - b[i + 1]) <= shift)
    ok_off &= off <= b[np.minimum(i + 2, n)] - keep
    # the closure itself keeps a duration (else both edges fall back)
    lo = np.where(ok_on, on, b[i])
    hi = np.where(ok_off, off, b[i + 1])
    ev = b if events is None else events
    if timing in ac.get("overlap_only", ()):
        # the segment holds more than the closure (Piper's /p/: closure, burst, aspiration):
        # the closure need only overlap it
        bad = (hi - lo < keep) | (lo >= ev[i + 1]) | (hi <= ev[i])
    else:
        mid = 0.5 * (ev[i] + ev[i + 1])
        bad = (hi - lo < keep) | (lo > mid) | (hi < mid)
    ok_on &= ~bad
    ok_off &= ~bad
    out = b.copy()
    out[i[ok_on]] = on[ok_on]
    out[i[ok_off] + 1] = off[ok_off]
    return np.maximum.accumulate(out)


def visual_segments(utterance: Utterance, cfg: dict | None = None) -> VisualSegments:
    """The segments the rules work on: aligned, diphthongs split, rest at both edges."""
    cfg = config() if cfg is None else cfg
    table = target_table()
    segs = utterance.segments
    long_pause = cfg["pause_long_ms"] / 1000.0
    edge = cfg["edge_rest_ms"] / 1000.0
    if not segs:
        d = max(utterance.duration, 1e-3)
        return VisualSegments(np.array([-edge]), np.array([d + edge]), ("rest",),
                              table["rest"][None, :].copy(), np.array([-1]))
    b = np.array([s.start for s in segs] + [segs[-1].end])
    phs = [lookup(s.phoneme) for s in segs]
    names = [p.name for p in phs]
    kinds = [p.kind for p in phs]
    words = np.array([s.word for s in segs])
    word_initial = np.concatenate([[True], words[1:] != words[:-1]]) & (words >= 0)
    rate = float(utterance.info.get("rate", 175.0))
    events = b
    # the table of the source's timing: a backend's own (``info["alignment"]``: "piper",
    # "sphinx"), else the voice's (eSpeak)
    timing = utterance.info.get("alignment") or utterance.voice or "en"
    b = align_boundaries(b, names, kinds, cfg, rate, timing, word_initial)
    b = acoustic_boundaries(utterance, b, cfg, events)
    classes = [_class_of(s, p, long_pause) for s, p in zip(segs, phs, strict=True)]
    # split diphthongs into sub-segments
    counts = np.array([len(c) for c in classes])
    src = np.repeat(np.arange(len(segs)), counts)
    flat = [c for cs in classes for c in cs]
    frac_lo = np.concatenate([
        np.concatenate([[0.0], np.cumsum(cfg["diphthong_split"][str(len(cs))])[:-1]])
        if len(cs) > 1 else [0.0] for cs in classes])
    frac_hi = np.concatenate([
        np.cumsum(cfg["diphthong_split"][str(len(cs))]) if len(cs) > 1 else [1.0]
        for cs in classes])
    s0, s1 = b[:-1][src], b[1:][src]
    starts = s0 + frac_lo * (s1 - s0)
    ends = s0 + frac_hi * (s1 - s0)
    index, matrix = _target_matrix()
    fallback = index["consonant"]
    targets = matrix[np.array([index.get(c, fallback) for c in flat], dtype=np.intp)]
    # a stop's burst opens the lips: a short pause after it does not carry its closure over
    burst = cfg.get("burst_opens_lips")
    if burst:
        names_arr = np.array(names, dtype=object)
        after = np.concatenate([[False], np.isin(names_arr[:-1], burst["phonemes"])])
        sel = (np.array(flat, dtype=object) == "pause") & after[src]
        cols = [PARAMETERS.index(p) for p in cfg["occlusions"]]
        targets[np.ix_(sel, cols)] = 0.0
    # rest before and after the utterance
    starts = np.concatenate([[min(starts[0], 0.0) - edge], starts, [ends[-1]]])
    ends = np.concatenate([[starts[1]], ends, [ends[-1] + edge]])
    targets = np.concatenate([table["rest"][None], targets, table["rest"][None]])
    return VisualSegments(starts, ends, ("rest", *flat, "rest"), targets,
                          np.concatenate([[-1], src, [-1]]))


# -- pure maths ---------------------------------------------------------------------------------

def fill_undefined(centres: np.ndarray, targets: np.ndarray, neutral: np.ndarray) -> np.ndarray:
    """Replace NaN targets ``(n, m)`` by linear interpolation over segment ``centres (n,)``
    between the nearest defined segments (held constant beyond the outermost ones); a column
    with no defined target takes ``neutral (m,)``."""
    out = targets.copy()
    for j in range(out.shape[1]):
        col = out[:, j]
        ok = ~np.isnan(col)
        if not ok.any():
            col[:] = neutral[j]
        elif not ok.all():
            col[~ok] = np.interp(centres[~ok], centres[ok], col[ok])
    return out


def sample_steps(times: np.ndarray, starts: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The step function ``values (n, m)`` (segment i from ``starts[i]``) at ``times (k,)``.

    A sample within :data:`TIE` of a start counts as after it: the same instant computed on
    two time bases (a whole text, one of its sentences: ``olga.speech.streaming``) differs in
    the last bits, and must fall into the same segment."""
    idx = np.clip(np.searchsorted(starts, times + TIE, side="right") - 1, 0, len(starts) - 1)
    return values[idx]


def interval_mask(times: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """``(k,) bool``: the samples that bracket any interval ``[lo, hi]`` (from the last sample
    at or before ``lo`` to the first at or after ``hi``), so that linear interpolation between
    marked samples covers every instant of the interval, however short."""
    k = times.size
    h = times[1] - times[0] if k > 1 else 1.0
    t0 = times[0]
    a = np.clip(np.floor((lo - t0) / h + 1e-9).astype(np.int64), 0, k - 1)
    b = np.clip(np.ceil((hi - t0) / h - 1e-9).astype(np.int64), 0, k - 1)
    diff = np.zeros(k + 1, np.int64)
    np.add.at(diff, a, 1)
    np.add.at(diff, b + 1, -1)
    return np.cumsum(diff[:-1]) > 0


def smooth(x: np.ndarray, tau: np.ndarray, rate: float) -> np.ndarray:
    """Zero-phase first-order low-pass (forwards + backwards) of ``x (k, m)``, time constant
    ``tau (m,)`` seconds per column: convolution with ``a**|n|`` (a = exp(-1/(tau*rate)))
    normalised, edges held.  Done by FFT for all columns at once."""
    k, m = x.shape
    half = int(math.ceil(7.0 * float(np.max(tau)) * rate)) + 1
    n = np.arange(-half, half + 1)
    a = np.exp(-1.0 / (np.maximum(tau, 1e-6) * rate))
    kern = a[None, :] ** np.abs(n)[:, None]
    kern /= kern.sum(axis=0, keepdims=True)
    padded = np.concatenate([np.repeat(x[:1], half, 0), x, np.repeat(x[-1:], half, 0)])
    size = padded.shape[0] + kern.shape[0] - 1
    nfft = 1 << (size - 1).bit_length()
    y = np.fft.irfft(np.fft.rfft(padded, nfft, axis=0) * np.fft.rfft(kern, nfft, axis=0),
                     nfft, axis=0)
    return y[2 * half:2 * half + k]


def closure_steps(times, starts, ends, targets, col, threshold, widen, gap_share, tau=None):
    """Step values of occlusion column ``col`` with each closure widened by ``widen`` s on both
    sides (at most ``gap_share`` of the gap to the neighbouring closure).  Returns the widened
    step ``(k,)``, and the closures' ``lo, hi, value`` arrays.

    With ``tau`` (the smoothing time constant, s) each side is widened only as far as the
    smoothed curve needs to reach ``threshold`` at the edge: ``tau * ln((c - n) / (2 (c -
    threshold)))`` for closure value c and neighbour value n (``widen`` at most): next to a
    rest (90 %) nothing, so the lips do not stay closed into a pause after the burst."""
    v = targets[:, col]
    closed = v >= threshold
    lo, hi, val = starts[closed], ends[closed], v[closed]
    if lo.size:
        gaps = lo[1:] - hi[:-1]
        room = np.maximum(gaps * gap_share, 0.0)
        w_l = w_r = np.full(lo.size, float(widen))
        if tau is not None:
            idx = np.flatnonzero(closed)
            n_l = v[np.maximum(idx - 1, 0)]
            n_r = v[np.minimum(idx + 1, v.size - 1)]
            margin = 2.0 * np.maximum(val - threshold, 1e-3)
            w_l = np.clip(tau * np.log(np.maximum((val - n_l) / margin, 1.0)), 0.0, widen)
            w_r = np.clip(tau * np.log(np.maximum((val - n_r) / margin, 1.0)), 0.0, widen)
        left = np.minimum(w_l, np.concatenate([[np.inf], room]))
        right = np.minimum(w_r, np.concatenate([room, [np.inf]]))
        lo_w, hi_w = lo - left, hi + right
        t = times + TIE
        idx = np.clip(np.searchsorted(lo_w, t, side="right") - 1, 0, lo.size - 1)
        inside = (t >= lo_w[idx]) & (t < hi_w[idx])
        step = sample_steps(times, starts, v[:, None])[:, 0]
        step = np.where(inside, np.maximum(step, val[idx]), step)
    else:
        step = sample_steps(times, starts, v[:, None])[:, 0]
    return step, lo, hi, val


def protect_closures(times, curve, lo, hi, val):
    """Raise ``curve (k,)`` to each closure's value on the samples covering it."""
    if not lo.size:
        return curve
    out = curve.copy()
    for value in np.unique(val):
        sel = val == value
        mask = interval_mask(times, lo[sel], hi[sel])
        out[mask] = np.maximum(out[mask], value)
    return out


def grid(duration: float, rate: float, phase: float = 0.0) -> np.ndarray:
    """``phase + k / rate`` for every k that lands in ``[0, duration]`` (``0 <= phase < 1 /
    rate``: a piece of a longer text keeps the whole text's grid, ``olga.speech.streaming``)."""
    n = int(math.floor(max(duration - phase, 0.0) * rate + 1e-9)) + 1
    return np.arange(n) / rate + phase


def tracks_from_values(times: np.ndarray, values: np.ndarray) -> dict[str, Track]:
    return {p: Track(times, values[:, j]) for j, p in enumerate(PARAMETERS)}


# -- the model ----------------------------------------------------------------------------------

def smoothing_factor(cfg: dict, smoothing=None) -> float:
    """The co-articulation control (``cfg["coarticulation"]``): ``smoothing`` (None = the
    table's default) checked against its range.  It scales the time constants of the shape
    parameters (``"parameters"``: jaw, width, rounding, protrusion, tongue tip) in the rules
    and divides their dominance rates in Cohen-Massaro; the occlusions keep theirs, so the
    closures stay where and as long as they are."""
    co = cfg["coarticulation"]
    value = co["smoothing"] if smoothing is None else smoothing
    lo, hi = co["range"]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
        raise OlgaError(f"smoothing must be a number from {lo} to {hi} (1 = the tables' time "
                        f"constants), got {value!r}")
    return float(value)


def coarticulation_columns(cfg: dict) -> np.ndarray:
    """``(7,) bool``: the parameters the co-articulation control acts on."""
    return np.isin(np.array(PARAMETERS, dtype=object), cfg["coarticulation"]["parameters"])


class RulesModel:
    """The default co-articulation model (the paper's).  ``tracks(utterance, rate,
    smoothing=None)`` (see :func:`smoothing_factor`)."""

    name = "rules"

    def __init__(self, cfg: dict | None = None):
        self.cfg = config() if cfg is None else cfg

    def values(self, utterance: Utterance, rate: float = DEFAULT_RATE, smoothing=None,
               phase: float = 0.0):
        """``times (k,)`` and ``values (k, 7)`` in PARAMETERS order; the times are
        :func:`grid`'s (``phase``: the grid's offset, 0 for a whole utterance)."""
        if not rate >= 100:
            raise OlgaError(f"track rate must be at least 100 Hz, got {rate!r}")
        cfg = self.cfg
        factor = smoothing_factor(cfg, smoothing)
        vs = visual_segments(utterance, cfg)
        centres = 0.5 * (vs.starts + vs.ends)
        filled = fill_undefined(centres, vs.targets, target_table()["rest"])
        pad = cfg["edge_rest_ms"] / 1000.0
        t_out = grid(utterance.duration, rate, phase)
        lead = int(math.ceil(pad * rate))
        times = (np.arange(-lead, t_out.size + lead)) / rate + phase
        steps = sample_steps(times, vs.starts, filled)
        taus = np.array([cfg["smoothing_ms"][p] / 1000.0 for p in PARAMETERS])
        taus = np.where(coarticulation_columns(cfg), taus * factor, taus)
        closures = {}
        for name in cfg["occlusions"]:
            j = PARAMETERS.index(name)
            widen = taus[j] * math.log(10.0)
            step, lo, hi, val = closure_steps(times, vs.starts, vs.ends, filled, j,
                                              cfg["closure_threshold"], widen,
                                              cfg["closure_gap_share"], tau=taus[j])
            steps[:, j] = step
            closures[j] = (lo, hi, val)
        out = smooth(steps, taus, rate)
        for j, (lo, hi, val) in closures.items():
            out[:, j] = protect_closures(times, out[:, j], lo, hi, val)
        return t_out, out[lead:lead + t_out.size]

    def tracks(self, utterance: Utterance, rate: float = DEFAULT_RATE,
               smoothing=None, phase: float = 0.0) -> dict[str, Track]:
        times, values = self.values(utterance, rate, smoothing, phase)
        return tracks_from_values(times, values)
