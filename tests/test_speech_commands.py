"""olga::say and the speech side of olga::stop, on a manual clock (no audio device needed)."""

from __future__ import annotations

import pytest
from tclhelp import headless_interp, run_frames

from olga import paths, toolkit
from olga.anim.clock import ManualClock
from olga.session import Session


@pytest.fixture(scope="module")
def character():
    s = Session(clock=ManualClock(fps=50))
    s.load(paths.default_character())
    return s.character


_interp = headless_interp
run = run_frames


def test_say_moves_the_face_and_runs_command(character):
    tcl = _interp(character, soundtrack=True)
    ident = int(tcl.eval('olga::say "a papa, a baba, a mama" -command {set ::done 1}'))
    assert ident > 0
    assert tcl.eval("olga::saying") == "1"
    s = tcl.session
    seen = run_frames(tcl, 2.5, lambda s: s.values.get("bilabial_occlusion", 0.0))
    assert max(seen) >= 95 and min(seen) < 30
    assert s.soundtrack.end > 1.5
    assert tcl.eval("info exists ::done") == "1"
    assert tcl.eval("olga::saying") == "0"


def test_second_say_queues(character):
    tcl = _interp(character, soundtrack=True)
    tcl.eval("set ::log {}")
    tcl.eval('olga::say "one two" -command {lappend ::log first}')
    tcl.eval('olga::say "three" -command {lappend ::log second}')
    run(tcl, 0.3)
    assert tcl.eval("set ::log") == ""
    run(tcl, 3.0)
    assert tcl.eval("set ::log") == "first second"
    clips = sorted(t for t, _ in tcl.session.soundtrack.clips)
    assert len(clips) == 2 and clips[1] > 0.4  # the second started after the first ended


def test_long_text_sentence_by_sentence(character):
    tcl = _interp(character, soundtrack=True)
    tcl.eval('olga::say "First sentence here. Then a second one. And a third."')
    s = tcl.session
    run(tcl, 6.0)
    starts = [t for t, _ in s.soundtrack.clips]
    assert len(starts) == 3
    for (t0, x0), (t1, _) in zip(s.soundtrack.clips, s.soundtrack.clips[1:], strict=False):
        assert t1 == pytest.approx(t0 + x0.size / s.soundtrack.sample_rate, abs=1e-6)


def test_interrupt_and_stop(character):
    tcl = _interp(character, soundtrack=True)
    tcl.eval("set ::log {}")
    tcl.eval('olga::say "this is a rather long sentence to cut" -command {lappend ::log a}')
    tcl.eval('olga::say "never said" -command {lappend ::log b}')
    run(tcl, 0.3)
    tcl.eval('olga::say "cut in" -interrupt -command {lappend ::log c}')
    run(tcl, 2.0)
    assert tcl.eval("set ::log") == "c"
    tcl.eval('olga::say "and now stop" -command {lappend ::log d}')
    run(tcl, 0.2)
    assert int(tcl.eval("olga::stop")) >= 1
    run(tcl, 2.0)
    assert tcl.eval("set ::log") == "c"
    assert tcl.eval("olga::saying") == "0"


def test_marks_call_the_script(character):
    tcl = _interp(character, soundtrack=True)
    tcl.eval("set ::marks {}")
    tcl.eval("proc onmark {name} {lappend ::marks [list $name [olga::time]]}")
    tcl.eval('olga::say {<speak>hello <mark name="wave"/> world <mark name="nod"/> again</speak>}'
             ' -mark onmark')
    run(tcl, 2.5)
    marks = [tcl.tk.splitlist(m) for m in tcl.tk.splitlist(tcl.eval("set ::marks"))]
    assert [m[0] for m in marks] == ["wave", "nod"]
    assert 0.2 < float(marks[0][1]) < float(marks[1][1]) < 2.0


def test_errors_read_like_tcl(character):
    tcl = _interp(character)
    r = tcl.evaluate("olga::say hello -voice xx-nowhere")
    assert r.code == 1 and "xx-nowhere" in r.result and "available voices" in r.result
    r = tcl.evaluate("olga::say hello -model nope")
    assert r.code == 1 and "nope" in r.result
    r = tcl.evaluate("olga::say")  # the text is optional (-audio FILE), never silent
    assert r.code == 1 and "nothing to say" in r.result
    r = tcl.evaluate("olga::say hello there")
    assert r.code == 1 and "wrong # args" in r.result
    r = tcl.evaluate("olga::say hello -rate 9999")
    assert r.code == 1 and "rate" in r.result


