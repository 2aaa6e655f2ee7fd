"""Phone symbols of other speech sources -> the inventory's eSpeak NG mnemonics (data tables).

- ``tables/ipa.tsv``: Piper's IPA tokens (one character each, as its eSpeak phonemizer writes
  them) -> mnemonic; a row may span several tokens (``oʊ`` -> ``oU``, ``tʃ`` -> ``tS``), the
  longest match wins;
- ``tables/arpabet.tsv``: PocketSphinx / cmudict ARPAbet (``AA`` ... ``ZH``, stress digits
  stripped) -> mnemonic; ``SIL`` and fillers (``+NSN+``, ``+SPN+``, ...) are pauses.

:func:`ipa_segments` turns Piper's per-token sample counts into phoneme segments.  Times in
seconds.  A symbol in neither table is an :class:`olga.errors.OlgaError` naming it (a voice
that emits it needs a row: the tables are tested against what the voices emit).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from olga.errors import OlgaError
from olga.speech.phonemes import TABLES, _read_tsv

#: Piper tokens that are not phonemes
STRESS = {"ˈ": 2, "ˌ": 1}
#: combine with the phoneme before them (length, palatalisation, syllabic mark, tie bar)
POSTFIX = frozenset({"ː", "ˑ", "ʲ", "\u0329", "\u0361", "ʰ", "ʷ"})
#: punctuation -> pause mnemonic (comma-like: ``_:``; full stop-like: ``_``)
PUNCTUATION = {",": "_:", ";": "_:", ":": "_:", "—": "_:", "–": "_:", ".": "_", "!": "_",
               "?": "_", "…": "_", '"': None, "'": None, "(": None, ")": None}
WORD_GAP = " "
BOS, EOS, PAD = "^", "$", "_"


@lru_cache(maxsize=1)
def ipa_table() -> dict[str, str]:
    return {row[0]: row[1] for row in _read_tsv(TABLES / "ipa.tsv") if len(row) >= 2}


@lru_cache(maxsize=1)
def arpabet_table() -> dict[str, str]:
    return {row[0]: row[1] for row in _read_tsv(TABLES / "arpabet.tsv") if len(row) >= 2}


def arpabet(phone: str) -> str:
    """The mnemonic of an ARPAbet phone (``"AH0"`` -> ``"@"``, ``"+NSN+"`` -> ``"_"``)."""
    p = phone.strip().upper().rstrip("012")
    if not p or p.startswith("+") or p in ("SIL", "<SIL>", "<S>", "</S>"):
        return "_"
    try:
        return arpabet_table()[p]
    except KeyError:
        raise OlgaError(f"ARPAbet phone {phone!r} is not in tables/arpabet.tsv") from None


@dataclass(frozen=True)
class IpaSegment:
    """One phoneme (or pause) made of Piper tokens: ``mnemonic``, ``ipa`` (the tokens joined),
    ``start``/``end`` s, ``stress`` 0/1/2, ``word`` (0-based; -1 for pauses)."""

    mnemonic: str
    ipa: str
    start: float
    end: float
    stress: int
    word: int


def ipa_segments(tokens: list[tuple[str, int]], sample_rate: int) -> list[IpaSegment]:
    """Segments from Piper's ``[(token, n_samples)]`` (``^`` first, ``$`` last, as
    ``AudioChunk.phoneme_alignments`` gives them).

    - ``^``/``$`` (the model's leading and trailing silence) and punctuation are pauses;
    - a word gap (space) is split evenly between the phonemes on either side (its samples are
      the transition between the words' last and first sounds), or joins a pause next to it;
    - a stress mark's samples go to the phoneme after it (the vowel's onset), ``ː`` ``ʲ`` and
      the syllabic mark's to the phoneme before it;
    - multi-token rows (diphthongs, affricates) are matched longest first.

    Consecutive pauses merge.  Raises :class:`OlgaError` for a token no table lists.
    """
    table = ipa_table()
    longest = max(len(k) for k in table)
    sr = float(sample_rate)
    # 1. sample boundaries per token
    spans, t = [], 0
    for tok, n in tokens:
        spans.append((tok, t, t + int(n)))
        t += int(n)
    # 2. group into units: (kind, text, start, end, stress); kind phone | pause | gap
    units: list[list] = []
    stress = 0
    pending_start = None  # a stress mark's start, carried to the next phone
    i = 0
    while i < len(spans):
        tok, a, b = spans[i]
        if tok in STRESS:
            stress = max(stress, STRESS[tok])
            pending_start = a if pending_start is None else pending_start
            i += 1
            continue
        if tok in (BOS, EOS) or tok in PUNCTUATION:
            name = "_" if tok in (BOS, EOS) else PUNCTUATION[tok]
            if name is None:  # quotes and brackets: silent, their samples to the neighbours
                units.append(["gap", tok, a, b, 0])
            else:
                units.append(["pause", name, a, b, 0])
            i += 1
            continue
        if tok == WORD_GAP:
            units.append(["gap", tok, a, b, 0])
            i += 1
            continue
        if tok in POSTFIX:
            if units and units[-1][0] == "phone":
                units[-1][1] += tok
                units[-1][3] = b
            i += 1
            continue
        # longest run of phone tokens (with postfix marks inside) that the table lists
        found = None
        for k in range(min(longest, len(spans) - i), 0, -1):
            text = "".join(s[0] for s in spans[i:i + k])
            if text in table:
                found = k, text
                break
        if found is None:
            raise OlgaError(f"Piper phoneme {tok!r} (U+{ord(tok[0]):04X}) is not in "
                            f"tables/ipa.tsv")
        k, text = found
        start = spans[i][1] if pending_start is None else pending_start
        units.append(["phone", text, start, spans[i + k - 1][2], stress])
        stress, pending_start = 0, None
        i += k
    # 3. word gaps: split between the sounds around them (a pause takes the whole gap)
    out: list[list] = []
    for j, u in enumerate(units):
        if u[0] != "gap":
            out.append(u)
            continue
        a, b = u[2], u[3]
        prev_is = out[-1][0] if out else None
        nxt = next((v for v in units[j + 1:] if v[0] != "gap"), None)
        if prev_is == "pause":
            out[-1][3] = b
        elif nxt is not None and nxt[0] == "pause":
            nxt[2] = a
        elif out and nxt is not None:
            mid = (a + b) // 2
            out[-1][3] = mid
            nxt[2] = mid
        elif out:
            out[-1][3] = b
        elif nxt is not None:
            nxt[2] = a
        if out and out[-1][0] == "phone":
            out[-1].append("end_of_word")
    # 4. merge pauses, map, number words
    segs: list[IpaSegment] = []
    word = 0
    for u in out:
        kind, text, a, b, st = u[:5]
        if b <= a:
            continue
        if kind == "pause":
            if segs and segs[-1].mnemonic.startswith("_"):
                last = segs.pop()
                segs.append(IpaSegment(_longer(last.mnemonic, text), last.ipa + text,
                                       last.start, b / sr, 0, -1))
            else:
                segs.append(IpaSegment(text, text, a / sr, b / sr, 0, -1))
            if segs and any(s.word == word for s in segs):
                word += 1
            continue
        segs.append(IpaSegment(_mnemonic(table, text), text, a / sr, b / sr, st, word))
        if len(u) > 5:
            word += 1
    # word numbers without holes
    renum: dict[int, int] = {}
    return [IpaSegment(s.mnemonic, s.ipa, s.start, s.end, s.stress,
                       -1 if s.word < 0 else renum.setdefault(s.word, len(renum)))
            for s in segs]


def _mnemonic(table: dict[str, str], text: str) -> str:
    """The row of ``text``, else of ``text`` without its trailing marks (``ɪʲ`` -> ``ɪ``)."""
    t = text
    while t not in table and t and t[-1] in POSTFIX:
        t = t[:-1]
    if t not in table:
        raise OlgaError(f"Piper phoneme {text!r} is not in tables/ipa.tsv")
    return table[t]


def _longer(a: str, b: str) -> str:
    return a if len(a) >= len(b) else b


#: mnemonics the ARPAbet table does not give back, with the phones that stand for them
_TO_ARPABET_EXTRA = {
    "a#": ["AH"], "@2": ["AH"], "@5": ["AH"], "@-": ["AH"], "3": ["ER"], "V": ["AH"],
    "I2": ["IH"], "I#": ["IH"], "i": ["IY"], "E2": ["EH"], "e#": ["EH"], "e": ["EH"],
    "aa": ["AE"], "A@": ["AA", "R"], "A#": ["AA"], "0": ["AA"], "02": ["AA"], "O2": ["AO"],
    "O": ["AO"], "O@": ["AO", "R"], "o@": ["AO", "R"], "o": ["OW"], "u": ["UH"],
    "aI@": ["AY", "ER"], "aI3": ["AY", "ER"], "i@": ["IH", "R"], "i@3": ["IH", "R"],
    "e@": ["EH", "R"], "U@": ["UH", "R"], "t2": ["T"], "t#": ["T"], "d#": ["D"], "z#": ["Z"],
    "w#": ["W"], "r-": ["R"], "m-": ["M"], "n-": ["N"], "@L": ["AH", "L"], "?": [], "x": ["K"],
}


@lru_cache(maxsize=1)
def _to_arpabet_table() -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for phone, mnemonic in arpabet_table().items():
        if not mnemonic.startswith("_"):
            out.setdefault(mnemonic, [phone])
    out.update(_TO_ARPABET_EXTRA)
    return out


def to_arpabet(mnemonic: str) -> list[str]:
    """ARPAbet phones for an eSpeak mnemonic (``"aI"`` -> ``["AY"]``; pauses and mnemonics
    with no English counterpart -> ``[]``): eSpeak as the letter-to-sound rule for words that
    cmudict does not list."""
    from olga.speech.phonemes import clean

    return list(_to_arpabet_table().get(clean(mnemonic), []))
