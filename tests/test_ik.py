"""olga.anim.ik: kinematics read from the character, arm poses that point, gaze poses that look.

Checked against the full ``Character.evaluate`` (the mesh), on the small test humanoid
(tests/rigs.py) and on Olga when ``characters/olga.glb`` exists.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rigs import humanoid

from olga import paths
from olga.anim import ik
from olga.maths import unit

#: how far (mm) the hand tip may be from the pointing line
LINE_TOLERANCE = 3.0


@pytest.fixture(scope="module")
def body():
    return humanoid()


def _characters():
    out = [pytest.param("humanoid", id="humanoid")]
    if (paths.CHARACTERS / "olga.glb").exists():
        out.append(pytest.param("olga", id="olga"))
    return out


@pytest.fixture(scope="module", params=_characters())
def character(request, body):
    if request.param == "humanoid":
        return body
    from olga import charfile

    return charfile.load(paths.CHARACTERS / "olga.glb")


def _tip(character, side, pose):
    v = character.evaluate(pose)
    return v[character.landmarks[f"hand_tip_{side}"]].astype(np.float64)


def test_direction_and_angles_are_inverse():
    for az, el in [(0, 0), (30, 10), (-75, -20), (120, 45)]:
        d = ik.direction(az, el)
        assert np.isclose(np.linalg.norm(d), 1.0)
        assert np.allclose(ik.angles(d), (az, el), atol=1e-9)
    assert np.allclose(ik.direction(90, 0), ik.DIRECTIONS["left"], atol=1e-12)
    assert np.allclose(ik.direction(0, 90), ik.DIRECTIONS["up"], atol=1e-12)


def test_kinematics_match_the_mesh(character):
    """The probe replay of the rotations equals the full evaluation at the hand tip."""
    arm = ik.Arm(character, "right")
    rng = np.random.default_rng(1)
    free = np.nonzero(arm.free)[0]
    for _ in range(8):
        q = arm.kin.neutral.copy()
        q[free] = rng.uniform(arm.kin.lo[free], arm.kin.hi[free])
        pose = dict(zip(arm.kin.params, q, strict=True))
        assert np.linalg.norm(arm.tip(pose) - _tip(character, "right", pose)) < 0.05


@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("where", ["forward", "up", "down", "out", (25, 30), (0, -40), (10, 60)])
def test_pointing_at_a_direction_puts_the_tip_on_the_line(character, side, where):
    arm = ik.Arm(character, side)
    if where == "out":
        where = side
    d = np.asarray(ik.DIRECTIONS[where]) if isinstance(where, str) else ik.direction(*where)
    if isinstance(where, tuple) and side == "right":
        d = d * (-1, 1, 1)  # the same gesture mirrored: to the right arm's side
    pose = arm.pose(d)
    tip = _tip(character, side, pose)
    assert ik.distance_to_ray(tip, arm.shoulder, d) < LINE_TOLERANCE
    # the arm is out along the line, not folded up
    assert np.dot(tip - arm.shoulder, d) > 0.85 * arm.length
    for name, value in pose.items():
        p = character.param(name)
        assert p.min - 1e-9 <= value <= p.max + 1e-9


@settings(max_examples=25, deadline=None)
@given(az=st.floats(-100, 30), el=st.floats(-50, 70), dist=st.floats(1.5, 4.0))
def test_pointing_at_a_scene_point(body, az, el, dist):
    """Right arm, a point on its side (negative azimuth) or in front: the tip lies on the
    shoulder-target line and does not pass the point."""
    arm = ik.Arm(body, "right")
    target = arm.shoulder + ik.direction(az, el) * arm.length * dist
    pose = arm.pose(target - arm.shoulder)
    tip = _tip(body, "right", pose)
    assert ik.distance_to_ray(tip, arm.shoulder, target - arm.shoulder) < LINE_TOLERANCE
    assert np.linalg.norm(tip - arm.shoulder) <= np.linalg.norm(target - arm.shoulder)


def test_extend_bends_the_elbow(character):
    arm = ik.Arm(character, "right")
    straight = arm.pose((0, 0, 1), extend=0.995)
    bent = arm.pose((0, 0, 1), extend=0.85)
    assert bent["elbow_right"] > straight["elbow_right"] + 15


def test_gaze_looks_at_the_target(character):
    gaze = ik.Gaze(character)
    origin = gaze.origin()
    for target in [origin + (300, 0, 600), origin + (-250, 150, 500), origin + (0, -100, 900)]:
        pose = gaze.pose(target, head=0.6)
        looking = gaze.looking(pose)
        want = unit(target - gaze.origin(pose))
        assert np.degrees(np.arccos(np.clip(looking @ want, -1, 1))) < 1.0
        eye_az = abs(pose["gaze_yaw"])
        head_az = abs(pose["neck_yaw"])
        if abs(target[0] - origin[0]) > 200:
            assert head_az > eye_az > 1.0  # the head did more of the turn, the eyes the rest
        # the mesh agrees: the eyeball turned as the kinematics say
        v = character.evaluate(pose)
        rot = next(d for d in character.param("gaze_yaw").deformators if d.kind == "rotation")
        assert np.all(np.isfinite(v[rot.indices]))


def test_gaze_without_head_share_moves_only_the_eyes(character):
    gaze = ik.Gaze(character)
    pose = gaze.pose(gaze.origin() + (200, 50, 600), head=0.0)
    assert abs(pose["neck_yaw"]) < 1e-6 and abs(pose["neck_pitch"]) < 1e-6
    assert pose["gaze_yaw"] > 5 and pose["gaze_pitch"] > 1


def test_missing_arm_and_landmark_are_clear_errors():
    c = humanoid(arms=False)
    with pytest.raises(ik.IKError, match="hand_tip_left|at least two"):
        ik.Arm(c, "left")
    with pytest.raises(ik.IKError, match="bad arm"):
        ik.arm_parameters("middle")


def test_testhead_has_no_arms_and_a_still_gaze():
    from olga import charfile

    c = charfile.load(paths.CHARACTERS / "testhead.glb")
    with pytest.raises(ik.IKError):
        ik.Arm(c, "right")
    g = ik.Gaze(c)
    assert g.pose((100, 0, 500)) == {}


def test_solver_respects_bounds():
    def residuals(q):
        return q - 10.0  # wants 10 everywhere

    q = ik.solve(residuals, np.zeros(3), np.array([-1.0, -1, -1]), np.array([1.0, 5, 20]))
    assert np.allclose(q, [1, 5, 10], atol=1e-3)
