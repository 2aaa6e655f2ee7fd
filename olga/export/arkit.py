"""``-o out.arkit.json``: the 52 ARKit blendshape weights per frame, from Olga's parameters.

Layout (weights in 0..1, frame ``k`` at ``t = k / fps``)::

    {"format": "olga-arkit", "version": 1, "fps": 25.0, "duration": 1.24,
     "names": ["eyeBlinkLeft", ..., "tongueOut"],          # the 52, in Apple's order
     "frames": [[0.0, ...], ...]}                          # one row of 52 per frame

The mapping is data: ``tables/arkit.json`` (terms per ARKit name, each a clipped linear ramp of
one standard parameter; see its ``_doc`` and docs/export.md).  ``mouthClose`` is relative to
``jawOpen`` as in ARKit (the lips closed over an open jaw): ``mouthClose = bilabial / 100 x
jawOpen``.  A parameter the character lacks counts as 0.  All maths is over every frame at
once.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np

from olga.errors import OlgaError
from olga.export.base import TakeExporter
from olga.fileio import atomic_write

TABLE = Path(__file__).resolve().parent / "tables" / "arkit.json"
FORMAT = "olga-arkit"
#: weights are written with this many decimals
DECIMALS = 4


@lru_cache(maxsize=1)
def table() -> dict:
    """The mapping, checked: 52 distinct names, every mapped name among them, every term
    a parameter name with ``to != from``."""
    data = json.loads(TABLE.read_text(encoding="utf-8"))
    names = data["names"]
    if len(names) != 52 or len(set(names)) != 52:
        raise OlgaError(f"{TABLE}: 'names' must list the 52 ARKit blendshapes once each")
    for name, rule in data["weights"].items():
        if name not in names:
            raise OlgaError(f"{TABLE}: weights.{name}: not an ARKit blendshape name")
        for term in _terms(rule):
            if not isinstance(term.get("param"), str) or term.get("to", 0) == term.get("from", 0):
                raise OlgaError(f"{TABLE}: weights.{name}: a term needs 'param' and 'to' != "
                                f"'from', got {term}")
            if "times" in term and term["times"] not in names:
                raise OlgaError(f"{TABLE}: weights.{name}: 'times' {term['times']!r} is not an "
                                "ARKit blendshape name")
    return data


def _terms(rule) -> list[dict]:
    return rule["terms"] if isinstance(rule, dict) else rule


def ramp(values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """``clip((values - lo) / (hi - lo), 0, 1)``: 0 at ``lo``, 1 at ``hi`` (either order)."""
    return np.clip((np.asarray(values, np.float64) - lo) / (hi - lo), 0.0, 1.0)


def weights(column, frames: int, mapping: dict | None = None) -> np.ndarray:
    """``(frames, 52) float64`` ARKit weights in ``mapping["names"]`` order; ``column(name)``
    gives a parameter's ``(frames,)`` values (zeros for one the character lacks)."""
    mapping = table() if mapping is None else mapping
    names = mapping["names"]
    out = np.zeros((frames, len(names)))
    done: dict[str, np.ndarray] = {}
    pending = dict(mapping["weights"])
    while pending:  # a weight with 'times' waits for the weight it multiplies
        ready = [n for n, r in pending.items()
                 if all("times" not in t or t["times"] in done for t in _terms(r))]
        if not ready:
            raise OlgaError(f"{TABLE}: 'times' goes round in a circle among {sorted(pending)}")
        for name in ready:
            rule = pending.pop(name)
            union = isinstance(rule, dict) and rule.get("combine") == "union"
            acc = np.zeros(frames) if not union else np.ones(frames)
            for term in _terms(rule):
                x = term.get("gain", 1.0) * ramp(column(term["param"]), term.get("from", 0.0),
                                                 term["to"])
                if "times" in term:
                    x = x * done[term["times"]]
                acc = acc * (1.0 - x) if union else acc + x
            w = np.clip(1.0 - acc if union else acc, 0.0, 1.0)
            done[name] = w
            out[:, names.index(name)] = w
    return out


def document(fmt: str, names: list[str], fps: float, frames: np.ndarray) -> dict:
    return {"format": fmt, "version": 1, "fps": float(fps),
            "duration": frames.shape[0] / float(fps), "names": list(names),
            "frames": np.round(frames, DECIMALS).tolist()}


def write_json(doc: dict, path: Path) -> None:
    text = json.dumps(doc, separators=(",", ":"), allow_nan=False)
    atomic_write(path, (text + "\n").encode())


class ArkitExporter(TakeExporter):
    suffix = ".arkit.json"
    description = "the 52 ARKit blendshape weights per frame (tables/arkit.json)"

    def write(self, take, path: Path) -> str:
        w = weights(take.column, take.frames)
        write_json(document(FORMAT, table()["names"], take.fps, w), Path(path))
        used = int((w.max(axis=0) > 0).sum())
        return f"{path}: {take.frames} frames at {take.fps:g} fps, {used} of 52 shapes move"


EXPORTER = ArkitExporter()
