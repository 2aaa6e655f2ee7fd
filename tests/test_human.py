"""The human-like face (characters/human.glb): the same parameter names as Olga, so every rule
and gesture that drives Olga drives it unchanged, and the same occlusion guarantees.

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


@pytest.fixture(scope="module")
def human():
    return charfile.load(cc.CHARACTERS / "human.glb")


@pytest.fixture(scope="module")
def olga():
    return charfile.load(cc.CHARACTERS / "olga.glb")


def test_human_drives_like_olga(human, olga):
    for p in olga.parameters:
        if p.group in ("speech", "face") or p.name.startswith("neck"):
            q = human.param(p.name)
            assert (q.unit, q.min, q.max, q.neutral) == (p.unit, p.min, p.max, p.neutral), p.name
    # the same values evaluate on both (a rule's output needs no translation)
    values = {p.name: p.max for p in olga.parameters if human.has_param(p.name)}
    human.evaluate(values)


def test_human_proportions(human, olga):
    """Human-like: smaller eyes relative to the head than Olga's, a nose, a narrower head."""
    def eye_ratio(c):
        eye = c.part_vertices("eye_left")
        skin = c.part_vertices("skin")
        v = c.rest_vertices
        return np.ptp(v[eye, 0]) / np.ptp(v[skin, 0])
    assert eye_ratio(human) < 0.75 * eye_ratio(olga)
    assert "nose_tip" in human.landmarks and "hand_tip_left" not in human.landmarks


def test_human_occlusions(human):
    worst = cc.check_occlusions(human)
    assert worst["bilabial"] <= cc.TOL, worst
    assert worst["labiodental"] <= cc.TOL, worst
    assert worst["tongue"] <= cc.TOL, worst


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_human_no_interpenetration(human, data):
    values = {n: data.draw(st.floats(human.param(n).min, human.param(n).max), label=n)
              for n in SPEECH + ("smile",)}
    v = human.evaluate(values)
    assert cc.lip_overlap(human, v).max() <= cc.TOL
    v = human.evaluate(dict(values, jaw_rotation=0.0))
    assert cc.lip_overlap(human, v).max() <= cc.TOL
    v = human.evaluate(dict(values, jaw_rotation=0.0, labiodental_occlusion=0.0))
    assert cc.teeth_in_front_of_lips(human, v) <= cc.TOL


def test_human_parameters_move_their_own_region(human):
    cc.check_parameters_move_their_own_region(human)
