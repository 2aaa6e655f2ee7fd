"""Recorded speech through the lips: real human recordings (tests/data/speech, LibriVox and
CMU's goforward.raw) aligned with their transcripts by the real PocketSphinx 5, phone
decoding without a transcript, TextGrid in and out, Rhubarb output, and the command line."""

from __future__ import annotations

import json
import wave
from pathlib import Path

import numpy as np
import pytest

from olga import cli
from olga.errors import OlgaError
from olga.speech import measure, rhubarb, textgrid, tts
from olga.speech.backends import phonesets, recorded, sphinx
from olga.speech.models import get_model

pytest.importorskip("pocketsphinx", reason="olga[pocketsphinx] is part of make setup")

DATA = Path(__file__).parent / "data" / "speech"
LIBRIVOX = sorted(DATA.glob("librivox-*.wav"))
GOFORWARD = (DATA / "goforward.raw", "go forward ten meters")


def _takes():
    return [(f, f.with_suffix(".txt").read_text().strip()) for f in LIBRIVOX] + [GOFORWARD]


@pytest.fixture(scope="module")
def aligned():
    return [(f, text, recorded.align(f, text)) for f, text in _takes()]


def _reference_words(path: Path):
    """The word alignment published with the recording (pocketsphinx test data)."""
    doc = json.loads(path.with_suffix(".json").read_text())
    return [tts.Boundary(k, w["b"], w["b"] + w["d"], w["t"].split("(")[0])
            for k, w in enumerate(x for x in doc["w"] if not x["t"].startswith("<"))]


def test_the_recordings_are_there():
    assert len(LIBRIVOX) == 5 and GOFORWARD[0].stat().st_size > 50000
    assert len(sorted(DATA.glob("cards-*.wav"))) == 5
    total = sum(f.stat().st_size for f in DATA.iterdir())
    assert total < 2_000_000
    assert "Licence" in (DATA / "README.md").read_text() or "licence" in (
        DATA / "README.md").read_text()


def test_every_phone_of_the_model_maps():
    """each phone of the acoustic model and each cmudict phone has a row"""
    paths = sphinx.model_paths()
    phones = set()
    for line in paths["dict"].read_text(encoding="utf-8").splitlines()[:20000]:
        phones.update(line.split()[1:])
    assert len(phones) == 39
    for p in phones:
        name = phonesets.arpabet(p)
        from olga.speech import phonemes

        assert phonemes.lookup(name).listed, (p, name)
    assert phonesets.arpabet("SIL") == "_" and phonesets.arpabet("+NSN+") == "_"
    with pytest.raises(OlgaError, match="not in tables/arpabet.tsv"):
        phonesets.arpabet("QX")


def test_alignment_of_real_recordings(aligned):
    """the transcript's words in order; boundaries within 50 ms of the published alignment
    (all but at most one edge per recording); every /p b m f v/ closes"""
    errors, hand = [], []
    for f, text, u in aligned:
        assert [w.text for w in u.words] == sphinx.words_of(text), f
        assert u.info["alignment"] == "sphinx" and u.sample_rate == 16000
        segs = u.segments
        assert segs[0].start == 0.0 and abs(segs[-1].end - u.duration) < 1e-6
        for a, b in zip(segs, segs[1:], strict=False):
            assert abs(a.end - b.start) < 1e-9 and b.end > b.start
        tracks = get_model("rules").tracks(u)
        hit, total = measure.closures(u, tracks)
        assert hit == total > 0, f
        if f.suffix == ".wav":
            e = measure.word_boundary_errors(u.words, _reference_words(f))
            assert sum(x > 0.050 for x in e) <= 1, (f, e)
            errors += e
            # the second reference: word edges checked by hand on the waveform (README)
            from olga.speech.bench_sources import hand_checked_words

            checked = hand_checked_words(f)
            assert checked is not None and [w.text for w in checked] == \
                [w.text for w in u.words], f
            hand += measure.word_boundary_errors(u.words, checked)
    errors, hand = np.array(errors), np.array(hand)
    assert np.median(errors) <= 0.010 and (errors <= 0.050).mean() >= 0.98
    assert hand.size >= 140 and (hand <= 0.050).mean() >= 0.98


ISSUE_TEXT = "Bob bought a lamp. A papa, a baba, a mama."


def _tts_take_aligned(tmp_path, voice: str):
    """A take made by ``olga say`` (its words as the TTS timed them, in a TextGrid of the same
    synthesis), aligned again by ``olga align`` from the WAV alone: (TTS words, aligned words,
    the aligned Utterance)."""
    take, ref = tmp_path / f"{voice[:5]}.wav", tmp_path / f"{voice[:5]}.tts.TextGrid"
    out = tmp_path / f"{voice[:5]}.aligned.TextGrid"
    assert cli.main(["say", ISSUE_TEXT, "--voice", voice, "-o", str(take), "-o", str(ref)]) == 0
    assert cli.main(["align", str(take), ISSUE_TEXT, "-o", str(out)]) == 0
    return textgrid.read(ref).words, textgrid.read(out).words, recorded.align(take, ISSUE_TEXT)


