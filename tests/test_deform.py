"""Deformators: the four kinds, target and direct mode, weights, order, locality."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from olga import deform
from olga.deform import Deformator, PointRef


def run(vertices, d, a):
    pos4 = deform.homogeneous(np.asarray(vertices, np.float32))
    deform.apply(pos4, d, a)
    return pos4[:, :3].copy()


def grid(n=10):
    u = np.linspace(-10, 10, n)
    x, y = np.meshgrid(u, u)
    return np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], 1).astype(np.float32)


def test_translation_target_mode_brings_prototype_to_target():
    v = grid()
    idx = np.arange(0, 30)
    d = Deformator("translation", idx, np.ones(30), prototype=PointRef(vertex=5),
                   target=PointRef.at((3.0, 4.0, 12.0)))
    out = run(v, d, 1.0)
    np.testing.assert_allclose(out[5], (3, 4, 12), atol=1e-5)
    half = run(v, d, 0.5)
    np.testing.assert_allclose(half[5], (v[5] + (3, 4, 12)) / 2, atol=1e-5)


def test_weights_scale_the_amount_per_vertex():
    v = grid()
    idx = np.array([1, 2, 3])
    w = np.array([1.0, 0.5, 0.25])
    d = Deformator("translation", idx, w, amount=(0, 0, 8.0), drive=(0, 1))
    out = run(v, d, 1.0)
    np.testing.assert_allclose(out[idx, 2], [8, 4, 2], atol=1e-6)


def test_untouched_vertices_are_bit_for_bit_unchanged():
    v = grid(20)
    rng = np.random.default_rng(1)
    idx = np.sort(rng.choice(len(v), 50, replace=False))
    for kind, extra in [
        ("rotation", dict(pivot=PointRef.at((1, 2, 3)), axis=(0.3, 1, 0.2), amount=25.0)),
        ("translation", dict(amount=(1, 2, 3))),
        ("scaling", dict(pivot=PointRef.at((0, 0, 0)), amount=(1.5, 0.5, 2.0))),
        ("pull", dict(target=PointRef.at((5, 5, 5)))),
    ]:
        d = Deformator(kind, idx, rng.uniform(0.1, 1, 50), drive=(0, 1), **extra)
        out = run(v, d, 0.7)
        rest = np.setdiff1d(np.arange(len(v)), idx)
        assert out[rest].tobytes() == v[rest].tobytes(), kind
        assert not np.allclose(out[idx], v[idx]), kind


def test_rotation_target_mode_about_axis():
    v = np.array([[10, 0, 0], [0, 0, 0], [0, 10, 0]], np.float32)
    d = Deformator("rotation", [0], [1.0], pivot=PointRef(vertex=1), prototype=PointRef(vertex=0),
                   target=PointRef(vertex=2), axis=(0, 0, 1))
    out = run(v, d, 1.0)
    np.testing.assert_allclose(out[0], (0, 10, 0), atol=1e-4)
    out = run(v, d, 0.5)
    np.testing.assert_allclose(out[0], (10 * math.cos(math.pi / 4), 10 * math.sin(math.pi / 4), 0),
                               atol=1e-4)


def test_rotation_with_axis_comes_as_close_as_possible():
    # the target is off the plane of rotation: the prototype reaches its projection's direction
    v = np.array([[10, 0, 0], [0, 0, 0], [0, 5, 7]], np.float32)
    d = Deformator("rotation", [0], [1.0], pivot=PointRef(vertex=1), prototype=PointRef(vertex=0),
                   target=PointRef(vertex=2), axis=(0, 0, 1))
    out = run(v, d, 1.0)
    np.testing.assert_allclose(out[0], (0, 10, 0), atol=1e-4)


def test_weighted_rotation_turns_each_vertex_by_its_own_angle():
    v = np.array([[10, 0, 0], [10, 0, 0], [0, 0, 0]], np.float32)
    d = Deformator("rotation", [0, 1], [1.0, 0.5], pivot=PointRef(vertex=2), axis=(0, 0, 1),
                   amount=90.0, drive=(0, 1))
    out = run(v, d, 1.0)
    np.testing.assert_allclose(out[0], (0, 10, 0), atol=1e-4)
    np.testing.assert_allclose(out[1], (10 / math.sqrt(2), 10 / math.sqrt(2), 0), atol=1e-4)
    # rotation keeps the distance to the pivot (no shrinking, unlike a linear blend)
    assert np.linalg.norm(out[1]) == pytest.approx(10, abs=1e-4)


def test_direct_rotation_degrees_per_unit():
    v = np.array([[0, -10, 0]], np.float32)
    d = Deformator("rotation", [0], [1.0], pivot=PointRef.at((0, 0, 0)), axis=(1, 0, 0),
                   amount=1.0, drive=(0, 1))
    out = run(v, d, d.activation(30.0))
    np.testing.assert_allclose(out[0], (0, -10 * math.cos(math.radians(30)),
                                        -10 * math.sin(math.radians(30))), atol=1e-4)


def test_scaling_target_mode_per_axis():
    v = np.array([[10, 2, 0], [5, 5, 5], [0, 0, 0]], np.float32)
    d = Deformator("scaling", [0, 1], [1, 1], pivot=PointRef(vertex=2), prototype=PointRef(vertex=0),
                   target=PointRef.at((15, 2, 0)), axes=(True, False, False))
    out = run(v, d, 1.0)
    np.testing.assert_allclose(out[0], (15, 2, 0), atol=1e-5)
    np.testing.assert_allclose(out[1], (7.5, 5, 5), atol=1e-5)


def test_pull_converges_on_the_target():
    v = grid()
    idx = np.arange(len(v))
    t = (2.0, -3.0, 20.0)
    d = Deformator("pull", idx, np.ones(len(v)), target=PointRef.at(t))
    out = run(v, d, 1.0)
    np.testing.assert_allclose(out, np.tile(t, (len(v), 1)), atol=1e-4)
    half = run(v, d, 0.5)
    np.testing.assert_allclose(half, (v + np.asarray(t)) / 2, atol=1e-4)
    # unlike a translation, the region shrinks towards the target
    spread = np.ptp(half[:, :2], axis=0)
    assert np.all(spread < np.ptp(v[:, :2], axis=0) * 0.51)


def test_pull_along_axis_moves_only_on_that_line():
    v = grid()
    d = Deformator("pull", np.arange(len(v)), np.ones(len(v)), target=PointRef.at((0, 0, 10)),
                   axis=(0, 0, 1))
    out = run(v, d, 1.0)
    np.testing.assert_allclose(out[:, :2], v[:, :2], atol=1e-5)
    np.testing.assert_allclose(out[:, 2], 10, atol=1e-5)


def test_target_mode_activation_is_clamped_direct_is_not():
    d = Deformator("translation", [0], [1], prototype=PointRef(vertex=0),
                   target=PointRef.at((1, 1, 1)))
    assert d.activation(150) == 1.0 and d.activation(-5) == 0.0
    d2 = Deformator("translation", [0], [1], amount=(1, 0, 0), drive=(0, 1))
    assert d2.activation(-5) == -5.0
    d3 = Deformator("translation", [0], [1], prototype=PointRef(vertex=0),
                    target=PointRef.at((1, 1, 1)), drive=(0, -100))
    assert d3.activation(-50) == 0.5 and d3.activation(50) == 0.0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(kind="twist", indices=[0], weights=[1], amount=(1, 0, 0)), "unknown deformator type"),
        (dict(kind="translation", indices=[0, 1], weights=[1], amount=(1, 0, 0)), "2 indices but 1"),
        (dict(kind="translation", indices=[1, 0], weights=[1, 1], amount=(1, 0, 0)), "sorted"),
        (dict(kind="translation", indices=[0], weights=[1.5], amount=(1, 0, 0)), "[0, 1]"),
        (dict(kind="rotation", indices=[0], weights=[1], amount=5.0), "pivot"),
        (dict(kind="pull", indices=[0], weights=[1]), "pull needs a target"),
        (dict(kind="translation", indices=[0], weights=[1]), "amount"),
    ],
)
def test_bad_definitions_are_refused_with_a_reason(kwargs, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        Deformator(**kwargs)


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from(["rotation", "scaling", "translation", "pull"]),
    st.floats(0, 1),
    st.lists(st.floats(0, 1), min_size=20, max_size=20),
)
def test_vectorised_matches_per_vertex_definition(kind, a, weights):
    """Xi = Xp * A * wi, checked against a plain per-vertex implementation."""
    rng = np.random.default_rng(3)
    v = rng.uniform(-20, 20, (40, 3)).astype(np.float32)
    idx = np.arange(5, 25)
    w = np.asarray(weights, np.float32)
    pivot, target = np.array([1.0, -2.0, 3.0]), np.array([7.0, 9.0, -4.0])
    d = Deformator(kind, idx, w, pivot=PointRef.at(pivot) if kind in ("rotation", "scaling") else None,
                   prototype=PointRef(vertex=10) if kind != "pull" else None,
                   target=PointRef.at(target), axis=(0.0, 0.0, 1.0) if kind == "rotation" else None)
    out = run(v, d, a)
    xp = deform.amount(d, deform.homogeneous(v))
    for i, wi in zip(idx, w, strict=True):
        x = v[i].astype(np.float64)
        s = a * wi
        if kind == "translation":
            exp = x + np.asarray(xp) * s
        elif kind == "pull":
            exp = x + (target - x) * s
        elif kind == "scaling":
            exp = pivot + (x - pivot) * (1 + (np.asarray(xp) - 1) * s)
        else:
            axis, angle = xp
            exp = pivot + deform.rotation_matrix(axis, angle * s) @ (x - pivot)
        np.testing.assert_allclose(out[i], exp, atol=2e-3, rtol=1e-4)


# ----------------------------------------------------------------- morph (the fifth kind)


def _morph(target=None, weights=None, n=20):
    rng = np.random.default_rng(5)
    off = rng.normal(size=(n, 3)).astype(np.float32) * 4
    w = np.linspace(0.2, 1.0, n).astype(np.float32) if weights is None else weights
    kw = {} if target is None else dict(prototype=PointRef(vertex=14), target=PointRef.at(target))
    return Deformator("morph", np.arange(5, 5 + n), w, offsets=off, **kw), off, w


@settings(max_examples=40, deadline=None)
@given(st.floats(-2, 2), st.lists(st.floats(0, 1), min_size=20, max_size=20))
def test_morph_direct_mode_is_the_blendshape_sum(a, weights):
    """x_i + o_i * w_i * A, checked against the plain definition; other vertices untouched."""
    v = np.random.default_rng(1).uniform(-20, 20, (40, 3)).astype(np.float32)
    d, off, w = _morph(weights=np.asarray(weights, np.float32))
    out = run(v, d, a)
    exp = v.astype(np.float64).copy()
    exp[5:25] += off * w[:, None] * a
    np.testing.assert_allclose(out, exp, atol=1e-4)
    assert np.array_equal(out[:5], v[:5]) and np.array_equal(out[25:], v[25:])


def test_morph_target_mode_brings_the_prototype_closest_to_the_target():
    v = np.random.default_rng(2).uniform(-20, 20, (40, 3)).astype(np.float32)
    d0, off, w = _morph()
    o = off[9] * w[9]  # the prototype's weighted offset (vertex 14 is row 9)
    for share in (0.3, 1.0, 1.4):
        target = v[14] + share * o
        d, _, _ = _morph(target=target)
        out = run(v, d, 1.0)
        np.testing.assert_allclose(out[14], target, atol=1e-4)
        exp = v[5:25] + off * w[:, None] * share
        np.testing.assert_allclose(out[5:25], exp, atol=1e-4)
        assert deform.morph_scale(d, deform.homogeneous(v)) == pytest.approx(share, abs=1e-5)
    # a far target: the shape is not blown up (at most MORPH_MAX of its offsets); behind: none
    d, _, _ = _morph(target=v[14] + 50 * o)
    assert deform.morph_scale(d, deform.homogeneous(v)) == deform.MORPH_MAX
    d, _, _ = _morph(target=v[14] - 3 * o)
    assert np.array_equal(run(v, d, 1.0), v)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(kind="morph", indices=[0, 1], weights=[1, 1]), "needs offsets"),
        (dict(kind="morph", indices=[0, 1], weights=[1, 1], offsets=[[1, 0, 0]]),
         "2 vertices, 1 offsets"),
        (dict(kind="morph", indices=[0], weights=[1], offsets=[[np.nan, 0, 0]]), "finite"),
        (dict(kind="morph", indices=[0], weights=[1], offsets=[[1, 0, 0]], amount=(1, 0, 0)),
         "no pivot, axis or amount"),
        (dict(kind="morph", indices=[0], weights=[1], offsets=[[1, 0, 0]],
              prototype=PointRef(vertex=3), target=PointRef.at((0, 0, 0))),
         "one of its influenced vertices"),
        (dict(kind="morph", indices=[0], weights=[1], offsets=[[0, 0, 0]],
              prototype=PointRef(vertex=0), target=PointRef.at((0, 0, 0))), "non-zero"),
        (dict(kind="translation", indices=[0], weights=[1], amount=(1, 0, 0),
              offsets=[[1, 0, 0]]), "only a morph has offsets"),
    ],
)
def test_bad_morphs_are_refused_with_a_reason(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Deformator(**kwargs)
