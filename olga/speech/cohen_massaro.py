"""The Cohen & Massaro (1993) dominance model, on the same targets as the rules.

For segment s and parameter p, with tau = t_centre(s) + offset - t in ms::

    D_sp(t) = alpha_sp * exp(-theta_ant * |tau|**c)   for tau >= 0 (the segment is ahead)
    D_sp(t) = alpha_sp * exp(-theta_car * |tau|**c)   for tau <  0 (the segment is past)
    F_p(t)  = sum_s D_sp(t) T_sp / sum_s D_sp(t)

Segments are the rules' visual segments (same alignment, diphthong split and edge rest).  A
target the table leaves undefined takes the rules' interpolated value with the low dominance
``alpha_undefined`` ("don't care").  A weighted average rarely reaches full closure, so
closures get ``alpha_closure`` and, as in the rules, an override that raises each occlusion to
its target on the samples covering its segment.  Parameters: ``tables/dominance.json``.

Vectorised: dominance is evaluated only on (segment, sample) pairs within the window where it
exceeds ``cutoff * alpha`` and summed with ``np.bincount``.
"""

from __future__ import annotations

import json
import math
from functools import lru_cache

import numpy as np

from olga.anim.track import Track
from olga.errors import OlgaError
from olga.speech import rules
from olga.speech.phonemes import TABLES
from olga.speech.tts import Utterance


@lru_cache(maxsize=1)
def dominance_config() -> dict:
    return json.loads((TABLES / "dominance.json").read_text(encoding="utf-8"))


def dominance_tables(classes, defined: np.ndarray, dom: dict, closure: np.ndarray):
    """``alpha, theta_ant, theta_car (n, m)`` for segment ``classes`` (n names), ``defined
    (n, m) bool`` and ``closure (n, m) bool`` (occlusion targets at or above the threshold)."""
    n, m = defined.shape
    alpha = np.where(defined, dom["alpha_defined"], dom["alpha_undefined"]).astype(float)
    alpha[closure] = dom["alpha_closure"]
    ant = np.full((n, m), float(dom["theta_ant_per_ms"]))
    car = np.full((n, m), float(dom["theta_car_per_ms"]))
    ant[closure] = car[closure] = float(dom.get("theta_closure_per_ms", dom["theta_car_per_ms"]))
    cls = np.array(classes, dtype=object)
    for o in dom.get("overrides", []):
        rows = np.isin(cls, o["classes"])
        cols = np.isin(np.array(rules.PARAMETERS, dtype=object), o["parameters"])
        sel = rows[:, None] & cols[None, :]
        for key, arr in (("theta_ant_per_ms", ant), ("theta_car_per_ms", car), ("alpha", alpha)):
            if key in o:
                arr[sel] = o[key]
    return alpha, ant, car


def blend(times, centres, targets, alpha, ant, car, c, cutoff):
    """``F (k, m)`` at ``times (k,)`` s from segment ``centres (n,)`` s and ``(n, m)`` tables."""
    k = times.size
    n, m = targets.shape
    rate = 1.0 / (times[1] - times[0]) if k > 1 else 1.0
    theta_min = np.minimum(ant, car).min(axis=1)  # (n,)
    reach = (math.log(1.0 / cutoff) / theta_min) ** (1.0 / c) / 1000.0  # s
    # (a sample on the edge of the reach counts as inside, on any time base: rules.TIE)
    tie = rules.TIE * rate
    lo = np.clip(np.ceil((centres - reach - times[0]) * rate - tie).astype(np.int64), 0, k)
    hi = np.clip(np.floor((centres + reach - times[0]) * rate + tie).astype(np.int64) + 1, 0, k)
    counts = np.maximum(hi - lo, 0)
    seg = np.repeat(np.arange(n), counts)
    starts = np.repeat(lo - np.concatenate([[0], np.cumsum(counts)[:-1]]), counts)
    sample = starts + np.arange(seg.size)
    tau = (centres[seg] - times[sample]) * 1000.0  # ms, >= 0: segment still ahead
    mag = np.abs(tau) ** c
    num = np.zeros((k, m))
    den = np.zeros((k, m))
    for j in range(m):
        theta = np.where(tau >= 0, ant[seg, j], car[seg, j])
        d = alpha[seg, j] * np.exp(-theta * mag)
        num[:, j] = np.bincount(sample, weights=d * targets[seg, j], minlength=k)
        den[:, j] = np.bincount(sample, weights=d, minlength=k)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = num / den
    # far from every segment (cannot happen inside an utterance): hold the nearest value
    bad = ~np.isfinite(out)
    if bad.any():
        for j in range(m):
            ok = ~bad[:, j]
            if ok.any():
                out[~ok, j] = np.interp(times[~ok], times[ok], out[ok, j])
            else:
                out[:, j] = targets[:, j].mean()
    return out


class CohenMassaroModel:
    """Dominance-function co-articulation; ``tracks(utterance, rate, smoothing=None)`` like
    the rules (``smoothing`` divides the dominance rates of the shape parameters)."""

    name = "cohen-massaro"

    def __init__(self, cfg: dict | None = None, dom: dict | None = None):
        self.cfg = rules.config() if cfg is None else cfg
        self.dom = dominance_config() if dom is None else dom

    def values(self, utterance: Utterance, rate: float = rules.DEFAULT_RATE, smoothing=None,
               phase: float = 0.0):
        if not rate >= 100:
            raise OlgaError(f"track rate must be at least 100 Hz, got {rate!r}")
        cfg, dom = self.cfg, self.dom
        factor = rules.smoothing_factor(cfg, smoothing)
        vs = rules.visual_segments(utterance, cfg)
        centres = 0.5 * (vs.starts + vs.ends) + dom["offset_ms"] / 1000.0
        defined = ~np.isnan(vs.targets)
        filled = rules.fill_undefined(centres, vs.targets, rules.target_table()["rest"])
        occl = np.isin(np.array(rules.PARAMETERS, dtype=object), cfg["occlusions"])
        closure = (filled >= cfg["closure_threshold"]) & occl[None, :]
        alpha, ant, car = dominance_tables(vs.classes, defined, dom, closure)
        if factor != 1.0:  # wider dominance = more co-articulation (the occlusions keep theirs)
            cols = rules.coarticulation_columns(cfg)[None, :] & ~closure
            ant = np.where(cols, ant / factor, ant)
            car = np.where(cols, car / factor, car)
        times = rules.grid(utterance.duration, rate, phase)
        out = blend(times, centres, filled, alpha, ant, car, float(dom["c"]), float(dom["cutoff"]))
        for name in cfg["occlusions"]:
            j = rules.PARAMETERS.index(name)
            sel = closure[:, j]
            out[:, j] = rules.protect_closures(times, out[:, j], vs.starts[sel], vs.ends[sel],
                                               filled[sel, j])
        return times, out

    def tracks(self, utterance: Utterance, rate: float = rules.DEFAULT_RATE,
               smoothing=None, phase: float = 0.0) -> dict[str, Track]:
        times, values = self.values(utterance, rate, smoothing, phase)
        return rules.tracks_from_values(times, values)
