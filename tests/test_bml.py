"""The BML realizer on a real session (manual clock, 100 fps): strokes on their sync points
within one frame, gaze, nods, face lexemes, composition, malformed blocks refused whole."""

from __future__ import annotations

import numpy as np
import pytest
from tclhelp import headless_interp, run_frames

from olga.bml.parse import BMLError
from olga.bml.realizer import Realizer

NS = 'xmlns="http://www.bml-initiative.org/bml/bml-1.0"'
FPS = 100
FRAME = 1.0 / FPS


@pytest.fixture(scope="module")
def olga_character():
    from olga import charfile, paths

    return charfile.load(paths.default_character())


@pytest.fixture
def stage(olga_character):
    interp = headless_interp(olga_character, fps=FPS)
    events = []
    rz = Realizer(interp, emit=lambda kind, e, only=None: events.append(
        dict(e, kind=kind, t=interp.session.now())))
    interp.eval("olga::target oven2 {-450 -150 650}; olga::target oven5 {420 -120 650}")
    return interp, rz, events


def spoken_marks(interp) -> dict[str, float]:
    """The session times at which the speech actually said its marks."""
    sp = interp.session.speaker.last
    return {m.name.rsplit(":", 1)[-1]: sp.start + off + m.time
            for off, part, _ in sp.parts for m in part.marks}


def record(interp, seconds, names):
    rows = run_frames(interp, seconds, each=lambda s: [s.now()] + [s.values[n] for n in names])
    return np.asarray(rows)


def peak_time(rows, col, sign=1.0):
    i = int(np.argmax(sign * rows[:, col]))
    return rows[i, 0]


POINT_AT_SYNC = f"""<bml {NS} id="b1">
  <speech id="s1"><text>This is <sync id="tm1"/>the cheapest oven, and it heats well.</text></speech>
  <gesture id="g1" lexeme="POINT" target="oven2" stroke="s1:tm1"/>
</bml>"""


def test_gesture_stroke_on_its_sync_point(stage):
    interp, rz, events = stage
    r = rz.submit(None, POINT_AT_SYNC)
    rows = record(interp, 4.0, ["shoulder_right_pitch", "shoulder_left_pitch"])
    tm1 = spoken_marks(interp)["tm1"]
    assert r["sync"]["s1:tm1"] == pytest.approx(tm1, abs=1e-3)  # the synthesis that played
    col = 1 if np.ptp(rows[:, 1]) > np.ptp(rows[:, 2]) else 2
    sign = 1.0 if abs(rows[:, col].max()) > abs(rows[:, col].min()) else -1.0
    assert abs(peak_time(rows, col, sign) - tm1) <= FRAME + 1e-9
    stroke = next(e for e in events if e["event"] == "gesture_stroke")
    assert stroke["t"] == pytest.approx(tm1, abs=1e-3) and stroke["lexeme"] == "POINT"
    kinds = [(e["event"], e.get("status")) for e in events if e["kind"] == "bml"]
    assert kinds[0] == ("blockProgress", "start") and kinds[-1] == ("blockProgress", "end")


def test_beat_and_nod_on_sync_points(stage):
    interp, rz, events = stage
    rz.submit(None, f"""<bml {NS} id="b2">
      <speech id="s1"><text>It is <sync id="w1"/>really fast, <sync id="w2"/>believe me.</text></speech>
      <gesture id="g1" lexeme="BEAT" stroke="s1:w1"/>
      <head id="h1" lexeme="NOD" stroke="s1:w2"/>
    </bml>""")
    rows = record(interp, 3.5, ["elbow_right", "neck_pitch"])
    marks = spoken_marks(interp)
    assert abs(peak_time(rows, 1) - marks["w1"]) <= FRAME + 1e-9  # the beat's forearm flick
    # neck_pitch: the beat's head stroke (down) then the nod's (down, deeper)
    after = rows[rows[:, 0] > marks["w2"] - 0.3]
    assert abs(after[int(np.argmin(after[:, 2])), 0] - marks["w2"]) <= FRAME + 1e-9


