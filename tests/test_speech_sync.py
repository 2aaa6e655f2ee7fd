"""Audio-visual synchrony, measured on the exported files (WAV + JSON) as a user would.

The acoustic closure of each /p b m/ is found from the waveform (olga.speech.align: the closure
silence of a voiceless stop, the voice bar or silence of /b/, the murmur of /m/; /f v/ by their
frication); the JSON phoneme list only says where to look.  The visual closure is the run of
track samples where the occlusion is >= 95 %.  Edges the waveform does not show (after a pause,
between two nasals) are not measurements and are not compared.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from olga import wav
from olga.speech import align, export, tts
from olga.speech.models import get_model
from olga.speech.tts import Segment

TEXT = "a papa, a baba, a mama"
#: running sentences with the hard contexts: after a pause ("Please"), next to nasals and
#: fricatives ("bring me", "of Bombay"), nasal clusters (/mp/, /mb/), Swedish "en babba"
RUNNING = {
    "en": ("Please bring me the map of Bombay.",
           "Bob bought a lamp, maybe a bumpy umbrella for his mum.",
           "Happy people eat apples by the sea.",
           "Some impossible combination, jump up, come back."),
    "sv": ("Det var en babba och en mamma.",
           "Pappa tog bilen, mamma tog bussen.",
           "Han kom hem med en lampa i november."),
}


def _export(tmp_path, text, model, rate, voice="en"):
    u = tts.synthesize(text, voice=voice, rate=rate)
    tracks = get_model(model).tracks(u)
    audio, js = tmp_path / "a.wav", tmp_path / "a.json"
    export.write_wav(u, audio)
    export.write_json(u, tracks, js)
    samples, sr = wav.read_wav(audio)
    doc = json.loads(js.read_text())
    assert doc["sample_rate"] == sr
    segs = [Segment(p["phoneme"], p["start"], p["end"], word=-1 if p["phoneme"].startswith("_")
                    else 0) for p in doc["phonemes"]]
    return samples, sr, segs, doc["tracks"]


def _rows(tmp_path, text, model, rate, voice="en", names=("p", "b", "m"),
          track="bilabial_occlusion"):
    samples, sr, segs, tracks = _export(tmp_path, text, model, rate, voice)
    tr = tracks[track]
    return segs, align.synchrony(samples, sr, segs, tr["times"], tr["values"], names)


#: eSpeak NG's timing drifts from one synthesis to the next in one process (internal state):
#: the issue's figures must hold for every synthesis, not for a lucky one
REPEATS = 5


@pytest.mark.parametrize("model", ["rules", "cohen-massaro"])
@pytest.mark.parametrize("rate", [130, 175, 250])
def test_visual_closure_matches_acoustic_closure(tmp_path, model, rate):
    """The issue's requirement, at every rate and for both models, over several syntheses in
    a row: every /p b m/ of "a papa, a baba, a mama" closes and opens within 10 ms of its
    acoustic closure, and the audio never leads by more than 15 ms."""
    tts.synthesize("the synthesiser's state moves on with every call")
    for rep in range(REPEATS):
        segs, rows = _rows(tmp_path, TEXT, model, rate)
        assert [r.phonemes for r in rows] == ["p", "p", "b", "b", "m", "m"], rep
        for r in rows:
            assert all(r.seen), (rep, r)
            for what, e in zip(("closing", "opening"), r.errors, strict=True):
                assert abs(e) <= 0.010, (rep, r.phonemes, what, e)
                assert e <= 0.015, (rep, r.phonemes, what, e)  # the audio never leads by more


def test_alignment_follows_the_waveform_not_the_tables():
    """the visual closures are placed on each utterance's own waveform: without the
    per-utterance step (table offsets only) the same utterance is further off, and a silent
    waveform (no landmark seen) leaves the table alignment as it is"""
    import copy

    from olga.speech import rules

    tables_only = copy.deepcopy(rules.config())
    tables_only.pop("acoustic_alignment")
    u = tts.synthesize(TEXT)
    errs = {}
    for name, cfg in (("waveform", rules.config()), ("tables", tables_only)):
        t, v = rules.RulesModel(cfg).values(u)
        occ = v[:, rules.PARAMETERS.index("bilabial_occlusion")]
        rows = align.synchrony(u.samples, u.sample_rate, u.segments, t, occ)
        errs[name] = np.abs([e for r in rows for e in r.errors if e is not None])
    assert errs["waveform"].mean() <= errs["tables"].mean()
    assert errs["waveform"].max() <= 0.010
    silent = tts.Utterance(np.zeros_like(u.samples), u.sample_rate, u.segments,
                           voice=u.voice, info=u.info)
    a = rules.visual_segments(silent)
    b = rules.visual_segments(silent, tables_only)
    assert np.array_equal(a.starts, b.starts) and np.array_equal(a.ends, b.ends)


@pytest.mark.parametrize("model", ["rules", "cohen-massaro"])
@pytest.mark.parametrize("voice", ["en", "sv"])
@pytest.mark.parametrize("rate", [130, 175, 250])
def test_synchrony_in_running_sentences(tmp_path, model, voice, rate):
    """Over running sentences with the hard contexts: nearly every seen edge within 10 ms,
    the median error a few ms.  (Every edge within 10 ms is not reached yet: edges the
    per-utterance alignment leaves to the tables can miss; docs/speech.md, "Measured
    synchrony".)"""
    errors = []
    for text in RUNNING[voice]:
        segs, rows = _rows(tmp_path, text, model, rate, voice)
        assert len(rows) >= 3, text
        for r in rows:
            errors += [e for e in r.errors if e is not None]
    e = np.abs(errors)
    assert e.size >= 20
    assert np.median(e) <= 0.0045
    assert np.mean(e <= 0.010) >= 0.92
    assert np.mean(np.asarray(errors) <= 0.015) >= 0.94  # audio leading by more is rare


def test_detector_does_not_swallow_neighbours():
    """the closure stays inside its own neighbourhood: it never reaches back past the previous
    segment's event (a pause, a nasal, a fricative), and /mp/, /mb/ join into one closure"""
    for voice, text in (("en", "Please bring me the map of Bombay."),
                        ("en", "Bob bought a lamp, maybe a bumpy umbrella."),
                        ("sv", "Det var en babba och en mamma.")):
        u = tts.synthesize(text, voice=voice)
        segs = u.segments
        marks = align.acoustic_landmarks(u.samples, u.sample_rate, segs)
        assert len(marks) == sum(s.phoneme in ("p", "b", "m") for s in segs)
        for m in marks:
            if m.index > 0:
                assert m.onset >= segs[m.index - 1].start - 1e-9, (text, m)
            assert m.release > m.onset
            if m.index == 0 or segs[m.index - 1].is_pause:
                assert not m.onset_seen  # the silence before runs on: no edge to measure
        groups = align.closure_groups(marks)
        joined = ["".join(x.phoneme for x in g) for g in groups if len(g) > 1]
        if "lamp" in text:
            assert "mp" in joined and "mb" in joined


def _vowel_side_errors(u, tracks, names, track):
    """errors of the closure edges that face a vowel (where the waveform shows the edge)"""
    from olga.speech.phonemes import lookup

    segs = u.segments
    tr = tracks[track]
    out = []
    for r in align.synchrony(u.samples, u.sample_rate, segs, tr.times, tr.values, names):
        for e, k in zip(r.errors, (r.index - 1, r.index + len(r.phonemes)), strict=True):
            if e is not None and 0 <= k < len(segs) and lookup(segs[k].phoneme).kind == "vowel":
                out.append(e)
    return np.asarray(out)


def test_labiodentals_follow_their_frication():
    """/f v/ are aligned with the waveform (the oral-band drop of the constriction, with
    frication noise), not left at the events: next to vowels, where the constriction's edges
    show, the labiodental closure is closer to them than event timing would be, mostly within
    10 ms, and the audio rarely leads by more than 15 ms (docs/speech.md has the figures).  (Next to consonants the frication
    runs on and the edges are not measurable.)"""
    import copy

    from olga.speech import rules
    from olga.speech.cohen_massaro import CohenMassaroModel

    events = copy.deepcopy(rules.config())
    events["alignment"]["phonemes"].pop("labiodental")
    events.pop("acoustic_alignment")  # event timing: neither the tables nor the waveform
    texts = {"en": ("Five fluffy violets survived the fever of February, a cup of coffee.",
                    "Every visitor gave Phil a cup of coffee and a muffin."),
             "sv": ("Fem fina fiskar simmade i viken vid Visby.",)}
    for voice, group in texts.items():
        after, before = [], []
        for text in group:
            for rate in (130, 175, 250):
                u = tts.synthesize(text, voice=voice, rate=rate)
                for model, naive in ((get_model("rules"), rules.RulesModel(events)),
                                     (get_model("cohen-massaro"), CohenMassaroModel(events))):
                    args = (("f", "v"), "labiodental_occlusion")
                    after.append(_vowel_side_errors(u, model.tracks(u), *args))
                    before.append(_vowel_side_errors(u, naive.tracks(u), *args))
        a, b = np.abs(np.concatenate(after)), np.abs(np.concatenate(before))
        assert a.size >= 30, voice
        assert a.mean() < b.mean(), (voice, a.mean(), b.mean())
        assert np.mean(a <= 0.010) >= 0.80, voice
        assert np.mean(np.concatenate(after) <= 0.015) >= 0.90, voice  # audio leading: rare


def test_naive_event_timing_would_be_late(tmp_path):
    """the compensation matters: a /p/ closing at its event would miss its silence by ~40 ms"""
    segs, rows = _rows(tmp_path, TEXT, "rules", 175)
    p_events = [s.start for s in segs if s.phoneme == "p"]
    for r, ev in zip(rows[:2], p_events, strict=True):
        assert r.phonemes == "p" and ev - r.acoustic[0] > 0.030


def test_measured_offsets_match_the_table():
    """re-measuring gives what rules.json holds (within a few ms), for both voices"""
    from olga.speech.rules import _at_rate, config, voice_alignment

    al = config()["alignment"]
    for voice in ("en", "sv"):
        table = voice_alignment(al, voice)
        for row in align.measure(voice, rates=(130, 250)):
            rate = row["rate"]
            got = row["voiceless_stop"]["onset_ms"]
            assert abs(got - _at_rate(table["voiceless_stop"]["onset_ms"], al, rate)) <= 4
            got = row["voiced_stop"]["release_before_next_ms"]
            want = _at_rate(table["voiced_stop"]["release_before_next_ms"], al, rate)
            assert abs(got - want) <= 4
