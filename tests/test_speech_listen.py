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


def test_a_posed_lip_frame_counts_as_drawn_only_when_a_draw_shows_it():
    """olga listen --window's figure: a frame posed on the face is "drawn" when the view has
    drawn vertices handed to it after the pose (a draw of older vertices, e.g. one already
    queued when the frame was posed, does not count)"""
    import time

    from olga.app.listen import WindowLips

    class View:
        drawn_vertices_at = 0.0

    class Root:
        def __init__(self):
            self.jobs = []

        def after(self, ms, fn):
            self.jobs.append(fn)

    class Session:
        class mixer:
            parameters = {"bilabial_occlusion": None}

        def __init__(self):
            self.posed = []

        def pose(self, values):
            self.posed.append(values)

    class Window:
        def __init__(self):
            self.session, self.root = Session(), Root()
            self.view = type("Holder", (), {"view": View()})()

    class Chain:
        latency = 0.08
        t0 = 0.0

    window = Window()
    lips = WindowLips(window, Chain())
    view = window.view.view
    view.drawn_vertices_at = time.perf_counter()  # a draw handed its vertices before the pose
    lips._queue.put(listen.Frame(0.0, {"bilabial_occlusion": 100.0}, 0.0))
    lips._poll()
    assert window.session.posed == [{"bilabial_occlusion": 100.0}]
    assert lips.drawn == [None]
    lips._poll()  # that older draw is on screen: still not drawn
    assert lips.drawn == [None]
    view.drawn_vertices_at = time.perf_counter()  # vertices handed after the pose, drawn
    lips._poll()
    assert lips.drawn[0] is not None and lips.drawn[0] >= lips.posed[0]


def test_a_lip_frame_posed_while_a_draw_is_queued_is_ticked_into_that_draw():
    """when the view waits to draw vertices ticked before the pose, the window ticks again at
    once (Animator.frame_now: the scheduled frame is replaced, not doubled), so the queued
    draw shows the new lip frame"""
    import itertools

    from olga.app.animator import Animator
    from olga.app.listen import WindowLips

    jobs: dict = {}
    ids = itertools.count(1)

    def schedule(ms, fn):
        token = next(ids)
        jobs[token] = fn
        return token

    class Session:
        time = 0.0
        mixer = type("M", (), {"parameters": {"bilabial_occlusion": None}})()

        def __init__(self):
            self.change_listeners: list = []
            self.ticks = 0
            self.value = 0.0

        def pose(self, values):
            self.value = values["bilabial_occlusion"]

        def tick(self):
            self.ticks += 1
            return self.value

        values: dict = {}

        def next_event(self, t):
            return t

        def now(self):
            return 0.0

    session = Session()
    drawn = []
    animator = Animator(session, lambda v, values: drawn.append(v), schedule,
                        lambda token: jobs.pop(token))

    class View:
        drawn_vertices_at = 0.0
        draw_queued = True

    window = type("W", (), {})()
    window.session, window.animator = session, animator
    window.root = type("R", (), {"after": staticmethod(schedule)})()
    window.view = type("Holder", (), {"view": View()})()
    animator.wake()
    scheduled = set(jobs)
    lips = WindowLips(window, type("C", (), {"latency": 0.08, "t0": 0.0})())
    lips._queue.put(listen.Frame(0.0, {"bilabial_occlusion": 100.0}, 0.0))
    lips._poll()
    assert session.ticks == 1 and drawn == [100.0]  # ticked at once, with the new pose
    assert not scheduled & set(jobs)  # the frame that was scheduled is gone (replaced)
    window.view.view.draw_queued = False
    lips._queue.put(listen.Frame(0.01, {"bilabial_occlusion": 50.0}, 0.0))
    lips._poll()
    assert session.ticks == 1  # no draw waiting: the loop's next frame shows it
