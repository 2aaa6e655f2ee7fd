"""Rhubarb Lip Sync-compatible mouth cues: ``-o take.rhubarb.tsv`` and ``-o take.rhubarb.json``.

Rhubarb's nine mouth shapes (A-F basic, G H X extended; ``tables/rhubarb.tsv`` maps each visual
class onto one, with Rhubarb's documented meaning) from Olga's visual segments
(``olga.speech.rules.visual_segments``: aligned with the waveform, diphthongs split, a rest
at both edges), so tools that read Rhubarb's output (Spine, Moho, Godot and Blender add-ons)
use Olga's timing.

Formats, as Rhubarb documents them (its "Output formats" page):

- TSV: one line per cue, ``<start>\\t<shape>``, times in seconds with two decimals; the first
  line at 0.00; the last line is the end of the recording (its duration truncated to 0.01 s)
  with a closed mouth (``X``);
- JSON: ``{"metadata": {"soundFile": ..., "duration": ...}, "mouthCues": [{"start", "end",
  "value"}, ...]}``; cues are contiguous, the first starts at 0.00 and the last ends at the
  duration (truncated to 0.01 s).

Cue times are rounded to 0.01 s; neighbouring cues with one shape merge; a cue that rounds
to nothing goes.  Short pauses inside speech keep the shape before them; rests are ``X``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from olga.errors import OlgaError
from olga.speech.phonemes import TABLES, _read_tsv

SHAPES = ("A", "B", "C", "D", "E", "F", "G", "H", "X")
BASIC = ("A", "B", "C", "D", "E", "F")
#: what each shape means (Rhubarb's mouth-shape descriptions, shortened)
MEANING = {
    "A": "lips closed (M, B, P)",
    "B": "lips slightly parted, teeth closed (K, S, T; EE)",
    "C": "mid-open mouth (EH, AE)",
    "D": "wide-open mouth (AH as in father)",
    "E": "slightly rounded lips (AW, ER)",
    "F": "lips rounded and pushed forward (OO, W)",
    "G": "upper teeth touching the lower lip (F, V)",
    "H": "tongue raised behind the upper front teeth (long L)",
    "X": "idle position (pauses)",
}


@dataclass(frozen=True)
class Cue:
    start: float
    end: float
    shape: str


@lru_cache(maxsize=1)
def shape_table() -> dict[str, str | None]:
    out = {}
    for row in _read_tsv(TABLES / "rhubarb.tsv"):
        if len(row) >= 2:
            shape = row[1].strip()
            if shape != "-" and shape not in SHAPES:
                raise OlgaError(f"tables/rhubarb.tsv: class {row[0]!r} has shape {shape!r}, "
                                f"not one of {' '.join(SHAPES)}")
            out[row[0]] = None if shape == "-" else shape
    return out


def shape_of(visual_class: str) -> str | None:
    """The shape of a visual class (None: continues the shape before it)."""
    table = shape_table()
    return table.get(visual_class, table["vowel"] if visual_class[:1].islower() else "B")


def cues(utterance, fps: float | None = 100.0) -> list[Cue]:
    """The mouth cues of ``utterance`` over ``[0, duration]``; with ``fps`` the times are
    rounded to ``1 / fps`` s (100: Rhubarb's 0.01 s), None keeps them exact."""
    from olga.speech.rules import visual_segments

    vs = visual_segments(utterance)
    duration = utterance.duration
    raw: list[list] = []
    for a, b, cls in zip(vs.starts, vs.ends, vs.classes, strict=True):
        a, b = max(float(a), 0.0), min(float(b), duration)
        if b <= a:
            continue
        shape = shape_of(cls)
        if shape is None:
            shape = raw[-1][2] if raw else "X"
        if raw and raw[-1][2] == shape:
            raw[-1][1] = b
        else:
            raw.append([a, b, shape])
    if not raw:
        raw = [[0.0, duration, "X"]]
    raw[0][0] = 0.0
    raw[-1][1] = duration
    if fps is None:
        return [Cue(a, b, s) for a, b, s in raw]
    q = 1.0 / fps
    end = _truncate(duration, q)
    out: list[Cue] = []
    for a, b, s in raw:
        a, b = round(round(a / q) * q, 6), min(round(round(b / q) * q, 6), end)
        if out:
            a = out[-1].end
        if b <= a:
            continue
        if out and out[-1].shape == s:
            out[-1] = Cue(out[-1].start, b, s)
        else:
            out.append(Cue(a, b, s))
    if not out:
        return [Cue(0.0, end, "X")]
    if out[-1].end < end:
        out[-1] = Cue(out[-1].start, end, out[-1].shape)
    return out


def _truncate(t: float, q: float) -> float:
    return round(math.floor(t / q + 1e-6) * q, 6)


def tsv_text(utterance) -> str:
    """Rhubarb's TSV: the cue starts, then the end of the recording with ``X``."""
    cs = cues(utterance)
    lines = [f"{c.start:.2f}\t{c.shape}" for c in cs]
    lines.append(f"{cs[-1].end:.2f}\tX")
    return "\n".join(lines) + "\n"


def json_document(utterance, sound_file: str = "") -> dict:
    cs = cues(utterance)
    return {"metadata": {"soundFile": sound_file, "duration": round(cs[-1].end, 2)},
            "mouthCues": [{"start": round(c.start, 2), "end": round(c.end, 2), "value": c.shape}
                          for c in cs]}


def write(utterance, path, sound_file: str = "") -> Path:
    """``.rhubarb.tsv`` or ``.rhubarb.json`` (by the name), written atomically."""
    from olga.fileio import atomic_write

    p = Path(path)
    name = p.name.lower()
    if name.endswith(".tsv"):
        text = tsv_text(utterance)
    elif name.endswith(".json"):
        text = json.dumps(json_document(utterance, sound_file), indent=2) + "\n"
    else:
        raise OlgaError(f"{p}: a Rhubarb file ends in .rhubarb.tsv or .rhubarb.json")
    atomic_write(p, text.encode("utf-8"))
    return p


def read(path) -> list[Cue]:
    """The cues of a Rhubarb TSV or JSON file (Rhubarb's own output, or Olga's), checked
    against the documented format: errors name the file and line (or cue)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise OlgaError(f"{p}: cannot read ({exc.strerror or exc})") from exc
    if p.name.lower().endswith(".json"):
        try:
            doc = json.loads(text)
            items = doc["mouthCues"]
            out = [Cue(float(c["start"]), float(c["end"]), str(c["value"])) for c in items]
        except (ValueError, KeyError, TypeError) as exc:
            raise OlgaError(f"{p}: not Rhubarb JSON ({exc})") from exc
        if out and out[0].start != 0.0:
            raise OlgaError(f"{p}: the first cue must start at 0.00, not {out[0].start}")
        for k, c in enumerate(out):
            _check_cue(p, f"cue {k}", c)
            if k and abs(c.start - out[k - 1].end) > 1e-9:
                raise OlgaError(f"{p}: cue {k} starts at {c.start} but cue {k - 1} ends at "
                                f"{out[k - 1].end} (cues must be contiguous)")
        return out
    rows = []
    for n, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        parts = line.split("\t")
        if len(parts) != 2:
            raise OlgaError(f"{p}:{n}: a line is '<seconds>\\t<shape>', got {line!r}")
        try:
            t = float(parts[0])
        except ValueError:
            raise OlgaError(f"{p}:{n}: {parts[0]!r} is not a time in seconds") from None
        rows.append((n, t, parts[1].strip()))
    if len(rows) < 2:
        raise OlgaError(f"{p}: a Rhubarb TSV needs at least a cue and the end line")
    if rows[0][1] != 0.0:
        raise OlgaError(f"{p}:{rows[0][0]}: the first line must be at 0.00, not {rows[0][1]}")
    if rows[-1][2] not in ("X", "A"):
        raise OlgaError(f"{p}:{rows[-1][0]}: the last line (the end) must be a closed mouth, "
                        f"X or A, not {rows[-1][2]!r}")
    out = [Cue(t, rows[k + 1][1], s) for k, (_, t, s) in enumerate(rows[:-1])]
    for (n, _, _), c in zip(rows, out, strict=False):
        _check_cue(p, f"line {n}", c)
    return out


def _check_cue(p, where, c: Cue) -> None:
    if c.shape not in SHAPES:
        raise OlgaError(f"{p}: {where}: shape {c.shape!r} is not one of {' '.join(SHAPES)}")
    if not (math.isfinite(c.start) and math.isfinite(c.end)) or c.end <= c.start:
        raise OlgaError(f"{p}: {where}: times {c.start} .. {c.end} do not make a cue")
