"""Recorded speech and live lips in the real main window (Tk under Xvfb, real PocketSphinx):
``olga::say -audio FILE`` aligns without freezing the window, ``olga listen --window`` drives
the window's lips from sound."""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest
from windowhelp import open_main_window, pump

pytestmark = pytest.mark.gui
pytest.importorskip("pocketsphinx", reason="olga[pocketsphinx] is part of make setup")

if not os.environ.get("DISPLAY"):
    pytest.skip("no DISPLAY: the window tests need an X server (run under xvfb-run)",
                allow_module_level=True)

DATA = Path(__file__).parent / "data" / "speech"
TAKE = DATA / "librivox-0930.wav"


@pytest.fixture(scope="module")
def app():
    window = open_main_window(size=(900, 700), settle=1.0)
    yield window
    window.quit()


def test_say_audio_aligns_while_the_window_runs(app):
    """the command returns at once; Tk keeps handling events (an `after` loop keeps counting)
    while the worker process aligns; then the recording plays and the lips close on its /m/"""
    interp, session, root = app.interp, app.session, app.root
    from olga.speech.speaker import last_spoken

    interp.eval("set ::ticks 0; proc tick {} {incr ::ticks; after 10 tick}; tick")
    text = TAKE.with_suffix(".txt").read_text().strip()
    t0 = time.monotonic()
    interp.eval(f'olga::say -audio "{TAKE}" -text "{text}" -command {{set ::done 1}}')
    returned = time.monotonic() - t0
    gaps, last, closed = [], time.monotonic(), 0.0
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        spoken = last_spoken(session)
        if spoken is not None and spoken.parts:
            break
        pump(root, 0.02)
        now = time.monotonic()
        gaps.append(now - last)
        last = now
    waited = time.monotonic() - t0
    spoken = last_spoken(session)
    assert spoken is not None and spoken.parts, "the recording never started"
    ticks = int(interp.eval("set ::ticks"))
    # the window ran on: the `after` loop ran all along, no pump was held up
    assert returned < waited / 2, (returned, waited)
    assert ticks >= 3 * waited, (ticks, waited)  # (10 ms asked; a loaded machine gives less)
    # (a single stall would be the whole alignment; llvmpipe's buffer swap alone can take a
    # second or two on a loaded machine, so the test asks for many short turns, not no long one;
    # on a quiet machine the alignment takes well under a second: a turn per 100 ms waited)
    assert len(gaps) >= max(5.0, waited / 0.1) and float(np.median(gaps)) < 0.1, (gaps, waited)
    u = spoken.utterance()
    assert u.info["backend"] == "sphinx-align"
    m = next(s for s in u.segments if s.phoneme in ("m", "b", "p"))
    while session.now() - spoken.start < m.end + 0.1:
        pump(root, 0.005)
        t = session.now() - spoken.start
        if m.start - 0.02 <= t <= m.end + 0.02:
            closed = max(closed, session.value("bilabial_occlusion"))
    assert closed >= 90
    interp.eval("olga::stop speech")
    interp.eval("after cancel tick; set ::ticks 0")


def test_say_audio_failure_is_a_console_message(app, tmp_path):
    """a file that is there but no audio: reported on the console as a Tcl background error
    naming it, no Python traceback, -command not run"""
    interp, root = app.interp, app.root
    bad = tmp_path / "noise.wav"
    bad.write_bytes(b"RIFF\x00\x00garbage, not audio")
    written = []
    interp_write = interp.write
    interp.write = lambda chan, text: (written.append((chan, text)), interp_write(chan, text))
    try:
        interp.eval(f'olga::say -audio "{bad}" -text "hello" -command {{set ::bad 1}}')
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not written:
            pump(root, 0.05)
    finally:
        interp.write = interp_write
    text = "".join(t for _, t in written)
    assert "olga::say -audio" in text and "noise.wav" in text, text
    assert "Traceback" not in text
    assert interp.eval("info exists ::bad") == "0"
    assert "noise.wav" in app.console.text.get("1.0", "end")


def test_listen_drives_the_window_lips(tmp_path):
    """`olga listen --window --file take.wav` (a recording played as if live; there is no
    microphone here): the chain's frames pose the window's face as the sound goes, every
    frame is drawn, the lips close on the recording's /p b m/; the latency from the sound to
    its drawn lip frame is reported, and the screenshot shows the face with closed lips"""
    import json
    import subprocess
    import sys

    from PIL import Image

    from olga.speech import export, tts

    take = tmp_path / "take.wav"
    export.write_wav(tts.synthesize("A papa, a baba, a mama. Maybe a map.", voice="en-us"),
                     take)
    shot, report = tmp_path / "shot.png", tmp_path / "report.json"
    olga = str(Path(sys.executable).with_name("olga"))
    r = subprocess.run([olga, "listen", "--window", "--file", str(take),
                        "--screenshot", str(shot), "--report", str(report)],
                       capture_output=True, text=True, timeout=180,
                       env=dict(os.environ, EGL_PLATFORM="surfaceless"))
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Traceback" not in r.stderr
    rep = json.loads(report.read_text())
    assert rep["frames"] >= 250 and rep["frames_closed"] >= 5, rep
    assert "latency_drawn_ms_median" in rep and 0 < rep["latency_drawn_ms_median"] < 5000, rep
    assert rep["latency_drawn_ms_median"] >= rep["latency_posed_ms_median"] >= 70, rep
    assert rep["screenshot_bilabial_occlusion"] >= 95
    image = np.asarray(Image.open(shot).convert("RGB"))
    assert image.shape[0] > 300 and image.shape[1] > 400
    assert image.std() > 20  # a drawn window, not a blank one
    assert "latency_drawn_ms_median=" in r.stdout


def test_listen_options_and_no_microphone(capsys):
    from olga import cli

    assert cli.main(["listen", "--screenshot", "x.png", "--file", str(TAKE)]) == 2
    assert "--screenshot goes with --window" in capsys.readouterr().err
