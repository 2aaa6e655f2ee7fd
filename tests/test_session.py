"""The session on stage: character + mixer + clock + scheduled callbacks (olga.session)."""

from __future__ import annotations

import numpy as np
import pytest

from olga import charfile, paths
from olga.anim.clock import ManualClock, RealClock
from olga.errors import OlgaError, ParameterError
from olga.session import Session


@pytest.fixture(scope="module")
def character():
    return charfile.load(paths.default_character())


@pytest.fixture
def session(character):
    return Session(character, clock=ManualClock(fps=50))


def test_manual_clock_frames():
    c = ManualClock(fps=30)
    assert c.frame(3) == pytest.approx(0.1) and c.now() == pytest.approx(0.1)
    c.advance()
    assert c.now() == pytest.approx(4 / 30)
    with pytest.raises(ValueError, match="backwards"):
        c.set(0.0)


def test_real_clock_pauses():
    c = RealClock()
    c.pause()
    t = c.now()
    assert c.paused and c.now() == t
    c.resume()
    assert c.now() >= t


def test_each_clock_says_its_time_at_a_moment_ahead():
    """``time_at(perf)``: what the clock will read when perf_counter reaches ``perf`` (the
    window poses a frame for the time it is shown at): on at the clock's speed, frozen while
    paused, a manual clock only where it is set, an audio clock as its wall clock moves"""
    import time

    from olga.speech.audio import AudioClock

    fast = RealClock(speed=2.0)
    ahead = time.perf_counter() + 0.5
    assert fast.time_at(ahead) == pytest.approx(fast.now() + 1.0, abs=0.01)
    assert fast.time_at(0.0) == pytest.approx(fast.now(), abs=0.01)  # never before now
    fast.pause()
    assert fast.time_at(ahead) == fast.now()
    manual = ManualClock(1.25)
    assert manual.time_at(ahead) == 1.25
    audio = AudioClock(RealClock(speed=0.5))
    assert audio.time_at(time.perf_counter() + 1.0) == pytest.approx(audio.now() + 0.5, abs=0.01)
    audio.base.pause()
    assert audio.time_at(ahead) == pytest.approx(audio.now(), abs=1e-9)


def test_tick_deforms_only_when_values_change(session, character):
    v0 = session.tick(0.0)
    assert v0.shape == character.rest_vertices.shape and v0.dtype == np.float32
    assert session.tick(0.02) is v0  # nothing moved: the same array, no deformation
    session.traj("jaw_rotation", [0.1, 20])
    v1 = session.tick(0.1)
    assert v1 is not v0 and not np.allclose(v1, v0)
    assert session.values["jaw_rotation"] == pytest.approx(20)


def test_busy_until_work_is_done(session):
    assert not session.busy()
    session.traj("eyelid_closure", [0.2, 100, 0.4, 0])
    fired = []
    session.at(0.6, lambda: fired.append(session.now()))
    frames = 0
    while session.busy():
        session.tick()
        session.clock.advance()
        frames += 1
    assert fired == [pytest.approx(0.6)]
    assert frames == pytest.approx(0.6 * 50, abs=2)
    assert session.values["eyelid_closure"] == 0


def test_callbacks_fire_in_order_at_their_due_time(session):
    log = []
    session.at(0.3, lambda: log.append(("b", session.now())))
    session.at(0.1, lambda: log.append(("a", session.now())))
    gone = session.at(0.2, lambda: log.append(("never", 0)))
    assert session.cancel_at(gone) and not session.cancel_at(999)
    session.tick(1.0)  # one late frame fires both, each seeing its own due time
    assert log == [("a", pytest.approx(0.1)), ("b", pytest.approx(0.3))]
    with pytest.raises(OlgaError, match="delay"):
        session.at(-1, lambda: None)


def test_trajectory_from_a_callback_starts_on_time(session):
    session.at(0.5, lambda: session.traj("jaw_rotation", [0.5, 20], interp="linear"))
    session.tick(0.7)  # fired at 0.5; the trajectory is 0.2 s into its 0.5 s
    assert session.values["jaw_rotation"] == pytest.approx(8.0)


def test_set_value_and_pose(session):
    session.set_value("jaw_rotation", 10)
    assert session.value("jaw_rotation") == 10
    with pytest.raises(ParameterError, match="outside its range"):
        session.set_value("jaw_rotation", 100)
    with pytest.raises(ParameterError):
        session.pose({"mouth_width": 50, "nope": 1})
    assert session.value("mouth_width") == 0  # nothing set when one value is bad
    session.pose({"mouth_width": 50, "eyelid_closure": 20})
    assert session.value("mouth_width") == 50


def test_listeners(session, character):
    changes, swaps = [], []
    session.change_listeners.append(lambda: changes.append(1))
    session.character_listeners.append(lambda: swaps.append(1))
    session.set_value("jaw_rotation", 3)
    assert changes
    session.set_character(character)
    assert swaps == [1] and session.value("jaw_rotation") == 0


def test_no_character():
    s = Session(clock=ManualClock())
    assert s.tick() is None and not s.busy()
    with pytest.raises(OlgaError, match="no character on stage"):
        s.set_value("jaw_rotation", 1)


def test_load(tmp_path):
    s = Session(clock=ManualClock())
    s.load(paths.default_character())
    assert s.character.name and s.path == paths.default_character()


def test_a_callback_that_reschedules_itself_does_not_hang(session):
    count = []

    def again():
        count.append(session.now())
        session.at(0, again)

    session.at(0.1, again)
    session.tick(0.5)
    session.tick(0.6)
    assert len(count) == 2  # one per tick
    assert session.busy()
