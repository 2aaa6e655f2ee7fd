"""The second pass of phone decoding (audio alone): lip closures the phone decoder missed.

PocketSphinx's phone decoder (:func:`olga.speech.backends.recorded.recognize`, first pass)
hears many stop closures as silence (eSpeak's and Piper's /p/ above all) and often gives a
/b/ or /m/ the wrong place (/d/, /g/, /n/, /v/, /w/).  The lips must close on every /p b m/,
so a second pass looks at the waveform itself and asks the acoustic model again:

1. :func:`candidates`: **acoustic closures** from the waveform (16 kHz, 20 ms Hann frames at a
   5 ms hop): a *stop* is a run of 15-200 ms whose energy (60-8000 Hz) lies at least
   ``stop_drop_db`` (18) below the louder sound on *both* sides (the strongest frame 10-80 ms
   before and 10-80 ms after), next to speech (within 35 dB of the recording's 99th
   percentile); a *nasal murmur* is a run of 20-200 ms, inside speech, where the oral band
   (800-3500 Hz) drops ``nasal_drop_db`` (15) below both sides while the low band (60-400 Hz)
   stays within 12 dB of its neighbours (the murmur of /m n N/, the voice bar of /b/);
2. :func:`rescore`: for each candidate the first pass did not already call /p b m/, a local
   forced alignment of a short stretch (the candidate and ``pad_s`` on each side) with the
   first pass's phones around it and, in the middle, one word whose alternative pronunciations
   are all the stops (P T K B D G) or all the nasals (M N NG); PocketSphinx's triphone acoustic
   model picks one.  A labial pick puts that phone over the candidate's interval.

What it gains and costs is measured in docs/speech.md ("Audio alone"): more closures reached,
some more frames closed where the reference has none.  Times in seconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SR = 16000
HOP = 80  # 5 ms
WIN = 320  # 20 ms
LABIAL = frozenset({"P", "B", "M"})
STOPS = ("P", "T", "K", "B", "D", "G")
NASALS = ("M", "N", "NG")


@dataclass(frozen=True)
class Candidate:
    kind: str  # "stop" | "nasal"
    start: float
    end: float


def _bands(x: np.ndarray) -> dict[str, np.ndarray]:
    n = 1 + max(0, (x.size - WIN) // HOP)
    if x.size < WIN:
        x = np.pad(x, (0, WIN - x.size))
    idx = np.arange(WIN)[None, :] + HOP * np.arange(n)[:, None]
    frames = x.astype(np.float32)[idx] * np.hanning(WIN).astype(np.float32)
    power = np.abs(np.fft.rfft(frames, 512, axis=1)) ** 2
    f = np.fft.rfftfreq(512, 1.0 / SR)

    def band(a: float, b: float) -> np.ndarray:
        return 10.0 * np.log10(power[:, (f >= a) & (f < b)].sum(axis=1) + 1e-3)

    return {"all": band(60, 8000), "low": band(60, 400), "mid": band(800, 3500)}


def _sides(e: np.ndarray, near: int = 2, far: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """The strongest value ``near..far`` frames before and after each frame."""
    pad = np.concatenate([np.full(far, -200.0), e, np.full(far, -200.0)])
    from numpy.lib.stride_tricks import sliding_window_view

    win = sliding_window_view(pad, far - near + 1).max(axis=1)  # win[i] = max pad[i:i+w]
    n = e.size
    before = win[np.arange(n)]  # pad[t : t+w] = e[t-far : t-near]
    after = win[np.arange(n) + far + near]  # e[t+near : t+far]
    return before, after


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(),
                    strict=True))


def candidates(x16: np.ndarray, stop_drop_db: float = 18.0,
               nasal_drop_db: float = 15.0) -> list[Candidate]:
    """Acoustic stop closures and nasal murmurs of ``x16`` (int16, 16 kHz), in time order
    (see the module docstring)."""
    if x16.size < WIN * 4:
        return []
    b = _bands(x16)
    e = b["all"]
    top = float(np.percentile(e, 99))
    before, after = _sides(e)
    side = np.minimum(before, after)
    stop = (e < side - stop_drop_db) & (side > top - 35.0)
    mb, ma = _sides(b["mid"])
    lb, la = _sides(b["low"])
    nasal = ((b["mid"] < np.minimum(mb, ma) - nasal_drop_db)
             & (b["low"] > np.maximum(lb, la) - 12.0) & (e > top - 35.0) & ~stop)
    half = WIN / 2 / SR
    out = []
    for kind, mask, shortest in (("stop", stop, 0.015), ("nasal", nasal, 0.020)):
        for a, z in _runs(mask):
            if shortest <= (z - a) * HOP / SR <= 0.2:
                out.append(Candidate(kind, a * HOP / SR + half, z * HOP / SR + half))
    return sorted(out, key=lambda c: c.start)


_VOWELS = ("AH", "AA", "IY", "EH", "AE", "UW", "ER", "AY", "EY", "OW")


def _words(dec) -> None:
    """The pseudo-words of the second pass, added once to the decoder's dictionary."""
    if dec.lookup_word("olgastop"):
        return
    for name, alts in (("olgastop", STOPS), ("olganasal", NASALS), ("olgavowel", _VOWELS)):
        for k, alt in enumerate(alts):
            dec.add_word(name if k == 0 else f"{name}({k + 1})", alt, False)
    dec.add_word("olgaph", "AH", True)  # a last word to update the search (never aligned)


