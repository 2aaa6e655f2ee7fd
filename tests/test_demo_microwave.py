"""The microwave-oven demo, closed loop and headless: questions synthesised by eSpeak NG and
fed as --audio-in are recognised (PocketSphinx 5, the domain's grammar) to the right intent;
for each answer about oven k, Olga's gaze and pointing rays meet the screen inside oven k's
canvas item.  The dialogue's understanding and its "it" resolution on typed questions."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from olga.demos.microwave import dialogue

pytestmark = pytest.mark.slow


def test_understanding_of_every_test_question():
    for text, intent, ovens in dialogue.test_questions():
        f = dialogue.understand(text)
        assert (f.intent, f.ovens) == (intent, ovens), text


def test_it_refers_to_the_last_oven_or_the_clicked_one():
    d = dialogue.Dialogue()
    assert d.ask("which one is the cheapest").ovens == ["oven4"]
    assert d.ask("how big is it").plain == "The Studio holds 17 litres."
    d.click("oven3")
    assert d.ask("does this one have a grill").plain == "Yes, the Chef has a grill."
    assert d.ask("compare it with the grand").ovens[:2] == ["oven3", "oven5"]
    assert "Which oven do you mean" in dialogue.Dialogue().ask("how much is it").plain


def test_spoken_questions_closed_loop(tmp_path):
    pytest.importorskip("pocketsphinx", reason="pip install 'olga[pocketsphinx]'")
    from olga.speech import tts
    from olga.wav import write_wav

    questions = dialogue.test_questions()
    assert len(questions) >= 30
    files = []
    for i, (text, _, _) in enumerate(questions):
        u = tts.synthesize(text, voice="en-us", rate=160)
        files.append(write_wav(tmp_path / f"q{i:02d}.wav", u.samples, u.sample_rate))
    cmd = [sys.executable, "-m", "olga.cli", "demo", "microwave", "--headless", "--json"]
    for f in files:
        cmd += ["--audio-in", str(f)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=1500)
    assert r.returncode == 0, r.stderr[-3000:]
    records = [json.loads(line) for line in r.stdout.splitlines() if line.startswith("{")]
    assert len(records) == len(questions)
    right = 0
    pointed = 0
    for rec, (text, intent, ovens) in zip(records, questions, strict=True):
        f = dialogue.understand(rec["heard"])
        right += (f.intent, f.ovens) == (intent, ovens)
        if len(set(rec["ovens"])) != 1:
            continue  # an answer about one oven (a comparison moves on to the next at once)
        for c in rec["checks"]:
            assert c["gaze_inside"] and c["point_inside"], (text, c)
            pointed += 1
    print(f"{right} of {len(questions)} recognised to the right intent; {pointed} looks checked")
    assert right >= 0.9 * len(questions)
    assert pointed >= 20  # most answers are about an oven


def test_typed_questions_gaze_and_point_at_the_oven():
    cmd = [sys.executable, "-m", "olga.cli", "demo", "microwave", "--headless", "--json",
           "--ask", "which one is the biggest", "--ask", "how much is it",
           "--ask", "tell me about the family", "--ask", "which one is the most powerful"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    recs = [json.loads(line) for line in r.stdout.splitlines()]
    assert [c["oven"] for rec in recs for c in rec["checks"]] == ["oven5", "oven5", "oven2",
                                                                  "oven3"]
    assert all(c["gaze_inside"] and c["point_inside"] for rec in recs for c in rec["checks"])