def test_alignment_of_an_espeak_take(tmp_path, capsys):
    """eSpeak NG's take of the issue's sentence was not aligned at all ("PocketSphinx found no
    alignment"): its pauses and stop closures are digital zeros.  Now it aligns: every word in
    order, most of its 10 words within 50 ms of eSpeak's own word times at both edges (measured:
    10 of 10 in 5 of 6 syntheses in a row, 8 of 10 in the other: eSpeak says the text a little
    differently each time, and then "baba, a mama" can lose its "a" to the pause's other
    side; docs/speech.md), and every /p b m/ closes"""
    tts_words, words, u = _tts_take_aligned(tmp_path, "en")
    assert "aligned in" in capsys.readouterr().out
    assert [w.text for w in words] == sphinx.words_of(ISSUE_TEXT)
    assert [w.text.lower() for w in tts_words] == [w.text for w in words]
    good = [max(abs(a.start - b.start), abs(a.end - b.end)) <= 0.050
            for a, b in zip(words, tts_words, strict=True)]
    assert sum(good) >= 7, list(zip(words, tts_words, strict=True))
    # the pauses after "lamp." and "papa," are pauses, not parts of the words around them
    pauses = [s for s in u.segments if s.is_pause and 0.1 < s.start < u.duration - 0.1]
    assert len(pauses) >= 2 and all(p.end - p.start >= 0.08 for p in pauses)
    hit, total = measure.closures(u, get_model("rules").tracks(u))
    assert hit == total >= 11


def test_alignment_of_a_piper_take(tmp_path):
    pytest.importorskip("piper", reason="olga[piper] is part of make setup")
    tts_words, words, u = _tts_take_aligned(tmp_path, "piper:en_US-joe-medium")
    assert [w.text for w in words] == sphinx.words_of(ISSUE_TEXT)
    assert len(tts_words) == len(words)
    good = [max(abs(a.start - b.start), abs(a.end - b.end)) <= 0.050
            for a, b in zip(words, tts_words, strict=True)]
    assert sum(good) >= 8, list(zip(words, tts_words, strict=True))
    hit, total = measure.closures(u, get_model("rules").tracks(u))
    assert hit == total >= 11


def _burst(u, word) -> float:
    """The burst of a TTS word's first stop after a pause: where eSpeak's digital silence
    before it ends (s)."""
    from olga.speech import align

    t, db = align.energy_db(u.samples, u.sample_rate, 0.005)
    seg = next(s for s in u.segments if s.word == word.index and not s.is_pause)
    lo, hi = np.searchsorted(t, seg.start - 0.030), np.searchsorted(t, seg.end + 0.030)
    return float(t[lo + np.flatnonzero(db[lo:hi] > -60.0)[0]])


def test_a_word_initial_stop_after_a_pause_starts_a_closure_before_its_burst(tmp_path):
    """"calm: bubbles" and "up, Pam": the stop's closure after a pause is as silent as the
    pause, and PocketSphinx gave the word (and the lips' closure) most of the pause: starts
    130-230 ms before eSpeak's own word times, the lips closed 200-540 ms before the burst.
    Now the stop starts the recording's own typical closure before its burst (found on the
    waveform) and the rest is a pause: the word starts within 50 ms of eSpeak's, the lips close
    at most 100 ms before the burst (as eSpeak's own tracks do), and every closure closes."""
    from olga.speech import align

    texts = ("Imagine a moment of calm: bubbles pop.", "Keep the map up, Pam.")
    rules = get_model("rules")
    for text, word in zip(texts, ("bubbles", "pam"), strict=True):
        take, out = tmp_path / f"{word}.wav", tmp_path / f"{word}.TextGrid"
        ref = tmp_path / f"{word}.tts.TextGrid"  # eSpeak's own word times of the take
        assert cli.main(["say", text, "-o", str(take), "-o", str(ref)]) == 0
        assert cli.main(["align", str(take), text, "-o", str(out)]) == 0
        said = recorded.align(take, text)
        w = next(x for x in textgrid.read(out).words if x.text == word)
        r = next(x for x in textgrid.read(ref).words if x.text.lower() == word)
        assert abs(w.start - r.start) <= 0.050, (word, w, r)
        i = next(k for k, s in enumerate(said.segments) if s.word == w.index)
        assert said.segments[i - 1].is_pause and said.segments[i - 1].duration >= 0.1
        burst = _burst(said, next(x for x in said.words if x.text == word))
        assert 0.02 <= burst - said.segments[i].start <= 0.08, (word, burst)
        track = rules.tracks(said)["bilabial_occlusion"]
        on, off = align.visual_closures(track.times, track.values)
        k = next(j for j in range(len(on)) if on[j] <= burst - 0.003 <= off[j])
        assert burst - on[k] <= 0.100, (word, burst, on[k])
        hit, total = measure.closures(said, rules.tracks(said))
        assert hit == total


def test_a_transcript_in_the_wrong_order_is_refused(tmp_path, capsys):
    """A transcript that is not what is said, in an order PocketSphinx can still force through
    the recording ("meters ten forward go" for "go forward ten meters"), was aligned; now each
    word's fit (its acoustic score against a free phone loop's on the same frames) gives it
    away: a clear error naming the file and the words, on the command line too (no
    traceback); ``check=False`` aligns it anyway.  The correct transcripts of every test
    recording fit (tools/align_check_dev.py: none of 189 correct ones refused)."""
    f, text = GOFORWARD
    wrong = "meters ten forward go"
    with pytest.raises(OlgaError) as err:
        recorded.align(f, wrong)
    msg = str(err.value)
    assert msg.startswith(f"{f}: the transcript does not fit the recording")
    assert "'go' at" in msg and "in this order?" in msg
    u = recorded.align(f, wrong, check=False)
    assert [w.text for w in u.words] == wrong.split()
    assert min(u.info["word_fit"]) < recorded.WORD_MISFIT or \
        np.mean(u.info["word_fit"]) < recorded.MEAN_MISFIT
    capsys.readouterr()
    assert cli.main(["align", str(f), wrong, "-o", str(tmp_path / "w.json")]) == 2
    err_text = capsys.readouterr().err
    assert "does not fit the recording" in err_text and "Traceback" not in err_text
    assert "--no-fit-check" in err_text
    assert not (tmp_path / "w.json").exists()
    for f, text in _takes():
        fit = recorded.align(f, text).info["word_fit"]
        assert len(fit) == len(sphinx.words_of(text))
        assert min(fit) > recorded.WORD_MISFIT and np.mean(fit) > recorded.MEAN_MISFIT, f


