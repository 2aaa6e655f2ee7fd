"""Blendshape avatars: a rigged face baked into ARKit's 52 targets (`olga export --blendshapes
arkit`), checked by the Khronos validator, imported back (`olga import`: morph deformators
driving Olga's standard parameters), spoken with the lips closed at every /p b m/."""

from __future__ import annotations

import json
import os
import shutil
import subprocess

import heads
import numpy as np
import pytest

from olga import avatar, charfile
from olga.cli import main as olga_main
from olga.export import arkit
from olga.importer import import_mesh
from olga.rig import landmarks
from olga.rig.rigger import rig

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """(rigged ico head, avatar path, imported character, export stdout)."""
    base = tmp_path_factory.mktemp("avatar")
    scene, marks = heads.ico_head()
    scene.export(base / "ico.glb")
    c, _ = import_mesh(base / "ico.glb", scale=1.0)
    face, _ = rig(c, landmarks.parse({"landmarks": marks}, c.rest_vertices))
    face.save(base / "face.glb")
    out = base / "avatar.glb"
    assert olga_main(["export", str(base / "face.glb"), "--blendshapes", "arkit", "-o",
                      str(out)]) == 0
    assert olga_main(["import", str(out), "-o", str(base / "back.glb")]) == 0
    return face, out, charfile.load(base / "back.glb")


def test_avatar_passes_the_khronos_validator(exported):
    node = shutil.which("node")
    if not node or not os.path.exists(os.path.join(ROOT, ".tools/gltf/node_modules/gltf-validator")):
        pytest.fail("the Khronos glTF validator is not installed: run `make setup`")
    env = dict(os.environ, NODE_PATH=os.path.join(ROOT, ".tools/gltf/node_modules"))
    run = subprocess.run([node, os.path.join(ROOT, "tools/validate_gltf.js"), str(exported[1])],
                         capture_output=True, text=True, env=env, timeout=120)
    report = json.loads(run.stdout)
    assert report["issues"]["numErrors"] == 0, report["issues"]["messages"][:5]
    assert report["issues"]["numWarnings"] == 0, report["issues"]["messages"][:5]
    assert report["info"]["hasMorphTargets"]


def test_avatar_has_the_52_arkit_targets_by_name(exported):
    _, path, _ = exported
    doc, _ = charfile.parse_glb(path, path.read_bytes())
    mesh = doc["meshes"][0]
    assert mesh["extras"]["targetNames"] == arkit.table()["names"]
    assert all(len(p["targets"]) == 52 for p in mesh["primitives"])


def test_imported_avatar_moves_like_the_basis(exported):
    """The import's parameters reproduce the avatar's own blendshapes: jaw_rotation 25 = the
    jawOpen target at weight 1, exactly (the morph kind is the blendshape sum)."""
    face, path, back = exported
    data = avatar.read_morph_gltf(path)
    v = back.evaluate({"jaw_rotation": 25.0})
    np.testing.assert_allclose(v, data["vertices"] + data["targets"]["jawOpen"], atol=2e-3)
    v = back.evaluate({"smile": 100.0})
    exp = data["vertices"] + data["targets"]["mouthSmileLeft"] + data["targets"][
        "mouthSmileRight"] + 0.3 * (data["targets"]["cheekSquintLeft"]
                                    + data["targets"]["cheekSquintRight"])
    np.testing.assert_allclose(v, exp, atol=2e-3)


def test_basis_error_on_the_viseme_poses_is_reported_and_small_outside_the_mouth(exported):
    face, _, _ = exported
    T, fig = avatar.bake_arkit(face)
    out = fig["viseme_error_outside_mm"]
    # a turned jaw is not linear: a few mm at the open vowels, most where the lower lip is
    # tucked under the incisors over an open jaw (/f v/, about 6 mm); the lips of /p b m/ close
    assert max(out.values()) < 8.0, out
    assert out["bilabial"] < 1.0, out
    assert set(fig["viseme_error_mm"]) == set(out)


def test_imported_avatar_speaks_and_closes_its_lips(exported):
    from olga.speech import rules, tracks, tts

    _, _, back = exported
    try:
        u = tts.synthesize("a papa, a baba, a mama")
    except Exception as exc:  # noqa: BLE001
        pytest.skip(f"no speech synthesis: {exc}")
    tr = tracks(u)
    vs = rules.visual_segments(u)
    lm = back.landmarks
    closed = opened = 0
    for start, end, cls in zip(vs.starts, vs.ends, vs.classes, strict=True):
        t = 0.5 * (start + end)
        pose = {k: float(np.clip(tk.at(t), back.param(k).min, back.param(k).max))
                for k, tk in tr.items() if back.has_param(k)}
        v = back.evaluate(pose)
        gap = float(np.linalg.norm(v[lm["upper_lip_center"]] - v[lm["lower_lip_center"]]))
        if cls == "bilabial":
            assert gap <= 0.5, (t, gap)
            closed += 1
        elif cls == "a" and start > 0.1:  # (not the first, still opening from rest)
            assert gap > 5.0, (t, gap)
            opened += 1
    assert closed >= 6 and opened >= 2


def test_lip_closure_at_every_jaw(exported):
    _, _, back = exported
    lm = back.landmarks
    for jaw in (0.0, 6.25, 12.5, 25.0):
        v = back.evaluate({"jaw_rotation": jaw, "bilabial_occlusion": 100.0})
        assert np.linalg.norm(v[lm["upper_lip_center"]] - v[lm["lower_lip_center"]]) <= 0.5