def _phone_word(dec, phone: str) -> str:
    name = f"olgaph{phone.lower()}"
    if not dec.lookup_word(name):
        dec.add_word(name, phone, True)
    return name


def _is_silence(phone: str) -> bool:
    return phone in ("SIL", "<sil>", "<s>", "</s>") or phone.startswith(("+", "["))


def rescore(x16: np.ndarray, phones: list[tuple[str, float, float]], pad_s: float = 0.08,
            **detector) -> list[tuple[str, float, float]]:
    """``phones`` (the first pass: ``[(ARPAbet or SIL, start, end)]``) with the labial
    closures the second pass finds put in (see the module docstring)."""
    from olga.speech.backends import sphinx

    found = candidates(x16, **detector)
    if not found:
        return phones
    duration = x16.size / SR
    out = list(phones)
    with sphinx.shared("align", sphinx.SAMPLE_RATE, **sphinx.WIDE_BEAMS) as dec:
        _words(dec)
        for c in found:
            over = [p for p, a, b in phones if a < c.end and b > c.start and not _is_silence(p)]
            if any(p in LABIAL for p in over):
                continue
            s0, s1 = max(0.0, c.start - pad_s), min(duration, c.end + pad_s)
            before = [p for p, a, b in phones if not _is_silence(p) and (a + b) / 2 >= s0
                      and b <= c.start + 0.01]
            after = [p for p, a, b in phones if not _is_silence(p) and (a + b) / 2 <= s1
                     and a >= c.end - 0.01]
            middle = "olgastop" if c.kind == "stop" else "olganasal"
            names = ([_phone_word(dec, p) for p in before] or
                     (["olgavowel"] if c.start - s0 > 0.05 else []))
            names.append(middle)
            names += ([_phone_word(dec, p) for p in after] or
                      (["olgavowel"] if s1 - c.end > 0.05 else []))
            try:
                dec.set_align_text(" ".join(names))
                sphinx.process(dec, x16[int(s0 * SR):int(s1 * SR)])
                if dec.hyp() is None:
                    continue
                picked = [dec.lookup_word(s.word) for s in dec.seg()
                          if s.word.split("(")[0] == middle]
            except RuntimeError:  # no path through the stretch: keep the first pass
                continue
            if not picked or picked[0] is None or picked[0].strip() not in LABIAL:
                continue
            out = _put(out, picked[0].strip(), c.start, c.end)
    return out


def _put(phones: list, phone: str, a: float, b: float) -> list:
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
