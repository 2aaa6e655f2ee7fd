"""The evaluation plan (olga.deformplan) against the reference path (olga.deform.apply)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from olga import charfile, deformplan
from olga.character import Character, Parameter, Part
from olga.deform import Deformator, PointRef
from olga.paths import CHARACTERS
from olga.tools.bench_deform import bench_character, full_rig_values


def size_of(c) -> float:
    lo, hi = c.bounds()
    return float(np.max(hi - lo))


def assert_same(c, values):
    """The plan's vertices equal the reference's to float32 rounding of the character's size."""
    ref = c.evaluate_reference(values)
    new = c.evaluate_homogeneous(values)
    assert new.shape == ref.shape and new.dtype == np.float32
    np.testing.assert_allclose(new, ref, rtol=0, atol=2e-6 * size_of(c))
    return ref


@pytest.fixture(scope="module")
def sheet():
    """100k vertices, 40 deformators of the four kinds (target mode, smooth weights,
    overlapping): the deformation benchmark's mesh."""
    return bench_character()


def test_plan_equals_the_reference_on_the_benchmark_mesh(sheet):
    moved = assert_same(sheet, {p.name: 80.0 for p in sheet.parameters})[:, :3]
    assert np.abs(moved - sheet.rest_vertices).max() > 10.0


def test_plan_equals_the_reference_for_combined_parameter_values(sheet):
    rng = np.random.default_rng(5)
    for _ in range(3):
        values = {p.name: float(rng.uniform(p.min, p.max)) for p in sheet.parameters}
        for p in rng.choice(sheet.parameters, 10, replace=False):
            values[p.name] = p.neutral  # some off: the plan skips them as the reference does
        assert_same(sheet, values)


def test_the_working_order_makes_influences_contiguous(sheet):
    stats = sheet.plan().stats()
    assert stats["gathered"] == 0
    assert stats["runs_mean"] <= 5 and stats["runs_max"] <= deformplan.MAX_RUNS
    assert stats["padding"] < 0.05
    # in the file order the same influences are ~77 runs each
    file_runs = np.mean([len(deformplan.runs(d.indices)) for p in sheet.parameters
                         for d in p.deformators])
    assert file_runs > 10 * stats["runs_mean"]


def test_a_plan_does_not_depend_on_the_time_it_took(sheet, monkeypatch):
    """Two plans of one rig give bit-identical vertices even when the machine is slow while
    one of them is built (a time budget once made the vertex order, and so the float32
    rounding, depend on the load: two exports of one take differed at edge pixels)."""
    import time

    ds = [d for p in sheet.parameters for d in p.deformators]
    first = deformplan.Plan(sheet.rest_vertices, ds)
    real = time.perf_counter
    ticks = iter(range(10**9))
    monkeypatch.setattr(time, "perf_counter", lambda: real() + next(ticks))  # 1 s per look
    slow = deformplan.Plan(sheet.rest_vertices.copy(), ds)
    monkeypatch.undo()
    assert np.array_equal(first.order, slow.order)
    rng = np.random.default_rng(3)
    for _ in range(3):
        a = rng.uniform(0.0, 1.0, len(ds))
        assert np.array_equal(first.evaluate(a), slow.evaluate(a))


def test_order_is_a_permutation_and_rank_its_inverse(sheet):
    plan = sheet.plan()
    assert np.array_equal(np.sort(plan.order), np.arange(sheet.n_vertices))
    assert np.array_equal(plan.order[plan.rank], np.arange(sheet.n_vertices))


@pytest.mark.parametrize("name", ["olga.glb", "human.glb", "testhead.glb"])
def test_plan_equals_the_reference_on_the_characters_own_rigs(name):
    path = CHARACTERS / name
    if not path.exists():
        pytest.skip(f"{path} not built")
    c = charfile.load(path)
    moved = assert_same(c, full_rig_values(c))[:, :3]
    assert np.abs(moved - c.rest_vertices).max() > 0.01 * size_of(c)
    rng = np.random.default_rng(11)
    values = {p.name: float(rng.uniform(p.min, p.max)) for p in c.parameters}
    assert_same(c, values)
    for p in c.parameters[:12]:  # one at a time: each moves only its own region, as before
        far = p.max if p.max - p.neutral >= p.neutral - p.min else p.min
        assert_same(c, {p.name: far})


def test_vertices_outside_every_influence_stay_bit_for_bit(sheet):
    values = {p.name: 80.0 for p in sheet.parameters}
    out = sheet.evaluate(values)
    touched = np.unique(np.concatenate([d.indices for p in sheet.parameters for d in p.deformators]))
    rest = np.setdiff1d(np.arange(sheet.n_vertices), touched)
    assert rest.size > 1000
    assert out[rest].tobytes() == sheet.rest_vertices[rest].tobytes()


