"""olga.anim.idle: blinks at natural, irregular intervals, head and eye movements, breathing;
switchable; never "scheduled work"."""

from __future__ import annotations

import numpy as np
import pytest
from rigs import humanoid

from olga import paths, toolkit
from olga.anim import idle
from olga.anim.clock import ManualClock, RealClock
from olga.session import Session


@pytest.fixture(scope="module")
def body():
    return humanoid()


def _session(character, fps=100, seed=3):
    s = Session(character, clock=ManualClock(fps=fps))
    tcl = toolkit.make_interp(s)
    tcl.eval(f"olga::idle on -seed {seed}")
    return s, tcl


def _play(s, seconds, names):
    out = {n: [] for n in names}
    times = []
    for _ in range(int(round(seconds * s.clock.fps))):
        t = s.clock.advance()
        s.tick(t)
        times.append(t)
        for n in names:
            out[n].append(s.values[n])
    return np.asarray(times), {n: np.asarray(v) for n, v in out.items()}


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_blink_intervals_are_natural_and_irregular(seed):
    b = idle.Blinks(np.random.default_rng(seed))
    starts = b.group_starts(600.0)
    gaps = np.diff(starts)
    assert gaps.min() >= 2.0 - 1e-9 and gaps.max() <= 6.0 + 1e-9
    assert 2.8 < gaps.mean() < 4.5
    assert gaps.std() > 0.5  # irregular, not a metronome
    assert len(set(np.round(gaps, 3))) > 0.9 * len(gaps)
    # successive gaps barely correlated
    assert abs(np.corrcoef(gaps[:-1], gaps[1:])[0, 1]) < 0.3
    every = b.starts(600.0)
    assert 0.04 < (len(every) - len(starts)) / len(starts) < 0.25  # some double blinks


def test_blink_shape_closes_and_opens():
    s = np.linspace(-0.1, 0.5, 601)
    v = idle.blink_shape(s)
    assert v.min() == 0.0 and np.isclose(v.max(), 1.0)
    closed = s[v > 0.99]
    assert closed.min() == pytest.approx(idle.BLINK_CLOSE, abs=0.01)
    assert v[s > idle.BLINK_LENGTH + 1e-9].max() == 0.0


def test_idle_blinks_the_eyelids_in_the_session(body):
    s, _ = _session(body)
    times, v = _play(s, 20.0, ["eyelid_closure"])
    lid = v["eyelid_closure"]
    assert lid.max() == pytest.approx(100.0)  # full blinks (clamped to the range)
    shut = times[1:][(lid[1:] > 50) & (lid[:-1] <= 50)]  # closing crossings
    groups = shut[np.r_[True, np.diff(shut) > 1.0]]
    assert 3 <= len(groups) <= 10
    assert np.all(np.diff(groups) >= 1.9)
    # lids mostly open: a blink is short
    assert (lid > 50).mean() < 0.08


def test_idle_moves_head_eyes_and_breathes(body):
    s, _ = _session(body)
    names = ["neck_yaw", "neck_pitch", "neck_roll", "gaze_yaw", "gaze_pitch",
             "shoulder_left_roll", "shoulder_right_roll", "jaw_rotation"]
    _, v = _play(s, 12.0, names)
    for n in ["neck_yaw", "neck_pitch", "neck_roll"]:
        assert 0.1 < np.ptp(v[n]) < 5.0, n  # small, but there
        assert np.abs(np.diff(v[n])).max() < 0.1  # smooth drift, no jumps
    for n in ["gaze_yaw", "gaze_pitch"]:
        assert 0.2 < np.ptp(v[n]) < 6.0, n
    # breathing on the shoulders: about 14 a minute
    roll = v["shoulder_left_roll"]
    assert 0.3 < np.ptp(roll) <= 0.5 + 1e-9
    rising = np.sum((roll[1:] > 0.25) & (roll[:-1] <= 0.25))
    assert 2 <= rising <= 4
    assert np.ptp(v["jaw_rotation"]) == 0.0  # idle leaves the mouth to speech


