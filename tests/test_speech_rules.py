"""Visual speech rules and the Cohen-Massaro model: closures, anticipation, tables, maths."""

from __future__ import annotations

import numpy as np
import pytest

from olga.errors import OlgaError
from olga.speech import rules, tts
from olga.speech.models import get_model, model_names

LONG_ENGLISH = """
Good morning, my name is Olga. I am a cartoon robot, and I can tell you almost everything
about microwave ovens. Put the food in the middle of the plate, cover it, and choose a power
level that suits the dish. Metal pans must never go inside, because they make sparks.

When the bell rings, wait a minute before you open the door, since the steam is very hot.
Would you like to hear about defrosting frozen bread, or shall we talk about popcorn? Maybe
baby lambs prefer warm milk; Bob bought a bumpy blue umbrella for his mum in Bombay.

Five fluffy violets survived the fever of February. Phil gave every visitor a vivid leaflet,
a cup of coffee and a muffin. Very often, if a fine view of the valley appears, people stop,
breathe, and photograph it. The happy puppy dropped the pebble by the map, then slept.
"""
MODELS = ["rules", "cohen-massaro"]


@pytest.fixture(scope="module")
def long_utterance():
    return tts.synthesize(" ".join(LONG_ENGLISH.split()))


def _segment_max(track, seg, n=9):
    return float(np.max(track.at(np.linspace(seg.start, seg.end, n))))


@pytest.mark.parametrize("model", MODELS)
def test_every_closure_closes(long_utterance, model):
    u = long_utterance
    tracks = get_model(model).tracks(u)
    bil, lab = tracks["bilabial_occlusion"], tracks["labiodental_occlusion"]
    n_b = n_f = 0
    for seg in u.segments:
        if seg.phoneme in ("p", "b", "m"):
            n_b += 1
            assert _segment_max(bil, seg) >= 95, (seg, model)
        elif seg.phoneme in ("f", "v"):
            n_f += 1
            assert _segment_max(lab, seg) >= 95, (seg, model)
    assert n_b > 40 and n_f > 20


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("rate", [80, 175, 450])
def test_closures_survive_any_rate(model, rate):
    u = tts.synthesize("a papa, a baba, a mama, five vivid muffins", rate=rate)
    tracks = get_model(model).tracks(u)
    for seg in u.segments:
        if seg.phoneme in ("p", "b", "m"):
            assert _segment_max(tracks["bilabial_occlusion"], seg) >= 95
        if seg.phoneme in ("f", "v"):
            assert _segment_max(tracks["labiodental_occlusion"], seg) >= 95


def test_short_segment_still_closes():
    """however short: a 2 ms bilabial between open vowels at 200 Hz tracks"""
    from olga.speech.tts import Segment, Utterance

    segs = (Segment("a", 0.0, 0.2003), Segment("p", 0.2003, 0.2023), Segment("a", 0.2023, 0.4))
    u = Utterance(np.zeros(int(0.4 * 22050), np.int16), 22050, segs)
    for model in MODELS:
        tr = get_model(model).tracks(u)["bilabial_occlusion"]
        assert _segment_max(tr, segs[1]) >= 95
        assert tr.at(0.1) < 20 and tr.at(0.3) < 20


@pytest.mark.parametrize("model", MODELS)
def test_rounding_anticipation(model):
    def rounding_during_s(word):
        u = tts.synthesize(word)
        s = next(seg for seg in u.segments if seg.phoneme == "s")
        tr = get_model(model).tracks(u)
        t = np.linspace(s.start, s.end, 9)
        return float(tr["lip_rounding"].at(t).mean()), float(tr["lip_protrusion"].at(t).mean())

    sue, see = rounding_during_s("sue"), rounding_during_s("see")
    assert sue[0] > 30 and sue[1] > 30
    assert see[0] < 10 and see[1] < 10


def test_undefined_targets_interpolated():
    centres = np.array([0.0, 1.0, 2.0, 4.0])
    targets = np.array([[0.0, np.nan], [np.nan, np.nan], [np.nan, 5.0], [40.0, np.nan]])
    out = rules.fill_undefined(centres, targets, np.array([7.0, 9.0]))
    assert out[:, 0].tolist() == [0.0, 10.0, 20.0, 40.0]
    assert out[:, 1].tolist() == [5.0, 5.0, 5.0, 5.0]
    out = rules.fill_undefined(centres, np.full((4, 1), np.nan), np.array([7.0]))
    assert out[:, 0].tolist() == [7.0] * 4


