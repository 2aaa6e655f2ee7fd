"""Import of static meshes through trimesh, and the command-line tools around the file."""

import json
import subprocess
import sys

import numpy as np
import pytest
import trimesh

from olga import charfile
from olga.errors import CharacterFileError
from olga.importer import import_mesh
from olga.paths import CHARACTERS

HEAD = CHARACTERS / "testhead.glb"


def olga(*args):
    return subprocess.run([sys.executable, "-m", "olga.cli", *args], capture_output=True, text=True,
                          timeout=120)


@pytest.mark.parametrize("suffix", [".obj", ".ply", ".stl", ".off", ".glb"])
def test_import_formats(tmp_path, suffix):
    mesh = trimesh.creation.icosphere(2, radius=0.05 if suffix == ".glb" else 50)
    src = tmp_path / f"ball{suffix}"
    mesh.export(src)
    character, report = import_mesh(src)
    assert len(character.triangles) == len(mesh.faces)
    size = np.ptp(character.rest_vertices, axis=0)
    np.testing.assert_allclose(size, 100, rtol=0.05)  # glTF metres became millimetres
    out = tmp_path / "c.glb"
    charfile.save(character, out)
    assert charfile.load(out).n_vertices == character.n_vertices


def test_scene_with_several_meshes_keeps_parts_colours_and_transforms(tmp_path):
    a = trimesh.creation.box((0.02, 0.02, 0.02))
    a.visual.face_colors = [255, 0, 0, 255]
    b = trimesh.creation.icosphere(1, radius=0.01)
    b.visual.vertex_colors = np.tile([0, 0, 255, 255], (len(b.vertices), 1))
    scene = trimesh.Scene()
    scene.add_geometry(a, node_name="cube")
    scene.add_geometry(b, node_name="ball", transform=trimesh.transformations.translation_matrix((0.1, 0, 0)))
    src = tmp_path / "scene.glb"
    scene.export(src)
    character, report = import_mesh(src)
    names = [p.name for p in character.parts]
    assert sorted(names) == ["ball", "cube"]
    ball = character.part_vertices("ball")
    assert character.rest_vertices[ball, 0].mean() == pytest.approx(100, abs=1)
    cube = character.part("cube")
    colors = character.vertex_colors
    assert colors is not None or cube.color[0] > 0.9
    if colors is not None:
        assert colors[ball, 2].min() > 0.9
    assert report.lines()[0].startswith("imported")


def test_unreadable_mesh_is_a_clear_error(tmp_path):
    bad = tmp_path / "bad.obj"
    bad.write_text("this is not a mesh\n")
    with pytest.raises(CharacterFileError):
        import_mesh(bad)
    with pytest.raises(CharacterFileError, match="no such file"):
        import_mesh(tmp_path / "missing.ply")


