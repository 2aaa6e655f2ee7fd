"""olga.evaluation: the audio-visual intelligibility test (stimuli, SNR, manifest, run, score)."""

from __future__ import annotations

import csv
import json
import os

import numpy as np
import pytest

from olga.errors import OlgaError
from olga.evaluation import scoring
from olga.evaluation import stimuli as S

SR = 22050


# ---------------------------------------------------------------------------- levels and SNR


def test_active_level_of_a_tone_with_silence():
    """Active level ignores the silence: a tone half the time reads near its own RMS, whereas
    the plain RMS over the whole signal is 3 dB lower."""
    t = np.arange(2 * SR) / SR
    x = 0.5 * np.sin(2 * np.pi * 440 * t)
    x[SR:] = 0.0
    level, activity = S.active_level(x, SR)
    tone = 20 * np.log10(0.5 / np.sqrt(2))
    assert S.rms_db(x) == pytest.approx(tone - 3.01, abs=0.05)
    assert tone - 1.5 < level <= tone  # the hangover counts ~0.2 s of silence as active
    assert 0.5 < activity < 0.65
    full_level, full_activity = S.active_level(x[:SR], SR)
    assert full_level == pytest.approx(tone, abs=0.2) and full_activity > 0.95


def test_active_level_scales_with_the_signal():
    rng = np.random.default_rng(0)
    x = rng.standard_normal(SR) * 0.1
    a, _ = S.active_level(x, SR)
    b, _ = S.active_level(x * 0.5, SR)
    assert b - a == pytest.approx(-6.02, abs=0.05)
    with pytest.raises(OlgaError, match="silence"):
        S.active_level(np.zeros(100), SR)


