"""Trajectories and the layered mixer (olga.anim.trajectory, olga.anim.mixer)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from olga.anim.mixer import RELEASE, Mixer, MixerError
from olga.anim.track import Track
from olga.anim.trajectory import TAKEOVER, Trajectory, TrajectoryError, parse_keys, takeover
from olga.character import Parameter
from olga.errors import ParameterError


def params():
    return [
        Parameter("jaw_rotation", "deg", -3.0, 25.0, 0.0, "speech"),
        Parameter("mouth_width", "%", 0.0, 100.0, 0.0, "speech"),
        Parameter("bilabial_occlusion", "%", 0.0, 100.0, 0.0, "speech"),
        Parameter("eyelid_closure", "%", 0.0, 100.0, 0.0, "face"),
        Parameter("head_turn", "deg", -60.0, 60.0, 0.0, "body"),
    ]


@pytest.fixture
def mixer():
    return Mixer(params())


# ---------------------------------------------------------------------------- trajectories


def test_parse_keys_errors():
    with pytest.raises(TrajectoryError, match="odd number"):
        parse_keys([0, 1, 2])
    with pytest.raises(TrajectoryError, match="at least one"):
        parse_keys([])
    with pytest.raises(TrajectoryError, match="must increase: 0.5 after 1"):
        parse_keys([1, 0, 0.5, 3])
    with pytest.raises(TrajectoryError, match="cannot be negative"):
        parse_keys([-1, 0])


def test_linear_and_step():
    lin = Trajectory([0, 1, 2], [0, 10, 0], "linear")
    assert lin.at(0.5) == pytest.approx(5)
    assert lin.at(5) == 0 and lin.at(-1) == 0
    step = Trajectory([0, 1, 2], [0, 10, 4], "step")
    assert step.at(0.99) == 0 and step.at(1.0) == 10 and step.at(1.5) == 10 and step.at(3) == 4
    np.testing.assert_allclose(lin.at(np.array([0.0, 1.0, 1.5])), [0, 10, 5])


def test_smooth_passes_keys_without_overshoot():
    keys_t, keys_v = [0, 0.3, 0.5, 1.0, 1.2], [0, 20, 21, 5, 5]
    s = Trajectory(keys_t, keys_v, "smooth")
    np.testing.assert_allclose(s.at(np.array(keys_t)), keys_v, atol=1e-9)
    t = np.linspace(0, 1.2, 2001)
    v = s.at(t)
    # monotone between keys: never outside the two neighbouring keys
    for i in range(len(keys_t) - 1):
        t0, v0, t1, v1 = keys_t[i], keys_v[i], keys_t[i + 1], keys_v[i + 1]
        seg = v[(t >= t0) & (t <= t1)]
        assert seg.min() >= min(v0, v1) - 1e-9 and seg.max() <= max(v0, v1) + 1e-9
    # eases in and out: zero velocity at both ends
    assert abs(s.at(1e-4) - s.at(0)) < 1e-2 and abs(s.at(1.2) - s.at(1.2 - 1e-4)) < 1e-2


def test_takeover_starts_from_current():
    tr = takeover([0.5, 20], current=7.0)
    assert tr.at(0) == 7.0 and tr.at(0.5) == 20
    tr0 = takeover([0, 20, 1, 0], current=7.0)
    assert tr0.at(0) == pytest.approx(7.0)
    assert tr0.at(TAKEOVER) == pytest.approx(tr0._curve(np.array([TAKEOVER]))[0])
    assert takeover([0, 20], current=7.0, interp="step").at(0) == 20  # a step jumps


# ---------------------------------------------------------------------------- the mixer


def test_trajectory_plays_and_leaves_last_value(mixer):
    ch = mixer.trajectory("jaw_rotation", [0.5, 20, 1.0, 10], 2.0)
    assert mixer.values(2.0)["jaw_rotation"] == 0
    assert mixer.values(2.5)["jaw_rotation"] == pytest.approx(20)
    assert mixer.busy(2.9)
    assert mixer.values(3.2)["jaw_rotation"] == pytest.approx(10)
    assert not mixer.busy(3.2)
    assert mixer.base["jaw_rotation"] == pytest.approx(10)
    assert ch not in mixer.channels()


def test_new_trajectory_takes_over_without_jump(mixer):
    mixer.trajectory("jaw_rotation", [1.0, 20], 0.0)
    before = mixer.values(0.5)["jaw_rotation"]
    mixer.trajectory("jaw_rotation", [0, 0, 0.5, 0], 0.5)  # first key at 0: blended
    after = mixer.values(0.5)["jaw_rotation"]
    assert after == pytest.approx(before)
    samples = [mixer.values(t)["jaw_rotation"] for t in np.arange(0.5, 1.2, 0.005)]
    assert max(abs(np.diff(samples))) < 1.0  # no jump, only motion
    assert samples[-1] == pytest.approx(0)


def test_unknown_things_are_named(mixer):
    with pytest.raises(ParameterError, match="jaw_rotation"):
        mixer.trajectory("jaw", [0, 1], 0)
    with pytest.raises(MixerError, match='bad mode "mul": must be set or add'):
        mixer.trajectory("jaw_rotation", [0, 1], 0, mode="mul")
    with pytest.raises(MixerError, match="must be linear, smooth, or step"):
        mixer.trajectory("jaw_rotation", [0, 1], 0, interp="cubic")


def test_values_are_clamped(mixer):
    mixer.trajectory("jaw_rotation", [0.1, 500], 0)
    mixer.trajectory("mouth_width", [0.1, -50], 0, mode="add", layer="expression")
    v = mixer.values(0.2)
    assert v["jaw_rotation"] == 25.0 and v["mouth_width"] == 0.0


def test_higher_priority_set_wins_and_release_is_smooth(mixer):
    mixer.trajectory("head_turn", [0.1, 10, 5, 10], 0, layer="gesture")
    mixer.trajectory("head_turn", [0.1, 40, 1, 40], 0, layer="expression")
    assert mixer.values(0.5)["head_turn"] == pytest.approx(40)
    # the expression trajectory ends above a gesture still playing: it fades out, no jump
    vals = [mixer.values(t)["head_turn"] for t in np.arange(0.9, 1.6, 0.01)]
    assert vals[-1] == pytest.approx(10)
    assert max(abs(np.diff(vals))) < 3.0


def test_smile_widens_mouth_while_speaking_and_p_still_closes(mixer):
    speech = {
        "mouth_width": Track([0, 0.2, 0.4], [20, 30, 20]),
        "bilabial_occlusion": Track([0, 0.15, 0.2, 0.25, 0.4], [0, 0, 100, 0, 0]),
    }
    mixer.trajectory("mouth_width", [0.1, 25], 0.0, mode="add", layer="expression")  # a smile
    # an expression that tries to part the lips, with a high priority and as an offset
    mixer.trajectory("bilabial_occlusion", [0.1, 0], 0.0, layer="expression", priority=99)
    mixer.trajectory("bilabial_occlusion", [0.1, -60], 0.0, mode="add", layer="expression")
    mixer.add_tracks(speech, start=1.0)
    v = mixer.values(1.2)  # the /p/
    assert v["bilabial_occlusion"] == pytest.approx(100)
    assert v["mouth_width"] == pytest.approx(30 + 25)  # speech width plus the smile
    after = mixer.values(2.0)  # speech over: the smile stays
    assert after["mouth_width"] == pytest.approx(25)
    assert not mixer.busy(2.0)


def test_tracks_fade_in_and_out(mixer):
    chans = mixer.add_tracks({"jaw_rotation": Track([0, 1], [10, 10])}, start=5.0, fade=0.2)
    assert mixer.values(4.7)["jaw_rotation"] == 0
    assert 0 < mixer.values(4.9)["jaw_rotation"] < 10
    assert mixer.values(5.5)["jaw_rotation"] == pytest.approx(10)
    assert 0 < mixer.values(6.1)["jaw_rotation"] < 10
    assert mixer.values(6.3)["jaw_rotation"] == 0
    assert not set(chans) & set(mixer.channels())


def test_cancel_freezes_where_it_is(mixer):
    mixer.trajectory("jaw_rotation", [1, 20], 0)
    mixer.trajectory("mouth_width", [1, 40], 0, mode="add", layer="expression")
    mid_jaw = mixer.values(0.5)["jaw_rotation"]
    assert mixer.cancel("jaw_rotation", 0.5) == 1
    assert mixer.cancel("mouth_width", 0.5) == 1
    later = mixer.values(3.0)
    assert later["jaw_rotation"] == pytest.approx(mid_jaw)
    assert later["mouth_width"] == pytest.approx(20)
    assert not mixer.busy(3.0)


def test_set_base_checks_and_drops_trajectories(mixer):
    mixer.trajectory("jaw_rotation", [1, 20], 0)
    mixer.set_base("jaw_rotation", 5)
    assert mixer.values(0.5)["jaw_rotation"] == 5
    with pytest.raises(ParameterError, match="outside its range"):
        mixer.set_base("jaw_rotation", 90)


def test_stop_fades_a_layer(mixer):
    mixer.add_tracks({"jaw_rotation": Track([0, 10], [12, 12])}, start=0.0, fade=0.0)
    assert mixer.values(1.0)["jaw_rotation"] == 12
    mixer.stop("speech", 1.0)
    assert mixer.values(1.0 + RELEASE + 0.01)["jaw_rotation"] == 0
    assert not mixer.busy(1.0 + RELEASE + 0.01)


def test_add_offset_ending_on_zero_goes_away(mixer):
    mixer.trajectory("eyelid_closure", [0.05, 100, 0.15, 0], 0, mode="add", layer="idle")  # blink
    assert mixer.values(0.05)["eyelid_closure"] == 100
    assert mixer.values(0.2)["eyelid_closure"] == 0
    assert mixer.channels() == []


# ---------------------------------------------------------------------------- property


PARAMS = params()
NAMES = [p.name for p in PARAMS]
ops = st.one_of(
    st.tuples(
        st.just("traj"), st.sampled_from(NAMES),
        st.lists(st.tuples(st.floats(0.001, 2.0), st.floats(-500, 500)), min_size=1, max_size=5),
        st.sampled_from(["linear", "smooth", "step"]), st.sampled_from(["set", "add"]),
        st.sampled_from(["gesture", "expression", "idle", "speech", "custom"]),
        st.one_of(st.none(), st.floats(-100, 100)),
    ),
    st.tuples(st.just("tracks"), st.sampled_from(NAMES),
              st.lists(st.floats(-300, 300), min_size=1, max_size=6), st.sampled_from(["set", "add"])),
    st.tuples(st.just("cancel"), st.sampled_from(NAMES)),
    st.tuples(st.just("stop"), st.sampled_from(["gesture", "expression", "speech", "idle"])),
    st.tuples(st.just("base"), st.sampled_from(NAMES), st.floats(0, 1)),
)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 0.5), ops), min_size=1, max_size=25))
def test_no_parameter_ever_leaves_its_range(steps):
    """Any random sequence of overlapping trajectories, tracks, cancels and stops."""
    m = Mixer(PARAMS)
    by_name = {p.name: p for p in PARAMS}
    t = 0.0
    for dt, op in steps:
        t += dt
        kind = op[0]
        if kind == "traj":
            _, name, pairs, interp, mode, layer, priority = op
            times = np.cumsum([p[0] for p in pairs])
            keys = [x for tt, (_, v) in zip(times, pairs, strict=True) for x in (tt, v)]
            m.trajectory(name, keys, t, interp=interp, mode=mode, layer=layer, priority=priority)
        elif kind == "tracks":
            _, name, values, mode = op
            m.add_tracks({name: Track(np.arange(len(values)) * 0.1, values)}, t, mode=mode)
        elif kind == "cancel":
            m.cancel(op[1], t)
        elif kind == "stop":
            m.stop(op[1], t)
        else:
            p = by_name[op[1]]
            m.set_base(op[1], p.min + op[2] * (p.max - p.min))
        for tt in (t, t + 0.013, t + 0.1):
            for name, v in m.values(tt).items():
                p = by_name[name]
                assert math.isfinite(v) and p.min <= v <= p.max, (name, v)
    end = t + 10.0
    m.values(end)
    assert not m.busy(end)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.floats(0.01, 1.0), st.floats(-100, 100)), min_size=1, max_size=6),
       st.sampled_from(["linear", "smooth", "step"]), st.floats(-50, 50),
       st.lists(st.floats(-0.5, 5.0), min_size=1, max_size=20))
def test_scalar_and_array_evaluation_agree(pairs, interp, current, ts):
    """The animation loop's one-time path gives what the vectorised path gives."""
    times = np.cumsum([p[0] for p in pairs])
    keys = [x for tt, (_, v) in zip(times, pairs, strict=True) for x in (tt, v)]
    for first_at_zero in (False, True):
        k = list(keys)
        if first_at_zero:
            k[0] = 0.0
        tr = takeover(k, current, interp)
        np.testing.assert_allclose([tr.at(float(t)) for t in ts], tr.at(np.array(ts)),
                                   rtol=1e-9, atol=1e-9)


def test_rebind_keeps_held_values_and_channels_of_parameters_that_remain(mixer):
    """The deformation editor changes a character's parameters while it plays."""
    mixer.set_base("jaw_rotation", 20.0)
    mixer.set_base("eyelid_closure", 40.0)
    mixer.trajectory("mouth_width", [0, 0, 1, 80], 0.0)
    edited = params()
    edited[0] = Parameter("jaw_rotation", "deg", -3.0, 15.0, 0.0, "speech")  # narrower range
    del edited[3]  # eyelid_closure removed
    edited.append(Parameter("smile", "%", 0.0, 100.0, 0.0, "face"))
    mixer.rebind(edited)
    values = mixer.values(0.5)
    assert values["jaw_rotation"] == 15.0  # clamped to the new range
    assert 0 < values["mouth_width"] < 80  # the trajectory plays on
    assert values["smile"] == 0.0 and "eyelid_closure" not in values
    with pytest.raises(ParameterError):
        mixer.param("eyelid_closure")
