"""``olga avtest score``: % correct per condition, visual gain, confusions, viseme groups.

Input: responses CSV files as written by ``olga avtest run`` (columns ``subject``,
``consonant`` (the stimulus), ``response``, ``condition``, ``vowel``, ...).  Measures:

- **% correct** per condition (and per condition and vowel): responses equal to the consonant.
- **Visual gain** ``G = (AV - A) / (100 - A)`` (Sumby & Pollack's relative gain, as used by
  Beskow et al.): how much of what audio alone misses the face recovers.  Computed for every
  audio-visual condition against ``audio``.
- **Confusion matrix** per condition: rows the consonant presented, columns the response.
- **Viseme-group accuracy**: a response counts if it is in the same Jeffers & Barley (1971)
  group as the consonant; what a perfect speechreader without audio could reach.
"""

from __future__ import annotations

import csv
import io
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from olga.errors import OlgaError
from olga.evaluation.stimuli import CONSONANTS, LABELS

#: Jeffers & Barley (1971) consonant viseme groups, restricted to the 17 test consonants
#: (the full groups: {f v} {r w} {p b m} {T D} {S Z tS dZ} {s z} {t d n l} {k g N})
VISEME_GROUPS = (("f", "v"), ("r",), ("p", "b", "m"), ("T", "D"), ("S",), ("s", "z"),
                 ("t", "d", "n", "l"), ("k", "g"))
GROUP_OF = {c: i for i, g in enumerate(VISEME_GROUPS) for c in g}

#: the paper's results (Beskow et al. 1997, synthetic male voice / natural voice), % correct
PAPER = {
    "synthetic voice": {"audio": 30, "av_parke": 45, "av_olga": 47},
    "natural voice": {"audio": 62, "av_parke": 70, "av_natural": 76},
}

CONDITION_ORDER = ("audio", "av_olga", "av_human", "visual")
REQUIRED = ("consonant", "response", "condition")