def test_consonant_takes_vowel_context():
    """mouth width is undefined for /m/: between /i:/ it stays spread, between /u:/ narrow"""
    from olga.speech.tts import Segment, Utterance

    for vowel, lo, hi in (("i:", 80, 100), ("u:", 0, 20)):
        segs = (Segment(vowel, 0.0, 0.2), Segment("m", 0.2, 0.3), Segment(vowel, 0.3, 0.5))
        u = Utterance(np.zeros(int(0.5 * 22050), np.int16), 22050, segs)
        for model in MODELS:
            tr = get_model(model).tracks(u)
            assert lo <= tr["mouth_width"].at(0.25) <= hi, (vowel, model)
            assert tr["bilabial_occlusion"].at(0.25) >= 95


def test_diphthong_two_subtargets():
    u = tts.synthesize("day")
    vs = rules.visual_segments(u)
    idx = [i for i, c in enumerate(vs.classes) if c in ("E", "I")]
    assert [vs.classes[i] for i in idx] == ["E", "I"]
    e, i = idx
    total = vs.ends[i] - vs.starts[e]
    assert (vs.ends[e] - vs.starts[e]) / total == pytest.approx(0.6)
    jaw = rules.RulesModel().tracks(u)["jaw_rotation"]
    assert jaw.at(vs.starts[e] + 0.3 * total) > jaw.at(vs.ends[i] - 0.05 * total)


def test_smoothing_is_zero_phase_and_preserves_level():
    x = np.zeros((400, 2))
    x[200:] = 100.0
    y = rules.smooth(x, np.array([0.01, 0.04]), 200.0)
    assert y.shape == x.shape
    assert np.allclose(y[:50], 0, atol=1e-6) and np.allclose(y[-50:], 100, atol=1e-6)
    # symmetric about the step edge (between samples 199 and 200)
    assert np.allclose(y[200:260, 1] - 50, 50 - y[140:200, 1][::-1], atol=1e-6)
    assert y[205, 0] > y[205, 1]  # shorter time constant = faster


def test_tracks_cover_the_utterance():
    u = tts.synthesize("hello world")
    for model in MODELS:
        for rate in (100.0, 200.0, 500.0):
            tr = get_model(model).tracks(u, rate=rate)
            assert set(tr) == set(rules.PARAMETERS)
            t = tr["jaw_rotation"].times
            assert t[0] == 0.0 and np.allclose(np.diff(t), 1 / rate)
            assert u.duration - 1 / rate < t[-1] <= u.duration + 1e-9
            for name, track in tr.items():
                lo, hi = (0, 20) if name == "jaw_rotation" else (0, 100)
                assert track.values.min() >= lo - 1e-6 and track.values.max() <= hi + 1e-6


def test_swedish_sentence():
    u = tts.synthesize("Hej, jag heter Olga. Hur mår du idag? Sju sjösjuka sjömän.", voice="sv")
    tr = rules.RulesModel().tracks(u)
    du = [s for s in u.segments if s.phoneme == "u-"]
    assert du, [s.phoneme for s in u.segments]
    mid = 0.5 * (du[0].start + du[0].end)
    assert tr["lip_rounding"].at(mid) > 60
    for s in u.segments:
        if s.phoneme in ("m", "p", "b"):
            assert _segment_max(tr["bilabial_occlusion"], s) >= 95


def test_models_registry():
    assert model_names()[:2] == ["rules", "cohen-massaro"]
    with pytest.raises(OlgaError, match="'nope'.*rules, cohen-massaro"):
        get_model("nope")
    with pytest.raises(OlgaError, match="rate"):
        rules.RulesModel().tracks(tts.synthesize("hi"), rate=50)


def test_models_differ_but_agree_roughly(long_utterance):
    a = get_model("rules").tracks(long_utterance)
    b = get_model("cohen-massaro").tracks(long_utterance)
    for name in rules.PARAMETERS:
        diff = np.abs(a[name].values - b[name].values)
        assert diff.max() > 0.5, name  # two models, not one
        scale = 20 if name == "jaw_rotation" else 100
        assert diff.mean() < 0.2 * scale, name