def test_gaze_and_face_lexeme(stage):
    interp, rz, events = stage
    r = rz.submit(None, f"""<bml {NS} id="b3">
      <gaze id="z1" target="oven5" start="0" end="2.0"/>
      <faceLexeme id="f1" lexeme="RAISE_BROWS" amount="0.8" start="0.5" end="1.5"/>
    </bml>""")
    want = dict(zip(*[iter(interp.eval("olga::gazepose oven5").split())] * 2, strict=True))
    rows = record(interp, 2.6, ["gaze_yaw", "neck_yaw", "eyebrow_raise"])
    ready = r["sync"]["z1:ready"]
    at_ready = rows[np.argmin(np.abs(rows[:, 0] - ready - 0.05))]
    assert at_ready[2] == pytest.approx(float(want["neck_yaw"]), abs=1.5)
    assert rows[-1, 2] == pytest.approx(0.0, abs=0.5)  # looked back by the end
    assert r["sync"]["z1:end"] == pytest.approx(2.0, abs=1e-6)  # the hold stretched to fit
    brows = rows[:, 3]
    assert brows[rows[:, 0] < 0.45].max() < 1.0
    assert brows[(rows[:, 0] > 0.9) & (rows[:, 0] < 1.1)].min() > 50
    assert brows[rows[:, 0] > 1.6].max() < 5.0


def test_constraint_block_synchronizes(stage):
    interp, rz, events = stage
    r = rz.submit(None, f"""<bml {NS} id="b4">
      <speech id="s1"><text>Look at <sync id="t1"/>this one.</text></speech>
      <pointing id="p1" target="oven2" mode="LEFT_HAND"/>
      <constraint id="c1">
        <synchronize ref="s1:t1"><sync ref="p1:stroke"/></synchronize>
        <after ref="s1:start"><sync ref="p1:end"/></after>
      </constraint>
    </bml>""")
    assert r["sync"]["p1:stroke"] == pytest.approx(r["sync"]["s1:t1"], abs=1e-6)
    rows = record(interp, 3.0, ["shoulder_left_pitch", "shoulder_left_roll"])
    col = 1 if np.ptp(rows[:, 1]) > np.ptp(rows[:, 2]) else 2
    sign = 1.0 if abs(rows[:, col].max()) > abs(rows[:, col].min()) else -1.0
    assert abs(peak_time(rows, col, sign) - spoken_marks(interp)["t1"]) <= FRAME + 1e-9


def test_append_waits_and_replace_cuts(stage):
    interp, rz, events = stage
    first = rz.submit(None, f'<bml {NS} id="a1"><speech id="s1"><text>One, two, three.'
                            '</text></speech></bml>')
    second = rz.submit(None, f'<bml {NS} id="a2" composition="APPEND"><speech id="s1">'
                             '<text>Four.</text></speech><head id="h1" lexeme="SHAKE"/></bml>')
    assert second["start"] == pytest.approx(first["end"], abs=1e-6)
    run_frames(interp, first["end"] - interp.session.now() + 0.3)
    assert interp.session.speaker.last.text.find("Four") >= 0  # the second block speaks now
    third = rz.submit(None, f'<bml {NS} id="a3" composition="REPLACE"><head id="h1" '
                            'lexeme="NOD"/></bml>')
    assert third["start"] == pytest.approx(interp.session.now(), abs=1e-6)
    statuses = [(e["block"], e["status"]) for e in events if e["event"] == "blockProgress"]
    assert ("a2", "cancelled") in statuses
    run_frames(interp, 0.3)
    assert not interp.eval("olga::saying") == "1"  # the replaced speech was cut
    run_frames(interp, 1.0)
    statuses = [(e["block"], e["status"]) for e in events if e["event"] == "blockProgress"]
    assert ("a3", "end") in statuses and ("a2", "end") not in statuses