def test_audio_clock_follows_the_player():
    from olga.anim.clock import ManualClock as Base
    from olga.speech.audio import AudioClock

    class FakePlayer:
        duration = 1.0
        t = 0.0

        def time(self):
            return self.t

    base = Base()
    clock = AudioClock(base)
    base.set(5.0)
    assert clock.now() == 5.0
    p = FakePlayer()
    clock.follow(p, 5.0)
    base.set(5.2)  # the wall clock runs ahead, the sound is late: the clock waits for it
    p.t = 0.1
    assert clock.now() == pytest.approx(5.1)
    p.t = 1.0  # ended
    assert clock.now() == pytest.approx(6.0)
    base.set(6.5)
    assert clock.now() == pytest.approx(6.0 + (6.5 - 5.2))
    assert not clock.following


def test_live_session_follows_the_audio_clock(character):
    """a real-time session: the speaker plays (silently here) and drives the session clock"""
    import time
    import warnings

    from olga.anim.clock import RealClock
    from olga.speech.audio import AudioClock, AudioWarning

    s = Session(character, clock=RealClock())
    tcl = toolkit.make_interp(s)
    tcl.write = lambda chan, text: None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AudioWarning)
        tcl.eval('olga::say "Hi. Bye." -command {set ::done 1}')
    assert isinstance(s.clock, AudioClock) and s.clock.following
    t_end = time.monotonic() + 5.0
    closed = 0.0
    while tcl.eval("info exists ::done") == "0" and time.monotonic() < t_end:
        s.tick()
        closed = max(closed, s.values.get("bilabial_occlusion", 0.0))
        time.sleep(0.01)
    assert tcl.eval("info exists ::done") == "1"
    assert closed >= 90  # the /b/ of "bye"
    assert not s.clock.following


def test_marks_dict_runs_each_marks_script(character):
    tcl = _interp(character, soundtrack=True)
    tcl.eval("set ::log {}")
    tcl.eval("olga::say {Look at <mark name='m1'/>this oven, <mark name='m2'/>now.} "
             "-marks {m1 {lappend ::log one} m2 {lappend ::log two}}")
    run(tcl, 3.0)
    assert tcl.eval("set ::log") == "one two"
    r = tcl.evaluate("olga::say hi -marks {m1}")
    assert r.code == 1 and "pairs" in r.result


def test_say_smoothing_option(character):
    """-smoothing is checked at once, and the face still closes for /m/"""
    tcl = _interp(character, soundtrack=True)
    r = tcl.evaluate("olga::say hello -smoothing 99")
    assert r.code == 1 and "smoothing must be a number from 0.25 to 4" in r.result
    r = tcl.evaluate("olga::say hello -smoothing soft")
    assert r.code == 1 and "floating-point" in r.result
    tcl.eval('olga::say "a mama" -smoothing 3 -command {set ::done 1}')
    seen = run_frames(tcl, 1.5, lambda s: s.values.get("bilabial_occlusion", 0.0))
    assert max(seen) >= 95
    assert tcl.eval("info exists ::done") == "1"


# ---------------------------------------------------------------------------- olga::say -textfile

FILE_TEXT = "First sentence here. Then a second one. And a third."


def _phonemes_of_parts(tcl) -> list[list[str]]:
    return [[s.phoneme for s in u.segments] for _, u, _ in tcl.session.speaker.last.parts]


def _said(character, scripts, seconds: float):
    """Each script run in an interpreter of its own on a soundtrack for ``seconds``: the
    phonemes of each said part, per script, and the interpreters."""
    said, interps = [], []
    for script in scripts:
        tcl = _interp(character, soundtrack=True)
        tcl.eval(script)
        run(tcl, seconds)
        said.append(_phonemes_of_parts(tcl))
        interps.append(tcl)
    return said, interps


def test_textfile_says_what_the_argument_says(character, tmp_path):
    """The file (with a byte-order mark) is said as the same text given as an argument: the
    same sentences, one after another (streamed), the same phonemes; -command runs at the end."""
    src = tmp_path / "t.txt"
    src.write_bytes(b"\xef\xbb\xbf" + FILE_TEXT.encode("utf-8"))
    said, interps = _said(character, (f"olga::say {{{FILE_TEXT}}}",
                                      f"olga::say -textfile {src} -command {{set ::done 1}}"), 6.0)
    for tcl in interps:
        assert len(tcl.session.soundtrack.clips) == 3  # sentence by sentence
        assert tcl.session.speaker.last.text == FILE_TEXT  # the mark is not part of the text
    assert said[0] == said[1]
    assert interps[1].eval("info exists ::done") == "1"


