"""Character: evaluation order, predictable combinations, value checks, joints, normals."""

import numpy as np
import pytest

from olga.build import CharacterBuilder
from olga.errors import ParameterError
from olga.paths import CHARACTERS


@pytest.fixture(scope="module")
def head():
    from olga import charfile

    return charfile.load(CHARACTERS / "testhead.glb")


def lip_gap(c, v):
    return float(np.linalg.norm(v[c.landmarks["upper_lip_center"]] - v[c.landmarks["lower_lip_center"]]))


@pytest.mark.parametrize("jaw", [-3, 0, 5, 12, 25])
def test_bilabial_occlusion_closes_the_lips_whatever_the_jaw(head, jaw):
    """The paper's central claim: the motion is defined by a target point, so after the jaw
    has rotated, full bilabial occlusion still brings the lower lip onto the upper lip."""
    open_ = head.evaluate({"jaw_rotation": jaw})
    closed = head.evaluate({"jaw_rotation": jaw, "bilabial_occlusion": 100})
    assert lip_gap(head, closed) <= 0.5
    if jaw > 5:
        assert lip_gap(head, open_) > 5


def test_half_occlusion_halves_the_gap(head):
    v0 = head.evaluate({"jaw_rotation": 20})
    v5 = head.evaluate({"jaw_rotation": 20, "bilabial_occlusion": 50})
    assert lip_gap(head, v5) == pytest.approx(lip_gap(head, v0) / 2, rel=0.02)


def test_each_parameter_touches_only_its_own_vertices(head):
    rest = head.rest_vertices
    for p in head.parameters:
        moved = np.any(head.evaluate({p.name: p.max}) != rest, axis=1)
        own = np.zeros(head.n_vertices, bool)
        for d in p.deformators:
            own[d.indices] = True
        assert moved.any(), p.name
        assert not np.any(moved & ~own), p.name


def test_missing_values_are_neutral(head):
    np.testing.assert_array_equal(head.evaluate({}), head.evaluate(head.neutral_values()))
    np.testing.assert_array_equal(head.evaluate({}), head.rest_vertices)


@pytest.mark.parametrize("value, message", [
    (float("nan"), "not finite"), (float("inf"), "not finite"), (99.0, "outside its range"),
    ("abc", "not a number"),
])
def test_bad_values_raise_clear_errors(head, value, message):
    with pytest.raises(ParameterError, match=message) as err:
        head.evaluate({"jaw_rotation": value})
    assert "jaw_rotation" in str(err.value)


def test_unknown_parameter_suggests_a_name(head):
    with pytest.raises(ParameterError, match="did you mean jaw_rotation"):
        head.evaluate({"jaw_rotaton": 3})


def test_joint_hierarchy_shoulder_carries_the_hand():
    """Leaf-to-root order with rest-pose pivots composes like forward kinematics."""
    import trimesh

    b = CharacterBuilder("arm")
    upper = b.add_mesh("upper", trimesh.creation.box((100, 10, 10), trimesh.transformations
                       .translation_matrix((50, 0, 0))))
    fore = b.add_mesh("fore", trimesh.creation.box((100, 10, 10), trimesh.transformations
                      .translation_matrix((150, 0, 0))))
    tip = b.landmark("tip", b.nearest((200, 0, 0), "fore"))
    b.joint("shoulder", (0, 0, 0))
    b.joint("elbow", (100, 0, 0), parent="shoulder")
    elbow = b.parameter("elbow", unit="deg", min=0, max=150, group="body", joint="elbow")
    b.deformator(elbow, "rotation", fore.indices, pivot=(100, 0, 0), axis=(0, 0, 1), amount=1.0,
                 drive=(0, 1))
    shoulder = b.parameter("shoulder", unit="deg", min=-90, max=90, group="body", joint="shoulder")
    b.deformator(shoulder, "rotation", np.concatenate([upper.indices, fore.indices]),
                 pivot=(0, 0, 0), axis=(0, 0, 1), amount=1.0, drive=(0, 1))
    c = b.build()
    v = c.evaluate({"elbow": 90, "shoulder": 90})
    # shoulder up 90 puts the elbow at (0, 100); elbow 90 more points the forearm to -x
    np.testing.assert_allclose(v[tip][:2], (-100, 100), atol=6)
    v = c.evaluate({"elbow": 90})
    assert np.array_equal(v[upper.indices], c.rest_vertices[upper.indices])


def test_normals_are_unit_and_follow_the_surface(head):
    v = head.evaluate({"jaw_rotation": 10})
    n = head.normals(v)
    assert n.shape == v.shape and n.dtype == np.float32
    lengths = np.linalg.norm(n, axis=1)
    assert np.allclose(lengths[lengths > 0], 1, atol=1e-5)
    skin = head.part_vertices("skin")
    # the skin is a closed ellipsoid around the origin: normals point outwards
    assert np.mean(np.einsum("ij,ij->i", n[skin], v[skin]) > 0) > 0.99