def test_idle_is_not_scheduled_work(body):
    s, tcl = _session(body)
    assert tcl.eval("olga::idle") == "1"
    assert not s.busy()
    assert tcl.eval("olga::busy") == "0"
    tcl.eval("olga::traj jaw_rotation {0.2 10}")
    assert s.busy()
    _play(s, 0.3, [])
    assert not s.busy()


def test_headless_run_finishes_with_idle_on(tmp_path):
    from olga.headless import Headless

    script = tmp_path / "s.tcl"
    script.write_text("olga::idle on\nolga::traj jaw_rotation {0.5 10}\n")
    h = Headless(paths.CHARACTERS / "testhead.glb", fps=50)
    assert h.source(script) is None
    assert h.animate(limit=30) == 0
    assert h.session.now() == pytest.approx(0.5, abs=0.05)


def test_idle_auto_is_on_live_and_off_offline(body):
    live = Session(body, clock=RealClock())
    assert toolkit.make_interp(live).eval("olga::idle") == "1"
    assert idle.active(live)
    offline = Session(body, clock=ManualClock())
    assert toolkit.make_interp(offline).eval("olga::idle") == "0"
    assert not idle.active(offline)


def test_idle_off_fades_out_and_on_again(body):
    s, tcl = _session(body)
    _play(s, 3.0, [])
    tcl.eval("olga::idle off")
    _, v = _play(s, 2.0, ["neck_yaw", "eyelid_closure"])
    assert v["neck_yaw"][-50:].max() == 0.0 and v["eyelid_closure"][-50:].max() == 0.0
    assert np.abs(np.diff(v["neck_yaw"])).max() < 0.1  # faded, not cut
    assert s.mixer.channels(layer="idle") == []
    tcl.eval("olga::idle on")
    _, v = _play(s, 3.0, ["neck_yaw"])
    assert np.ptp(v["neck_yaw"]) > 0.05


def test_idle_survives_reset_stop_and_a_new_character(body):
    s, tcl = _session(body)
    _play(s, 1.0, [])
    tcl.eval("olga::reset")
    _, v = _play(s, 3.0, ["neck_yaw"])
    assert np.ptp(v["neck_yaw"]) > 0.05
    tcl.eval("olga::stop")
    _play(s, 1.0, [])
    tcl.eval("olga::traj jaw_rotation {0.1 3}")  # any change puts idle life back
    _, v = _play(s, 3.0, ["neck_yaw"])
    assert np.ptp(v["neck_yaw"]) > 0.05
    s.set_character(humanoid(arms=False))
    assert s.mixer.channels(layer="idle")


def test_idle_adds_to_what_else_plays(body):
    """Idle offsets ride on gestures and speech, and never push a parameter out of range."""
    s, tcl = _session(body)
    tcl.eval("olga::param neck_yaw 59.5")
    tcl.eval("olga::traj eyelid_closure {0.2 100}")
    _, v = _play(s, 15.0, ["neck_yaw", "eyelid_closure"])
    assert v["neck_yaw"].max() <= 60.0 and v["neck_yaw"].min() > 55
    assert v["eyelid_closure"][30:].min() == 100.0


def test_same_seed_same_life(body):
    a, _ = _session(body, seed=11)
    b, _ = _session(body, seed=11)
    c, _ = _session(body, seed=12)
    _, va = _play(a, 5.0, ["gaze_yaw", "eyelid_closure"])
    _, vb = _play(b, 5.0, ["gaze_yaw", "eyelid_closure"])
    _, vc = _play(c, 5.0, ["gaze_yaw", "eyelid_closure"])
    assert np.array_equal(va["gaze_yaw"], vb["gaze_yaw"])
    assert not np.array_equal(va["gaze_yaw"], vc["gaze_yaw"])


def test_testhead_blinks_and_nothing_else():
    from olga import charfile

    c = charfile.load(paths.CHARACTERS / "testhead.glb")
    curves = idle.Idle(0).curves({p.name: p for p in c.parameters})
    assert set(curves) == {"eyelid_closure"}
    s, _ = _session(c)
    _, v = _play(s, 8.0, ["eyelid_closure", "jaw_rotation"])
    assert v["eyelid_closure"].max() == 100.0 and np.ptp(v["jaw_rotation"]) == 0.0
