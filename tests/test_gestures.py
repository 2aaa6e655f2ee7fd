"""The gesture and expression templates of tcl/lib: their trajectories (timing, peaks, return to
neutral), effort, pointing by inverse kinematics, speech marks, graceful degradation on
characters without some parameters, and ranges under random overlapping sequences.

Played on a manual clock at 100 frames per second, idle life off (the default offline).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rigs import humanoid

from olga import paths, toolkit
from olga.anim import ik
from olga.anim.clock import ManualClock
from olga.anim.track import Track
from olga.session import Session

FPS = 100
TEMPLATES = ["point", "wave", "nod", "shake", "shrug", "beat", "think", "listen", "lookat",
             "blink", "smile", "surprise", "frown", "sad", "neutral"]


@pytest.fixture(scope="module")
def body():
    return humanoid()


class Stage:
    """A session on a manual clock with an interpreter; ``play`` samples parameter values."""

    def __init__(self, character):
        self.session = Session(character, clock=ManualClock(fps=FPS))
        self.tcl = toolkit.make_interp(self.session)
        assert self.tcl.eval("olga::idle") == "0"

    def eval(self, script: str) -> str:
        return self.tcl.eval(script)

    def play(self, seconds: float, names=None):
        s = self.session
        names = list(s.mixer.order if names is None else names)
        times, rows = [], []
        for _ in range(int(round(seconds * FPS))):
            t = s.clock.advance()
            s.tick(t)
            times.append(t - self.t0)
            rows.append([s.values[n] for n in names])
        table = np.asarray(rows, dtype=np.float64).reshape(len(rows), len(names))
        return np.asarray(times), dict(zip(names, table.T, strict=True))

    def start(self, script: str) -> float:
        self.t0 = self.session.now()
        return float(self.eval(script))

    def neutral(self, name: str) -> float:
        return self.session.character.param(name).neutral


@pytest.fixture
def stage(body):
    return Stage(body)


def _all_back(stage, names=None, tol=1e-6):
    values = stage.session.values
    for n in names or values:
        assert abs(values[n] - stage.neutral(n)) < tol, f"{n} did not come back: {values[n]}"


# ---------------------------------------------------------------------------- help


def test_help_lists_every_template_with_usage(stage):
    listing = stage.eval("olga::help")
    for name in TEMPLATES:
        assert f"olga::{name}" in listing
        text = stage.eval(f"olga::help {name}")
        assert text.startswith(f"olga::{name}")
    assert "-effort e" in stage.eval("olga::help point")
    assert "-intensity f" in stage.eval("olga::help smile")


def test_templates_are_global_commands(stage):
    for name in TEMPLATES:
        assert stage.eval(f"namespace origin {name}") == f"::olga::{name}"


def test_bad_options_are_tcl_errors(stage):
    r = stage.tcl.evaluate("nod -tims 3")
    assert r.code == 1 and 'bad option "-tims": must be' in r.result
    r = stage.tcl.evaluate("point nowhere")
    assert r.code == 1 and 'bad target "nowhere"' in r.result
    r = stage.tcl.evaluate("blink -eye middle")
    assert r.code == 1 and "must be both, left, or right" in r.result
    r = stage.tcl.evaluate("smile -intensity lots")
    assert r.code == 1 and "intensity" in r.result


@pytest.mark.parametrize("gesture", ["nod", "shake", "shrug", "beat", "wave", "think", "listen",
                                     "blink", "lookat {20 10} -hold 0", "point {300 0 400}"])
@pytest.mark.parametrize("seconds", ["0.01", "0.05", "0.2"])
def test_any_positive_duration_makes_a_gesture_that_comes_back(stage, gesture, seconds):
    """Short gestures keep their keys in order (a 0.05 s wave, a quick shake, think with
    ``-duration`` under twice its ``-onset``, lookat ``-hold 0`` once failed with
    "trajectory times must increase") and end where they started."""
    length = stage.start(f"{gesture} -duration {seconds}")
    stage.play(length + 0.1)
    _all_back(stage, tol=1e-5)


@pytest.mark.parametrize("value, words", [("0", "more than 0"), ("-1", "more than 0"),
                                          ("1e9", "at most 3600"), ("nan", "finite number")])
def test_a_duration_out_of_range_is_refused_in_tcl_words(stage, value, words):
    for gesture in ("nod", "wave", "think", "lookat {20 10}"):
        r = stage.tcl.evaluate(f"{gesture} -duration {value}")
        assert r.code == 1 and words in r.result and "-duration" in r.result, (gesture, r.result)
        assert not stage.session.busy()
    r = stage.tcl.evaluate("think -onset -0.5")
    assert r.code == 1 and "for -onset" in r.result


# ---------------------------------------------------------------------------- head


def test_nod_timing_peaks_and_return(stage):
    length = stage.start("nod -times 2 -amplitude 10 -duration 0.5 -effort 0.5")
    t, v = stage.play(length + 0.2, ["neck_pitch", "neck_yaw"])
    pitch = v["neck_pitch"]
    speed = 0.6 + 0.9 * 0.5
    assert length == pytest.approx(2 * 0.5 / speed + 0.15)
    first = t[np.argmin(pitch)]
    assert first == pytest.approx(0.45 * 0.5 / speed, abs=0.02)  # the first nod is the deepest
    assert pitch.min() == pytest.approx(-10.0, abs=0.3)
    assert pitch.max() > 1.0  # rebounds a little up
    assert np.ptp(v["neck_yaw"]) == 0.0
    _all_back(stage, ["neck_pitch"])
    assert not stage.session.busy()


def test_shake_swings_both_ways_and_returns(stage):
    length = stage.start("shake -times 3 -amplitude 12")
    _, v = stage.play(length + 0.1, ["neck_yaw", "eyebrow_shape"])
    yaw = v["neck_yaw"]
    assert yaw.max() == pytest.approx(12, abs=0.5) and yaw.min() < -8
    crossings = np.sum(np.diff(np.sign(yaw[np.abs(yaw) > 0.5])) != 0)
    assert crossings >= 5
    assert v["eyebrow_shape"].min() < -20  # the brows frown meanwhile
    _all_back(stage)


def test_effort_changes_the_movement_not_only_its_size(stage):
    def nod(effort):
        stage.session.mixer.reset()
        stage.start(f"nod -times 1 -effort {effort}")
        t, v = stage.play(1.5, ["neck_pitch"])
        return t[np.argmin(v["neck_pitch"])], v["neck_pitch"].min(), v["neck_pitch"].max()

    t_low, low, up_low = nod(0.1)
    t_high, high, up_high = nod(0.9)
    assert t_high < 0.7 * t_low  # faster
    assert high < 1.3 * low  # deeper (negative)
    assert up_high > 1.5 * up_low  # more rebound


def test_effort_point_rises_faster_and_overshoots(stage):
    def point(effort):
        stage.session.mixer.reset()
        pose = dict(_pairs(stage.eval(f"olga::armpose right -extend {0.95 + 0.04 * effort} -- forward")))
        stage.start(f"point forward -effort {effort} -hold 0.5 -look 0")
        t, v = stage.play(0.9, ["shoulder_right_pitch"])
        goal = pose["shoulder_right_pitch"]
        reach = t[np.argmax(v["shoulder_right_pitch"] >= 0.9 * goal)]
        return reach, v["shoulder_right_pitch"].max() / goal

    slow, over_low = point(0.1)
    fast, over_high = point(0.9)
    assert fast < 0.6 * slow
    assert over_low < 1.01 and over_high > 1.1


def _pairs(s: str):
    words = s.split()
    return [(words[i], float(words[i + 1])) for i in range(0, len(words), 2)]


# ---------------------------------------------------------------------------- arms


@pytest.mark.parametrize("target", ["right", "forward", "up", "{-30 20}", "{-400 1500 500}"])
def test_point_brings_the_hand_tip_onto_the_line(stage, target):
    c = stage.session.character
    length = stage.start(f"point {target} -duration 0.5 -hold 1.0")
    stage.play(0.9)  # risen, holding
    arm = ik.cached(c, "arm", "right")
    tip = stage.session.vertices[c.landmarks["hand_tip_right"]].astype(np.float64)
    words = target.strip("{}").split()
    if len(words) == 3:
        point = np.asarray([float(w) for w in words])
        assert ik.distance_to_ray(tip, arm.shoulder, point - arm.shoulder) < 5.0
        assert np.linalg.norm(tip - arm.shoulder) < np.linalg.norm(point - arm.shoulder)
    else:
        d = ik.DIRECTIONS[words[0]] if len(words) == 1 else ik.direction(*map(float, words))
        assert ik.distance_to_ray(tip, arm.shoulder, d) < 5.0
    values = stage.session.values
    assert values["index_right_curl"] < 5  # the index finger out
    assert abs(values["shoulder_left_pitch"]) < 1e-9  # the other arm stays down
    stage.play(length - 0.9 + 0.1)
    _all_back(stage)
    assert not stage.session.busy()


def test_point_chooses_the_arm_on_the_targets_side(stage):
    stage.start("point left -hold 0.2")
    stage.play(0.6)
    v = stage.session.values
    assert v["shoulder_left_roll"] > 30 and abs(v["shoulder_right_roll"]) < 1e-9


def test_point_looks_at_the_target_and_back(stage):
    length = stage.start("point right -hold 0.8")
    _, v = stage.play(length + 0.1, ["gaze_yaw", "neck_yaw"])
    assert v["gaze_yaw"].min() < -5 and v["neck_yaw"].min() < -5  # to the character's right
    _all_back(stage, ["gaze_yaw", "neck_yaw"])


def test_point_at_a_named_target_and_a_landmark(stage):
    stage.eval("olga::target oven {-500 1200 500}")
    assert stage.eval("olga::target oven") == "-500.0 1200.0 500.0"
    stage.start("point oven -hold 0.3")
    stage.play(0.7)
    c = stage.session.character
    arm = ik.cached(c, "arm", "right")
    tip = stage.session.vertices[c.landmarks["hand_tip_right"]].astype(np.float64)
    assert ik.distance_to_ray(tip, arm.shoulder, np.array([-500, 1200, 500]) - arm.shoulder) < 5
    stage.play(3.0)
    stage.start("point hand_tip_left -hold 0.1")  # a landmark: the other hand
    stage.play(3.0)
    _all_back(stage)


def test_wave_oscillates_and_returns(stage):
    length = stage.start("wave -times 3")
    t, v = stage.play(length + 0.1)
    c = stage.session.character
    assert v["shoulder_right_roll"].max() > 40 or v["shoulder_right_pitch"].max() > 40
    assert v["elbow_right"].max() > 40  # the forearm up
    names = [n for n in v if n.startswith(("shoulder_right", "wrist_right"))]
    swing = max(names, key=lambda n: np.ptp(v[n][(t > 0.7) & (t < length - 0.7)]))
    mid = v[swing][(t > 0.7) & (t < length - 0.7)]
    crossings = np.sum(np.diff(np.sign(mid - mid.mean())) != 0)
    assert crossings >= 4
    assert np.ptp(v["shoulder_left_pitch"]) == 0.0
    _all_back(stage)
    del c


def test_shrug_beat_think_listen_come_back(stage):
    for script, moved in [("shrug", ["elbow_left", "elbow_right", "eyebrow_raise"]),
                          ("beat", ["neck_pitch", "eyebrow_raise", "elbow_right"]),
                          ("think", ["gaze_yaw", "elbow_right", "eyebrow_shape"]),
                          ("listen", ["neck_roll", "eyebrow_raise", "smile"])]:
        length = stage.start(script)
        _, v = stage.play(length + 0.1)
        for n in moved:
            assert np.ptp(v[n]) > 2.0, (script, n)
        _all_back(stage)
        assert not stage.session.busy(), script


def test_think_brings_the_hand_near_the_chin(stage):
    c = stage.session.character
    stage.start("think -duration 3")
    stage.play(1.2)
    tip = stage.session.vertices[c.landmarks["hand_tip_right"]]
    nose = stage.session.vertices[c.landmarks["nose_tip"]]
    assert np.linalg.norm(tip - nose) < 200  # up at the face (the humanoid's head is 260 mm)


# ---------------------------------------------------------------------------- gaze, blink


def test_lookat_eyes_first_then_head(stage):
    length = stage.start("lookat {40 10} -duration 0.6")
    t, v = stage.play(length + 0.3, ["gaze_yaw", "neck_yaw", "gaze_pitch"])
    early = np.searchsorted(t, 0.15)
    assert v["gaze_yaw"][early] > 10 and v["neck_yaw"][early] < 0.3 * v["gaze_yaw"][early]
    assert v["neck_yaw"][-1] > v["gaze_yaw"][-1] > 0  # the head took most of the turn
    gaze = ik.cached(stage.session.character, "gaze")
    looking = gaze.looking(stage.session.values)
    assert np.degrees(np.arccos(looking @ ik.direction(40, 10))) < 4  # ~parallel (far target)
    stage.play(2.0)
    assert stage.session.values["neck_yaw"] == pytest.approx(v["neck_yaw"][-1])  # it stays


def test_lookat_hold_looks_back(stage):
    length = stage.start("lookat right -hold 0.5")
    stage.play(length + 0.1)
    _all_back(stage, ["gaze_yaw", "neck_yaw", "gaze_pitch", "neck_pitch"])


def test_lookat_camera_looks_forward(stage):
    stage.start("lookat {-30 0}")
    stage.play(1.0)
    stage.start("lookat camera")
    stage.play(1.0)
    v = stage.session.values
    assert abs(v["neck_yaw"]) < 1.0 and abs(v["gaze_yaw"]) < 1.5


def test_blink_closes_and_opens(stage):
    stage.start("blink")
    t, v = stage.play(0.4, ["eyelid_closure"])
    lid = v["eyelid_closure"]
    assert lid.max() == pytest.approx(100.0, abs=0.5)
    assert 0.05 <= t[np.argmax(lid)] <= 0.12
    assert lid[t > 0.26].max() < 1e-6


# ---------------------------------------------------------------------------- expressions


def test_smile_reaches_intensity_stays_and_neutral_removes_it(stage):
    stage.start("smile -intensity 0.8")
    t, v = stage.play(1.0, ["smile", "mouth_width"])
    assert v["smile"][np.searchsorted(t, 0.3)] == pytest.approx(76.0, abs=0.5)
    assert v["smile"][-1] == pytest.approx(76.0)
    assert not stage.session.busy()  # a held expression is not scheduled work
    stage.start("neutral")
    stage.play(0.5)
    _all_back(stage)


def test_expression_duration_fades_back_by_itself(stage):
    length = stage.start("surprise -duration 1.5")
    assert length == pytest.approx(1.5)
    t, v = stage.play(1.7, ["eyebrow_raise", "jaw_rotation"])
    assert v["eyebrow_raise"].max() == pytest.approx(95.0, abs=0.5)
    assert v["jaw_rotation"].max() == pytest.approx(9.0, abs=0.2)
    _all_back(stage)


def test_a_new_expression_replaces_the_old_one_smoothly(stage):
    stage.start("smile")
    stage.play(0.5)
    stage.start("sad")
    _, v = stage.play(0.6, ["smile", "eyebrow_shape"])
    assert v["smile"][-1] == pytest.approx(0.0, abs=1e-6) and v["eyebrow_shape"][-1] > 80
    assert np.abs(np.diff(v["smile"])).max() < 10  # no jump


def test_expression_adds_to_speech_and_the_closure_still_closes(stage):
    mixer, t0 = stage.session.mixer, stage.session.now()
    times = np.linspace(0, 1, 11)
    mixer.add_tracks({"mouth_width": Track(times, np.full(11, 20.0)),
                      "bilabial_occlusion": Track(times, np.full(11, 100.0))}, t0)
    stage.start("smile -onset 0.2")
    stage.play(0.5)
    v = stage.session.values
    assert v["mouth_width"] == pytest.approx(60.0)  # speech 20 + the smile's 40
    assert v["bilabial_occlusion"] == pytest.approx(100.0)


def test_user_defined_expression(stage):
    stage.eval("olga::expression smirk {smile 40 eyebrow_raise -20}")
    assert stage.eval("olga::expression smirk") == "smile 40 eyebrow_raise -20"
    assert "olga::smirk" not in stage.eval("olga::help")  # undocumented until olga::doc
    stage.start("smirk -intensity 0.5")
    stage.play(0.5)
    assert stage.session.values["smile"] == pytest.approx(20.0)


def test_example_user_gesture_file(stage):
    stage.eval(f"source {paths.TCL / 'examples' / 'my_gesture.tcl'}")
    assert "greet" in stage.eval("olga::help")
    length = stage.start("greet -effort 0.8")
    _, v = stage.play(length + 0.2)
    assert np.ptp(v["neck_pitch"]) > 3 and np.ptp(v["smile"]) > 10
    assert not stage.session.busy()


# ---------------------------------------------------------------------------- speech marks


def test_say_marks_start_gestures_on_their_word(body):
    pytest.importorskip("espeakng_loader")
    from olga.video import Soundtrack

    stage = Stage(body)
    stage.session.soundtrack = Soundtrack()
    stage.eval("set ::when {}")
    stage.t0 = stage.session.now()
    stage.eval("""olga::say "Look at <mark name='m1'/>this oven." """
               """-marks {m1 {lappend ::when [olga::time]; point right}}""")
    t, v = stage.play(3.0, ["shoulder_right_roll", "jaw_rotation"])
    when = float(stage.eval("lindex $::when 0"))
    assert 0.15 < when < 1.0  # after "Look at"
    moving = t[np.argmax(np.abs(v["shoulder_right_roll"]) > 0.5)]
    assert moving == pytest.approx(when, abs=0.05)
    assert np.ptp(v["jaw_rotation"]) > 1  # and it spoke


# ---------------------------------------------------------------------------- degradation


@pytest.mark.parametrize("name", ["testhead.glb", "human.glb"])
def test_heads_run_every_template(name):
    """The test head (jaw, lips, eyelids) and the human head (a face and a neck, no arms)."""
    from olga import charfile

    if not (paths.CHARACTERS / name).exists():
        pytest.skip(f"no {name}")
    stage = Stage(charfile.load(paths.CHARACTERS / name))
    for name in TEMPLATES:
        script = f"{name} right" if name in ("point", "lookat") else name
        length = stage.start(script)
        stage.play(min(length, 3.0) + 0.1)
    stage.start("neutral")
    stage.play(0.5)
    assert stage.eval("olga::hasparam elbow_right") == "0"
    values = stage.session.values
    for n in values:
        if not n.startswith(("gaze_", "neck_")):  # the last lookat stays
            assert abs(values[n] - stage.neutral(n)) < 1e-6, n


def _moving(values: dict) -> set[str]:
    return {n for n, v in values.items() if np.ptp(v) > 1e-6}


def test_armless_character_points_with_the_head():
    stage = Stage(humanoid(arms=False))
    assert stage.eval("olga::hasparam elbow_right") == "0"
    length = stage.start("point right -hold 0.5")
    _, v = stage.play(length / 2, ["neck_yaw"])
    assert v["neck_yaw"].min() < -10
    stage.play(length / 2 + 0.5)
    length = stage.start("wave")  # no arm to wave: the head rocks instead
    _, v = stage.play(length + 0.5)
    assert _moving(v) == {"neck_roll"} and v["neck_roll"].max() > 3 and v["neck_roll"].min() < -3
    assert stage.tcl.background_errors == 0
    _all_back(stage)


def test_headless_character_without_neck_or_gaze():
    """Without neck and eyes, looking and nodding move nothing (and fail nothing); the other
    gestures play on what the character has and come back."""
    stage = Stage(humanoid(neck=False, gaze=False))
    arm = {"elbow_right", "shoulder_right_pitch", "shoulder_right_roll", "shoulder_right_yaw"}
    moved = {}
    for script in ["lookat right", "nod", "shake", "point right", "think", "listen"]:
        length = stage.start(script)
        assert length > 0.3, script
        _, v = stage.play(min(length, 3.0) + 0.1)
        moved[script] = _moving(v)
    assert moved["lookat right"] == set() and moved["nod"] == set()
    assert not any(n.startswith(("neck_", "gaze_")) for ns in moved.values() for n in ns)
    assert arm <= moved["point right"] and arm <= moved["think"]
    assert {"smile", "eyebrow_raise"} <= moved["listen"]
    assert stage.tcl.background_errors == 0
    stage.play(2.0)
    _all_back(stage)


# ---------------------------------------------------------------------------- ranges


_STEPS = st.lists(
    st.tuples(
        st.sampled_from([
            "point right", "point left -effort 1", "point {-20 40} -hold 0.2", "point up",
            "point {300 1700 400}", "wave -effort 1", "nod -effort 1 -amplitude 40",
            "shake -amplitude 50", "shrug -intensity 2", "beat -arm both -effort 1", "think",
            "listen -intensity 3", "lookat {60 -40}", "lookat camera -hold 0.2",
            "blink", "smile -intensity 2", "surprise -intensity 3", "frown", "sad -duration 1",
            "neutral", "speech"]),
        st.floats(0.0, 0.8)),
    min_size=1, max_size=8)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(steps=_STEPS, seed=st.integers(0, 1000))
def test_no_parameter_leaves_its_range(body, steps, seed):
    """Random overlapping gestures, expressions, speech-like tracks and idle life: every value
    every frame is within its parameter's range, and the mesh evaluates."""
    stage = Stage(body)
    stage.eval(f"olga::idle on -seed {seed}")
    rng = np.random.default_rng(seed)
    params = body.parameters
    lo = np.array([p.min for p in params])
    hi = np.array([p.max for p in params])
    names = [p.name for p in params]
    stage.t0 = stage.session.now()
    for script, wait in steps:
        if script == "speech":
            times = np.linspace(0, 0.6, 13)
            tracks = {n: Track(times, rng.uniform(-150, 250, 13))
                      for n in ("jaw_rotation", "mouth_width", "bilabial_occlusion", "smile")}
            stage.session.mixer.add_tracks(tracks, stage.session.now())
        else:
            stage.eval(script)
        _, v = stage.play(wait, names)
        if v[names[0]].size:
            values = np.stack([v[n] for n in names], axis=1)
            assert np.all(values >= lo - 1e-9) and np.all(values <= hi + 1e-9)
    _, v = stage.play(1.0, names)
    values = np.stack([v[n] for n in names], axis=1)
    assert np.all(values >= lo - 1e-9) and np.all(values <= hi + 1e-9)
    assert np.all(np.isfinite(stage.session.vertices))


