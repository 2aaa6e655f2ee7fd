"""Olga (characters/olga.glb): the paper's full parameter set and its guarantees.

Millimetres, degrees; see docs/parameters.md.
"""

from __future__ import annotations

import charchecks as cc
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from olga import charfile

SPEECH = ("jaw_rotation", "mouth_width", "lip_rounding", "lip_protrusion",
          "labiodental_occlusion", "bilabial_occlusion", "tongue_tip_elevation")
FACE = ("eyelid_closure", "eyelid_closure_left", "eyelid_closure_right", "smile",
        "eyebrow_raise", "eyebrow_shape", "gaze_yaw", "gaze_pitch")
NECK = ("neck_yaw", "neck_pitch", "neck_roll")
LANDMARKS = ("upper_lip_center", "lower_lip_center", "mouth_corner_left", "mouth_corner_right",
             "upper_incisor_edge", "tongue_tip", "palate_target", "eye_left", "eye_right",
             "nose_tip", "hand_tip_left", "hand_tip_right")


@pytest.fixture(scope="module")
def olga():
    return charfile.load(cc.CHARACTERS / "olga.glb")


def test_olga_has_the_standard_parameters(olga):
    names = set(olga.parameter_names)
    body = {f"{j}_{s}_{a}" for j, axes in (("shoulder", ("pitch", "yaw", "roll")),
                                          ("wrist", ("pitch", "yaw")))
            for s in ("left", "right") for a in axes}
    body |= {f"elbow_{s}" for s in ("left", "right")}
    body |= {f"{g}_{s}_curl" for g in ("thumb", "index", "fingers") for s in ("left", "right")}
    missing = (set(SPEECH) | set(FACE) | set(NECK) | body) - names
    assert not missing
    assert olga.param("jaw_rotation").unit == "deg"
    for n in SPEECH[1:]:
        assert olga.param(n).unit == "%" and olga.param(n).group == "speech"


def test_olga_landmarks_and_size(olga):
    assert set(LANDMARKS) <= set(olga.landmarks)
    assert 10_000 <= len(olga.triangles) <= 25_000
    lo, hi = olga.bounds()
    assert 400 < hi[1] - lo[1] < 900  # a cartoon figure of about 60 cm, in mm


def test_every_target_parameter_has_target_and_prototype(olga):
    for p in olga.parameters:
        if p.unit == "%" and p.group in ("speech", "face"):
            assert p.deformators, p.name
            assert all(d.target is not None and (d.prototype is not None or d.kind == "pull")
                       for d in p.deformators), p.name


def test_bilabial_occlusion_closes_the_lips_for_every_jaw_and_shape(olga):
    worst = cc.check_occlusions(olga)
    assert worst["bilabial"] <= cc.TOL, worst
    assert worst["labiodental"] <= cc.TOL, worst
    assert worst["tongue"] <= cc.TOL, worst


@pytest.mark.parametrize("jaw", [0.0, 5.0, 12.5, 25.0])
def test_jaw_opens_the_lips_and_bilabial_closes_them(olga, jaw):
    v = olga.evaluate({"jaw_rotation": jaw})
    gap = cc.lip_gaps(olga, v)[-1]
    assert gap >= 1.5 * jaw  # about 1.8 mm per degree at the lips
    v = olga.evaluate({"jaw_rotation": jaw, "bilabial_occlusion": 100.0})
    assert cc.lip_gaps(olga, v).max() <= cc.TOL


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_no_interpenetration_over_random_combinations(olga, data):
    values = {}
    for n in SPEECH + ("smile",):
        p = olga.param(n)
        values[n] = data.draw(st.floats(p.min, p.max), label=n)
    v = olga.evaluate(values)
    assert cc.lip_overlap(olga, v).max() <= cc.TOL
    closed = dict(values, jaw_rotation=0.0)
    v = olga.evaluate(closed)
    assert cc.lip_overlap(olga, v).max() <= cc.TOL
    # the mouth closed (without labiodental occlusion, whose lower lip is meant to touch the
    # incisors): the teeth stay behind the lips
    v = olga.evaluate(dict(closed, labiodental_occlusion=0.0))
    assert cc.teeth_in_front_of_lips(olga, v) <= cc.TOL