def test_lip_landmarks_guessed_without_extras(exported, tmp_path):
    """An avatar that does not name its lips: found from mouthClose and jawOpen."""
    _, path, _ = exported
    data = avatar.read_morph_gltf(path)
    guess = avatar._guess_lips(data["vertices"], data["targets"], "mouthClose", "jawOpen")
    v = data["vertices"]
    true = data["landmarks"]
    assert np.linalg.norm(v[guess["lower_lip_center"]] - v[true["lower_lip_center"]]) < 3.0
    assert np.linalg.norm(v[guess["upper_lip_center"]] - v[true["upper_lip_center"]]) < 3.0


def test_avatar_table_names_match_the_export_table():
    t = avatar.avatar_table()
    assert t["arkit"]["names"] == arkit.table()["names"]
    assert len(t["oculus"]["names"]) == 15
    params = set(t["units"])
    assert set(t["arkit"]["parameters"]) <= params and set(t["oculus"]["parameters"]) <= params


def test_take_as_arkit_weights(exported, tmp_path):
    """`olga say -o x.arkit.glb --character face.glb`: the avatar once, 52 weights per frame
    (the ARKit mapping of the take's values), validator-clean; the lips of the rebuilt frames
    (rest + weights x targets) close at /p b m/."""
    from olga.export import arkit

    face, _, _ = exported
    cpath = tmp_path / "face.glb"
    face.save(cpath)
    out = tmp_path / "papa.arkit.glb"
    assert olga_main(["say", "a papa, a baba, a mama", "-o", str(out), "--character",
                      str(cpath)]) == 0
    assert (tmp_path / "papa.wav").exists()
    doc, blob = charfile.parse_glb(out, out.read_bytes())
    anim = doc["animations"][0]
    frames = doc["extras"]["olga"]["frames"]
    acc = doc["accessors"][anim["samplers"][0]["output"]]
    assert acc["count"] == frames * 52
    view = doc["bufferViews"][acc["bufferView"]]
    w = np.frombuffer(blob, np.float32, frames * 52, view.get("byteOffset", 0)).reshape(frames, 52)
    names = arkit.table()["names"]
    data = avatar.read_morph_gltf(out)
    T = np.stack([data["targets"][n] for n in names])
    lm = data["landmarks"]
    gaps = []
    for k in range(frames):
        v = data["vertices"] + np.tensordot(w[k].astype(np.float64), T, axes=1)
        gaps.append(np.linalg.norm(v[lm["upper_lip_center"]] - v[lm["lower_lip_center"]]))
    gaps = np.array(gaps)
    jaw = w[:, names.index("jawOpen")]
    close = w[:, names.index("mouthClose")]
    closing = (close > 0.95 * jaw) & (jaw > 0.05)
    assert closing.sum() >= 3 and gaps[closing].max() < 1.0, gaps[closing]
    assert gaps.max() > 5.0  # and the mouth opens
    size_per_s = (out.stat().st_size - 0) / doc["extras"]["olga"]["duration"]
    assert frames * 52 * 4 / doc["extras"]["olga"]["duration"] < 6000  # weights: ~5 kB/s
    del size_per_s
    node = shutil.which("node")
    env = dict(os.environ, NODE_PATH=os.path.join(ROOT, ".tools/gltf/node_modules"))
    run = subprocess.run([node, os.path.join(ROOT, "tools/validate_gltf.js"), str(out)],
                         capture_output=True, text=True, env=env, timeout=120)
    report = json.loads(run.stdout)
    assert report["issues"]["numErrors"] == 0 and report["issues"]["numWarnings"] == 0
    assert report["info"]["animationCount"] == 1


def test_an_oculus_viseme_avatar_imports_and_closes_its_lips(exported, tmp_path):
    """An avatar with the 15 Oculus visemes as morph targets (made here from the rigged face's
    own poses) imports with Olga's parameters driving them; bilabial closure in target mode
    closes the lips over any opening of viseme_aa."""
    from olga import charfile as cf
    from olga.fileio import atomic_write

    face, _, _ = exported
    names = avatar.avatar_table()["oculus"]["names"]
    rest = face.evaluate({}).astype(np.float64)
    poses = {"viseme_aa": {"jaw_rotation": 25.0},
             "viseme_PP": {"jaw_rotation": 25.0, "bilabial_occlusion": 100.0},
             "viseme_I": {"mouth_width": 100.0}, "viseme_U": {"lip_rounding": 100.0}}
    T = np.zeros((len(names), face.n_vertices, 3), np.float32)
    for k, n in enumerate(names):
        if n in poses:
            T[k] = face.evaluate(poses[n]) - rest
    T[names.index("viseme_PP")] -= T[names.index("viseme_aa")]  # closing relative to the jaw
    doc, blob = avatar.avatar_gltf(face, T, names)
    doc["extras"] = {}  # no landmarks named: they are guessed
    path = tmp_path / "oculus.glb"
    atomic_write(path, cf.glb_bytes(doc, blob))
    c, notes = avatar.import_avatar(path)
    assert any("oculus" in n for n in notes), notes
    assert {"jaw_rotation", "bilabial_occlusion", "mouth_width", "lip_rounding"} <= set(
        c.parameter_names)
    lm = c.landmarks
    for jaw in (0.0, 6.25, 12.5, 25.0):
        v = c.evaluate({"jaw_rotation": jaw, "bilabial_occlusion": 100.0})
        assert np.linalg.norm(v[lm["upper_lip_center"]] - v[lm["lower_lip_center"]]) <= 0.5
    v = c.evaluate({"jaw_rotation": 25.0})
    assert np.linalg.norm(v[lm["upper_lip_center"]] - v[lm["lower_lip_center"]]) > 10.0
