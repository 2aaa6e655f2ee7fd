"""A denser character with the same rig (olga.subdivide) and the dense Olga build script."""

import subprocess
import sys

import numpy as np
import pytest
import trimesh

from olga import charfile
from olga.build import CharacterBuilder
from olga.character import Character, Parameter, Part
from olga.deform import Deformator, PointRef
from olga.paths import CHARACTERS, ROOT
from olga.subdivide import at_least, midpoint_split, subdivided


def sphere_character(two=False) -> Character:
    """An icosphere of radius 50 (one part, or two spheres as two parts) with a rotation, a
    translation with a weight gradient and a morph."""
    b = CharacterBuilder("ball")
    s = trimesh.creation.icosphere(subdivisions=2, radius=50.0)
    b.add_part("skin", s.vertices, s.faces)
    if two:
        b.add_part("other", s.vertices + (200.0, 0, 0), s.faces)
    v = np.asarray(s.vertices)
    top = np.flatnonzero(v[:, 1] > 10.0)
    nod = b.parameter("nod", unit="deg", min=-30, max=30)
    b.deformator(nod, "rotation", top, np.clip((v[top, 1] - 10.0) / 30.0, 0.0, 1.0),
                 pivot=PointRef.at((0.0, 0.0, 0.0)), axis=(1.0, 0.0, 0.0), amount=1.0,
                 drive=(0.0, 1.0))
    lift = b.parameter("lift")
    front = np.flatnonzero(v[:, 2] > 0.0)
    b.deformator(lift, "translation", front, np.clip(v[front, 2] / 50.0, 0.0, 1.0),
                 amount=(0.0, 20.0, 0.0))
    bulge = b.parameter("bulge")
    rng = np.random.default_rng(2)
    side = np.flatnonzero(v[:, 0] > 20.0)
    b.deformator(bulge, "morph", side, np.full(side.size, 0.8),
                 offsets=rng.normal(size=(side.size, 3)) * 3.0)
    return b.build()


def test_midpoint_split_counts_and_keeps_the_old_vertices():
    s = trimesh.creation.icosphere(subdivisions=1)
    v, f, edges = midpoint_split(np.asarray(s.vertices, np.float32), s.faces)
    assert len(f) == 4 * len(s.faces) and len(edges) == len(s.edges_unique)
    assert len(v) == len(s.vertices) + len(s.edges_unique)
    assert np.array_equal(v[:len(s.vertices)], np.asarray(s.vertices, np.float32))
    fine = trimesh.Trimesh(v, f, process=False)
    assert fine.is_watertight and fine.is_winding_consistent
    assert fine.euler_number == s.euler_number
    # flat midpoints: the surface is the same, so the area is the same
    assert fine.area == pytest.approx(s.area, rel=1e-5)
    # triangle t's children are rows 4t..4t+3, the corners among them
    assert set(f[4 * 7:4 * 7 + 4].reshape(-1)) >= set(s.faces[7])


def test_smooth_midpoints_lie_nearer_the_curved_surface():
    s = trimesh.creation.icosphere(subdivisions=2, radius=50.0)
    v = np.asarray(s.vertices, np.float32)
    normals = v / np.linalg.norm(v, axis=1, keepdims=True)
    flat, _, _ = midpoint_split(v, s.faces)
    curved, _, _ = midpoint_split(v, s.faces, normals=normals)
    n = len(v)
    flat_err = np.abs(np.linalg.norm(flat[n:], axis=1) - 50.0)
    curved_err = np.abs(np.linalg.norm(curved[n:], axis=1) - 50.0)
    assert curved_err.max() < 0.2 * flat_err.max()


def test_a_split_next_to_an_unsplit_triangle_is_refused():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], np.float32)
    f = np.array([[0, 1, 2], [1, 3, 2]])
    with pytest.raises(ValueError, match="split and an unsplit triangle"):
        midpoint_split(v, f, np.array([True, False]))


@pytest.mark.parametrize("values", [{"nod": 25.0}, {"lift": 80.0}, {"bulge": 100.0},
                                    {"nod": -20.0, "lift": 50.0, "bulge": 60.0}])
def test_the_rig_comes_along(values):
    small = sphere_character()
    dense = subdivided(small, 1, smooth=False)
    a, b = small.evaluate(values), dense.evaluate(values)
    n = small.n_vertices
    # the old vertices keep their numbers and move exactly as before
    np.testing.assert_allclose(b[:n], a, atol=1e-4)
    # a midpoint stays near the middle of its deformed edge: exactly for the linear kinds; a
    # rotation turns it by the mean of its ends' angles, which bends it off the chord (here
    # 25 degrees across a weight ramp of two edges: up to a tenth of the edge's length)
    _, _, edges = midpoint_split(small.rest_vertices, small.triangles)
    ends = a[edges]
    off = np.linalg.norm(b[n:] - ends.mean(axis=1), axis=1)
    length = np.linalg.norm(ends[:, 0] - ends[:, 1], axis=1)
    assert (off <= 0.15 * length + 1e-4).all(), float((off / length).max())
    moved = np.linalg.norm(b[n:] - dense.rest_vertices[n:], axis=1)
    assert moved.max() > 5.0  # they did move