def test_every_parameter_moves_its_own_region_only(olga):
    cc.check_parameters_move_their_own_region(olga)


def test_eyelids_do_not_move_the_hands(olga):
    v = olga.evaluate({"eyelid_closure": 100.0})
    rest = olga.evaluate({})
    for side in ("left", "right"):
        assert np.allclose(v[olga.landmarks[f"hand_tip_{side}"]],
                           rest[olga.landmarks[f"hand_tip_{side}"]])


def test_joint_hierarchy(olga):
    rest = olga.evaluate({})
    owner = cc.part_of_vertex(olga)
    names = np.array([p.name for p in olga.parts])
    joints = {j.name: j for j in olga.joints}
    for side in ("left", "right"):
        tip = olga.landmarks[f"hand_tip_{side}"]
        upper = np.flatnonzero(names[owner] == f"upper_arm_{side}")
        forearm = np.flatnonzero(names[owner] == f"forearm_{side}")
        palm = np.flatnonzero(names[owner] == f"palm_{side}")
        for p in (f"shoulder_{side}_pitch", f"shoulder_{side}_roll", f"elbow_{side}",
                  f"wrist_{side}_pitch"):
            v = olga.evaluate({p: 40.0})
            assert np.linalg.norm(v[tip] - rest[tip]) > 10.0, p
        v = olga.evaluate({f"elbow_{side}": 90.0})
        assert np.allclose(v[upper], rest[upper])
        assert not np.allclose(v[forearm], rest[forearm])
        v = olga.evaluate({f"wrist_{side}_pitch": 60.0})
        assert np.allclose(v[forearm], rest[forearm])
        v = olga.evaluate({f"index_{side}_curl": 100.0})
        assert np.allclose(v[palm], rest[palm])
        assert joints[f"elbow_{side}"].parent == f"shoulder_{side}"
        assert joints[f"wrist_{side}"].parent == f"elbow_{side}"
        for g in ("thumb", "index", "fingers"):
            assert joints[f"{g}_{side}_1"].parent == f"wrist_{side}"
            assert joints[f"{g}_{side}_2"].parent == f"{g}_{side}_1"


def test_forward_kinematics_composes(olga):
    """Elbow then shoulder: the forearm turns with the upper arm (rigid chain, lengths kept)."""
    rest = olga.evaluate({})
    s = np.asarray([j.pivot for j in olga.joints if j.name == "shoulder_left"][0])
    tip = olga.landmarks["hand_tip_left"]
    v = olga.evaluate({"elbow_left": 90.0, "shoulder_left_pitch": 60.0,
                       "shoulder_left_roll": 30.0, "wrist_left_pitch": 20.0})
    assert abs(np.linalg.norm(v[tip] - s) - np.linalg.norm(rest[tip] - s)) > 5.0
    e = olga.landmarks["elbow_left"]
    w = olga.landmarks["wrist_left"]
    assert np.isclose(np.linalg.norm(v[w] - v[e]), np.linalg.norm(rest[w] - rest[e]), atol=0.05)


def test_shoulder_pitch_raises_the_arm_forwards(olga):
    rest = olga.evaluate({})
    for side in ("left", "right"):
        tip = olga.landmarks[f"hand_tip_{side}"]
        v = olga.evaluate({f"shoulder_{side}_pitch": 90.0})
        assert v[tip, 2] - rest[tip, 2] > 150.0
        v = olga.evaluate({f"shoulder_{side}_roll": 90.0})
        sx = 1.0 if side == "left" else -1.0
        assert sx * (v[tip, 0] - rest[tip, 0]) > 150.0


def test_neck_carries_the_deformed_face(olga):
    v = olga.evaluate({"neck_yaw": 40.0, "bilabial_occlusion": 100.0, "jaw_rotation": 15.0})
    assert cc.lip_gaps(olga, v).max() <= cc.TOL
    v = olga.evaluate({"neck_yaw": 40.0, "tongue_tip_elevation": 100.0, "jaw_rotation": 15.0})
    assert np.linalg.norm(cc.point(olga, v, "tongue_tip") - cc.point(olga, v, "palate_target")) <= cc.TOL
    rest = olga.evaluate({})
    assert v[olga.landmarks["nose_tip"], 0] - rest[olga.landmarks["nose_tip"], 0] > 20.0
