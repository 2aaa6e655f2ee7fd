"""The speech runtime (olga.speech.speaker): sources, the one path to the stage, events on the
session clock.  Real eSpeak NG, a real session on a manual clock (no audio device needed)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from tclhelp import headless_interp, run_frames

from olga import paths
from olga.anim.clock import ManualClock
from olga.errors import OlgaError
from olga.session import Session
from olga.speech import tts
from olga.speech.speaker import (
    Request,
    Speaker,
    TextSource,
    UtteranceSource,
    put_on_stage,
    say_utterance,
)
from olga.video import Soundtrack


@pytest.fixture(scope="module")
def character():
    s = Session(clock=ManualClock(fps=50))
    s.load(paths.default_character())
    return s.character


def _session(character, soundtrack=True):
    s = Session(character, clock=ManualClock(fps=100))
    if soundtrack:
        s.soundtrack = Soundtrack()
    return s


def _run(session, seconds):
    for _ in range(int(round(seconds * session.clock.fps))):
        session.clock.advance()
        session.tick()


def test_events_come_at_their_times_on_the_session_clock(character):
    s = _session(character)
    sp = Speaker.of(s)
    assert Speaker.of(s) is sp and s.speaker is sp
    events = []
    sp.subscribe(lambda ev: events.append((ev, s.now())))
    ident = sp.say(Request(TextSource('<speak>a papa <mark name="m1"/>mama</speak>')))
    utt = sp.last.utterance()
    _run(s, utt.duration + 0.1)
    kinds = [ev.kind for ev, _ in events]
    assert kinds[0] == "start" and kinds[-1] == "end" and "cut" not in kinds
    assert all(ev.id == ident for ev, _ in events)
    phonemes = [(ev.name, ev.time, now) for ev, now in events if ev.kind == "phoneme"]
    assert [p for p, _, _ in phonemes] == [seg.phoneme for seg in utt.segments]
    for (_, t, now), seg in zip(phonemes, utt.segments, strict=True):
        assert t == pytest.approx(seg.start, abs=1e-9)
        assert now == pytest.approx(t)  # told when it sounds, not before
    (mark, now), = [(ev, now) for ev, now in events if ev.kind == "mark"]
    assert mark.name == "m1" and mark.time == pytest.approx(utt.marks[0].time) and now == mark.time
    end = events[-1][0]
    assert end.time == pytest.approx(utt.duration) and not end.spoken.active


def test_listeners_choose_kinds_and_can_leave(character):
    s = _session(character)
    sp = Speaker.of(s)
    seen = []
    leave = sp.subscribe(lambda ev: seen.append(ev.kind), kinds={"start", "cut"})
    sp.say(Request(TextSource("a papa")))
    _run(s, 0.2)
    assert sp.stop() == 1
    assert seen == ["start", "cut"]
    leave()
    sp.say(Request(TextSource("mama")))
    assert seen == ["start", "cut"]
    with pytest.raises(OlgaError, match="unknown speech event kinds"):
        sp.subscribe(print, kinds={"word"})


def test_no_phoneme_callbacks_are_scheduled_without_a_listener_for_them(character):
    s = _session(character)
    sp = Speaker.of(s)
    sp.say(Request(TextSource("a papa")))
    quiet = len(s.pending())
    s2 = _session(character)
    Speaker.of(s2).subscribe(lambda ev: None, kinds={"phoneme"})
    Speaker.of(s2).say(Request(TextSource("a papa")))
    assert len(s2.pending()) == quiet + len(s2.speaker.last.utterance().segments)


class Recorded:
    """A second kind of speech, made outside the speaker: recorded audio with its alignment
    (here eSpeak's output played back at half the volume), delivered in two halves."""

    def __init__(self, utterance):
        self.utterance = utterance
        self.text = utterance.text

    def check(self) -> None:
        pass

    def parts(self, live):
        u = self.utterance
        cut = len(u.segments) // 2
        t = u.segments[cut].start
        k = int(round(t * u.sample_rate))
        first = replace(u, samples=u.samples[:k] // 2, segments=u.segments[:cut], marks=())
        second = replace(u, samples=u.samples[k:] // 2, marks=(),
                         segments=tuple(replace(sg, start=sg.start - k / u.sample_rate,
                                                end=sg.end - k / u.sample_rate)
                                        for sg in u.segments[cut:]))
        yield first
        yield second


def test_a_new_source_plugs_in_without_changing_the_speaker(character):
    utt = tts.synthesize("a mama, a papa")
    s = _session(character)
    ident = Speaker.of(s).say(Request(Recorded(utt)))
    spoken = s.speaker.last
    assert spoken.id == ident and len(spoken.parts) == 2
    (o0, u0, _), (o1, _, _) = spoken.parts
    assert o0 == 0.0 and o1 == pytest.approx(u0.duration)  # the halves join without a gap
    starts = [t for t, _ in s.soundtrack.clips]
    assert starts == [0.0, pytest.approx(u0.duration)]
    mixed = s.soundtrack.mix(utt.duration)
    expected = (utt.samples // 2).astype(np.float32) / 32768.0
    assert np.abs(mixed[:len(expected)] - expected).max() < 1e-6  # the audio as recorded
    _run(s, 0.5)
    assert s.values["bilabial_occlusion"] != pytest.approx(0.0) or s.mixer.channels(layer="speech")


def test_a_ready_utterance_goes_the_same_path_as_a_request(character):
    utt = tts.synthesize("a papa")
    from olga.speech.models import get_model

    tracks = get_model("rules").tracks(utt)
    a = _session(character)
    say_utterance(a, utt, tracks)
    b = _session(character)
    put_on_stage(b, utt, tracks, 0.0)
    for t in np.linspace(0.0, utt.duration, 23):
        assert a.mixer.values(t) == b.mixer.values(t)
    assert [(t, x.tobytes()) for t, x in a.soundtrack.clips] == \
        [(t, x.tobytes()) for t, x in b.soundtrack.clips]
    assert a.speaker.last.text == "a papa"


def test_bad_requests_fail_when_said_not_when_their_turn_comes(character):
    s = _session(character)
    sp = Speaker.of(s)
    with pytest.raises(OlgaError, match="empty"):
        sp.say(Request(TextSource("   ")))
    with pytest.raises(OlgaError):
        sp.say(Request(TextSource("a"), model="nonsense"))
    with pytest.raises(OlgaError, match="no samples"):
        sp.say(Request(UtteranceSource(replace(tts.synthesize("a"), samples=np.zeros(0, np.int16)))))
    assert sp.last is None and not sp.saying


def test_olga_say_and_stop_reach_the_sessions_speaker(character):
    tcl = headless_interp(character, soundtrack=True)
    s = tcl.session
    assert s.speaker is None
    tcl.eval('olga::say "a papa"')
    tcl.eval('olga::say "mama"')
    assert s.speaker is not None and tcl.eval("olga::saying") == "1"
    assert s.speaker.saying and len(s.speaker.queue) == 1
    run_frames(tcl, 0.2)
    n = int(tcl.eval("olga::stop speech"))
    assert n >= 2 and tcl.eval("olga::saying") == "0"  # two requests cut, plus the channels
