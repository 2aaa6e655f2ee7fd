"""eSpeak NG backend: utterance structure, voices, marks, streaming, thread safety, lazy import."""

from __future__ import annotations

import subprocess
import sys
import threading

import numpy as np
import pytest

from olga.errors import OlgaError
from olga.speech import tts


def test_utterance_structure():
    u = tts.synthesize("Hello there. How are you?")
    assert u.sample_rate == 22050
    assert u.samples.dtype == np.int16 and u.samples.ndim == 1
    assert u.duration == pytest.approx(u.samples.size / 22050)
    segs = u.segments
    assert segs and 0.0 <= segs[0].start < 0.05
    for a, b in zip(segs, segs[1:], strict=False):
        assert a.end <= b.start + 1e-9 and a.start < a.end
    assert segs[-1].end <= u.duration + 1e-9
    names = [s.phoneme for s in segs]
    assert names[:4] == ["h", "@", "l", "oU"]
    assert not any(c in n for n in names for c in "',")  # stress stripped
    assert any(s.stress == 2 for s in segs)
    assert [w.text for w in u.words] == ["Hello", "there", "How", "are", "you"]
    assert [s.word for s in segs if not s.is_pause][:4] == [0, 0, 0, 0]
    assert len(u.sentences) == 2
    assert u.sentences[1].start == pytest.approx(u.words[2].start)
    assert u.sentences[0].text == "Hello there."


def test_ssml_marks():
    u = tts.synthesize('one <mark name="a"/> two <mark name="b"/> three', ssml=True)
    assert [m.name for m in u.marks] == ["a", "b"]
    t_a, t_b = (m.time for m in u.marks)
    assert 0 < t_a < t_b < u.duration
    assert t_a == pytest.approx(u.words[1].start, abs=0.02)


def test_unknown_voice_lists_voices():
    with pytest.raises(OlgaError) as err:
        tts.synthesize("hello", voice="xx-nowhere")
    msg = str(err.value)
    assert "'xx-nowhere'" in msg and "available voices" in msg
    assert " sv" in msg and "en-us" in msg


@pytest.mark.parametrize("kw", [{"rate": 20}, {"rate": 900}, {"pitch": 101}, {"rate": "fast"}])
def test_bad_rate_pitch(kw):
    with pytest.raises(OlgaError, match="rate|pitch"):
        tts.synthesize("hello", **kw)


def test_empty_text():
    with pytest.raises(OlgaError, match="nothing to say"):
        tts.synthesize("   ")


def test_rate_changes_duration():
    slow = tts.synthesize("the quick brown fox jumps over the lazy dog", rate=120)
    fast = tts.synthesize("the quick brown fox jumps over the lazy dog", rate=300)
    assert slow.duration > 1.6 * fast.duration


def test_voices():
    voices = tts.get_backend().voices()
    langs = {v.language for v in voices}
    assert {"sv", "en-us"} <= langs and len(voices) > 50


def test_stream_sentence_by_sentence():
    text = "This is the first sentence. Here is the second one! And a third? Yes."
    whole = tts.synthesize(text)
    parts = list(tts.stream(text))
    assert len(parts) == 4
    assert parts[0].text.startswith("This is the first sentence.")
    assert sum(p.duration for p in parts) == pytest.approx(whole.duration, rel=0.02)
    for a, b in zip(parts, parts[1:], strict=False):
        assert b.offset == pytest.approx(a.offset + a.duration)
    joined = tts.concatenate(parts)
    def sounds(u):
        return [s.phoneme for s in u.segments if not s.is_pause]

    assert sounds(joined) == sounds(whole)
    assert [w.text for w in joined.words] == [w.text for w in whole.words]


def test_stream_by_clause():
    text = "Good morning, my name is Olga. I can tell you, if you like, everything."
    whole = tts.synthesize(text)
    parts = list(tts.stream(text, unit="clause"))
    assert len(parts) == 5
    joined = tts.concatenate(parts)
    assert joined.duration == pytest.approx(whole.duration, rel=0.02)
    assert [s.phoneme for s in joined.segments if not s.is_pause] == \
        [s.phoneme for s in whole.segments if not s.is_pause]
    with pytest.raises(OlgaError, match="unit"):
        next(tts.stream(text, unit="word"))


def test_stream_can_be_abandoned():
    gen = tts.stream("One. Two. Three. Four. Five. Six.")
    first = next(gen)
    assert first.duration > 0
    gen.close()
    assert tts.synthesize("still works").duration > 0  # the lock was released


def test_threads_do_not_corrupt_each_other():
    jobs = [("a papa, a baba, a mama", "en"), ("Hej, jag heter Olga.", "sv"),
            ("the quick brown fox", "en-us"), ("sju sjösjuka sjömän", "sv")]
    reference = {j: tts.synthesize(j[0], voice=j[1]) for j in jobs}
    results, errors = [], []

    def work(job):
        try:
            for _ in range(3):
                results.append((job, tts.synthesize(job[0], voice=job[1])))
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(j,)) for j in jobs for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert len(results) == 3 * 2 * len(jobs)
    for job, u in results:
        ref = reference[job]
        assert [s.phoneme for s in u.segments] == [s.phoneme for s in ref.segments]
        assert u.duration == pytest.approx(ref.duration, rel=0.02)
        assert u.voice == job[1]


def test_import_does_not_load_espeak():
    code = ("import sys, olga.speech, olga.speech.rules, olga.speech.models;"
            "assert not any('espeak' in m for m in sys.modules), sorted(sys.modules)")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_a_shared_backend_is_made_once_for_all_threads():
    """``tts.shared``: the registry's factory gives every caller, on any thread, the one instance
    of the process; it is made on the first call, under the backend's lock."""
    made = []

    class Engine:
        def __init__(self):
            made.append(self)

    lock = threading.RLock()
    factory = tts.shared(Engine, lock)
    assert made == []  # nothing is made before it is asked for
    got = []
    threads = [threading.Thread(target=lambda: got.append(factory())) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(made) == 1 and all(g is made[0] for g in got) and factory() is made[0]


def test_the_espeak_backend_is_one_instance():
    from olga.speech import espeak

    assert tts.get_backend("espeak") is tts.get_backend("espeak") is espeak.backend()
