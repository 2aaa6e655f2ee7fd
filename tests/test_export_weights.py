"""olga.export.arkit and olga.export.visemes: weights per frame from Olga's parameters and from
the phoneme segments, and their tables (olga/export/tables)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from olga.export import arkit, visemes

FPS = 25.0


def columns(**values):
    """A ``column(name)`` over len(values) frames from keyword arrays."""
    frames = len(next(iter(values.values())))

    def column(name):
        return np.asarray(values.get(name, np.zeros(frames)), float)

    return column, frames


def arkit_of(**values) -> dict[str, np.ndarray]:
    column, frames = columns(**values)
    w = arkit.weights(column, frames)
    return {n: w[:, i] for i, n in enumerate(arkit.table()["names"])}


# ----------------------------------------------------------------------------- ARKit


def test_arkit_table_has_the_52_names():
    names = arkit.table()["names"]
    assert len(names) == len(set(names)) == 52
    assert {"jawOpen", "mouthClose", "mouthFunnel", "mouthPucker", "tongueOut",
            "eyeBlinkLeft", "browInnerUp", "eyeLookOutLeft", "cheekPuff"} <= set(names)


def test_jaw_and_mouth_close_relative_to_it():
    w = arkit_of(jaw_rotation=[0, 12.5, 25, 10, 10], bilabial_occlusion=[0, 0, 0, 100, 50])
    np.testing.assert_allclose(w["jawOpen"], [0, 0.5, 1, 0.4, 0.4])
    # ARKit's mouthClose closes the lips over jawOpen: full closure = the jaw's own weight
    np.testing.assert_allclose(w["mouthClose"], [0, 0, 0, 0.4, 0.2])
    assert np.all(w["mouthClose"] <= w["jawOpen"])


def test_lips_eyes_brows_gaze():
    w = arkit_of(lip_rounding=[100, 0, 0], lip_protrusion=[100, 0, 0], smile=[0, 100, 0],
                 eyelid_closure=[0, 50, 0], eyelid_closure_left=[0, 50, 100],
                 eyebrow_raise=[100, -50, 0], eyebrow_shape=[0, 0, -100],
                 gaze_yaw=[35, -17.5, 0], gaze_pitch=[0, 30, -15])
    assert w["mouthFunnel"][0] > 0.5 and w["mouthPucker"][0] == 1.0
    np.testing.assert_allclose(w["mouthSmileLeft"], [0, 1, 0])
    np.testing.assert_allclose(w["eyeBlinkLeft"], [0, 0.75, 1])  # the two lids combine
    np.testing.assert_allclose(w["eyeBlinkRight"], [0, 0.5, 0])
    np.testing.assert_allclose(w["browOuterUpLeft"], [1, 0, 0])
    np.testing.assert_allclose(w["browDownRight"], [0, 1, 1])
    # positive yaw: the eyes turn to the character's left: the left eye out, the right in
    np.testing.assert_allclose(w["eyeLookOutLeft"], [1, 0, 0])
    np.testing.assert_allclose(w["eyeLookInRight"], [1, 0, 0])
    np.testing.assert_allclose(w["eyeLookInLeft"], [0, 0.5, 0])
    np.testing.assert_allclose(w["eyeLookUpRight"], [0, 1, 0])
    np.testing.assert_allclose(w["eyeLookDownLeft"], [0, 0, 0.5])
    assert all(np.all((x >= 0) & (x <= 1)) for x in w.values())
    assert not w["tongueOut"].any()


def test_a_character_without_a_parameter_gives_zero():
    w = arkit_of(jaw_rotation=[10, 10])
    assert not w["eyeBlinkLeft"].any() and not w["mouthSmileLeft"].any()


def test_bad_tables_are_named(tmp_path, monkeypatch):
    bad = json.loads(arkit.TABLE.read_text())
    bad["weights"]["jawOpenn"] = [{"param": "jaw_rotation", "to": 25}]
    path = tmp_path / "arkit.json"
    path.write_text(json.dumps(bad))
    monkeypatch.setattr(arkit, "TABLE", path)
    arkit.table.cache_clear()
    try:
        with pytest.raises(Exception, match="jawOpenn"):
            arkit.table()
    finally:
        arkit.table.cache_clear()


# ----------------------------------------------------------------------------- visemes


@pytest.fixture(scope="module")
def synth():
    from olga import speech

    def say(text):
        try:
            return speech.synthesize(text)
        except Exception as exc:  # noqa: BLE001 - no TTS here
            pytest.skip(f"no speech synthesis here: {exc}")

    return say


def test_viseme_table_covers_every_class():
    from olga.speech import rules

    t = visemes.table()
    assert t["names"] == ["sil", "PP", "FF", "TH", "DD", "kk", "CH", "SS", "nn", "RR", "aa",
                          "E", "ih", "oh", "ou"]
    assert set(rules.target_table()) <= set(t["classes"])


def test_viseme_curves_sum_to_one_and_close_for_p_b_m_f(synth):
    u = synth("a papa, a mama, a baba, a fafa.")
    times, w = visemes.curves(u)
    names = visemes.table()["names"]
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-9)
    assert w.min() >= 0.0
    from olga.speech import rules

    vs = rules.visual_segments(u)
    checked = 0
    for start, end, cls in zip(vs.starts, vs.ends, vs.classes, strict=True):
        mid = 0.5 * (start + end)
        if cls in ("bilabial", "labiodental") and 0 <= mid <= times[-1]:
            j = names.index("PP" if cls == "bilabial" else "FF")
            assert np.interp(mid, times, w[:, j]) == pytest.approx(1.0), (cls, mid)
            checked += 1
        if cls == "a" and 0 <= mid <= times[-1]:
            row = np.array([np.interp(mid, times, w[:, i]) for i in range(len(names))])
            assert names[int(np.argmax(row))] == "aa"
    assert checked >= 7
    assert w[0, names.index("sil")] > 0.99 and w[-1, names.index("sil")] > 0.99  # rest around
    assert times[0] < 0 < u.duration < times[-1]


def test_rounding_is_anticipated_like_the_rules(synth):
    """In "sue" the lips are already rounded (ou) during /s/; in "see" they are not."""
    from olga.speech import rules

    names = visemes.table()["names"]
    ou = {}
    for word in ("sue", "see"):
        u = synth(word)
        times, w = visemes.curves(u)
        vs = rules.visual_segments(u)
        s = [i for i, c in enumerate(vs.classes) if c == "sibilant"][0]
        ou[word] = np.interp(vs.ends[s] - 0.01, times, w[:, names.index("ou")])
    assert ou["sue"] > 0.2 and ou["sue"] > 3 * ou["see"], ou


def test_frames_of_a_take_put_each_utterance_at_its_start(synth):
    from olga.export.take import SpeechRecord, Take

    u = synth("mama")
    sound = SpeechRecord()
    sound.add_utterance(u, 1.0)
    frames = int((1.0 + u.duration + 0.5) * FPS)
    take = Take(character=type("C", (), {"parameter_names": []})(), fps=FPS,
                values=np.zeros((frames, 0)), sound=sound)
    w = visemes.frame_weights(take)
    names = visemes.table()["names"]
    assert np.all(w[:int(0.9 * FPS), names.index("sil")] == 1.0)
    times, c = visemes.curves(u)
    k = int(np.ceil(1.2 * FPS))
    np.testing.assert_allclose(w[k], [np.interp(k / FPS - 1.0, times, c[:, j])
                                      for j in range(len(names))])
    assert w[:, names.index("PP")].max() == pytest.approx(1.0)


def test_the_coarticulation_control_smooths_the_visemes_but_keeps_the_closures(synth):
    from olga.speech import rules

    u = synth("a papa, a mama.")
    names = visemes.table()["names"]
    vs = rules.visual_segments(u)
    mids = [0.5 * (a + b) for a, b, c in zip(vs.starts, vs.ends, vs.classes, strict=True)
            if c == "bilabial"]
    variation = {}
    for smoothing in (0.25, 4.0):
        times, w = visemes.curves(u, smoothing=smoothing)
        variation[smoothing] = np.abs(np.diff(w[:, names.index("aa")])).sum()
        assert all(np.interp(m, times, w[:, names.index("PP")]) == pytest.approx(1.0)
                   for m in mids)
    assert variation[4.0] < variation[0.25]
    with pytest.raises(Exception, match="smoothing"):
        visemes.curves(u, smoothing=99)