def test_say_marks_must_be_pairs(body):
    stage = Stage(body)
    r = stage.tcl.evaluate("olga::say \"a <mark name='m'/>b\" -marks {m}")
    assert r.code == 1 and "pairs" in r.result


@pytest.mark.parametrize("character", ["olga.glb", "human.glb", "testhead.glb"])
def test_showcase_runs_headless_without_errors(character):
    pytest.importorskip("espeakng_loader")
    from olga.headless import Headless

    path = paths.CHARACTERS / character
    if not path.exists():
        pytest.skip(f"no {character}")
    h = Headless(path, fps=25)
    out = []
    h.interp.write = lambda chan, text: out.append((chan, text))
    assert h.source(paths.TCL / "examples" / "showcase.tcl") is None
    assert h.animate(limit=60) == 0
    assert not [text for chan, text in out if chan == "stderr"], out
    assert 12.0 < h.session.now() < 40.0


def test_a_gesture_that_interrupts_another_ends_where_the_first_would(stage):
    stage.start("point right -hold 1")
    stage.play(0.4)  # rising
    stage.start("point up -hold 0.3")
    stage.play(0.3)
    stage.start("lookat {30 0}")  # stays
    stage.play(0.2)
    length = stage.start("point forward -hold 0.2")
    stage.play(length + 0.2)
    v = stage.session.values
    for name in ("shoulder_right_pitch", "shoulder_right_roll", "elbow_right", "index_right_curl"):
        assert abs(v[name]) < 1e-6, name
    assert v["neck_yaw"] > 5  # the lookat's goal, not where the head was when point started
