"""Audio player: the stream clock (with a fake PortAudio stream) and the silent fallback."""

from __future__ import annotations

import time
import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from olga.speech import audio
from olga.speech.tts import Utterance


def _utt(seconds=0.3, sr=22050):
    n = int(seconds * sr)
    return Utterance((np.sin(np.arange(n) * 0.05) * 8000).astype(np.int16), sr, ())


class FakeStream:
    """Plays by hand: ``pump(frames)`` calls the callback as PortAudio would."""

    def __init__(self, sr, callback, latency=0.05):
        self.sr, self.cb, self.latency = sr, callback, latency
        self.time = 100.0  # the stream clock, s
        self.out = []
        self.stopped = False

    def pump(self, frames):
        buf = np.zeros((frames, 1), np.int16)
        info = SimpleNamespace(outputBufferDacTime=self.time + self.latency)
        self.cb(buf, frames, info, None)
        self.out.append(buf[:, 0].copy())

    def stop(self):
        self.stopped = True

    def close(self):
        pass


def test_clock_is_the_stream_clock():
    streams = []

    def open_stream(sr, cb):
        streams.append(FakeStream(sr, cb))
        return streams[-1]

    p = audio.Player(open_stream=open_stream)
    assert p.time() is None and p.done
    u = _utt()
    p.start(u)
    s = streams[0]
    assert p.time() == 0.0 and not p.done
    s.pump(1024)  # will sound at stream time 100.05
    assert p.time() == 0.0  # not yet audible
    s.time = 100.05 + 0.01
    assert p.time() == pytest.approx(0.01)
    s.pump(1024)  # anchor: 1024 frames before it, DAC time 100.11
    s.time = 100.11 + 0.002
    assert p.time() == pytest.approx(1024 / 22050 + 0.002)
    while sum(len(o) for o in s.out) < u.samples.size + 2048:
        s.pump(1024)
    s.time += 1.0
    assert p.time() == pytest.approx(u.duration) and p.done
    played = np.concatenate(s.out)
    assert np.array_equal(played[: u.samples.size], u.samples)
    assert not played[u.samples.size:].any()
    p.stop()
    assert s.stopped and p.time() is None


def test_enqueue_extends_the_clock():
    streams = []
    p = audio.Player(open_stream=lambda sr, cb: streams.append(FakeStream(sr, cb)) or streams[-1])
    a, b = _utt(0.2), _utt(0.1)
    p.start(a)
    p.enqueue(b)
    assert p.duration == pytest.approx(a.duration + b.duration)
    with pytest.raises(ValueError):
        p.enqueue(_utt(0.1, sr=16000))


def test_no_device_warns_once_and_runs_silently(monkeypatch):
    def no_device(sr, cb):
        raise RuntimeError("PortAudio library not found")

    monkeypatch.setattr(audio, "_warned", False)
    with pytest.warns(audio.AudioWarning, match="PortAudio library not found") as rec:
        p = audio.Player(open_stream=no_device)
        p.start(_utt(0.15))
        q = audio.Player(open_stream=no_device)
        q.start(_utt(0.15))
    assert len(rec) == 1
    assert p.silent
    t0 = p.time()
    time.sleep(0.05)
    assert p.time() > t0 and not p.done
    time.sleep(0.15)
    assert p.done and p.time() == pytest.approx(p.duration)
    p.stop()
    assert p.time() is None


def test_default_player_on_this_machine():
    """whatever the machine has: a device, or one warning and a silent clock"""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", audio.AudioWarning)
        p = audio.Player()
        p.start(_utt(0.1))
        time.sleep(0.02)
        t = p.time()
        p.stop()
    assert t is not None and 0.0 <= t <= 0.1