def read_responses(paths) -> list[dict]:
    """All rows of the given responses CSV files (each row gets ``source``: the file name)."""
    rows = []
    for p in paths:
        p = Path(p)
        if not p.is_file():
            raise OlgaError(f"{p}: no such responses file")
        with p.open(newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            missing = [c for c in REQUIRED if c not in (reader.fieldnames or [])]
            if missing:
                raise OlgaError(f"{p}: not a responses file (missing columns: {', '.join(missing)})")
            for line, r in enumerate(reader, 2):
                if r["response"] not in CONSONANTS or r["consonant"] not in CONSONANTS:
                    raise OlgaError(f"{p}:{line}: consonant {r['consonant']!r} / response "
                                    f"{r['response']!r} is not one of {' '.join(CONSONANTS)}")
                r["source"] = p.name
                rows.append(r)
    if not rows:
        raise OlgaError("no responses to score")
    return rows


def percent(hits: int, n: int) -> float:
    return 100.0 * hits / n if n else float("nan")


def visual_gain(av: float, a: float) -> float:
    """``G = (AV - A) / (100 - A)`` in percent-point fractions (0.24 = 24 %)."""
    if a >= 100.0:
        return float("nan")
    return (av - a) / (100.0 - a)


def confusion(rows: list[dict]) -> np.ndarray:
    """``(17, 17) int`` counts: ``[presented, response]`` in ``CONSONANTS`` order."""
    index = {c: i for i, c in enumerate(CONSONANTS)}
    m = np.zeros((len(CONSONANTS), len(CONSONANTS)), int)
    for r in rows:
        m[index[r["consonant"]], index[r["response"]]] += 1
    return m


def score(rows: list[dict]) -> dict:
    """Everything ``olga avtest score`` prints, as a dict (JSON-ready)."""
    by_cond: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        by_cond[r["condition"]].append(r)
    conds = [c for c in CONDITION_ORDER if c in by_cond] + sorted(
        c for c in by_cond if c not in CONDITION_ORDER)
    conditions: dict[str, dict] = {}
    out: dict = {"n": len(rows), "subjects": sorted({r.get("subject", "") for r in rows}),
                 "conditions": conditions}
    for c in conds:
        rs = by_cond[c]
        hits = sum(r["response"] == r["consonant"] for r in rs)
        group_hits = sum(GROUP_OF[r["response"]] == GROUP_OF[r["consonant"]] for r in rs)
        per_vowel = {}
        for v in sorted({r.get("vowel", "") for r in rs}):
            vs = [r for r in rs if r.get("vowel", "") == v]
            per_vowel[v] = percent(sum(r["response"] == r["consonant"] for r in vs), len(vs))
        per_subject = {}
        for s in sorted({r.get("subject", "") for r in rs}):
            ss = [r for r in rs if r.get("subject", "") == s]
            per_subject[s] = percent(sum(r["response"] == r["consonant"] for r in ss), len(ss))
        conditions[c] = {
            "n": len(rs), "correct": hits, "percent": percent(hits, len(rs)),
            "viseme_percent": percent(group_hits, len(rs)), "per_vowel": per_vowel,
            "per_subject": per_subject, "confusion": confusion(rs).tolist(),
        }
    if "audio" in conditions:
        a = conditions["audio"]["percent"]
        out["gain"] = {c: visual_gain(d["percent"], a) for c, d in conditions.items()
                       if c.startswith("av")}
    return out


def format_matrix(m, title: str) -> str:
    labels = [LABELS[c][0] for c in CONSONANTS]
    w = 4
    lines = [title, " " * 4 + "".join(f"{lb:>{w}}" for lb in labels) + "   %"]
    m = np.asarray(m)
    for i, lb in enumerate(labels):
        row = m[i]
        n = row.sum()
        cells = "".join(f"{(v if v else '.'):>{w}}" for v in row)
        lines.append(f"{lb:>3} {cells}  {percent(row[i], n):3.0f}" if n else f"{lb:>3} {cells}    -")
    return "\n".join(lines)


def report(result: dict, confusions: bool = True) -> str:
    """The human-readable report."""
    buf = io.StringIO()
    p = buf.write
    p(f"{result['n']} responses from {len(result['subjects'])} subject(s): "
      f"{', '.join(result['subjects'])}\n\n")
    p(f"{'condition':<10} {'n':>5} {'% correct':>10} {'viseme %':>9}   per vowel\n")
    for c, d in result["conditions"].items():
        vowels = "  ".join(f"{v}: {x:.0f}" for v, x in d["per_vowel"].items())
        p(f"{c:<10} {d['n']:>5} {d['percent']:>10.1f} {d['viseme_percent']:>9.1f}   {vowels}\n")
    if result.get("gain"):
        p("\nvisual gain G = (AV - A) / (100 - A):\n")
        for c, g in result["gain"].items():
            p(f"  {c:<10} {100 * g:6.1f} %\n")
    p("\npaper (Beskow et al. 1997, 3 dB SNR): synthetic voice A 30 % -> AV Parke 45 %, "
      "AV Olga 47 % (G 21 %, 24 %); natural voice A 62 % -> AV Parke 70 %, natural face 76 % "
      "(G 21 %, 37 %)\n")
    p("viseme groups (Jeffers & Barley 1971): "
      + " ".join("{" + " ".join(LABELS[c][0] for c in g) + "}" for g in VISEME_GROUPS) + "\n")
    if confusions:
        for c, d in result["conditions"].items():
            p("\n" + format_matrix(d["confusion"], f"confusions, {c} (rows: presented, "
                                                   "columns: response)") + "\n")
    return buf.getvalue()


def to_json(result: dict) -> str:
    def clean(x):
        if isinstance(x, float) and x != x:
            return None
        if isinstance(x, dict):
            return {k: clean(v) for k, v in x.items()}
        if isinstance(x, list):
            return [clean(v) for v in x]
        return x

    return json.dumps(clean(result), indent=1)
