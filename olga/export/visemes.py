"""``-o out.visemes.json``: Oculus (Meta) viseme weights per frame, from the phoneme segments.

Layout (weights in 0..1 summing to 1 in every frame, frame ``k`` at ``t = k / fps``)::

    {"format": "olga-visemes", "version": 1, "fps": 25.0, "duration": 1.24,
     "names": ["sil", "PP", "FF", "TH", "DD", "kk", "CH", "SS", "nn", "RR",
               "aa", "E", "ih", "oh", "ou"],
     "frames": [[1.0, 0.0, ...], ...]}

The curves go through the speech rules' own steps (``olga.speech.rules``), with visemes in
place of parameter targets: the visual segments (aligned to the waveform, diphthongs split, rest
at the edges), one viseme per segment from ``tables/visemes.json`` (or undefined, then
interpolated between the neighbours' visemes: the rules' under-specification), the step
function sampled at 200 Hz, the closures (PP, FF) widened, the zero-phase low-pass with the
time constant of each viseme's articulator, the closures held at 1 over their segments, each
frame normalised to sum 1.  Outside every utterance the weights are ``sil = 1``.  The
co-articulation control (``--smoothing``) acts on them as on the rules; the co-articulation
model chosen with ``--model`` does not change them.
"""

from __future__ import annotations

import json
import math
from functools import lru_cache
from pathlib import Path

import numpy as np

from olga.errors import OlgaError
from olga.export.arkit import document, write_json
from olga.export.base import TakeExporter

TABLE = Path(__file__).resolve().parent / "tables" / "visemes.json"
FORMAT = "olga-visemes"
RATE = 200.0


@lru_cache(maxsize=1)
def table() -> dict:
    """The phoneme -> viseme table, checked against the speech rules' classes and parameters."""
    from olga.speech import rules

    data = json.loads(TABLE.read_text(encoding="utf-8"))
    names = data["names"]
    allowed = set(names) | {"-"}
    for key in ("classes", "phonemes"):
        for ph, vis in data[key].items():
            if vis not in allowed:
                raise OlgaError(f"{TABLE}: {key}.{ph}: {vis!r} is not a viseme ({', '.join(names)})"
                                " or '-'")
    missing = set(rules.target_table()) - set(data["classes"])
    if missing:
        raise OlgaError(f"{TABLE}: classes: no viseme for {', '.join(sorted(missing))}")
    for vis in names:
        if data["smoothing"].get(vis) not in rules.PARAMETERS:
            raise OlgaError(f"{TABLE}: smoothing.{vis}: must name one of {rules.PARAMETERS}")
    return data


def segment_visemes(utterance, vs) -> np.ndarray:
    """``(n,) int`` viseme index of each visual segment ``vs`` (-1: undefined)."""
    from olga.speech.phonemes import lookup

    data = table()
    index = {v: i for i, v in enumerate(data["names"])}
    index["-"] = -1
    out = np.empty(len(vs.classes), np.intp)
    for i, (cls, src) in enumerate(zip(vs.classes, vs.source, strict=True)):
        vis = data["classes"].get(cls, data["classes"]["consonant"])
        if src >= 0:
            ph = lookup(utterance.segments[src].phoneme)
            if not ph.is_diphthong and ph.name in data["phonemes"]:
                vis = data["phonemes"][ph.name]
        out[i] = index[vis]
    return out


def curves(utterance, rate: float = RATE, smoothing=None) -> tuple[np.ndarray, np.ndarray]:
    """``times (k,)`` s and ``weights (k, 15)``, over ``[0, utterance.duration]`` and the rest
    the rules put before and after it (``edge_rest_ms``), where the weights return to sil.
    ``smoothing``: the co-articulation control (``rules.smoothing_factor``; None = the
    table's), scaling the time constants of the visemes whose articulator it acts on."""
    from olga.speech import rules

    data, cfg = table(), rules.config()
    factor = rules.smoothing_factor(cfg, smoothing)
    names = data["names"]
    m = len(names)
    vs = rules.visual_segments(utterance, cfg)
    which = segment_visemes(utterance, vs)
    onehot = np.full((which.size, m), np.nan)
    defined = which >= 0
    onehot[defined] = np.eye(m)[which[defined]]
    centres = 0.5 * (vs.starts + vs.ends)
    filled = rules.fill_undefined(centres, onehot, np.eye(m)[names.index("sil")])
    t_out = rules.grid(utterance.duration, rate)
    lead = int(math.ceil(cfg["edge_rest_ms"] / 1000.0 * rate))
    times = np.arange(-lead, t_out.size + lead) / rate
    steps = rules.sample_steps(times, vs.starts, filled)
    articulator = [data["smoothing"][v] for v in names]
    taus = np.array([cfg["smoothing_ms"][p] / 1000.0 for p in articulator])
    taus = np.where(np.isin(articulator, cfg["coarticulation"]["parameters"]), taus * factor,
                    taus)
    closures = {}
    for vis in data["closures"]:
        j = names.index(vis)
        steps[:, j], lo, hi, _ = rules.closure_steps(
            times, vs.starts, vs.ends, filled, j, 0.95, taus[j] * math.log(10.0),
            cfg["closure_gap_share"], tau=taus[j])
        closures[j] = (lo, hi)
    out = np.clip(rules.smooth(steps, taus, rate), 0.0, None)
    out /= np.maximum(out.sum(axis=1, keepdims=True), 1e-12)
    for j, (lo, hi) in closures.items():
        if lo.size:
            out[rules.interval_mask(times, lo, hi)] = np.eye(m)[j]
    return times, out


def frame_weights(take) -> np.ndarray:
    """``(frames, 15)``: the visemes of every utterance of ``take`` at ``t = k / fps``
    (a later utterance wins where two overlap), ``sil = 1`` elsewhere."""
    names = table()["names"]
    t = take.times
    out = np.zeros((take.frames, len(names)))
    out[:, names.index("sil")] = 1.0
    for start, utterance in take.utterances:
        times, w = curves(utterance, smoothing=take.smoothing)
        local = t - start
        inside = (local >= times[0]) & (local <= times[-1])
        if inside.any():
            out[inside] = np.stack([np.interp(local[inside], times, w[:, j])
                                    for j in range(w.shape[1])], axis=1)
    return out


class VisemeExporter(TakeExporter):
    suffix = ".visemes.json"
    description = "Oculus viseme weights per frame (tables/visemes.json)"

    def write(self, take, path: Path) -> str:
        w = frame_weights(take)
        write_json(document(FORMAT, table()["names"], take.fps, w), Path(path))
        top = np.array(table()["names"])[np.argmax(w, axis=1)]
        seq = [v for i, v in enumerate(top) if i == 0 or v != top[i - 1]]
        return f"{path}: {take.frames} frames at {take.fps:g} fps: {' '.join(seq)}"


EXPORTER = VisemeExporter()