BAD = [
    ("<bml", "not well-formed XML"),
    (f"<speak {NS}/>", "root element must be <bml>"),
    (f"<bml {NS}/>", "<bml>: attribute id is missing"),
    (f'<bml {NS} id="x" composition="MIX"/>', 'attribute composition: "MIX"'),
    (f'<bml {NS} id="x"><gesture lexeme="POINT" target="oven2"/></bml>',
     "<gesture> (behaviour 2 of block x): attribute id is missing"),
    (f'<bml {NS} id="x"><gesture id="g1" lexeme="JUGGLE"/></bml>',
     '<gesture id="g1">, attribute lexeme: "JUGGLE" must be one of POINT'),
    (f'<bml {NS} id="x"><gesture id="g1" lexeme="POINT" target="nowhere"/></bml>',
     '<gesture id="g1">, attribute target: "nowhere"'),
    (f'<bml {NS} id="x"><head id="h1" lexeme="NOD" amount="7"/></bml>',
     '<head id="h1">, attribute amount: 7 is not within 0..1'),
    (f'<bml {NS} id="x"><head id="h1" lexeme="NOD" amount="nan"/></bml>',
     '<head id="h1">, attribute amount: nan is not within'),
    (f'<bml {NS} id="x"><head id="h1" lexeme="NOD" start="s9:tm1"/></bml>',
     '<head id="h1">, attribute start: "s9:tm1": no behaviour "s9"'),
    (f'<bml {NS} id="x"><speech id="s1"><text>Hi.</text></speech>'
     '<head id="h1" lexeme="NOD" start="s1:tm7"/></bml>',
     '<head id="h1">, attribute start: "tm7" is not a sync point of <speech id="s1">'),
    (f'<bml {NS} id="x"><head id="h1" lexeme="NOD" start="h2:end"/>'
     '<head id="h2" lexeme="SHAKE" start="h1:end"/></bml>', "the constraints form a cycle"),
    (f'<bml {NS} id="x"><head id="h1" lexeme="NOD" start="soon"/></bml>',
     '<head id="h1">, attribute start: "soon" is not a sync reference'),
    (f'<bml {NS} id="x"><head id="h1" lexeme="NOD"/><head id="h1" lexeme="SHAKE"/></bml>',
     '<head id="h1">, attribute id: used twice'),
    (f'<bml {NS} id="x"><dance id="d1"/></bml>', "<dance> is not a BML 1.0 behaviour"),
    (f'<bml {NS} id="x"><speech id="s1"><text>  </text></speech></bml>', "the <text> is empty"),
    (f'<bml {NS} id="x"><speech id="s1" end="3"><text>Hi</text></speech></bml>',
     "a speech can be constrained by its start only"),
    (f'<bml {NS} id="x"><gaze id="z1" target="oven2" influence="TAIL"/></bml>',
     '<gaze id="z1">, attribute influence: "TAIL"'),
    (f'<bml {NS} id="x"><faceLexeme id="f1" lexeme="WIGGLE_EARS"/></bml>',
     '<faceLexeme id="f1">, attribute lexeme: "WIGGLE_EARS"'),
    (f'<bml {NS} id="x"><head id="h1" lexeme="NOD" start="other:g1:start"/></bml>',
     "references to other blocks are not supported"),
    ('<?xml version="1.0"?><!DOCTYPE bml [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;">'
     f']><bml {NS} id="x"><speech id="s1"><text>&b;&b;&b;</text></speech></bml>',
     "DTDs and entity declarations are not allowed"),
    (f'<bml {NS} id="x"><speech id="s1"><text>&xxe;</text></speech></bml>',
     "not well-formed XML"),
]


@pytest.mark.parametrize("xml,words", BAD, ids=[f"bad{i}" for i in range(len(BAD))])
def test_malformed_block_refused_whole(stage, xml, words):
    interp, rz, events = stage
    # a good behaviour first: it must not start when the block is refused
    xml = xml.replace('id="x">', 'id="x"><gesture id="ok1" lexeme="WAVE"/>', 1) \
        if 'id="x">' in xml else xml
    with pytest.raises(BMLError) as info:
        rz.submit(None, xml)
    assert words in str(info.value)
    assert interp.session.pending() == [] and not interp.session.busy()
    run_frames(interp, 0.2)
    assert not interp.session.mixer.busy(interp.session.now())
    assert events == []


def test_unknown_extension_is_a_warning(stage):
    interp, rz, events = stage
    r = rz.submit(None, f'<bml {NS} xmlns:x="urn:x" id="e1"><x:sparkle id="q"/>'
                        '<head id="h1" lexeme="NOD"/><locomotion id="l1"/></bml>')
    assert any("extension" in w for w in r["warnings"])
    assert any("locomotion" in w for w in r["warnings"])
    run_frames(interp, 0.1)
    assert any(e["event"] == "warning" for e in events)