def test_alignment_voiceless_stop_closes_before_event():
    u = tts.synthesize("a papa")
    vs = rules.visual_segments(u)
    src = [i for i, s in enumerate(u.segments) if s.phoneme == "p"]
    al = rules.config()["alignment"]
    table = rules.voice_alignment(al, "en")["voiceless_stop"]
    for i in src:
        k = int(np.flatnonzero(vs.source == i)[0])
        ev = u.segments[i].start
        word_initial = u.segments[i].word != u.segments[i - 1].word
        lead = table["onset_word_initial_ms" if word_initial else "onset_ms"]
        assert vs.starts[k] == pytest.approx(ev + rules._at_rate(lead, al, 175) / 1000, abs=0.002)
        assert vs.ends[k] == pytest.approx(ev, abs=1e-9)
        assert 0.030 < ev - vs.starts[k] < 0.050


def test_alignment_table_by_voice():
    """measured per voice: a voice not listed uses its language, else English"""
    al = rules.config()["alignment"]
    assert set(al["voices"]) >= {"en", "sv"}
    assert rules.voice_alignment(al, "sv") is al["voices"]["sv"]
    assert rules.voice_alignment(al, "en-us") is al["voices"]["en"]
    assert rules.voice_alignment(al, "sv+f3") is al["voices"]["sv"]
    assert rules.voice_alignment(al, "fi") is al["voices"]["en"]
    for table in al["voices"].values():
        for rule in table.values():
            for values in rule.values():  # one value per rate, or one for all
                assert isinstance(values, (int, float)) or len(values) == len(al["rates"])


@pytest.mark.parametrize("model", MODELS)
def test_smoothing_control_keeps_closures_and_reduces_jitter(long_utterance, model):
    """the co-articulation control: more smoothing, fewer short jaw movements; every closure
    still closes, at any setting; occlusions unchanged"""
    from olga.speech import jitter

    u = long_utterance
    m = get_model(model)
    base = m.tracks(u)
    short = {}
    for factor in (0.25, 1.0, 2.0, 4.0):
        tr = m.tracks(u, smoothing=factor)
        short[factor] = jitter.report(tr)["jaw_rotation"].short
        for seg in u.segments:
            if seg.phoneme in ("p", "b", "m"):
                assert _segment_max(tr["bilabial_occlusion"], seg) >= 95, (factor, seg)
            elif seg.phoneme in ("f", "v"):
                assert _segment_max(tr["labiodental_occlusion"], seg) >= 95, (factor, seg)
        if factor != 1.0:
            # (Cohen-Massaro: up to ~1 % from the dominance window's cut-off moving)
            for name in ("bilabial_occlusion", "labiodental_occlusion"):
                assert np.abs(tr[name].values - base[name].values).max() < 1.5
    assert short[4.0] < short[2.0] < short[1.0] <= short[0.25]
    assert np.allclose(m.tracks(u, smoothing=None)["jaw_rotation"].values,
                       base["jaw_rotation"].values)
    with pytest.raises(OlgaError, match="smoothing must be a number from 0.25 to 4"):
        m.tracks(u, smoothing=10)


def test_jitter_measure():
    """reversals: a 10 Hz wobble of 10 units has 20 half-cycles of 50 ms per second; a slow
    one none; swings under delta do not count"""
    from olga.speech import jitter

    t = np.arange(0, 2.0, 0.005)
    fast = jitter.jitter(t, 10 * np.sin(2 * np.pi * 10 * t), delta=2.0)
    assert fast.short == fast.movements and 36 <= fast.movements <= 40
    assert fast.median_s == pytest.approx(0.05, abs=0.006)
    slow = jitter.jitter(t, 10 * np.sin(2 * np.pi * 1 * t), delta=2.0)
    assert slow.short == 0
    tiny = jitter.jitter(t, 10 * np.sin(2 * np.pi * 1 * t) + 0.5 * np.sin(2 * np.pi * 20 * t),
                         delta=2.0)
    assert tiny.short == 0


@pytest.mark.parametrize("model", MODELS)
def test_jitter_of_long_text_is_low(long_utterance, model):
    """over a long text: few short reversals of the jaw and lip shape (peers report 74 % of
    shapes under 100 ms; docs/speech.md "Jitter" has the figures)"""
    from olga.speech import jitter

    rep = jitter.report(get_model(model).tracks(long_utterance))
    assert rep["jaw_rotation"].share < 0.30
    assert rep["mouth_width"].share < 0.10
    assert rep["lip_rounding"].share < 0.30
