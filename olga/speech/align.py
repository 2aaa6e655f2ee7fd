"""Acoustic landmarks found in the waveform, and the alignment of visual segments with them.

eSpeak's phoneme events mark where each phoneme's *synthesis* starts, which is not always where
its visible articulation starts.  Measured on voice ``en`` at 175 words per minute
(docs/speech.md, "Alignment"; the offsets shrink at faster rates, and Swedish differs):

- voiceless stops (p t k) after a vowel: the closure silence begins ~40 ms before the stop's
  event, inside the preceding segment; the event is the burst (the lips open there);
- voiced stops (b d g): after a vowel the closure starts at the event, after a consonant it
  is a silence starting ~28 ms before; released ~20 ms before the next event;
- nasals (m n): the murmur starts at the event (word-initial after a vowel ~19 ms before) and
  ends ~27 ms before the next (vowel) event;
- /f v/: the constriction starts ~7 ms before the event.

``olga.speech.rules.align_boundaries`` moves the segment boundaries accordingly (the offsets
are data, per voice and speaking rate, in ``tables/rules.json`` under ``"alignment"``; this
module's ``__main__`` re-measures them).  eSpeak's timing drifts by a few ms from one synthesis
to the next, so ``olga.speech.rules.acoustic_boundaries`` then puts every closure edge that
:func:`acoustic_landmarks` sees in the utterance's own waveform on that edge.  :func:`acoustic_landmarks` finds closures and
labiodental constrictions in the waveform; :func:`synchrony` compares them with a track; the
measurements and the synchrony tests use both.

Units: seconds; energies in dB re full scale.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def energy_db(samples: np.ndarray, sample_rate: int, window: float = 0.008,
              hop: float = 0.001, pre_emphasis: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Short-time energy: ``times (n,)`` (window centres, s) and ``db (n,)`` (dB re full scale).

    ``pre_emphasis`` (e.g. 0.97) filters ``x[n] - a x[n-1]`` first, so that the low-frequency
    voice bar of a voiced closure and the murmur of a nasal count as quiet.
    ``samples (k,)`` int16 or float; a centred rectangular window of ``window`` seconds
    (summed from per-hop block energies, float32 where that is exact enough).
    """
    return _energy_db(_as_float32(samples), sample_rate, window, hop, pre_emphasis)


def _as_float32(samples) -> np.ndarray:
    """``(k,) float32`` in [-1, 1) (int16, or float already scaled or in int16 units)."""
    x = np.asarray(samples)
    if x.dtype.kind in "iu" or np.abs(x).max(initial=0) > 1.5:
        return x.astype(np.float32) * np.float32(1.0 / 32768.0)
    return x.astype(np.float32, copy=False)