def test_white_noise_is_seeded_and_exact():
    a = S.white_noise(10000, -29.0, seed=5)
    b = S.white_noise(10000, -29.0, seed=5)
    c = S.white_noise(10000, -29.0, seed=6)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert S.rms_db(a) == pytest.approx(-29.0, abs=1e-9)
    # white: flat spectrum (low and high halves carry the same power within 5 %)
    p = np.abs(np.fft.rfft(a)) ** 2
    lo, hi = p[1:len(p) // 2].mean(), p[len(p) // 2:].mean()
    assert abs(lo / hi - 1) < 0.05


@pytest.mark.parametrize("snr", [3.0, -6.0, 10.0])
def test_degrade_reaches_the_snr(snr):
    rng = np.random.default_rng(1)
    t = np.arange(int(0.4 * SR)) / SR
    speech = 0.3 * np.sin(2 * np.pi * 200 * t) * np.hanning(t.size) + 0.01 * rng.standard_normal(t.size)
    d = S.degrade(speech, SR, snr, seed=3)
    assert d["snr_db"] == pytest.approx(snr, abs=0.01)
    assert d["speech_db"] == pytest.approx(S.SPEECH_LEVEL, abs=0.05) or np.abs(d["mix"]).max() <= 0.99
    assert len(d["mix"]) == len(d["clean"]) == t.size + round(S.LEAD_IN * SR) + round(S.LEAD_OUT * SR)
    assert np.allclose(d["mix"], d["clean"] + d["noise"])
    assert np.abs(d["mix"]).max() <= 0.99


def test_token_text_is_exact_phoneme_input():
    assert S.token_text("p", "a") == "[[A:'pA:]]"
    assert S.token_text("T", "i") == "[[i:'Ti:]]"
    assert S.token_text("S", "u") == "[[u:'Su:]]"
    with pytest.raises(OlgaError, match="consonant"):
        S.token_text("x", "a")
    with pytest.raises(OlgaError, match="vowel"):
        S.token_text("p", "o")


def test_espeak_speaks_the_exact_consonant():
    """eSpeak's phoneme input: 'th' and 'dh' are not letters t+h, the vowels are the asked ones."""
    from olga.evaluation.make import synthesize_token

    for cons, vow in (("T", "i"), ("D", "a"), ("S", "u"), ("r", "a")):
        utt, tracks = synthesize_token(cons, vow)
        phones = [s.phoneme for s in utt.segments if not s.is_pause]
        assert phones == [S.VOWELS[vow], cons, S.VOWELS[vow]]
        assert "bilabial_occlusion" in tracks


# ---------------------------------------------------------------------------- the set


def test_plan_is_complete_and_seeded():
    chars = {"olga": "characters/olga.glb", "human": "characters/human.glb"}
    rows, skipped = S.plan(characters=chars)
    assert not skipped
    assert len(rows) == 17 * 3 * 4
    keys = {(r.consonant, r.vowel, r.condition) for r in rows}
    assert len(keys) == len(rows)
    assert {r.condition for r in rows} == set(S.DEFAULT_CONDITIONS)
    # one noise seed per token, the same in every condition of that token
    seeds = {}
    for r in rows:
        seeds.setdefault((r.consonant, r.vowel), set()).add(r.seed)
    assert all(len(s) == 1 for s in seeds.values())
    assert len({next(iter(s)) for s in seeds.values()}) == 51
    assert all(r.snr is None for r in rows if r.condition == "visual")
    assert all(r.snr == 3.0 for r in rows if r.condition != "visual")
    assert len({r.file.lower() for r in rows}) == len(rows)  # T/t, D/d, S/s apart on any FS
    rows2, skipped2 = S.plan(characters={"olga": "x.glb", "human": None})
    assert skipped2 == ["av_human (no characters/human.glb)"]
    assert {r.condition for r in rows2} == {"audio", "av_olga", "visual"}


def test_presentation_orders_differ_per_subject_and_repeat():
    rows, _ = S.plan(characters={"olga": "o.glb", "human": None})
    a = S.presentation_order(rows, "s01")
    assert sorted(a) == list(range(len(rows)))
    assert a == S.presentation_order(rows, "s01")
    assert a != S.presentation_order(rows, "s02")


@pytest.fixture(scope="module")
def small_set(tmp_path_factory):
    """A small set with videos: p S k in a and u, the conditions that can be made."""
    from olga.evaluation.make import make_set

    out = tmp_path_factory.mktemp("avtest") / "set"
    try:
        doc = make_set(out, consonants=("p", "S", "k"), vowels=("a", "u"), subjects=3, fps=20,
                       width=160, height=120, log=lambda *a: None)
    except (OlgaError, OSError, ImportError) as exc:
        pytest.skip(f"cannot make videos here: {exc}")
    return out, doc


@pytest.mark.slow
def test_make_writes_a_complete_manifest(small_set):
    out, doc = small_set
    rows = doc["stimuli"]
    conds = {r["condition"] for r in rows}
    assert {"audio", "av_olga", "visual"} <= conds
    assert len(rows) == 3 * 2 * len(conds)
    with (out / "manifest.csv").open(newline="") as f:
        table = list(csv.DictReader(f))
    assert len(table) == len(rows)
    for col in ("file", "consonant", "vowel", "condition", "snr", "seed"):
        assert col in table[0]
    for r in table:
        assert (out / r["file"]).is_file()
        if r["condition"] == "visual":
            assert r["snr"] == "" and r["wav"] == ""
        else:
            assert float(r["snr"]) == 3.0 and (out / r["wav"]).is_file()
    assert json.loads((out / "manifest.json").read_text())["settings"]["snr_db"] == 3.0
    orders = sorted(p.name for p in (out / "orders").iterdir())
    assert orders == ["subject_01.csv", "subject_02.csv", "subject_03.csv"]
    with pytest.raises(OlgaError, match="already holds"):
        from olga.evaluation.make import make_set

        make_set(out, consonants=("p",), vowels=("a",), video=False, log=lambda *a: None)


@pytest.mark.slow
def test_produced_audio_has_the_requested_snr(small_set):
    """Measured on the WAV files as written (16-bit): within 0.1 dB of 3 dB, noise white."""
    out, doc = small_set
    audible = [r for r in doc["stimuli"] if r["wav"]]
    assert audible
    for r in {r["wav"]: r for r in audible}.values():
        mix, sr = S.read_wav(out / r["wav"])
        clean, _ = S.read_wav(out / r["clean"])
        snr = S.measured_snr(mix, clean, sr)
        assert snr == pytest.approx(3.0, abs=0.1), r["wav"]
        noise = mix - clean
        assert abs(noise[: int(0.4 * sr)].std() - noise[-int(0.4 * sr):].std()) < 0.1 * noise.std()


@pytest.mark.slow
def test_stimulus_videos(small_set):
    """Each video is H.264 + AAC, as long as its audio; the audio-only picture is black, the
    visual-only audio silent, the AV audio the noisy token (not shifted)."""
    av = pytest.importorskip("av")
    out, doc = small_set
    by = {(r["consonant"], r["vowel"], r["condition"]): r for r in doc["stimuli"]}
    for cond in ("audio", "av_olga", "visual"):
        r = by[("p", "a", cond)]
        with av.open(str(out / r["file"])) as c:
            assert c.streams.video[0].codec_context.name == "h264"
            assert c.streams.audio[0].codec_context.name == "aac"
            frames = [f.to_ndarray(format="rgb24") for f in c.decode(video=0)]
        with av.open(str(out / r["file"])) as c:
            audio = np.concatenate([f.to_ndarray().reshape(-1) for f in c.decode(audio=0)])
        assert len(frames) == int(np.ceil(r["duration"] * 20 - 1e-9))
        if cond == "audio":
            assert max(f.max() for f in frames) < 20
        else:
            assert frames[0].mean() > 60
        if cond == "visual":
            assert np.abs(audio).max() < 1e-3
        else:
            mix, sr = S.read_wav(out / r["wav"])
            n = len(mix)
            assert np.corrcoef(audio[:n], mix)[0, 1] > 0.9


# ---------------------------------------------------------------------------- run


@pytest.mark.slow
def test_study_records_every_answer_atomically_and_resumes(small_set, monkeypatch):
    from olga.evaluation.present import Study

    out, doc = small_set
    st = Study(out, "subject_02")
    assert st.total == len(doc["stimuli"]) and st.done == 0
    trial, first = st.current()
    assert trial == 1
    st.answer(first.consonant, 0.8)
    st.answer("b")
    # a fresh Study (a new process after a crash) sees both answers and goes on
    st2 = Study(out, "subject_02")
    assert st2.done == 2
    with st2.path.open(newline="") as f:
        saved = list(csv.DictReader(f))
    assert [r["response"] for r in saved] == [first.consonant, "b"]
    assert saved[0]["correct"] == "1" and saved[0]["rt_s"] == "0.800"
    # a failing write keeps the file as it was and does not count the answer
    import olga.fileio as fileio

    def fail(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(fileio, "atomic_write", fail)
    with pytest.raises(OSError):
        st2.answer("m")
    assert st2.done == 2
    monkeypatch.undo()
    assert len(Study(out, "subject_02").responses) == 2
    assert not [p for p in os.listdir(out) if p.endswith(".tmp")]
    with pytest.raises(OlgaError, match="expected one of"):
        st2.answer("x")
    with pytest.raises(OlgaError, match="subject id"):
        Study(out, "../evil")


# ---------------------------------------------------------------------------- score


def _write_responses(path, rows):
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["subject", "consonant", "vowel", "condition",
                                          "response"])
        w.writeheader()
        w.writerows(rows)


def test_score_of_a_synthetic_responses_file(tmp_path):
    """Audio: 30 % correct; AV: 47 %; visual: all answers in the right viseme group, 1/3
    correct.  Expected: G = (47 - 30) / 70 = 24.3 %; confusion counts exact."""
    rows = []
    for i in range(100):  # audio: 30 correct, the rest heard as 'k'
        c = "p" if i < 50 else "t"
        rows.append({"subject": "s1", "consonant": c, "vowel": "a", "condition": "audio",
                     "response": c if i % 10 < 3 else "k"})
    for i in range(100):  # AV: 47 correct, misses within the group of p (b) or of t (d)
        c = "p" if i < 50 else "t"
        miss = "b" if c == "p" else "d"
        rows.append({"subject": "s2", "consonant": c, "vowel": "i", "condition": "av_olga",
                     "response": c if i < 47 else miss})
    for c in ("p", "b", "m"):  # visual: each of p b m answered p, b, m once
        for resp in ("p", "b", "m"):
            rows.append({"subject": "s1", "consonant": c, "vowel": "u", "condition": "visual",
                         "response": resp})
    path = tmp_path / "responses_synthetic.csv"
    _write_responses(path, rows)
    result = scoring.score(scoring.read_responses([path]))
    c = result["conditions"]
    assert c["audio"]["n"] == 100 and c["audio"]["percent"] == pytest.approx(30.0)
    assert c["av_olga"]["percent"] == pytest.approx(47.0)
    assert result["gain"]["av_olga"] == pytest.approx(17 / 70)
    assert c["visual"]["percent"] == pytest.approx(100 / 3)
    assert c["visual"]["viseme_percent"] == pytest.approx(100.0)
    assert c["av_olga"]["viseme_percent"] == pytest.approx(100.0)
    # audio misses are 'k': the viseme group of p and t is never k's -> only the hits count
    assert c["audio"]["viseme_percent"] == pytest.approx(30.0)
    m = np.array(c["audio"]["confusion"])
    ip, it, ik = (S.CONSONANTS.index(x) for x in "ptk")
    assert m[ip, ip] == 15 and m[ip, ik] == 35 and m[it, it] == 15 and m[it, ik] == 35
    assert m.sum() == 100
    assert c["audio"]["per_vowel"] == {"a": 30.0}
    assert result["subjects"] == ["s1", "s2"]
    text = scoring.report(result)
    assert "24.3 %" in text and "audio" in text and "confusions, av_olga" in text
    assert json.loads(scoring.to_json(result))["gain"]["av_olga"] == pytest.approx(0.242857, abs=1e-5)


def test_visual_gain_of_the_paper():
    """The paper's numbers: A 30 -> AV 45 / 47 %; natural voice 62 -> 70 / 76 %."""
    assert scoring.visual_gain(45, 30) == pytest.approx(0.214, abs=1e-3)
    assert scoring.visual_gain(47, 30) == pytest.approx(0.243, abs=1e-3)
    assert scoring.visual_gain(76, 62) == pytest.approx(0.368, abs=1e-3)
    assert np.isnan(scoring.visual_gain(100, 100))


def test_viseme_groups_cover_the_17_consonants_once():
    flat = [c for g in scoring.VISEME_GROUPS for c in g]
    assert sorted(flat) == sorted(S.CONSONANTS)


def test_score_rejects_bad_files(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(OlgaError, match="missing columns"):
        scoring.read_responses([bad])
    wrong = tmp_path / "wrong.csv"
    _write_responses(wrong, [{"subject": "s", "consonant": "p", "vowel": "a",
                              "condition": "audio", "response": "q"}])
    with pytest.raises(OlgaError, match="wrong.csv:2"):
        scoring.read_responses([wrong])
    with pytest.raises(OlgaError, match="no such"):
        scoring.read_responses([tmp_path / "none.csv"])


def test_cli_score(tmp_path, capsys):
    from olga.cli import main

    path = tmp_path / "responses_x.csv"
    _write_responses(path, [{"subject": "x", "consonant": "p", "vowel": "a",
                             "condition": "audio", "response": "p"},
                            {"subject": "x", "consonant": "p", "vowel": "a",
                             "condition": "av_olga", "response": "p"}])
    assert main(["avtest", "score", str(path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["conditions"]["audio"]["percent"] == 100.0
    assert doc["gain"]["av_olga"] is None  # A = 100 %: no room for a gain
    assert main(["avtest", "score", str(tmp_path / "nope.csv")]) == 2


@pytest.mark.gui
@pytest.mark.slow
def test_run_window_plays_and_records(tmp_path):
    """The Tk window under Xvfb: each stimulus plays, the buttons come on, a click is saved."""
    if not os.environ.get("DISPLAY"):
        pytest.skip("needs a display (make test runs the tests under Xvfb)")
    from olga.evaluation.make import make_set
    from olga.evaluation.present import Study, run_window

    out = tmp_path / "tiny"
    make_set(out, consonants=("m",), vowels=("a",), subjects=1, fps=20, width=96, height=72,
             log=lambda *a: None)
    study = Study(out, "subject_01")
    seen = []

    def hook(root, buttons):
        def poll():
            if str(buttons["m"]["state"]) == "normal":
                seen.append(study.done)
                buttons["m" if study.done % 2 == 0 else "b"].invoke()
            root.after(40, poll)

        root.after(40, poll)

    assert run_window(study, silent=True, pause=0.05, hook=hook) == 0
    assert study.finished and seen == list(range(study.total))
    with study.path.open(newline="") as f:
        saved = list(csv.DictReader(f))
    assert [r["response"] for r in saved] == ["m" if i % 2 == 0 else "b" for i in range(study.total)]
    assert all(r["consonant"] == "m" for r in saved)