def test_morph_midpoints_move_by_the_mean_of_their_ends():
    small = sphere_character()
    dense = subdivided(small, 1, smooth=False)
    n = small.n_vertices
    d0 = dense.evaluate({"bulge": 100.0}) - dense.rest_vertices
    _, _, edges = midpoint_split(small.rest_vertices, small.triangles)
    np.testing.assert_allclose(d0[n:], 0.5 * (d0[edges[:, 0]] + d0[edges[:, 1]]), atol=1e-5)


def test_parts_landmarks_colours_and_file_round_trip(tmp_path):
    small = sphere_character(two=True)
    dense = subdivided(small, 1, parts=["skin"])
    skin, other = dense.part("skin"), dense.part("other")
    assert (skin.first, skin.count) == (0, 4 * small.part("skin").count)
    assert (other.first, other.count) == (skin.count, small.part("other").count)
    assert dense.metadata["subdivided"]["parts"] == ["skin"]
    path = tmp_path / "dense.glb"
    dense.save(path)
    again = charfile.load(path)
    assert again.n_vertices == dense.n_vertices
    assert np.array_equal(again.evaluate({"nod": 20.0}), dense.evaluate({"nod": 20.0}))
    with pytest.raises(ValueError, match="no part nose"):
        subdivided(small, 1, parts=["nose"])
    with pytest.raises(ValueError, match="would make about"):
        subdivided(small, 12)


def test_at_least_reaches_the_goal_without_overshooting():
    small = Character.load(CHARACTERS / "testhead.glb")
    for goal in (small.n_vertices + 1000, 3 * small.n_vertices, 9 * small.n_vertices):
        dense, how = at_least(small, goal)
        assert goal <= dense.n_vertices < 4 * goal, (goal, dense.n_vertices, how)
        assert [p.name for p in dense.parts] == [p.name for p in small.parts]
        assert dense.landmarks == small.landmarks


def test_the_dense_olga_build_script(tmp_path):
    out = tmp_path / "olga-dense.glb"
    run = subprocess.run([sys.executable, str(ROOT / "characters" / "build_olga_dense.py"),
                          "-o", str(out)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "wrote" in run.stdout and out.exists()
    dense = charfile.load(out)
    olga = charfile.load(CHARACTERS / "olga.glb")
    assert 100_000 <= dense.n_vertices < 130_000
    assert [p.name for p in dense.parameters] == [p.name for p in olga.parameters]
    values = {"jaw_rotation": 15.0, "smile": 70.0, "neck_yaw": 20.0}
    np.testing.assert_allclose(dense.evaluate(values)[:olga.n_vertices], olga.evaluate(values),
                               atol=1e-3)
    bad = subprocess.run([sys.executable, str(ROOT / "characters" / "build_olga_dense.py"),
                          "--vertices", "0", "-o", str(out)], capture_output=True, text=True)
    assert bad.returncode == 2 and "--vertices 0" in bad.stderr


def test_a_weight_split_across_an_edge_is_interpolated():
    v = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0]], np.float32)
    c = Character("t", v, [[0, 1, 2]], [Part("p", 0, 1)],
                  [Parameter("x", deformators=[Deformator("translation", [1], [0.8],
                                                          amount=(0, 0, 10.0))])])
    d = subdivided(c, 1, smooth=False)
    dz = d.evaluate({"x": 100.0})[:, 2]
    # vertex 1 moves 8; the midpoints of its two edges 4; the third midpoint stays
    assert dz[1] == pytest.approx(8.0)
    assert sorted(np.round(dz[3:], 5).tolist()) == [0.0, 4.0, 4.0]


def test_the_command_line(tmp_path):
    from olga.cli import main

    out = tmp_path / "head.glb"
    src = str(CHARACTERS / "testhead.glb")
    assert main(["subdivide", src, "-o", str(out), "--times", "1", "--parts", "skin"]) == 0
    dense = charfile.load(out)
    small = charfile.load(src)
    assert dense.part("skin").count == 4 * small.part("skin").count
    assert dense.part("nose").count == small.part("nose").count
    assert main(["subdivide", src, "-o", str(tmp_path / "v.glb"), "--vertices", "9000"]) == 0
    assert charfile.load(tmp_path / "v.glb").n_vertices >= 9000


@pytest.mark.parametrize("args, message", [
    (["--times", "9"], "would make about"),
    (["--parts", "elbow"], "no part elbow"),
    (["--vertices", "-5"], "is not in 1 .."),
    (["--vertices", "9000", "--parts", "skin"], "--parts goes with --times"),
])
def test_the_command_line_refuses_bad_requests_in_one_line(tmp_path, capsys, args, message):
    from olga.cli import main

    out = tmp_path / "x.glb"
    assert main(["subdivide", str(CHARACTERS / "testhead.glb"), "-o", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
