"""Measures of lip sync quality on any speech source (the figures of docs/speech.md and
``olga bench speech``).

- :func:`closures`: how many /p b m/ and /f v/ segments reach 95 % of their occlusion inside
  the segment (the paper's requirement: a short /p/ is not smoothed away);
- :func:`p_sync_errors`: for every /p/ the waveform shows, the visual closure's onset minus the
  acoustic silence's (after a vowel) and the visual release minus the burst (before a vowel),
  in seconds (``olga.speech.align.synchrony``);
- :func:`word_boundary_errors`: word edges of an alignment against a reference;
- :func:`frame_classes` / :func:`class_agreement`: the viseme class (Rhubarb's mouth shapes,
  ``olga.speech.rhubarb``) of every frame, and the share of frames where two utterances agree;
- :func:`closure_hits`: the share of a reference's /p b m/ closures that a second utterance's
  tracks reach (>= 95 %) within a tolerance; :func:`false_closures`, its cost: frames closed
  where the reference has no /p b m/.

Times in seconds.
"""

from __future__ import annotations

import numpy as np

from olga.speech import align, phonemes

BILABIAL = ("p", "b", "m")
LABIODENTAL = ("f", "v")
OCCLUSION = {"p": "bilabial_occlusion", "b": "bilabial_occlusion", "m": "bilabial_occlusion",
             "m-": "bilabial_occlusion", "f": "labiodental_occlusion",
             "v": "labiodental_occlusion"}


def _is_vowel(name: str) -> bool:
    return phonemes.lookup(name).kind == "vowel"


def closures(utterance, tracks, threshold: float = 95.0) -> tuple[int, int]:
    """``(closed, total)`` over the /p b m f v/ segments: the occlusion's peak inside the
    segment (9 points) reaches ``threshold``."""
    hit = total = 0
    for seg in utterance.segments:
        col = OCCLUSION.get(seg.phoneme)
        if col is None:
            continue
        total += 1
        peak = float(np.max(tracks[col].at(np.linspace(seg.start, seg.end, 9))))
        hit += peak >= threshold
    return hit, total


def p_sync_errors(utterance, tracks, threshold: float = 95.0) -> tuple[list, list]:
    """``(onset_errors, release_errors)`` s (visual - acoustic) of every /p/ alone in its lip
    closure: onsets where a vowel comes before it, releases where a vowel follows, each only
    where the waveform shows the edge."""
    t = tracks["bilabial_occlusion"]
    segs = utterance.segments
    on, off = [], []
    for row in align.synchrony(utterance.samples, utterance.sample_rate, segs, t.times,
                               t.values, BILABIAL, threshold):
        if row.phonemes != "p":
            continue
        i = row.index
        e_on, e_off = row.errors
        if e_on is not None and i > 0 and _is_vowel(segs[i - 1].phoneme):
            on.append(float(e_on))
        if e_off is not None and i + 1 < len(segs) and _is_vowel(segs[i + 1].phoneme):
            off.append(float(e_off))
    return on, off


def word_boundary_errors(words, reference) -> list[float]:
    """``|start - ref start|`` and ``|end - ref end|`` s of each word, in order (the two lists
    of :class:`olga.speech.tts.Boundary` must name the same words)."""
    if len(words) != len(reference):
        raise ValueError(f"{len(words)} words against {len(reference)} in the reference")
    out = []
    for w, r in zip(words, reference, strict=True):
        out += [abs(w.start - r.start), abs(w.end - r.end)]
    return out


def frame_classes(utterance, fps: float = 100.0) -> np.ndarray:
    """The Rhubarb mouth shape (``"A"`` ... ``"H"``, ``"X"``) of every frame ``k / fps``."""
    from olga.speech import rhubarb

    n = int(np.floor(utterance.duration * fps)) + 1
    times = np.arange(n) / fps
    cues = rhubarb.cues(utterance, fps=None)
    starts = np.array([c.start for c in cues])
    idx = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(cues) - 1)
    return np.array([cues[i].shape for i in idx], dtype=object)


def class_agreement(a, b, fps: float = 100.0) -> float:
    """The share of frames (over the shorter utterance) where ``a`` and ``b`` show the same
    mouth shape."""
    ca, cb = frame_classes(a, fps), frame_classes(b, fps)
    n = min(ca.size, cb.size)
    return float(np.mean(ca[:n] == cb[:n])) if n else 0.0


def closure_hits(reference, tracks, tolerance: float = 0.040,
                 threshold: float = 95.0) -> tuple[int, int]:
    """``(reached, total)`` over the reference utterance's /p b m/ segments: the bilabial
    occlusion of ``tracks`` (from another utterance of the same audio) reaches ``threshold``
    somewhere within ``tolerance`` s of the segment."""
    t = tracks["bilabial_occlusion"]
    hit = total = 0
    for seg in reference.segments:
        if seg.phoneme not in BILABIAL:
            continue
        total += 1
        ts = np.arange(seg.start - tolerance, seg.end + tolerance + 1e-9, 0.005)
        hit += float(np.max(t.at(ts))) >= threshold
    return hit, total


def false_closures(reference, tracks, tolerance: float = 0.040, fps: float = 100.0,
                   threshold: float = 95.0, pauses_allowed: bool = False) -> tuple[int, int]:
    """``(closed, frames)``: frames ``k / fps`` where ``tracks`` close the lips (bilabial
    >= ``threshold``) but the reference has no /p b m/ within ``tolerance`` s: the cost side of
    :func:`closure_hits`.  Lips shut through a pause count: the face driven by the reference's
    phones is open there (its own tracks close on under 1 % of pause frames).
    ``pauses_allowed``: the measure before 24 Dec, which let the lips close anywhere within
    ``tolerance`` of a pause of the reference too."""
    t = tracks["bilabial_occlusion"]
    times = np.arange(int(np.floor(reference.duration * fps)) + 1) / fps
    closed = t.at(times) >= threshold
    allowed = np.zeros(times.size, bool)
    for seg in reference.segments:
        if seg.phoneme in BILABIAL or (pauses_allowed and seg.is_pause):
            allowed |= (times >= seg.start - tolerance) & (times <= seg.end + tolerance)
    return int(np.sum(closed & ~allowed)), int(times.size)