def _energy_db(x: np.ndarray, sample_rate: int, window: float, hop: float,
               pre_emphasis: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`energy_db` of ``x (k,) float32`` in [-1, 1)."""
    if pre_emphasis:
        y = np.empty_like(x)
        y[:1] = x[:1]
        np.multiply(x[:-1], np.float32(-pre_emphasis), out=y[1:])
        y[1:] += x[1:]
        x = y
    w = max(1, int(round(window * sample_rate)))
    h = max(1, int(round(hop * sample_rate)))
    centres = np.arange(0, x.size, h)
    lo = np.clip(centres - w // 2, 0, x.size)
    hi = np.clip(centres + w - w // 2, 0, x.size)
    sq = x * x
    if w % h == 0 and (w // 2) % h == 0:
        # energy per hop-long block (the last one padded with zeros; a matrix product sums
        # the blocks fastest), then a running sum over the blocks
        n_blk = -(-x.size // h)
        pad = np.zeros(n_blk * h, np.float32)
        pad[:x.size] = sq
        blocks = pad.reshape(n_blk, h) @ np.ones(h, np.float32)
        c = np.concatenate([[0.0], np.cumsum(blocks, dtype=np.float64)])
        total = c[np.minimum(-(-hi // h), n_blk)] - c[lo // h]
    else:
        c = np.concatenate([[0.0], np.cumsum(sq, dtype=np.float64)])
        total = c[hi] - c[lo]
    power = total / np.maximum(hi - lo, 1)
    return centres / sample_rate, 10.0 * np.log10(power + 1e-10)


def band_energy_db(samples: np.ndarray, sample_rate: int, bands, window: float = 0.010,
                   hop: float = 0.001) -> tuple[np.ndarray, np.ndarray]:
    """Short-time energy per frequency band: ``times (n,)`` s and ``db (len(bands), n)``.

    ``bands``: ``[(lo_hz, hi_hz), ...]``; a centred Hann window of ``window`` s every ``hop`` s,
    one real FFT of all frames at once (the frames are a strided view of the padded signal).
    """
    x = _as_float32(samples)  # float32 frames and FFT: ample for levels in dB
    w = max(8, int(round(window * sample_rate)))
    h = max(1, int(round(hop * sample_rate)))
    padded = np.concatenate([np.zeros(w // 2, np.float32), x, np.zeros(w - w // 2, np.float32)])
    n = x.size // h + 1
    frames = (np.lib.stride_tricks.sliding_window_view(padded, w)[::h][:n]
              * np.hanning(w).astype(np.float32))
    spec = np.fft.rfft(frames, axis=1)
    power = (spec.real ** 2 + spec.imag ** 2).astype(np.float64) / (0.375 * w)
    freqs = np.fft.rfftfreq(w, 1.0 / sample_rate)
    out = np.stack([power[:, np.searchsorted(freqs, lo):np.searchsorted(freqs, hi)].sum(axis=1)
                    for lo, hi in bands])
    return np.arange(n) * (h / sample_rate), 10.0 * np.log10(out + 1e-10)


#: voiceless stops: their closure is a silence, the burst (lip release) ends it
VOICELESS_STOPS = frozenset({"p", "t", "k"})
#: stops: a silence before their burst (in a row, one stop's closure hides the next one's onset)
STOPS = frozenset({"p", "b", "t", "d", "k", "g", "t2", "d#", "t#", "d2", "k#", "g#"})
#: nasals: voiced through the closure (a low-frequency murmur, not a silence)
NASALS = frozenset({"m", "n", "N", "m-", "n-", "n^", "J"})
LABIODENTALS = frozenset({"f", "v"})
#: the frequency bands (Hz) of :func:`acoustic_landmarks`: oral formants, frication
ORAL_BAND, HIGH_BAND = (400.0, 2500.0), (4000.0, 11000.0)


@dataclass(frozen=True)
class Landmark:
    """The acoustic closure (or labiodental constriction) of one segment.

    ``index`` of the segment, its ``phoneme``; ``onset``/``release`` in seconds, the best
    estimate of each edge; ``onset_seen``/``release_seen`` False where the waveform shows no
    edge there (after a pause or utterance start the silence runs on; between two nasals the
    murmur runs on): the edge is then the search bound or the event, and not a measurement.
    ``how``: "silence" (voiceless stop), "voiced" (voice bar, or silence, of /b/),
    "murmur" (nasal), "frication" (/f v/).
    """

    index: int
    phoneme: str
    onset: float
    release: float
    onset_seen: bool
    release_seen: bool
    how: str


@dataclass(frozen=True)
class _Features:
    times: np.ndarray
    plain: np.ndarray  # dB, 8 ms rectangular window
    emph: np.ndarray  # dB, pre-emphasised
    oral: np.ndarray  # dB per band, 10 ms Hann, smoothed over 9 ms (-100 outside ``spans``)
    high: np.ndarray


def _features(samples, sample_rate, window, spans=(), band_spans=()) -> _Features:
    """The energies :func:`acoustic_landmarks` reads, only on the frames inside ``spans``
    ``[(lo_s, hi_s), ...]`` (all frames if none are given); the band energies (an FFT per
    frame, the costly part) only inside ``band_spans``.  Frames outside are NaN / -100 dB and
    never read."""
    x = _as_float32(samples)  # both energies from one float32 copy (exact enough in dB)
    hop = max(1, int(round(0.001 * sample_rate)))  # the frame grid: every hop samples
    k = -(-x.size // hop)
    times = np.arange(k) * (hop / sample_rate)
    if spans:
        plain = np.full(k, np.nan)
        emph = np.full(k, np.nan)
        for a, b in _crops(spans, x.size, sample_rate, hop):
            j = a // hop
            _, p = _energy_db(x[a:b], sample_rate, window, 0.001, 0.0)
            _, e = _energy_db(x[a:b], sample_rate, window, 0.001, 0.97)
            plain[j:j + p.size] = p
            emph[j:j + e.size] = e
    else:
        _, plain = _energy_db(x, sample_rate, window, 0.001, 0.0)
        _, emph = _energy_db(x, sample_rate, window, 0.001, 0.97)
    oral = np.full(k, -100.0)
    high = np.full(k, -100.0)
    kern = np.ones(9) / 9.0
    for a, b in _crops(band_spans, x.size, sample_rate, hop):
        t2, bands = band_energy_db(x[a:b], sample_rate, (ORAL_BAND, HIGH_BAND))
        # the band energies ripple with the pitch period: smooth over 9 ms (in power)
        power = 10.0 ** (bands / 10.0)
        bands = 10.0 * np.log10(np.stack([np.convolve(p, kern, mode="same")
                                          for p in power]) + 1e-10)
        idx = a // hop + np.arange(t2.size)
        ok = idx < k
        oral[idx[ok]] = bands[0, ok]
        high[idx[ok]] = bands[1, ok]
    return _Features(times, plain, emph, oral, high)


def _crops(spans, n, sample_rate, hop, margin=0.02):
    """Sample ranges ``(a, b)`` covering the merged ``spans`` (s) with ``margin`` s on each
    side (so windows and smoothing at the needed frames see only real signal), each starting
    on the frame grid."""
    for lo_s, hi_s in _merge(spans):
        a = max(0, int((lo_s - margin) * sample_rate)) // hop * hop
        b = min(n, int((hi_s + margin) * sample_rate) + 1)
        if b - a >= 32:
            yield a, b


def _merge(spans):
    """Overlapping ``(lo, hi)`` spans joined, in order."""
    out: list[list[float]] = []
    for lo, hi in sorted(spans):
        if out and lo <= out[-1][1] + 0.05:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return out


def _ref(times, db, lo, hi, q=90.0):
    """The sounding level of ``db`` over ``[lo, hi)`` (its ``q``-th percentile), or None."""
    v = db[np.searchsorted(times, lo):np.searchsorted(times, hi)]
    if v.size < 3:
        return None
    v = np.sort(v)
    pos = (v.size - 1) * q / 100.0
    i = int(pos)
    j = min(i + 1, v.size - 1)
    return float(v[i] + (v[j] - v[i]) * (pos - i))


def _is_vowel(phoneme: str) -> bool:
    from olga.speech.phonemes import lookup

    return lookup(phoneme).kind == "vowel"


def _run(quiet: np.ndarray, k: int, lo: int, hi: int) -> tuple[int, int, bool, bool]:
    """The run of True in ``quiet`` around ``k``, clipped to ``[lo, hi]``; and whether each
    end was cut by the bound (so no edge was seen there)."""
    left = np.flatnonzero(~quiet[lo:k + 1])
    a = lo + int(left[-1]) + 1 if left.size else lo
    right = np.flatnonzero(~quiet[k:hi + 1])
    b = k + int(right[0]) - 1 if right.size else hi
    return a, b, not left.size, not right.size


def acoustic_landmarks(samples, sample_rate, segments, names=("p", "b", "m"), search=0.08,
                       voiced_drop_db=14.0, voiceless_drop_db=30.0, frication_drop_db=12.0,
                       window=0.008, min_duration=0.012) -> list[Landmark]:
    """The acoustic closure of every segment whose phoneme is in ``names`` (``f v`` too).

    The event list only says where to look, and the search is bounded by the neighbouring
    segments' events: a closure never reaches back past the previous segment's event nor on
    past the next segment's end, so it cannot swallow a pause or a neighbouring consonant.
    Each edge is measured against the *adjacent* sound (its own reference level: a weak /n/
    murmur or /v/ frication before a /b/ is not "quiet" just because a vowel is louder):

    - voiceless stops (p t k): plain energy ``voiceless_drop_db`` below the neighbour (the
      closure silence; edges moved out by half a window, since a frame is silent only when
      its whole window is); the burst (the energy coming back) is the release;
    - voiced stops (b d g): pre-emphasised energy ``voiced_drop_db`` down (the low-frequency
      voice bar counts as quiet; eSpeak often makes the closure a plain silence);
    - nasals (m n): the murmur, by its spectral drop: pre-emphasised energy
      ``voiced_drop_db`` down (the low-frequency murmur stays, the oral formants go);
    - labiodentals (f v): the constriction, by the oral-band (400-2500 Hz) energy
      ``frication_drop_db`` down on frames that still carry frication noise (4-11 kHz within
      30 dB of the segment's own), so a stop's closure silence is not taken for it; a
      frication shorter than ``min_duration`` s is no landmark.

    Where the neighbour shows no contrast (a pause or the utterance edge; a nasal before a
    nasal or a /b/; another stop, whose closure silence runs into this one's), the edge is not
    seen: it is the end of the quiet run or the event, flagged in :class:`Landmark`.
    Bilabials in a row (/mp/, /mb/) each get their own landmark; :func:`closure_groups` joins
    them into one lip closure.
    """
    # the energies only where closures are looked for (from the previous event, or the search
    # bound, to the next segment's end: the search bounds and the reference levels below);
    # the band energies only around /f v/
    last = len(segments) - 1
    wanted = [i for i, seg in enumerate(segments) if seg.phoneme in names]
    spans = [(min(segments[i - 1].start, segments[i].start - search) if i > 0
              else segments[i].start - search,
              segments[i + 1].end if i < last else segments[i].end + search) for i in wanted]
    band_spans = [sp for sp, i in zip(spans, wanted, strict=True)
                  if segments[i].phoneme in LABIODENTALS]
    if not spans:
        return []
    feats = _features(samples, sample_rate, window, spans, band_spans)
    times = feats.times
    n_t = times.size
    out = []
    for i, seg in enumerate(segments):
        if seg.phoneme not in names:
            continue
        prev = segments[i - 1] if i > 0 else None
        nxt = segments[i + 1] if i + 1 < len(segments) else None
        if seg.phoneme in VOICELESS_STOPS:
            how, db, drop, edge = "silence", feats.plain, voiceless_drop_db, 0.5 * window
        elif seg.phoneme in NASALS:
            how, db, drop, edge = "murmur", feats.emph, voiced_drop_db, 0.0
        elif seg.phoneme in LABIODENTALS:
            how, db, drop, edge = "frication", feats.oral, frication_drop_db, 0.0
        else:
            how, db, drop, edge = "voiced", feats.emph, voiced_drop_db, 0.0
        # search bounds: not before the previous event, not past the next segment's end
        lo_t = seg.start - search
        if prev is not None:
            lo_t = max(lo_t, prev.start)
        hi_t = nxt.end if nxt is not None else seg.end + search
        lo = int(np.searchsorted(times, lo_t))
        hi = min(int(np.searchsorted(times, hi_t)), n_t - 1)
        if hi <= lo:
            continue
        # the core: the quietest frame from a little before the event to the segment's end
        core_lo = max(lo, int(np.searchsorted(times, seg.start - 0.6 * (seg.start - lo_t))))
        core_hi = max(core_lo + 1, min(int(np.searchsorted(times, seg.end)), hi))
        k = core_lo + int(np.argmin(db[core_lo:core_hi]))
        # reference levels of the adjacent sounds (their sounding part)
        left = prev if prev is not None and not prev.is_pause else None  # None: silence
        right = nxt if nxt is not None and not nxt.is_pause else None
        ref_l = _ref(times, db, left.start, times[k]) if left is not None else None
        ref_r = _ref(times, db, times[k], right.end) if right is not None else None
        if ref_l is None and ref_r is None:
            continue
        # between vowels the louder one sets the level (as the tables were measured); next to
        # a consonant or a pause, the adjacent sound alone
        louder = max(r for r in (ref_l, ref_r) if r is not None)
        vowel_l = left is not None and ref_l is not None and _is_vowel(left.phoneme)
        vowel_r = right is not None and ref_r is not None and _is_vowel(right.phoneme)
        both = vowel_l and vowel_r
        thr_l = (louder if both or ref_l is None else ref_l) - drop
        thr_r = (louder if both or ref_r is None else ref_r) - drop
        if not db[k] < max(thr_l, thr_r):
            continue
        quiet_l = db < thr_l
        quiet_r = db < thr_r
        if how == "frication":  # frication is noise: a silence (a stop's closure) is none
            ref_h = _ref(times, feats.high, seg.start, seg.end, 90.0)
            noisy = feats.high > (ref_h - 30.0 if ref_h is not None else -60.0)
            quiet_l &= noisy
            quiet_r &= noisy
            if not noisy[k]:  # the most constricted frame that still has frication
                cand = np.flatnonzero(noisy[core_lo:core_hi])
                if not cand.size:
                    continue
                k = core_lo + int(cand[np.argmin(db[core_lo:core_hi][cand])])
                if not db[k] < max(thr_l, thr_r):
                    continue
        a, _, cut_a, _ = _run(quiet_l, k, lo, hi)
        _, b, _, cut_b = _run(quiet_r, k, lo, hi)
        # an edge is seen where the neighbouring sound (or, before a pause, a voiceless stop's
        # own burst) comes back inside the search; next to a pause the lips may close or open
        # anywhere in the silence: no edge is seen, the estimate is the bound (or the event)
        # after another stop the silence may be that stop's closure: the lips' part is hidden
        after_stop = prev is not None and prev.phoneme in STOPS and how != "frication"
        onset_seen = bool(db[k] < thr_l and not cut_a and left is not None and not after_stop)
        release_seen = bool(db[k] < thr_r and not cut_b and (right is not None or how == "silence"))
        onset = float(times[a]) - edge if onset_seen else (
            float(times[a]) if ref_l is None else seg.start)
        release = float(times[b]) + edge if release_seen else (
            float(times[b]) if ref_r is None else seg.end)
        if how == "frication" and release - onset < min_duration:
            continue  # no closure to speak of: the waveform does not show one here
        out.append(Landmark(i, seg.phoneme, onset, release, bool(onset_seen),
                            bool(release_seen), how))
    return out


def acoustic_closures(samples, sample_rate, segments, names=("p", "b", "m"), **kw):
    """``[(segment_index, onset_s, release_s)]``: :func:`acoustic_landmarks` as plain
    triples (each edge the best estimate, seen or not)."""
    return [(m.index, m.onset, m.release)
            for m in acoustic_landmarks(samples, sample_rate, segments, names, **kw)]


def closure_groups(landmarks: list[Landmark], gap: float = 0.005) -> list[list[Landmark]]:
    """Landmarks of adjacent segments (``index`` consecutive) whose closures touch (within
    ``gap`` s) form one gesture: the lips of /mp/ or /mb/ close once."""
    groups: list[list[Landmark]] = []
    for m in landmarks:
        g = groups[-1] if groups else None
        if g and m.index == g[-1].index + 1 and m.onset - g[-1].release <= gap:
            g.append(m)
        else:
            groups.append([m])
    return groups


def visual_closures(times, values, threshold: float = 95.0) -> tuple[np.ndarray, np.ndarray]:
    """The runs of track samples at or above ``threshold``: ``onsets, releases (r,)`` s (the
    first and the last sample of each run)."""
    from olga.maths import runs

    firsts, ends = runs(np.asarray(values) >= threshold)
    t = np.asarray(times)
    return t[firsts], t[ends - 1]


@dataclass(frozen=True)
class SyncRow:
    """One lip closure (a group of landmarks): acoustic edges, the visual run that overlaps
    them best, and the errors (visual - acoustic, s; None where the acoustic edge was not
    seen)."""

    phonemes: str
    index: int
    acoustic: tuple[float, float]
    seen: tuple[bool, bool]
    visual: tuple[float, float]
    how: str

    @property
    def errors(self) -> tuple[float | None, float | None]:
        (v0, v1), (a0, a1), (s0, s1) = self.visual, self.acoustic, self.seen
        return (v0 - a0 if s0 else None, v1 - a1 if s1 else None)


def synchrony(samples, sample_rate, segments, track_times, track_values,
              names=("p", "b", "m"), threshold: float = 95.0) -> list[SyncRow]:
    """Visual against acoustic closures: for each closure group of :func:`acoustic_landmarks`
    (``names``), the visual run of ``track_values`` >= ``threshold`` that overlaps it most."""
    on, off = visual_closures(track_times, track_values, threshold)
    rows = []
    for g in closure_groups(acoustic_landmarks(samples, sample_rate, segments, names)):
        a_on, a_off = g[0].onset, g[-1].release
        if on.size:
            k = int(np.argmax(np.minimum(off, a_off) - np.maximum(on, a_on)))
            vis = (float(on[k]), float(off[k]))
        else:
            vis = (float("nan"), float("nan"))
        rows.append(SyncRow("".join(m.phoneme for m in g), g[0].index, (a_on, a_off),
                            (g[0].onset_seen, g[-1].release_seen), vis, g[0].how))
    return rows


# -- re-measuring the alignment tables ----------------------------------------------------------

#: texts the alignment tables are measured on, per language (running speech with /p b m f v/
#: after and before vowels, consonants and pauses)
MEASURE_TEXTS = {
    "en": (
        "a papa, a baba, a mama, a fava",
        "happy people eat apples by the sea",
        "the baby bought a lamb, maybe",
        "Please bring me the map of Bombay.",
        "Bob bought a lamp, maybe a bumpy umbrella for his mum.",
        "Five fluffy violets survived the fever of February.",
        "Some impossible combination, jump up and come back home.",
        "Every visitor gave Phil a cup of coffee and a muffin.",
    ),
    "sv": (
        "Det var en babba och en mamma.",
        "Pappa tog bilen, mamma tog bussen till byn.",
        "Han kom hem med en lampa i november.",
        "Fem fina fiskar simmade i viken vid Visby.",
        "Bo bor i ett rosa hus med en vacker trappa.",
        "Vi ville ha mera mat och lite varm mjölk.",
    ),
}
MEASURE_RATES = (80, 100, 130, 150, 175, 200, 250, 300, 350, 450)
#: which rule of ``rules.json`` ``"alignment"`` a landmark's phoneme measures
RULE_OF = {"p": "voiceless_stop", "b": "voiced_stop", "m": "nasal", "f": "labiodental",
           "v": "labiodental"}


def measure(voice: str = "en", rates=MEASURE_RATES, texts=None) -> list[dict]:
    """Median acoustic offsets (ms) per speaking rate, from the waveform, per rule
    (``RULE_OF``) and context; only edges that were seen (:class:`Landmark`) count:

    - ``onset_ms``: closure onset minus the event, after a vowel in the same word (negative:
      before it); ``onset_word_initial_ms``: after a vowel of the previous word;
      ``onset_after_consonant_ms``: after a consonant;
    - ``release_before_next_ms``: the next event minus the release, before a vowel;
      ``release_before_consonant_ms``: the same before a consonant.

    Returns one row per rate: ``{"rate": r, "voiceless_stop": {...}, "voiced_stop": ...}``
    with None where no edge was seen; what ``rules.json`` ``"alignment"`` holds per voice."""
    from olga.speech import tts

    lang = voice.split("-")[0].split("+")[0]
    texts = MEASURE_TEXTS.get(lang, MEASURE_TEXTS["en"]) if texts is None else texts
    rows = []
    for rate in rates:
        row = offsets([tts.synthesize(text, voice=voice, rate=rate) for text in texts])
        rows.append({"rate": rate, **row})
    return rows


def offsets(utterances) -> dict:
    """:func:`measure`'s medians for one set of utterances of any source (a TTS voice at one
    rate, or recordings aligned by PocketSphinx): ``{rule: {key: ms, "n": count}}``."""
    acc: dict = {}
    for u in utterances:
        segs = u.segments
        for m in acoustic_landmarks(u.samples, u.sample_rate, segs, tuple(RULE_OF)):
            s = segs[m.index]
            prev = segs[m.index - 1] if m.index > 0 else None
            nxt = segs[m.index + 1] if m.index + 1 < len(segs) else None
            rule = acc.setdefault(RULE_OF[s.phoneme], {})
            # a neighbour in the same lip closure (/mp/, /mb/) hides the edge
            if m.onset_seen and prev is not None and RULE_OF.get(prev.phoneme) != \
                    RULE_OF.get(s.phoneme) and prev.phoneme not in ("m", "p", "b"):
                if not _is_vowel(prev.phoneme):
                    key = "onset_after_consonant_ms"
                elif s.word != prev.word and s.word >= 0:
                    key = "onset_word_initial_ms"
                else:
                    key = "onset_ms"
                rule.setdefault(key, []).append((m.onset - s.start) * 1000.0)
            if m.release_seen and nxt is not None and not nxt.is_pause and \
                    nxt.phoneme not in ("p", "b", "m", "f", "v"):
                key = ("release_before_next_ms" if _is_vowel(nxt.phoneme)
                       else "release_before_consonant_ms")
                rule.setdefault(key, []).append((s.end - m.release) * 1000.0)
    row = {}
    for rule, keys in sorted(acc.items()):
        row[rule] = {k: round(float(np.median(v)), 1) for k, v in sorted(keys.items())}
        row[rule]["n"] = sum(len(v) for v in keys.values())
    return row


def alignment_table(rows: list[dict]) -> dict:
    """The per-rate lists of :func:`measure`'s rows, as ``rules.json`` stores them:
    ``{rule: {key: [value per rate]}}`` (a missing value is interpolated from the rates that
    have one)."""
    rates = np.array([r["rate"] for r in rows], float)
    out: dict = {}
    for rule in sorted({k for r in rows for k in r if k != "rate"}):
        keys = sorted({k for r in rows for k in r.get(rule, {}) if k != "n"})
        for key in keys:
            vals = np.array([r.get(rule, {}).get(key, np.nan) for r in rows], float)
            ok = ~np.isnan(vals)
            if ok.sum() == 0:
                continue
            vals = np.interp(rates, rates[ok], vals[ok])
            out.setdefault(rule, {})[key] = [round(float(v)) for v in vals]
    return out


if __name__ == "__main__":  # python -m olga.speech.align [voice ...]: re-measure, print JSON
    import json
    import sys

    for v in sys.argv[1:] or ["en", "sv"]:
        rows = measure(v)
        for r in rows:
            print(v, json.dumps(r), file=sys.stderr)
        print(json.dumps({v: alignment_table(rows)}))