def test_textfile_longer_than_an_argument_streams_live(character, tmp_path):
    """Live (a real-time session, played silently here), a 130 kB file is said sentence by
    sentence: the face follows the first sentence within seconds while the rest waits its
    turn (only a few sentences are synthesised ahead)."""
    import time
    import warnings

    from olga.anim.clock import RealClock
    from olga.speech.audio import AudioWarning

    src = tmp_path / "long.txt"
    sentence = "Bob bought a lamp and a papaya at the market. "
    src.write_text(sentence * (130_000 // len(sentence)), encoding="utf-8")
    s = Session(character, clock=RealClock())
    tcl = toolkit.make_interp(s)
    tcl.write = lambda chan, text: None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", AudioWarning)
            tcl.eval(f"olga::say -textfile {src}")
        spoken = s.speaker.last
        assert len(spoken.text) > 128_000
        t_end = time.monotonic() + 10.0
        closed = 0.0
        while closed < 90 and time.monotonic() < t_end:
            s.tick()
            closed = max(closed, s.values.get("bilabial_occlusion", 0.0))
            time.sleep(0.01)
        assert closed >= 90  # the /b/ of "Bob": the first sentence is playing
        assert tcl.eval("olga::saying") == "1"
        assert 1 <= len(spoken.parts) <= 4  # of ~2800 sentences
    finally:
        tcl.eval("olga::stop")


def test_thousand_sentences_offline(character):
    """Offline (a soundtrack) the whole text goes on the time line at once: 1200 sentences,
    one after another (it recursed a level per sentence: a RecursionError in olga::say)."""
    tcl = _interp(character, soundtrack=True)
    tcl.eval("olga::say {" + "Bob. " * 1200 + "}")
    clips = tcl.session.soundtrack.clips
    assert len(clips) == 1200 == len(tcl.session.speaker.last.parts)
    assert all(t1 > t0 for (t0, _), (t1, _) in zip(clips, clips[1:], strict=False))


def test_textfile_transcript_of_a_recording(character):
    """With -audio the file is the recording's transcript (aligned like -text)."""
    from pathlib import Path

    data = Path(__file__).parent / "data" / "speech"
    wav, txt = data / "cards-001.wav", data / "cards-001.txt"
    said, _ = _said(character, (
        f"olga::say -audio {wav} -text {{{txt.read_text(encoding='utf-8').strip()}}}",
        f"olga::say -audio {wav} -textfile {txt}"), 0.1)
    assert said[0] == said[1] and len(said[0][0]) > 5


@pytest.mark.parametrize("content,args,words", [
    (b"ok \xff bad", "", "-textfile {f}: not valid UTF-8 (byte 0xff at byte offset 3"),
    (b"\xef\xbb\xbfok \xc3", "", "-textfile {f}: not valid UTF-8 (byte 0xc3 at byte offset 6"),
    (b"  \n\n", "", "nothing to say: the text is empty (-textfile {f})"),
    (None, "", "-textfile {f}: no such file"),
    (b"hello", "hello", "give the text once"),
    (b"hello", "-text hello", "give the text once"),
    (b"hello", "-audio x.wav -textgrid x.TextGrid", "-textfile gives the transcript of -audio"),
    (b"<speak>hello <break time='fast'/></speak>", "-ssml", "-textfile {f}: "),
    (b"x" * 200_010, "-audio x.wav", "-textfile {f}: the file has 200010 bytes"),
], ids=["bad-byte", "bom-then-cut", "empty", "missing", "text-too", "-text-too", "textgrid",
        "bad-ssml", "transcript-too-long"])
def test_textfile_errors_are_tcl_errors(character, tmp_path, content, args, words):
    f = tmp_path / "t.txt"
    if content is not None:
        f.write_bytes(content)
    tcl = _interp(character, soundtrack=True)
    r = tcl.evaluate(f"olga::say {args} -textfile {f}")
    assert r.code == 1, r
    assert words.format(f=f) in r.result, r.result
    assert "Traceback" not in r.errorinfo and r.errorcode.startswith("OLGA"), r.errorinfo
    assert tcl.eval("olga::saying") == "0"  # nothing was queued


def test_textfile_refuses_a_directory_and_standard_input(character, tmp_path):
    tcl = _interp(character, soundtrack=True)
    r = tcl.evaluate(f"olga::say -textfile {tmp_path}")
    assert r.code == 1 and r.result == f"-textfile {tmp_path}: is a directory, not a text file"
    r = tcl.evaluate("olga::say -textfile -")
    assert r.code == 1 and "olga::say reads no standard input" in r.result


def test_textfile_is_in_the_help_and_the_docs(character):
    tcl = _interp(character)
    assert "?-textfile file?" in tcl.eval("olga::help say")
    assert "`-textfile FILE` reads the text from a file" in tcl.eval("olga::help say")
    from olga.tclbridge import standard_markdown

    assert "?-textfile file?" in standard_markdown()
