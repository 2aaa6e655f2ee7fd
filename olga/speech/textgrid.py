"""Praat TextGrids in and out (``pip install 'olga[textgrid]'``: ``praatio``).

Out (``-o take.TextGrid``, :func:`write`): two interval tiers over ``[0, duration]``:
``words`` (the words; gaps between them empty) and ``phones`` (every segment, labelled with
its inventory mnemonic, pauses included as ``_``, ``_:``...).  Reading Olga's own file back
gives the same segments and words exactly (times are written with full float precision).

In (``olga say --audio take.wav --textgrid take.TextGrid``, :func:`read`): a phone tier
(named ``phones``, ``phone``, ``segments`` or ``phonemes``; else the tier with the most
intervals) and optionally a word tier (``words``/``word``).  Labels may be inventory mnemonics
(Olga's own files), ARPAbet with or without stress digits (Montreal Forced Aligner, Gentle,
PocketSphinx: ``AH0``, ``sil``, ``sp``, ``spn``) or IPA (``tables/ipa.tsv``); empty
intervals and ``sil``/``sp``/``spn``/``<sil>`` are pauses.  A label none of these knows is an
error naming the tier, the interval and its time.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from olga.errors import MissingDependency, OlgaError
from olga.speech.tts import Boundary

INSTALL = "pip install 'olga[textgrid]'"
PHONE_TIERS = ("phones", "phone", "segments", "phonemes", "phoneme")
WORD_TIERS = ("words", "word")
PAUSE_LABELS = {"", "sil", "sp", "spn", "<sil>", "<s>", "</s>", "#", "_", "pau", "silence"}
_ARPABET = re.compile(r"^[A-Z]{1,2}[012]?$")


def _praatio():
    try:
        from praatio import textgrid
        from praatio.utilities.constants import Interval
    except ImportError as exc:
        raise MissingDependency("Praat TextGrid support (praatio)", INSTALL) from exc
    return textgrid, Interval


@dataclass(frozen=True)
class GridSegment:
    phoneme: str
    start: float
    end: float
    word: int
    raw: str


@dataclass(frozen=True)
class Grid:
    segments: tuple[GridSegment, ...]
    words: tuple[Boundary, ...]
    end: float


def write(utterance, path) -> Path:
    """The utterance's words and phones as a long-format TextGrid, written atomically."""
    from olga.fileio import atomic_write

    textgrid, Interval = _praatio()
    dur = float(utterance.duration)
    tg = textgrid.Textgrid(0.0, dur)
    phones = _tiled([(s.start, s.end, s.phoneme) for s in utterance.segments], dur, Interval)
    words = _tiled([(w.start, w.end, w.text or "?") for w in utterance.words], dur, Interval)
    tg.addTier(textgrid.IntervalTier("words", words, 0.0, dur))
    tg.addTier(textgrid.IntervalTier("phones", phones, 0.0, dur))
    p = Path(path)
    tmp_text = _serialise(tg, p)
    atomic_write(p, tmp_text.encode("utf-8"))
    return p


def _tiled(spans, dur: float, Interval) -> list:
    """``(start, end, label)`` spans as intervals one tier can hold: in time order, cut at the
    utterance's end, and never overlapping (a tier's intervals may not).  eSpeak NG's word
    events can overlap by a few tens of milliseconds (the end of "I" after the start of "am"):
    a word then ends where the next one starts, the start being the better-timed edge."""
    spans = sorted((float(a), min(float(b), dur), t) for a, b, t in spans)
    out: list = []
    for k, (a, b, text) in enumerate(spans):
        if k + 1 < len(spans):
            b = min(b, spans[k + 1][0])
        if out and a < out[-1].end:
            a = out[-1].end
        if b > a:
            out.append(Interval(a, b, text))
    return out


def _serialise(tg, p: Path) -> str:
    import os
    import tempfile

    fd, name = tempfile.mkstemp(suffix=".TextGrid", dir=str(p.parent) if p.parent.exists()
                                else None)
    os.close(fd)
    try:
        tg.save(name, format="long_textgrid", includeBlankSpaces=True)
        return Path(name).read_text(encoding="utf-8")
    finally:
        os.unlink(name)


