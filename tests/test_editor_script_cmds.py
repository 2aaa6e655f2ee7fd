"""Editor commands a script needs to rig a mesh it has never seen (issue 15): vertex positions,
weights from a dict, weights copied between deformators, selection by geometry in mm, the
import scale with a unit guess, and `olga::help` of an ensemble's subcommand without braces."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from editor.model import EditorSession


@pytest.fixture
def editor(tmp_path):
    m = trimesh.creation.icosphere(subdivisions=3, radius=80.0)
    path = tmp_path / "ball.obj"
    m.export(path)
    return EditorSession.open(path)


@pytest.fixture
def interp(editor):
    from editor.commands import make_interp

    return make_interp(editor)


def test_vertex_get_and_selection_by_geometry(interp, editor):
    v = editor.character.rest_vertices
    got = [float(x) for x in interp.eval("olga::edit::vertex get 5").split()]
    np.testing.assert_allclose(got, v[5], atol=1e-3)
    n = int(interp.eval("olga::edit::select box -20 -20 0 20 20 100"))
    inside = np.all((v >= (-20, -20, 0)) & (v <= (20, 20, 100)), axis=1)
    assert n == inside.sum() > 0 and np.array_equal(editor.selection, inside)
    n = int(interp.eval("olga::edit::select sphere 0 0 80 -radius 30"))
    assert n == int((np.linalg.norm(v - (0, 0, 80), axis=1) <= 30).sum())
    n = int(interp.eval("olga::edit::select plane 0 -10 0 0 -1 0"))
    assert n == int((v[:, 1] <= -10).sum())
    n2 = int(interp.eval("olga::edit::select sphere 0 0 80 -radius 30 -mode add"))
    assert n2 >= n
    with pytest.raises(Exception, match="no part named"):
        interp.eval("olga::edit::select box 0 0 0 1 1 1 -part nope")
    with pytest.raises(Exception, match="normal must not be zero"):
        interp.eval("olga::edit::select plane 0 0 0 0 0 0")


def test_weights_put_and_copy(interp, editor):
    interp.eval("olga::edit::param create jaw -unit deg -max 25 -group speech")
    interp.eval("olga::edit::select plane 0 -20 0 0 -1 0")
    interp.eval("olga::edit::deformator add rotation -name hinge")
    interp.eval("olga::edit::pivot point 0 -18 -5; olga::edit::axis 1 0 0; olga::edit::amount 25")
    assert int(interp.eval("olga::edit::weights put {3 0.25 7 1.0 11 0}")) == 3
    assert float(interp.eval("olga::edit::weights get 3")) == pytest.approx(0.25)
    assert float(interp.eval("olga::edit::weights get 11")) == 0.0
    with pytest.raises(Exception, match=r"a weight lies in \[0, 1\]"):
        interp.eval("olga::edit::weights put {3 1.5}")
    with pytest.raises(Exception, match="missing value"):
        interp.eval("olga::edit::weights put {3 0.5 9}")
    jaw = {int(k): float(w) for k, w in zip(*[iter(interp.eval("olga::edit::weights get").split())] * 2,
                                               strict=True)}
    interp.eval("olga::edit::param create lips -group speech")
    interp.eval("olga::edit::select vertices {1}")
    interp.eval("olga::edit::deformator add rotation -name undo")
    n = int(interp.eval("olga::edit::weights copy jaw 0 -scale 0.5"))
    assert n == len(jaw)
    got = editor.weights()
    for k, w in jaw.items():
        assert got[k] == pytest.approx(0.5 * w, abs=1e-6)
    interp.eval("olga::edit::undo")
    with pytest.raises(Exception, match="no parameter named"):
        interp.eval("olga::edit::weights copy nope")


def test_help_of_an_ensemble_subcommand_without_braces(interp):
    out = interp.eval("olga::help edit::weights falloff")
    assert "olga::edit::weights falloff x y z -radius mm" in out
    assert interp.eval("olga::help {edit::weights falloff}") == out


def test_import_scale_is_guessed_with_a_warning(tmp_path):
    m = trimesh.creation.icosphere(subdivisions=2, radius=7.5)  # a 15 cm head in cm
    path = tmp_path / "cm.obj"
    m.export(path)
    e = EditorSession.open(path)
    assert any("taken as cm" in line for line in e.messages), e.messages
    assert np.ptp(e.character.rest_vertices[:, 0]) == pytest.approx(150.0, rel=0.01)
    e2 = EditorSession.open(path, scale=1.0)  # the user's scale wins
    assert np.ptp(e2.character.rest_vertices[:, 0]) == pytest.approx(15.0, rel=0.01)


def test_part_colour_split_and_delete_faces(interp, editor):
    c = editor.character
    n_tri = len(c.triangles)
    interp.eval("olga::edit::part color [lindex [dict keys [olga::edit::part list]] 0] 0.2 0.1 0.1")
    assert editor.character.parts[0].color == (0.2, 0.1, 0.1, 1.0)
    with pytest.raises(Exception, match=r"in \[0, 1\]"):
        interp.eval("olga::edit::part color [lindex [dict keys [olga::edit::part list]] 0] 2 0 0")
    interp.eval("olga::edit::select box -30 -30 60 30 30 100")
    moved = int(interp.eval("olga::edit::part split lips -color {0.6 0.15 0.15}"))
    c2 = editor.character
    assert moved > 0 and c2.parts[-1].name == "lips" and c2.parts[-1].count == moved
    assert len(c2.triangles) == n_tri and c2.parts[-1].color == (0.6, 0.15, 0.15, 1.0)
    assert np.array_equal(np.sort(c2.triangles, axis=None), np.sort(c.triangles, axis=None))
    interp.eval("olga::edit::select sphere 0 0 80 -radius 15")
    gone = int(interp.eval("olga::edit::faces delete"))
    assert gone > 0 and len(editor.character.triangles) == n_tri - gone
    assert editor.character.n_vertices == c.n_vertices
    interp.eval("olga::edit::undo")
    assert len(editor.character.triangles) == n_tri
    with pytest.raises(Exception, match="exists already"):
        interp.eval("olga::edit::part split lips")