def test_padding_rows_inside_a_merged_run_are_left_bit_for_bit():
    """Two runs of one deformator a few vertices apart are merged into one slice; the vertices
    between them (weight 0) must not move, for an affine and for a weighted rotation."""
    v = np.random.default_rng(2).uniform(-50, 50, (400, 3)).astype(np.float32)
    idx = np.r_[10:60, 70:120]  # a gap of 10 vertices: merged
    for kind, extra in [
        ("rotation", dict(pivot=PointRef.at((1, 2, 3)), axis=(0.3, 1, 0.2), amount=25.0)),
        ("scaling", dict(pivot=PointRef.at((0, 0, 0)), amount=(1.5, 0.5, 2.0))),
        ("translation", dict(amount=(1.0, 2.0, 3.0))),
    ]:
        w = np.linspace(0.2, 1.0, idx.size).astype(np.float32)
        d = Deformator(kind, idx, w, drive=(0, 1), **extra)
        c = Character("gap", v, [[0, 1, 2]], [Part("p", 0, 1)], [Parameter("p", "%", 0, 1, 0, deformators=[d])])
        step = c.plan().steps[0]
        assert len(step.runs) == 1, step.runs
        out = c.evaluate({"p": 0.8})
        gap = np.r_[60:70]
        assert out[gap].tobytes() == v[gap].tobytes(), kind
        np.testing.assert_allclose(out, c.evaluate_reference({"p": 0.8})[:, :3], atol=1e-4)


def test_a_kind_without_a_fast_path_runs_the_reference_step(sheet, monkeypatch):
    """A new kind that registers no step still evaluates correctly (ReferenceStep)."""
    monkeypatch.setattr(deformplan, "STEPS", {})
    deformators = [d for p in sheet.parameters for d in p.deformators]
    plan = deformplan.Plan(sheet.rest_vertices, deformators)
    assert all(type(s) is deformplan.ReferenceStep for s in plan.steps)
    activations = [d.activation(80.0) for d in deformators]
    ref = sheet.evaluate_reference({p.name: 80.0 for p in sheet.parameters})
    np.testing.assert_allclose(plan.evaluate(activations), ref, atol=2e-6 * size_of(sheet))


def test_the_plan_follows_replaced_deformators():
    v = np.random.default_rng(4).uniform(-10, 10, (50, 3)).astype(np.float32)
    d = Deformator("translation", np.arange(10), np.ones(10), amount=(1.0, 0, 0), drive=(0, 1))
    p = Parameter("p", "%", 0, 1, 0, deformators=[d])
    c = Character("t", v, [[0, 1, 2]], [Part("p", 0, 1)], [p])
    first = c.plan()
    assert c.plan() is first
    np.testing.assert_allclose(c.evaluate({"p": 1})[:10, 0], v[:10, 0] + 1, atol=1e-6)
    p.deformators = [Deformator("translation", np.arange(20, 30), np.ones(10), amount=(0, 2.0, 0),
                                drive=(0, 1))]
    assert c.plan() is not first
    out = c.evaluate({"p": 1})
    np.testing.assert_allclose(out[20:30, 1], v[20:30, 1] + 2, atol=1e-6)
    assert out[:10].tobytes() == v[:10].tobytes()


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31), st.integers(2, 12))
def test_random_overlapping_rigs_evaluate_as_the_reference(seed, count):
    """Random influences (scattered, overlapping, some rigid), all four kinds, target and direct
    mode, control points on moving vertices."""
    rng = np.random.default_rng(seed)
    n = 600
    v = rng.uniform(-100, 100, (n, 3)).astype(np.float32)
    params = []
    for i in range(count):
        k = int(rng.integers(1, 200))
        idx = np.sort(rng.choice(n, k, replace=False))
        w = np.ones(k, np.float32) if rng.random() < 0.3 else rng.uniform(0, 1, k).astype(np.float32)
        kind = ["rotation", "scaling", "translation", "pull"][i % 4]
        vert = PointRef(vertex=int(rng.integers(n)))
        point = PointRef.at(rng.uniform(-100, 100, 3))
        if kind == "rotation":
            kw = dict(pivot=point, axis=(0.0, 1.0, 0.3), amount=float(rng.uniform(-40, 40)))
            if rng.random() < 0.5:
                kw = dict(pivot=point, prototype=vert, target=PointRef.at(rng.uniform(-100, 100, 3)),
                          axis=(0.0, 1.0, 0.3))
        elif kind == "scaling":
            kw = dict(pivot=vert, amount=tuple(rng.uniform(0.5, 1.5, 3)))
        elif kind == "translation":
            kw = dict(prototype=vert, target=point)
        else:
            kw = dict(target=vert)
        d = Deformator(kind, idx, w, drive=(0, 100), **kw)
        params.append(Parameter(f"p{i}", "%", 0, 100, 0, deformators=[d]))
    c = Character("random", v, [[0, 1, 2]], [Part("p", 0, 1)], params)
    values = {p.name: float(rng.uniform(0, 100)) for p in params}
    np.testing.assert_allclose(c.evaluate_homogeneous(values), c.evaluate_reference(values),
                               atol=2e-4, rtol=1e-5)