def test_cli_import_check_pose(tmp_path):
    src = tmp_path / "blob.ply"
    trimesh.creation.icosphere(2, radius=40).export(src)
    out = tmp_path / "blob.glb"
    r = olga("import", str(src), "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "wrote" in r.stdout
    r = olga("check", str(out), "--json")
    assert r.returncode == 0
    assert json.loads(r.stdout)["triangles"] == 320


def test_cli_check_summary_lists_parameters_and_deformators():
    r = olga("check", str(HEAD))
    assert r.returncode == 0
    assert "jaw_rotation" in r.stdout and "rotation    direct" in r.stdout
    summary = json.loads(olga("check", str(HEAD), "--json").stdout)
    assert summary["parameters"][0]["deformators"][0]["type"] == "rotation"


def test_cli_errors_have_no_traceback(tmp_path):
    bad = tmp_path / "bad.glb"
    bad.write_bytes(b"glTF" + b"\0" * 4)
    r = olga("check", str(bad))
    assert r.returncode == 2 and "Traceback" not in r.stderr and "truncated" in r.stderr
    r = olga("pose", str(HEAD), "--set", "jaw_rotation=99", "--landmarks")
    assert r.returncode == 2 and "outside its range" in r.stderr and "Traceback" not in r.stderr


def test_cli_pose_writes_meshes_and_landmarks(tmp_path):
    for suffix in (".obj", ".ply", ".glb"):
        out = tmp_path / f"posed{suffix}"
        r = olga("pose", str(HEAD), "--set", "jaw_rotation=20", "-o", str(out))
        assert r.returncode == 0, r.stderr
        mesh = trimesh.load(out, force="mesh", process=False)
        assert len(mesh.faces) == len(charfile.load(HEAD).triangles)
    r = olga("pose", str(HEAD), "--set", "jaw_rotation=20", "--set", "bilabial_occlusion=100",
             "--landmarks")
    marks = json.loads(r.stdout)
    gap = np.linalg.norm(np.subtract(marks["upper_lip_center"], marks["lower_lip_center"]))
    assert gap <= 0.5


# ---------------------------------------------------------------------------- bad inputs (issue 11)

_PLY = ("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        "{v}\n1 0 0\n0 1 0\n3 {f}\n")
_OBJ = "v {v}\nv 1 0 0\nv 0 1 0\nf {f}\n"
_OFF = "OFF\n3 1 0\n{v}\n1 0 0\n0 1 0\n3 {f}\n"

#: (label, file name, content, extra arguments, what the one-line message says)
BAD_IMPORTS = [
    ("OBJ NaN", "m.obj", _OBJ.format(v="0 0 nan", f="1 2 3"), [], "not finite"),
    ("OBJ Inf", "m.obj", _OBJ.format(v="0 inf 0", f="1 2 3"), [], "not finite"),
    ("OBJ 1e40", "m.obj", _OBJ.format(v="0 0 1e40", f="1 2 3"), [], "beyond 1e+06 mm"),
    ("OBJ 1e400", "m.obj", _OBJ.format(v="1e400 0 0", f="1 2 3"), [], "not finite"),
    ("OBJ index 0", "m.obj", _OBJ.format(v="0 0 0", f="0 1 2"), [], "at line 4: face index 0"),
    ("OBJ index -0", "m.obj", _OBJ.format(v="0 0 0", f="1 -0 2"), [], "face index -0"),
    ("OBJ index 0 with normals", "m.obj", _OBJ.format(v="0 0 0", f="0//1 1//1 2//1"), [],
     "face index 0"),
    ("PLY NaN", "m.ply", _PLY.format(v="nan 0 0", f="0 1 2"), [], "not finite"),
    ("PLY index out of range", "m.ply", _PLY.format(v="0 0 0", f="0 1 7"), [],
     "face vertex index 7 out of range"),
    ("PLY negative index", "m.ply", _PLY.format(v="0 0 0", f="0 -1 2"), [],
     "face vertex index -1 out of range"),
    ("OFF Inf", "m.off", _OFF.format(v="0 0 inf", f="0 1 2"), [], "not finite"),
    ("OFF 1e308", "m.off", _OFF.format(v="0 0 1e308", f="0 1 2"), [], "beyond 1e+06 mm"),
    ("scale nan", "m.obj", _OBJ.format(v="0 0 0", f="1 2 3"), ["--scale", "nan"], "--scale must be"),
    ("scale inf", "m.obj", _OBJ.format(v="0 0 0", f="1 2 3"), ["--scale", "inf"], "--scale must be"),
    ("scale 1e40", "m.obj", _OBJ.format(v="0 0 0", f="1 2 3"), ["--scale", "1e40"], "--scale must be"),
    ("scale 0", "m.obj", _OBJ.format(v="0 0 0", f="1 2 3"), ["--scale", "0"], "--scale must be"),
    ("scale -2", "m.obj", _OBJ.format(v="0 0 0", f="1 2 3"), ["--scale=-2"], "--scale must be"),
    ("scale that overflows", "m.obj", _OBJ.format(v="0 0 5000", f="1 2 3"), ["--scale", "1e5"],
     "beyond 1e+06 mm"),
    ("not UTF-8", "m.obj", "v 0 0 0\xff\xfe\nv 1 0 0\nf 1 2 3\n\xff\xfd", [], "trimesh cannot read"),
    ("random bytes PLY", "m.ply", None, [], "trimesh cannot read"),
    ("random bytes OBJ", "m.obj", None, [], "no triangle mesh"),
    ("random bytes STL", "m.stl", None, [], "no triangle mesh"),
    ("empty OFF", "m.off", "", [], ""),
    ("a folder", "dir.obj", "DIR", [], "not a file"),
    ("no such file", "missing.obj", "MISSING", [], "no such file"),
    ("output in a missing folder", "m.obj", _OBJ.format(v="0 0 0", f="1 2 3"),
     ["-o", "nodir/out.glb"], "folder nodir does not exist"),
    ("output not .glb", "m.obj", _OBJ.format(v="0 0 0", f="1 2 3"), ["-o", "out.txt"],
     "ending in .glb"),
    ("output is a folder", "m.obj", _OBJ.format(v="0 0 0", f="1 2 3"), ["-o", "."],
     "folder"),
]


@pytest.mark.parametrize("label,name,content,extra,message", BAD_IMPORTS,
                         ids=[case[0] for case in BAD_IMPORTS])
def test_bad_imports_are_one_line_exit_2_and_write_nothing(tmp_path, monkeypatch, capsys, label,
                                                           name, content, extra, message):
    from olga import cli

    monkeypatch.chdir(tmp_path)
    src = tmp_path / name
    if content == "DIR":
        src.mkdir()
    elif content is None:
        src.write_bytes(np.random.default_rng(11).integers(0, 256, 3000, dtype=np.uint8).tobytes())
    elif content != "MISSING":
        src.write_bytes(content.encode("latin-1") if "\xff" in content else content.encode())
    args = ["import", str(src)] + (extra if "-o" in extra else ["-o", "out.glb", *extra])
    code = cli.main(args)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("olga import: ") and message in err
    assert "Traceback" not in err and "charset_normalizer" not in err
    assert not (tmp_path / "out.glb").exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
