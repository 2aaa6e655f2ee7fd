"""Live lips: the streaming chain (blocks in -> incremental phone decoding -> tracks -> lip
frames) on real sound (Piper speech, a real recording), its latency, and olga listen."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from olga import cli
from olga.errors import OlgaError
from olga.speech import listen, tts

pytest.importorskip("pocketsphinx", reason="olga[pocketsphinx] is part of make setup")

DATA = Path(__file__).parent / "data" / "speech"


def test_frames_follow_the_sound_in_order():
    """every frame once, in order, each made no sooner than its sound plus the latency"""
    src = listen.FileSource(DATA / "goforward.raw", realtime=False)
    lips = listen.LiveLips(latency_s=0.08, fps=100.0)
    frames = listen.run(src, lips)
    times = np.array([f.time for f in frames])
    assert np.allclose(np.diff(times), 0.01) and times[0] == 0.0
    assert times[-1] >= src.samples.size / 16000 - 0.08 - 0.03
    made = np.array([f.made for f in frames])
    assert np.all(made >= times + 0.08 - 1e-9)
    jaw = np.array([f.values["jaw_rotation"] for f in frames])
    assert jaw.max() > 3 and jaw.min() < 2  # the mouth moves with the speech


def test_latency_and_closures_on_known_speech():
    """the /p b m/ of Piper speech reach the live lips, within the set latency of the sound
    plus the compute (CPU time per 20 ms block well under 20 ms: the chain keeps up)"""
    ref = tts.synthesize("A papa, a baba, a mama. Maybe the baby bought a lamp and a map.",
                         voice="piper")
    r = listen.measure_latency(ref, latency_s=0.08)
    assert r["closures"] >= 12 and r["reached"] >= 0.75 * r["closures"], r
    assert r["latency_ms_median"] >= 80.0
    assert r["block_cpu_ms_median"] < 20.0, r
    assert r["latency_ms_cpu_bound"] < 150.0, r


def test_real_time_playback_of_a_file():
    """a file played in real time takes its own duration, and the frames keep up with it"""
    import time

    x, sr = tts.synthesize("a map", voice="en").samples, 22050
    src = listen.FileSource((x, sr), realtime=True)
    t0 = time.perf_counter()
    frames = listen.run(src, listen.LiveLips(latency_s=0.05))
    took = time.perf_counter() - t0
    assert took >= x.size / sr - 0.03 and len(frames) > 20


def test_bad_settings():
    with pytest.raises(OlgaError, match="latency must be 0-2 s"):
        listen.LiveLips(latency_s=-1)
    with pytest.raises(OlgaError, match="fps must be"):
        listen.LiveLips(fps=0)


def test_olga_listen(capsys):
    assert cli.main(["listen", "--file", str(DATA / "goforward.raw"), "--fast"]) == 0
    out = capsys.readouterr().out
    assert "lips" in out and "sound to lip frame: median" in out
    rc = cli.main(["listen", "--duration", "0.5"])
    if rc == 2:  # no microphone here: it says so
        assert "no audio input device" in capsys.readouterr().err
    else:
        assert rc == 0