def test_steps_that_gather_their_rows_give_the_same_vertices(sheet, monkeypatch):
    """With no runs allowed every step gathers its rows in the working order instead."""
    monkeypatch.setattr(deformplan, "MAX_RUNS", 0)
    deformators = [d for p in sheet.parameters for d in p.deformators]
    plan = deformplan.Plan(sheet.rest_vertices, deformators)
    assert plan.stats()["gathered"] == len(deformators)
    ref = sheet.evaluate_reference({p.name: 80.0 for p in sheet.parameters})
    np.testing.assert_allclose(plan.evaluate([d.activation(80.0) for d in deformators]), ref,
                               atol=2e-6 * size_of(sheet))


def test_a_replaced_deformator_reuses_the_order_and_the_other_steps(sheet):
    """The editor makes a new Character around the same rest vertices for every brush dab:
    the plan keeps its vertex order and rebuilds only the changed step."""
    import dataclasses

    first = sheet.plan()
    params = [dataclasses.replace(p, deformators=list(p.deformators)) for p in sheet.parameters]
    d = params[3].deformators[0]
    params[3].deformators[0] = dataclasses.replace(d, weights=d.weights * np.float32(0.5))
    edited = Character("edited", sheet.rest_vertices, sheet.triangles, sheet.parts, params)
    plan = edited.plan()
    assert plan is not first and plan.order is first.order
    assert [a is b for a, b in zip(plan.steps, first.steps, strict=True)].count(False) == 1
    values = {p.name: 60.0 for p in params}
    np.testing.assert_allclose(edited.evaluate_homogeneous(values),
                               edited.evaluate_reference(values), atol=2e-6 * size_of(sheet))


def test_many_cells_are_sorted_instead_of_toured(monkeypatch):
    """A rig whose influences cut the mesh into more cells than MAX_TOUR_CELLS gets a sorted
    order (no cells x cells matrix) and still evaluates as the reference."""
    monkeypatch.setattr(deformplan, "MAX_TOUR_CELLS", 16)
    rng = np.random.default_rng(8)
    v = rng.uniform(-50, 50, (2000, 3)).astype(np.float32)
    params = []
    for i in range(12):
        idx = np.sort(rng.choice(len(v), 700, replace=False))
        d = Deformator("translation", idx, rng.uniform(0, 1, 700), amount=tuple(rng.normal(0, 2, 3)),
                       drive=(0, 1))
        params.append(Parameter(f"p{i}", "%", 0, 1, 0, deformators=[d]))
    c = Character("cells", v, [[0, 1, 2]], [Part("p", 0, 1)], params)
    _, members = deformplan.membership_cells(len(v), [p.deformators[0].indices for p in params])
    assert len(members) > 16
    values = {p.name: 0.9 for p in params}
    np.testing.assert_allclose(c.evaluate_homogeneous(values), c.evaluate_reference(values),
                               atol=1e-4)


@pytest.mark.parametrize("max_runs", [deformplan.MAX_RUNS, 0])
def test_morphs_evaluate_as_the_reference_in_the_plan(max_runs, monkeypatch):
    """The fifth kind: direct and target-mode morphs among affine deformators, overlapping,
    through MorphStep (runs) and through its gather fallback."""
    monkeypatch.setattr(deformplan, "MAX_RUNS", max_runs)  # 0: every step gathers
    rng = np.random.default_rng(21)
    v = rng.uniform(-50, 50, (3000, 3)).astype(np.float32)
    params = []
    for i in range(10):
        idx = np.sort(rng.choice(len(v), 400, replace=False)) if i % 2 else np.arange(300 * i, 300 * i + 500)
        w = rng.uniform(0.2, 1, idx.size).astype(np.float32)
        if i % 3 == 0:
            d = Deformator("translation", idx, w, amount=tuple(rng.normal(0, 3, 3)), drive=(0, 1))
        else:
            kw = {}
            if i % 3 == 2:
                kw = dict(prototype=PointRef(vertex=int(idx[7])),
                          target=PointRef.at(v[idx[7]] + rng.normal(0, 4, 3)))
            d = Deformator("morph", idx, w, offsets=rng.normal(0, 5, (idx.size, 3)), drive=(0, 1), **kw)
        params.append(Parameter(f"p{i}", "%", 0, 1, 0, deformators=[d]))
    c = Character("morphs", v, [[0, 1, 2]], [Part("p", 0, 1)], params)
    kinds = {type(s).__name__ for s in c.plan().steps}
    assert "MorphStep" in kinds and "ReferenceStep" not in kinds
    assert all(s.gather == (max_runs == 0) for s in c.plan().steps)
    for values in ({p.name: 0.8 for p in params}, {p.name: float(rng.uniform()) for p in params}):
        np.testing.assert_allclose(c.evaluate_homogeneous(values), c.evaluate_reference(values),
                                   atol=1e-4)
