"""Audio-visual synchrony, measured on the exported files (WAV + JSON) as a user would.

The acoustic closure of each /p b m/ is found from the waveform energy (olga.speech.align:
the closure silence of a voiceless stop, the low-energy voice bar or murmur of /b m/); the JSON
phoneme list only says where to look.  The visual closure is the run of track samples where
``bilabial_occlusion`` >= 95 %.  Both edges must agree within 10 ms, and the audio must never
lead the picture by more than 15 ms.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from olga.speech import align, export, tts
from olga.speech.models import get_model
from olga.speech.tts import Segment

TEXT = "a papa, a baba, a mama"


def _visual_closures(times, values):
    closed = np.asarray(values) >= 95.0
    d = np.diff(np.concatenate([[0], closed.astype(int), [0]]))
    on = np.asarray(times)[np.flatnonzero(d == 1)]
    off = np.asarray(times)[np.flatnonzero(d == -1) - 1]
    return on, off


def _measure(tmp_path, model, rate):
    u = tts.synthesize(TEXT, rate=rate)
    tracks = get_model(model).tracks(u)
    wav, js = tmp_path / "a.wav", tmp_path / "a.json"
    export.write_wav(u, wav)
    export.write_json(u, tracks, js)
    samples, sr = export.read_wav(wav)
    doc = json.loads(js.read_text())
    assert doc["sample_rate"] == sr
    segs = [Segment(p["phoneme"], p["start"], p["end"]) for p in doc["phonemes"]]
    acoustic = align.acoustic_closures(samples, sr, segs, names=("p", "b", "m"))
    bil = doc["tracks"]["bilabial_occlusion"]
    on, off = _visual_closures(bil["times"], bil["values"])
    rows = []
    for i, a_on, a_off in acoustic:
        k = int(np.argmax(np.minimum(off, a_off) - np.maximum(on, a_on)))  # best overlap
        rows.append((segs[i].phoneme, a_on, a_off, on[k], off[k]))
    return segs, rows


@pytest.mark.parametrize("model", ["rules", "cohen-massaro"])
@pytest.mark.parametrize("rate", [130, 175, 250])
def test_visual_closure_matches_acoustic_closure(tmp_path, model, rate):
    segs, rows = _measure(tmp_path, model, rate)
    assert [r[0] for r in rows] == ["p", "p", "b", "b", "m", "m"]
    for ph, a_on, a_off, v_on, v_off in rows:
        assert abs(v_on - a_on) <= 0.010, (ph, "closing", v_on - a_on)
        assert abs(v_off - a_off) <= 0.010, (ph, "opening", v_off - a_off)
        # audio leads when the acoustic landmark comes before the visual one
        assert a_on - v_on >= -0.015 and a_off - v_off >= -0.015, ph


def test_naive_event_timing_would_be_late(tmp_path):
    """the compensation matters: a /p/ closing at its event would miss its silence by ~40 ms"""
    segs, rows = _measure(tmp_path, "rules", 175)
    p_events = [s.start for s in segs if s.phoneme == "p"]
    for (ph, a_on, _a_off, _v_on, _v_off), ev in zip(rows[:2], p_events, strict=True):
        assert ph == "p" and ev - a_on > 0.030


def test_measured_offsets_match_the_table():
    """re-measuring gives what rules.json holds (within the tolerance of the synchrony test)"""
    from olga.speech.rules import _at_rate, config

    al = config()["alignment"]
    for row in align.measure(rates=(130, 175, 250)):
        rate = row["rate"]
        assert abs(row["p_lead_ms"] + _at_rate(al["voiceless_stop"]["onset_ms"], al, rate)) <= 6
        table_b = _at_rate(al["voiced_stop"]["release_before_next_ms"], al, rate)
        assert abs(row["b_release_before_next_ms"] - table_b) <= 8
