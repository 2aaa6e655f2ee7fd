"""Acoustic landmarks found in the waveform, and the alignment of visual segments with them.

eSpeak's phoneme events mark where each phoneme's *synthesis* starts, which is not always where
its visible articulation starts.  Measured on voice ``en`` at 175 words per minute
(docs/speech.md, "Alignment"; the offsets shrink at faster rates):

- voiceless stops (p t k) after a sounding segment: the closure silence begins ~35-47 ms before
  the stop's event, inside the preceding segment; the event is the burst (the lips open there);
- voiced stops (b d g): the closure starts ~3 ms before the event and is released ~25 ms before
  the next phoneme's event;
- nasals (m n): the closure starts ~3 ms (word-initial ~18 ms) before the event and is released
  ~27 ms before the next (vowel) event.

``olga.speech.rules.align_boundaries`` shifts the segment boundaries accordingly (the offsets
are data, per speaking rate, in ``tables/rules.json`` under ``"alignment"``);
:func:`acoustic_closures` finds closures from the waveform energy and is what the measurements
and the synchrony tests use.

Units: seconds; energies in dB re full scale.
"""

from __future__ import annotations

import numpy as np


def energy_db(samples: np.ndarray, sample_rate: int, window: float = 0.008,
              hop: float = 0.001, pre_emphasis: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Short-time energy: ``times (n,)`` (window centres, s) and ``db (n,)`` (dB re full scale).

    ``pre_emphasis`` (e.g. 0.97) filters ``x[n] - a x[n-1]`` first, so that the low-frequency
    voice bar of a voiced closure and the murmur of a nasal count as quiet.
    ``samples (k,)`` int16 or float; a centred rectangular window of ``window`` seconds.
    """
    x = np.asarray(samples, dtype=np.float64)
    if np.abs(x).max(initial=0) > 1.5:
        x = x / 32768.0
    if pre_emphasis:
        x = np.concatenate([x[:1], x[1:] - pre_emphasis * x[:-1]])
    w = max(1, int(round(window * sample_rate)))
    h = max(1, int(round(hop * sample_rate)))
    c = np.concatenate([[0.0], np.cumsum(x * x)])
    centres = np.arange(0, x.size, h)
    lo = np.clip(centres - w // 2, 0, x.size)
    hi = np.clip(centres + w - w // 2, 0, x.size)
    power = (c[hi] - c[lo]) / np.maximum(hi - lo, 1)
    return centres / sample_rate, 10.0 * np.log10(power + 1e-10)


#: voiceless stops: their closure is a silence, the burst (lip release) ends it
VOICELESS_STOPS = frozenset({"p", "t", "k"})


def acoustic_closures(samples, sample_rate, segments, names=("p", "b", "m"), search=0.06,
                      voiced_drop_db=14.0, voiceless_drop_db=30.0, window=0.008):
    """For each segment whose phoneme is in ``names``: the low-energy stretch of its closure.

    The event list only says where to look (from ``search`` s before the segment, but not
    before the middle of the previous segment, to the segment's end) and whether the stop is
    voiceless.  The closure is the run of frames, containing the quietest frame of that window,
    that lie at least the drop below the louder neighbouring sounding stretch:

    - voiceless stops (p t k): plain energy, ``voiceless_drop_db`` (the closure silence; the
      aspiration after the burst is louder and does not count);
    - others (b d g m n f v ...): pre-emphasised energy (the voice bar and the nasal murmur are
      low-frequency, so they count as quiet), ``voiced_drop_db``.

    Returns ``[(segment_index, onset_s, release_s)]``.
    """
    plain = energy_db(samples, sample_rate, window=window)
    emph = energy_db(samples, sample_rate, window=window, pre_emphasis=0.97)
    out = []
    for i, seg in enumerate(segments):
        if seg.phoneme not in names:
            continue
        voiceless = seg.phoneme in VOICELESS_STOPS
        times, db = plain if voiceless else emph
        drop = voiceless_drop_db if voiceless else voiced_drop_db
        prev = segments[i - 1] if i > 0 else None
        lo_t = seg.start - search
        if prev is not None:
            lo_t = max(lo_t, prev.start + 0.5 * (seg.start - prev.start))
        hi_t = seg.end
        win = (times >= lo_t) & (times < hi_t)
        if not win.any():
            continue
        ref_lo = (times >= lo_t - 0.08) & (times < lo_t)
        nxt = segments[i + 1] if i + 1 < len(segments) else None
        ref_hi = (times >= hi_t) & (times < (nxt.end if nxt else hi_t + 0.08))
        refs = [db[m].max() for m in (ref_lo, ref_hi) if m.any()]
        ref = max(refs) if refs else db[win].max()
        idx = np.flatnonzero(win)
        k = idx[np.argmin(db[idx])]
        quiet = db < ref - drop
        if not quiet[k]:
            continue
        a = k
        while a > 0 and quiet[a - 1]:
            a -= 1
        b = k
        while b + 1 < quiet.size and quiet[b + 1]:
            b += 1
        # a frame is silent only if its whole window is: the silence spans the windows' edges
        edge = 0.5 * window if voiceless else 0.0
        out.append((i, float(times[a]) - edge, float(times[b]) + edge))
    return out


# -- re-measuring the alignment tables ----------------------------------------------------------

MEASURE_TEXTS = (
    "a papa, a baba, a mama",
    "happy people eat apples by the sea",
    "the baby bought a lamb, maybe",
)
MEASURE_RATES = (80, 100, 130, 150, 175, 200, 250, 300, 350, 450)


def measure(voice: str = "en", rates=MEASURE_RATES, texts=MEASURE_TEXTS) -> list[dict]:
    """Median acoustic offsets (ms) per speaking rate, from the waveform: the lead of the /p/
    closure silence before its event, and the release of /b/ and /m/ before the next event
    (only where the neighbours are sounding).  What ``rules.json`` ``"alignment"`` holds."""
    from olga.speech import tts

    rows = []
    for rate in rates:
        lead, b_rel, m_rel = [], [], []
        for text in texts:
            u = tts.synthesize(text, voice=voice, rate=rate)
            segs = u.segments
            for i, onset, release in acoustic_closures(u.samples, u.sample_rate, segs):
                s = segs[i]
                if i == 0 or segs[i - 1].is_pause:
                    continue
                nxt = segs[i + 1] if i + 1 < len(segs) else None
                if s.phoneme == "p":
                    lead.append((s.start - onset) * 1000.0)
                elif nxt is not None and not nxt.is_pause and nxt.phoneme not in ("p", "b", "m"):
                    (b_rel if s.phoneme == "b" else m_rel).append((s.end - release) * 1000.0)
        rows.append({
            "rate": rate,
            "p_lead_ms": float(np.median(lead)) if lead else None,
            "b_release_before_next_ms": float(np.median(b_rel)) if b_rel else None,
            "m_release_before_next_ms": float(np.median(m_rel)) if m_rel else None,
        })
    return rows


if __name__ == "__main__":  # python -m olga.speech.align [voice]
    import sys

    print("rate  p lead  b release  m release   (ms, medians)")
    for r in measure(sys.argv[1] if len(sys.argv) > 1 else "en"):
        cells = [r["p_lead_ms"], r["b_release_before_next_ms"], r["m_release_before_next_ms"]]
        print(f"{r['rate']:4d}  " + "  ".join("    -    " if c is None else f"{c:7.1f}  "
                                             for c in cells))