def _label(text: str, tier: str, k: int, t: float, where) -> str:
    """The mnemonic of a phone label, "_" for a pause, or raise."""
    from olga.speech import phonemes
    from olga.speech.backends import phonesets

    lab = text.strip()
    if lab.lower() in PAUSE_LABELS:
        return "_"
    if lab.startswith("_"):
        return lab
    if lab in phonemes.inventory():
        return lab
    if _ARPABET.match(lab) and lab.rstrip("012") in phonesets.arpabet_table():
        return phonesets.arpabet(lab)
    ipa = phonesets.ipa_table()
    if lab in ipa:
        return ipa[lab]
    stripped = lab.replace("ˈ", "").replace("ˌ", "")
    if stripped in ipa:
        return ipa[stripped]
    raise OlgaError(f"{where}: tier {tier!r}, interval {k + 1} at {t:.3f} s: phone label "
                    f"{lab!r} is neither an inventory mnemonic, ARPAbet nor IPA that "
                    f"tables/ipa.tsv lists")


def read(path) -> Grid:
    """The phones and words of a TextGrid (see the module docstring)."""
    textgrid, _ = _praatio()
    p = Path(path)
    if not p.is_file():
        raise OlgaError(f"{p}: no such TextGrid file")
    try:
        tg = textgrid.openTextgrid(str(p), includeEmptyIntervals=True)
    except Exception as exc:  # noqa: BLE001 - praatio raises many kinds on a bad file
        raise OlgaError(f"{p}: not a Praat TextGrid ({type(exc).__name__}: {exc})") from exc
    tiers = {n: tg.getTier(n) for n in tg.tierNames}
    interval = {n: t for n, t in tiers.items() if t.tierType == "IntervalTier"}
    if not interval:
        raise OlgaError(f"{p}: no interval tier (phones are intervals)")
    lower = {n.lower(): n for n in interval}
    phone_name = next((lower[n] for n in PHONE_TIERS if n in lower), None)
    if phone_name is None:
        phone_name = max(interval, key=lambda n: len(interval[n].entries))
    word_name = next((lower[n] for n in WORD_TIERS if n in lower and lower[n] != phone_name),
                     None)
    words: list[Boundary] = []
    if word_name is not None:
        for e in interval[word_name].entries:
            if e.label.strip() and e.label.strip().lower() not in PAUSE_LABELS:
                words.append(Boundary(len(words), float(e.start), float(e.end),
                                      e.label.strip()))
    segs: list[GridSegment] = []
    t = float(tg.minTimestamp)
    for k, e in enumerate(interval[phone_name].entries):
        a, b = float(e.start), float(e.end)
        if not (math.isfinite(a) and math.isfinite(b)) or b <= a:
            raise OlgaError(f"{p}: tier {phone_name!r}, interval {k + 1}: times {a} .. {b}")
        if a > t + 1e-9:
            segs.append(GridSegment("_", t, a, -1, ""))
        name = _label(e.label, phone_name, k, a, p)
        if name == "_" and not e.label.strip().startswith("_") and segs and \
                segs[-1].phoneme == "_" and not segs[-1].raw.startswith("_"):
            segs[-1] = GridSegment("_", segs[-1].start, b, -1, segs[-1].raw)  # one silence
            t = b
            continue
        mid = 0.5 * (a + b)
        w = next((wb.index for wb in words if wb.start <= mid < wb.end), -1)
        segs.append(GridSegment(name, a, b, -1 if name.startswith("_") else w, e.label))
        t = b
    end = float(tg.maxTimestamp)
    if t < end - 1e-9:
        segs.append(GridSegment("_", t, end, -1, ""))
    if not any(not s.phoneme.startswith("_") for s in segs):
        raise OlgaError(f"{p}: tier {phone_name!r} has no phones")
    return Grid(tuple(segs), tuple(words), end)