def test_a_refused_transcript_can_be_aligned_anyway(tmp_path, capsys):
    """A user who knows the transcript is right (the fit check refused it) aligns it anyway:
    ``olga align --no-fit-check``, ``olga say --audio ... --no-fit-check``, a batch job's
    ``"fit_check": false`` and ``olga::say -nofitcheck``; the words are the transcript's, in its
    order.  The switch without a transcript to check is a clear error."""
    import json

    from tclhelp import headless_interp

    from olga import cli, paths
    from olga.anim.clock import ManualClock
    from olga.batch import jobs
    from olga.session import Session
    from olga.speech.speaker import last_spoken

    f, _ = GOFORWARD
    wrong = "meters ten forward go"
    capsys.readouterr()
    assert cli.main(["align", str(f), wrong, "--no-fit-check"]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert [line.split()[2] for line in printed[:-1]] == wrong.split()
    out = tmp_path / "w.json"
    assert cli.main(["align", str(f), wrong, "-o", str(out), "--no-fit-check"]) == 0
    aligned = [p["phoneme"] for p in json.loads(out.read_text())["phonemes"]]
    assert aligned[1] == "m"  # "meters" first, as the transcript says
    said = tmp_path / "s.json"
    assert cli.main(["say", "--audio", str(f), "--text", wrong, "-o", str(said)]) == 2
    assert "does not fit the recording" in capsys.readouterr().err and not said.exists()
    assert cli.main(["say", "--audio", str(f), "--text", wrong, "--no-fit-check",
                     "-o", str(said)]) == 0
    assert json.loads(said.read_text())["phonemes"] == json.loads(out.read_text())["phonemes"]
    capsys.readouterr()
    for argv in (["say", "hello", "--no-fit-check", "-o", str(tmp_path / "h.json")],
                 ["say", "--audio", str(f), "--no-fit-check", "-o", str(tmp_path / "a.json")]):
        assert cli.main(argv) == 2, argv
        err = capsys.readouterr().err
        assert "--no-fit-check is for a recording's transcript" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json", "w.json"]

    listed = tmp_path / "jobs.jsonl"
    listed.write_text(json.dumps({"audio": str(f), "text": wrong, "fit_check": False,
                                  "outputs": [str(tmp_path / "b.json")]}) + "\n"
                      + json.dumps({"audio": str(f), "text": wrong, "fit_check": "no",
                                    "outputs": [str(tmp_path / "c.json")]}) + "\n",
                      encoding="utf-8")
    with pytest.raises(OlgaError, match=r"jobs.jsonl:2: fit_check"):
        jobs.read(listed)
    listed.write_text(listed.read_text(encoding="utf-8").splitlines()[0] + "\n", encoding="utf-8")
    (job,) = jobs.read(listed)
    assert "--no-fit-check" in job.argv

    s = Session(clock=ManualClock(fps=50))
    s.load(paths.default_character())
    tcl = headless_interp(s.character, soundtrack=True)
    with pytest.raises(Exception, match="does not fit the recording"):
        tcl.eval(f'olga::say -audio "{f}" -text "{wrong}"')
    tcl.eval(f'olga::say -audio "{f}" -text "{wrong}" -nofitcheck')
    assert [w.text for w in last_spoken(tcl.session).utterance().words] == wrong.split()
    with pytest.raises(Exception, match="-nofitcheck is for a recording's transcript"):
        tcl.eval("olga::say hello -nofitcheck")


def test_what_pocketsphinx_hears():
    """digital silence gets a noise floor 45 dB under the loud frames (seeded: the same copy
    each time); a microphone's recording is heard as it is"""
    u = tts.synthesize(ISSUE_TEXT)
    x = recorded.resample(u.samples, u.sample_rate, sphinx.SAMPLE_RATE)
    assert (x == 0).mean() > 0.1
    y = sphinx.noise_floor(x)
    assert np.array_equal(y, sphinx.noise_floor(x)) and not (y == 0).mean() > 0.01
    quiet = (x == 0)
    loud = np.percentile(np.sqrt((x[: x.size // 160 * 160].reshape(-1, 160).astype(float) ** 2)
                                 .mean(axis=1)), 98)
    level = 20 * np.log10(np.sqrt((y[quiet].astype(float) ** 2).mean()) / loud)
    assert abs(level - sphinx.FLOOR_DB) < 1.0
    for f in LIBRIVOX:
        r, _ = recorded.read(f)
        assert sphinx.noise_floor(r) is r


def test_a_transcript_that_is_not_said_is_a_clear_error(tmp_path):
    f, _ = GOFORWARD
    with pytest.raises(OlgaError) as err:
        recorded.align(f, "the quick brown fox jumps over the lazy dog")
    msg = str(err.value)
    assert "goforward.raw" in msg and "'the quick brown fox ...'" in msg
    assert "is the transcript what is said" in msg


def test_an_ssml_transcript_is_aligned_by_its_words(tmp_path, capsys):
    """``olga say --audio take --ssml --text "<speak>..."``: the transcript's words, not its
    markup (the tags were aligned as the words 'speak ... speak')"""
    f, _ = GOFORWARD
    out = tmp_path / "t.TextGrid"
    text = "<speak>go <sub alias='forward'>fwd</sub> <break time='200ms'/> ten meters</speak>"
    assert cli.main(["say", "--audio", str(f), "--ssml", "--text", text, "-o", str(out)]) == 0
    assert [w.text for w in textgrid.read(out).words] == ["go", "forward", "ten", "meters"]
    assert cli.main(["say", "--audio", str(f), "--ssml", "--text", "<speak>go <break",
                     "-o", str(tmp_path / "u.json")]) == 2
    assert "not well-formed XML" in capsys.readouterr().err


def test_any_rate_and_channels(tmp_path):
    """a 44.1 kHz stereo copy aligns to the same words (resampled for PocketSphinx; the
    Utterance keeps the file's rate)"""
    from scipy.signal import resample_poly

    f, text = LIBRIVOX[1], LIBRIVOX[1].with_suffix(".txt").read_text()
    x, sr = recorded.read(f)
    y = resample_poly(x.astype(np.float64), 441, 160)
    stereo = np.stack([y, 0.5 * y], axis=1).clip(-32768, 32767).astype("<i2")
    out = tmp_path / "stereo44.wav"
    with wave.open(str(out), "wb") as w:
        w.setnchannels(2)
        w.setsampwidth(2)
        w.setframerate(44100)
        w.writeframes(stereo.tobytes())
    a = recorded.align(f, text)
    b = recorded.align(out, text)
    assert b.sample_rate == 44100 and abs(b.duration - a.duration) < 0.01
    for wa, wb in zip(a.words, b.words, strict=True):
        assert abs(wa.start - wb.start) <= 0.021 and abs(wa.end - wb.end) <= 0.021
    # and a format only PyAV reads: FLAC
    import av

    flac = tmp_path / "take.flac"
    with av.open(str(flac), "w") as c:
        s = c.add_stream("flac", rate=16000, layout="mono")
        frame = av.AudioFrame.from_ndarray(x[None, :], format="s16", layout="mono")
        frame.rate = 16000
        for p in s.encode(frame):
            c.mux(p)
        for p in s.encode(None):
            c.mux(p)
    y, sr = recorded.read(flac)
    assert sr == 16000 and np.array_equal(y[:x.size], x[:y.size])


def test_words_cmudict_does_not_know(tmp_path):
    """a word not in cmudict is pronounced by eSpeak NG's rules"""
    f, text = GOFORWARD
    u = recorded.align(f, "go forward ten meeters")
    assert [w.text for w in u.words] == ["go", "forward", "ten", "meeters"]
    assert [s.phoneme for s in u.segments if s.word == 3][:2] == ["m", "i:"]


def test_bad_input_is_refused(tmp_path):
    f, text = GOFORWARD
    with pytest.raises(OlgaError, match="no such audio file"):
        recorded.align(tmp_path / "none.wav", text)
    with pytest.raises(OlgaError, match="has no words"):
        recorded.align(f, " ,.; ")
    bad = tmp_path / "bad.wav"
    bad.write_bytes(b"RIFF\x00\x00garbage")
    with pytest.raises(OlgaError, match="bad.wav"):
        recorded.read(bad)
    with pytest.raises(OlgaError, match="NaN"):
        recorded.align((np.array([0.0, np.nan] * 8000), 16000), text)
    with pytest.raises(OlgaError, match="too short"):
        recorded.recognize((np.zeros(100, np.int16), 16000))
    odd = tmp_path / "odd.raw"
    odd.write_bytes(b"\x00\x01\x02")
    with pytest.raises(OlgaError, match="16-bit"):
        recorded.read(odd)


def test_phone_decoding_of_speech_whose_phones_are_known(aligned):
    """audio alone, against references whose phones are known (an aligned recording, Piper
    speech): most frames show the reference's mouth shape and most /p b m/ closures are
    reached within 40 ms.  (Floors, not the issue's goal of 85 % closures: PocketSphinx's phone
    decoder hears many /p/ closures as silence; docs/speech.md has the figures.)"""
    refs = [aligned[1][2], tts.synthesize("a papa, a baba, a mama. Maybe the baby bought a "
                                          "lamp and a map.", voice="piper")]
    hit = total = 0
    for ref in refs:
        dec = recorded.recognize((ref.samples, ref.sample_rate))
        assert dec.info["backend"] == "sphinx-phones" and not dec.words
        assert measure.class_agreement(ref, dec) >= 0.6
        h, t = measure.closure_hits(ref, get_model("rules").tracks(dec))
        hit, total = hit + h, total + t
    assert total >= 17 and hit / total >= 0.6, (hit, total)


def closure_counts(refs, second_pass: bool) -> tuple[int, int, float]:
    """audio alone on each reference's waveform: ``(closures reached, closures, share of frames
    closed where the reference has no /p b m/)`` summed over ``refs``"""
    rules = get_model("rules")
    hit = total = false = frames = 0
    for ref in refs:
        tracks = rules.tracks(recorded.recognize((ref.samples, ref.sample_rate),
                                                 second_pass=second_pass))
        h, t = measure.closure_hits(ref, tracks)
        f, n = measure.false_closures(ref, tracks)
        hit, total, false, frames = hit + h, total + t, false + f, frames + n
    return hit, total, false / frames


def test_second_pass_reaches_closures_the_phone_decoder_missed(aligned):
    """eSpeak, Piper and a human recording: the second pass (the spectral classifier of
    lip closures) reaches more /p b m/ than the first pass alone, at a small cost in frames
    closed where the reference is open"""
    text = "A papa, a baba, a mama. Maybe the baby bought a lamp and a map."
    refs = [tts.synthesize(text, voice="en-us"), tts.synthesize(text, voice="piper"),
            aligned[1][2]]
    counts = {second: closure_counts(refs, second) for second in (False, True)}
    # (eSpeak and Piper do not say a text quite the same twice in a process: floors)
    assert counts[True][0] >= counts[False][0] + 2, counts
    assert counts[True][0] / counts[True][1] >= 0.6, counts
    assert counts[True][2] <= 0.04, counts


def test_the_spectral_classifier_hears_labial_closures_in_held_out_speech():
    """the labial-vs-not frame classifier (trained on other texts) on eSpeak NG and Piper
    speech of a held-out sentence: most /p b m/ closures get a closure interval, and few
    closure intervals fall where the sentence has no /p b m/"""
    from olga.speech.backends import labial_model
    from olga.speech.bench_sources import HELDOUT_TEXTS

    found = labials = stray = runs = 0
    for voice in ("en-us", "piper"):
        ref = tts.synthesize(HELDOUT_TEXTS[1], voice=voice)
        x16 = recorded.resample(ref.samples, ref.sample_rate, 16000)
        got = labial_model.closures(x16)
        marks = [s for s in ref.segments if s.phoneme in ("p", "b", "m")]
        found += sum(any(a < s.end + 0.04 and b > s.start - 0.04 for a, b, _ in got)
                     for s in marks)
        labials += len(marks)
        stray += sum(not any(a < s.end + 0.04 and b > s.start - 0.04 for s in marks)
                     for a, b, _ in got)
        runs += len(got)
    assert labials >= 20 and found / labials >= 0.55, (found, labials, stray, runs)
    assert stray <= 0.3 * runs, (stray, runs)


def test_the_second_pass_on_held_out_speech():
    """audio alone on sentences and a speaker nothing was tuned or trained on (eSpeak NG and
    Piper saying bench_sources.HELDOUT_TEXTS, CMU's cards recordings): the second pass reaches
    more /p b m/ closures than the phone decoder alone, and closes the lips where the reference
    has no /p b m/ on at most 6 % of frames (4.3 % seen in a run when pauses were allowed)"""
    from olga.speech.bench_sources import HELDOUT_TEXTS

    refs = [tts.synthesize(HELDOUT_TEXTS[k], voice=v) for k in (0, 3) for v in ("en-us",
                                                                                "piper")]
    refs.append(recorded.align(DATA / "cards-005.wav", (DATA / "cards-005.txt").read_text()))
    counts = {second: closure_counts(refs, second) for second in (False, True)}
    assert counts[True][1] >= 35, counts
    assert counts[True][0] >= counts[False][0] + 4, counts
    assert counts[True][0] / counts[True][1] >= 0.65, counts
    assert counts[True][2] <= 0.06, counts


def test_a_closure_goes_only_where_the_decoder_heard_a_closure_like_sound():
    """the decoder's manner wins: with a model that hears a closure everywhere, a /d/ becomes
    /b/, an /n/ becomes /m/, a silence or an /uw/ (a murmur's spectrum) gets a /b/, and
    another vowel, an /l/ or a decoded /m/ stay"""
    from dataclasses import replace

    from olga.speech.backends import labial_model

    m = labial_model.model()
    always = replace(m, w2=np.zeros_like(m.w2), b2=10.0)
    x = np.zeros(1600, np.int16)  # 0.1 s: 8 frames, one closure of 80 ms
    [(a, b, p)] = labial_model.closures(x, always)
    assert a == pytest.approx(0.0075) and b == pytest.approx(0.0875) and p > 0.99
    for heard, now in (("D", "B"), ("N", "M"), ("SIL", "B"), ("UW", "B"), ("AH", "AH"),
                       ("L", "L"), ("IY", "IY"), ("M", "M")):
        got = labial_model.add_closures(x, [(heard, 0.0, 0.1)], always)
        assert now in [g[0] for g in got], (heard, got)
        if now != heard:  # cut back around the closure
            assert got == [(heard, 0.0, a), (now, a, b), (heard, b, 0.1)], got
    never = replace(m, w2=np.zeros_like(m.w2), b2=-10.0)
    assert labial_model.add_closures(x, [("D", 0.0, 0.1)], never) == [("D", 0.0, 0.1)]


def test_a_decoded_labial_is_stretched_over_the_whole_closure():
    """a decoded /m/ that covers only part of a closure the classifier hears (the decoder gave
    the rest to a vowel or a silence) is stretched over all of it; of two decoded labials in one
    closure (/m b/) the first reaches back to its start, the last on to its end"""
    from dataclasses import replace

    from olga.speech.backends import labial_model

    m = labial_model.model()
    always = replace(m, w2=np.zeros_like(m.w2), b2=10.0)
    x = np.zeros(1600, np.int16)
    [(a, b, _)] = labial_model.closures(x, always)
    got = labial_model.add_closures(x, [("AH", 0.0, 0.02), ("M", 0.02, 0.05),
                                        ("SIL", 0.05, 0.1)], always)
    assert got == [("AH", 0.0, a), ("M", a, b), ("SIL", b, 0.1)], got
    got = labial_model.add_closures(x, [("AH", 0.0, 0.03), ("M", 0.03, 0.04), ("B", 0.04, 0.06),
                                        ("ER", 0.06, 0.1)], always)
    assert got == [("AH", 0.0, a), ("M", a, 0.04), ("B", 0.04, b), ("ER", b, 0.1)], got
    # a labial the decoder heard over more than the closure keeps its own edges
    got = labial_model.add_closures(x, [("M", 0.0, 0.1)], always)
    assert got == [("M", 0.0, 0.1)], got


def _burst_gap_burst(gap_s: float, seed: int = 1) -> np.ndarray:
    """0.1 s of loud noise, ``gap_s`` of digital silence, 0.15 s of noise (16 kHz int16)"""
    rng = np.random.default_rng(seed)
    loud = [rng.normal(0.0, 3000.0, n).astype(np.int16) for n in (1600, 2400)]
    return np.concatenate([loud[0], np.zeros(round(gap_s * 16000), np.int16), loud[1]])


def test_a_stop_gap_is_a_closure_whatever_the_decoder_heard_unless_it_heard_its_place():
    """a near-silent gap before a burst, where the classifier hears a closure, gets a /b/ even
    where the decoder heard a fricative over it (the /p/ of "space" heard as /th/); a decoded
    /t d k g/ there keeps its place; a silence with no sound after it is no stop; of a pause
    only its last 100 ms can be the closure"""
    from dataclasses import replace

    from olga.speech.backends import labial_model

    m = labial_model.model()
    always = replace(m, w2=np.zeros_like(m.w2), b2=10.0)
    never = replace(m, w2=np.zeros_like(m.w2), b2=-10.0)
    x = _burst_gap_burst(0.05)
    assert labial_model.closures(x, always) == []  # one run over all 0.3 s: too long
    got = labial_model.add_closures(x, [("S", 0.0, 0.3)], always)
    [(name, a, b)] = [g for g in got if g[0] in labial_model.LABIAL]
    assert name == "B" and 0.09 <= a <= 0.11 and 0.14 <= b <= 0.16, got
    assert got[0] == ("S", 0.0, a) and got[-1] == ("S", b, 0.3)
    for placed in ("T", "K"):
        assert labial_model.add_closures(x, [(placed, 0.0, 0.3)], always) == [(placed, 0.0,
                                                                                0.3)]
    assert labial_model.add_closures(x, [("S", 0.0, 0.3)], never) == [("S", 0.0, 0.3)]
    tail = np.concatenate([x[:1600], np.zeros(4000, np.int16)])  # silence to the end
    prob = labial_model.probability(tail, always)
    assert labial_model.stop_gaps(tail, prob, [], always) == []
    pause = _burst_gap_burst(0.4)
    prob = labial_model.probability(pause, always)
    [(a, b)] = labial_model.stop_gaps(pause, prob, [], always)
    assert 0.39 <= a <= 0.41 and 0.49 <= b <= 0.51, (a, b)


def test_a_decoded_labial_the_classifier_hears_nothing_in_is_not_one():
    """the decoder's /b m p/ where the classifier's probability stays near 0 (eSpeak's /v/ and
    /dh/ heard as /b m/) become /d n t/; where it hears a closure they stay"""
    from dataclasses import replace

    from olga.speech.backends import labial_model

    m = labial_model.model()
    never = replace(m, w2=np.zeros_like(m.w2), b2=-10.0)
    always = replace(m, w2=np.zeros_like(m.w2), b2=10.0)
    x = np.zeros(1600, np.int16)
    heard = [("AH", 0.0, 0.02), ("B", 0.02, 0.04), ("M", 0.04, 0.06), ("P", 0.06, 0.08),
             ("IY", 0.08, 0.1)]
    got = labial_model.add_closures(x, heard, never)
    assert [g[0] for g in got] == ["AH", "D", "N", "T", "IY"], got
    prob = labial_model.probability(x, always)
    assert labial_model.veto(prob, heard) == heard


def test_lips_closed_through_a_pause_are_closed_in_error():
    """the cost measure counts frames where the lips are shut and the reference has no /p b m/
    within 40 ms, pauses too (the face the reference's phones drive is open there); the
    lenient measure before 24 Dec (pauses_allowed) did not count them"""
    from dataclasses import replace

    # "Ah. Ah." by hand (a synthesis here would change what eSpeak NG says in the tests after
    # this one: its output varies with what the process said before)
    rng = np.random.default_rng(2)
    samples = (rng.normal(0.0, 2000.0, 18522) * np.repeat([1, 0, 1], [5953, 6615, 5954])
               ).astype(np.int16)  # 0.84 s at 22 050 Hz: sound, 0.3 s of silence, sound
    ref = tts.Utterance(samples, 22050, (tts.Segment("A:", 0.0, 0.27, 2, 0),
                                         tts.Segment("_:", 0.27, 0.57),
                                         tts.Segment("A:", 0.57, 0.84, 2, 1)))
    [pause] = [s for s in ref.segments if s.is_pause]
    shut = tuple(replace(s, phoneme="m", raw="m") if s is pause else s for s in ref.segments)
    tracks = get_model("rules").tracks(replace(ref, segments=shut))
    strict, frames = measure.false_closures(ref, tracks)
    lenient, _ = measure.false_closures(ref, tracks, pauses_allowed=True)
    assert lenient == 0 and strict >= round(pause.duration * 100) - 10, (strict, lenient)
    assert frames == int(ref.duration * 100) + 1
    own, _ = measure.false_closures(ref, get_model("rules").tracks(ref))
    assert own == 0


def test_a_broken_labial_model_table_is_a_clear_error(tmp_path, monkeypatch):
    from olga.speech.backends import labial_model

    bad = tmp_path / "labial_model.json"
    bad.write_text('{"mean": [0.0], "scale": [1.0], "w1": [[1.0]], "b1": [0.0], "w2": [1.0], '
                   '"b2": 0, "threshold": 0.9, "shortest_s": 0.02, "longest_s": 0.25}')
    monkeypatch.setattr(labial_model, "TABLE", bad)
    labial_model.model.cache_clear()
    try:
        with pytest.raises(OlgaError, match=r"labial_model.json.*shapes \(1,\), \(1, 1\), "
                                            r"\(1,\); expected \(112,\)"):
            labial_model.model()
        bad.write_text("{")
        labial_model.model.cache_clear()
        with pytest.raises(OlgaError, match="cannot be read.*train_labial.py"):
            labial_model.model()
    finally:
        labial_model.model.cache_clear()
    monkeypatch.undo()
    assert labial_model.model().w1.shape == (112, 16)


def test_textgrid_round_trip_is_exact(aligned, tmp_path):
    _, _, u = aligned[0]
    path = textgrid.write(u, tmp_path / "take.TextGrid")
    grid = textgrid.read(path)
    assert [(s.phoneme, s.start, s.end, s.word) for s in grid.segments] == \
        [(s.phoneme, s.start, s.end, s.word) for s in u.segments]
    assert grid.words == u.words
    back = recorded.from_textgrid(LIBRIVOX[0], path)
    assert back.segments == tuple(tts.Segment(s.phoneme, s.start, s.end, 0, s.word, s.raw)
                                  for s in grid.segments)
    # written again from what was read: the same bytes
    again = textgrid.write(back, tmp_path / "again.TextGrid")
    assert again.read_bytes() == path.read_bytes()


def test_textgrid_of_overlapping_espeak_words(tmp_path):
    """eSpeak NG's word events for "I am a ..." overlap (the end of "I" comes after the next
    word's start); a tier may not hold overlapping intervals, so the word ends where the next
    starts: ``olga say ... -o x.TextGrid`` once stopped with an internal error here."""
    from olga import speech

    u = speech.synthesize("I am a different face.")
    # what eSpeak gives
    assert any(a.end > b.start for a, b in zip(u.words, u.words[1:], strict=False))
    assert cli.main(["say", "I am a different face.", "-o", str(tmp_path / "x.TextGrid")]) == 0
    grid = textgrid.read(tmp_path / "x.TextGrid")
    assert [w.text for w in grid.words] == [w.text for w in u.words]
    assert all(a.end <= b.start for a, b in zip(grid.words, grid.words[1:], strict=False))
    assert all(a.start < b.start for a, b in zip(grid.words, grid.words[1:], strict=False))
    assert grid.words[-1].end <= grid.end


def test_textgrid_from_other_tools(tmp_path):
    """ARPAbet with stress digits and MFA's silence labels; IPA; bad labels name the place"""
    from praatio import textgrid as ptg

    f, _ = GOFORWARD
    x, sr = recorded.read(f)
    tg = ptg.Textgrid(0.0, x.size / sr)
    tg.addTier(ptg.IntervalTier("words", [(0.5, 0.9, "go")], 0.0, x.size / sr))
    tg.addTier(ptg.IntervalTier("phones", [(0.3, 0.5, "sil"), (0.5, 0.6, "G"),
                                           (0.6, 0.9, "OW1"), (0.9, 1.0, "sp"),
                                           (1.0, 1.2, "ʃ")], 0.0, x.size / sr))
    path = tmp_path / "mfa.TextGrid"
    tg.save(str(path), format="short_textgrid", includeBlankSpaces=True)
    u = recorded.from_textgrid(f, path)
    names = [s.phoneme for s in u.segments]
    assert names == ["_", "g", "oU", "_", "S", "_"]
    assert [s.word for s in u.segments] == [-1, 0, 0, -1, -1, -1]
    assert u.words[0].text == "go"
    tg.getTier("phones").insertEntry((1.2, 1.3, "Q!"))
    tg.save(str(path), format="short_textgrid", includeBlankSpaces=True)
    with pytest.raises(OlgaError, match=r"tier 'phones', interval \d+ at 1.200 s: phone label "
                                        r"'Q!'"):
        textgrid.read(path)
    (tmp_path / "junk.TextGrid").write_text("hello")
    with pytest.raises(OlgaError, match="not a Praat TextGrid"):
        textgrid.read(tmp_path / "junk.TextGrid")


def test_rhubarb_output_follows_rhubarbs_format(aligned, tmp_path):
    """Rhubarb's documented TSV and JSON: first cue at 0.00, contiguous, two decimals, the
    last line the duration truncated to 0.01 s with X; shapes from A-H, X"""
    _, _, u = aligned[1]
    tsv = rhubarb.write(u, tmp_path / "t.rhubarb.tsv")
    js = rhubarb.write(u, tmp_path / "t.rhubarb.json", sound_file="/x/t.wav")
    lines = tsv.read_text().splitlines()
    assert lines[0].startswith("0.00\t")
    for line in lines:
        t, shape = line.split("\t")
        assert len(t.split(".")[1]) == 2 and shape in rhubarb.SHAPES
    end = float(lines[-1].split("\t")[0])
    assert lines[-1].endswith("\tX") and end == np.floor(u.duration * 100) / 100
    doc = json.loads(js.read_text())
    assert doc["metadata"] == {"soundFile": "/x/t.wav", "duration": end}
    cues = doc["mouthCues"]
    assert cues[0]["start"] == 0.0 and cues[-1]["end"] == end
    for a, b in zip(cues, cues[1:], strict=False):
        assert a["end"] == b["start"] and a["value"] != b["value"]
    assert rhubarb.read(tsv) == rhubarb.read(js)
    # "he was not an ill disposed young man": lips closed for the /p/ and the /m/s
    shapes = {c["value"] for c in cues}
    assert {"A", "X", "B", "C"} <= shapes
    m = next(s for s in u.segments if s.phoneme == "m")
    at = [c for c in cues if c["start"] <= 0.5 * (m.start + m.end) < c["end"]]
    assert at[0]["value"] == "A"
    bad = tmp_path / "bad.rhubarb.tsv"
    bad.write_text("0.00\tX\n0.10\tQ\n0.20\tX\n")
    with pytest.raises(OlgaError, match="line 2: shape 'Q'"):
        rhubarb.read(bad)
    bad.write_text("0.05\tX\n0.10\tA\n0.20\tX\n")
    with pytest.raises(OlgaError, match="first line must be at 0.00"):
        rhubarb.read(bad)
    bad.write_text("0.00\tX\n0.10\tA\n0.20\tC\n")
    with pytest.raises(OlgaError, match="must be a closed mouth"):
        rhubarb.read(bad)


def test_the_command_line(tmp_path, capsys):
    f, text = LIBRIVOX[4], LIBRIVOX[4].with_suffix(".txt").read_text()
    tg = tmp_path / "take.TextGrid"
    assert cli.main(["align", str(f), text, "-o", str(tg)]) == 0
    assert "8 words" in capsys.readouterr().out
    js = tmp_path / "take.json"
    assert cli.main(["say", "--audio", str(f), "--textgrid", str(tg), "-o", str(js)]) == 0
    doc = json.loads(js.read_text())
    assert doc["sample_rate"] == 16000 and doc["phonemes"][1]["phoneme"] == "h"
    rt = tmp_path / "take.rhubarb.tsv"
    assert cli.main(["say", "--audio", str(f), "--text", text, "-o", str(rt)]) == 0
    assert rt.read_text().startswith("0.00\tX\n")
    alone = tmp_path / "alone.json"
    assert cli.main(["say", "--audio", str(f), "-o", str(alone)]) == 0
    assert len(json.loads(alone.read_text())["phonemes"]) > 20
    capsys.readouterr()
    assert cli.main(["say", "--text", "hello", "-o", str(js)]) == 2
    assert cli.main(["say", "--audio", str(tmp_path / "no.wav"), "-o", str(js)]) == 2
    assert cli.main(["say", "-o", str(js)]) == 2
    err = capsys.readouterr().err
    assert "give --audio FILE too" in err and "no such audio file" in err
    assert "nothing to say" in err and "Traceback" not in err


def test_bad_input_on_the_command_line_is_one_clear_message(tmp_path, capsys):
    """as a user would: an output over the recording being read (``olga say --audio take.wav
    -o take.wav`` wrote over it; a .glb's .wav beside it too), an output ``olga align`` cannot
    write (said after the alignment, naming a temporary file), a silent recording; each is
    refused before any work, names the file, leaves the files as they were and shows no
    traceback"""
    take = tmp_path / "take.wav"
    assert cli.main(["say", ISSUE_TEXT, "-o", str(take)]) == 0
    before = take.read_bytes()
    cases = [
        (["say", "--audio", str(take), "--text", ISSUE_TEXT, "-o", str(take)],
         f"{take} is read (--audio): -o {take} would write over it"),
        (["say", "--audio", str(take), "--text", ISSUE_TEXT, "-o", str(tmp_path / "take.glb")],
         "(its .wav beside it) would write over it"),
        (["align", str(take), ISSUE_TEXT, "-o", str(take)],
         f"{take} is read (the recording)"),
        (["align", str(take), ISSUE_TEXT, "-o", str(tmp_path / "no" / "take.json")],
         f"cannot write {tmp_path / 'no' / 'take.json'}: folder"),
    ]
    silent = tmp_path / "silent.wav"
    with wave.open(str(silent), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(22050)
        w.writeframes(bytes(2 * 22050))
    cases.append((["align", str(silent), ISSUE_TEXT, "-o", str(tmp_path / "s.json")],
                  f"{silent}: the recording is silent (every sample is 0)"))
    capsys.readouterr()
    for argv, what in cases:
        assert cli.main(argv) == 2, argv
        err = capsys.readouterr().err
        assert what in err and "Traceback" not in err and ".tmp" not in err, (argv, err)
    assert take.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["silent.wav", "take.wav"]


def test_olga_say_with_a_recording_in_tcl():
    """olga::say -audio FILE -text ...: the recording is what plays, the lips close on its
    /m/ and /b/; -audio alone and -textgrid too; bad combinations are Tcl errors"""
    from tclhelp import headless_interp, run_frames

    from olga import paths
    from olga.anim.clock import ManualClock
    from olga.session import Session
    from olga.speech.speaker import last_spoken

    s = Session(clock=ManualClock(fps=50))
    s.load(paths.default_character())
    tcl = headless_interp(s.character, soundtrack=True)
    f, text = LIBRIVOX[4], LIBRIVOX[4].with_suffix(".txt").read_text().strip()
    tcl.eval(f'olga::say -audio "{f}" -text "{text}"')
    spoken = last_spoken(tcl.session)
    u = spoken.utterance()
    assert u.info["backend"] == "sphinx-align" and u.sample_rate == 16000
    x, _ = recorded.read(f)
    assert np.array_equal(u.samples, x)  # the recording itself is the sound
    m = next(seg for seg in u.segments if seg.phoneme == "m")
    bil = run_frames(tcl, m.end + 0.05, each=lambda ses: (
        ses.now() - spoken.start, ses.values["bilabial_occlusion"]))
    assert max(v for t, v in bil if m.start - 0.02 <= t <= m.end + 0.02) >= 90
    tcl.eval("olga::stop speech")
    tcl.eval(f'olga::say -audio "{f}" -interrupt')
    assert last_spoken(tcl.session).utterance().info["backend"] == "sphinx-phones"
    for bad, msg in (('olga::say -textgrid x.TextGrid', "give -audio FILE too"),
                     ("olga::say", "nothing to say"),
                     (f'olga::say -audio "{DATA}/none.wav" -text hi', "no such audio file")):
        with pytest.raises(Exception, match=msg):
            tcl.eval(bad)
