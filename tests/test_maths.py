"""The shared maths helpers (olga.maths): smoothstep and unit vectors."""

from __future__ import annotations

import numpy as np
import pytest

from olga.maths import smoothstep, unit


def test_smoothstep_is_the_cubic_between_its_edges():
    x = np.linspace(-1.0, 2.0, 61)
    t = np.clip(x, 0.0, 1.0)
    assert np.array_equal(smoothstep(0.0, 1.0, x), t * t * (3.0 - 2.0 * t))
    assert smoothstep(10.0, 20.0, 15.0) == 0.5
    assert smoothstep(10.0, 20.0, 5.0) == 0.0 and smoothstep(10.0, 20.0, 25) == 1.0
    # edges the other way round: 1 before, 0 after (a falloff from a centre)
    assert smoothstep(5.0, 0.0, np.array([0.0, 2.5, 5.0, 9.0])).tolist() == [1.0, 0.5, 0.0, 0.0]


def test_smoothstep_scalars_and_arrays_agree_bit_for_bit():
    xs = np.random.default_rng(1).uniform(-0.5, 1.5, 200)
    assert isinstance(smoothstep(0.0, 1.0, 0.3), float)
    assert [smoothstep(0.0, 1.0, float(x)) for x in xs] == smoothstep(0.0, 1.0, xs).tolist()


def test_unit_scales_to_length_one_and_keeps_zero_vectors():
    v = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 0.0], [1e-20, 0.0, 0.0]])
    u = unit(v)
    assert u.dtype == np.float64 and u[0].tolist() == [0.6, 0.8, 0.0]
    assert u[1].tolist() == [0.0, 0.0, 0.0] and u[2].tolist() == [0.0, 0.0, 0.0]
    assert unit([0.0, 0.0, 2.0]).tolist() == [0.0, 0.0, 1.0]  # one vector (3,)


def test_unit_in_place_keeps_the_dtype_of_its_output():
    rng = np.random.default_rng(2)
    n = rng.normal(size=(1000, 3)).astype(np.float32)
    n[5] = 0.0
    before = n.copy()
    out = unit(n, out=n)
    assert out is n and n.dtype == np.float32
    lengths = np.linalg.norm(n, axis=1)
    assert lengths[5] == 0.0
    assert np.delete(lengths, 5) == pytest.approx(1.0, abs=1e-6)
    assert np.allclose(n[0] * np.linalg.norm(before[0]), before[0], atol=1e-6)


def test_runs_of_true():
    """where each run of True starts and ends (exclusive): at the edges too, none in all-False
    or empty input"""
    from olga.maths import runs

    firsts, ends = runs(np.array([1, 1, 0, 0, 1, 0, 1, 1, 1], dtype=bool))
    assert firsts.tolist() == [0, 4, 6] and ends.tolist() == [2, 5, 9]
    for empty in (np.zeros(4, dtype=bool), np.zeros(0, dtype=bool)):
        firsts, ends = runs(empty)
        assert firsts.size == 0 and ends.size == 0
