"""``olga rig``: three head meshes of different topology, size and mouth (tests/heads.py) rigged
from landmarks (or from the surface), checked, spoken and looked at.

- the test head's outside (separate lip parts apart at rest, a skin behind them, eyeballs and
  lids), with its landmarks;
- an icosphere head (lips joined: the skin is cut), landmarks from a JSON file, a neck;
- a UV-sphere child head in centimetres with an open mouth, every landmark found automatically.
"""

from __future__ import annotations

import json
import re
import time

import heads
import numpy as np
import pytest

from olga import charfile
from olga.cli import main as olga_main
from olga.rig import checks


def _rig_cli(tmp_path, mesh_path, marks=None, extra=()):
    out = tmp_path / "face.glb"
    args = ["rig", str(mesh_path), "-o", str(out), *extra]
    if marks is not None:
        lj = tmp_path / "landmarks.json"
        lj.write_text(json.dumps({"unit": "mm", "landmarks": marks}))
        args += ["--landmarks", str(lj)]
    t0 = time.process_time()
    rc = olga_main(args)
    cpu = time.process_time() - t0
    return rc, out, cpu


@pytest.fixture(scope="module")
def rigged(tmp_path_factory):
    """name -> (rigged character, exit status, CPU seconds, stdout lines)."""
    out = {}
    base = tmp_path_factory.mktemp("rig")
    scene, marks = heads.testhead_mesh()
    scene.export(base / "testhead.glb")
    scene, ico_marks = heads.ico_head()
    (base / "ico").mkdir()
    scene.export(base / "ico" / "ico.glb")
    heads.uv_head().export(base / "uv.obj")
    jobs = {"testhead": (base / "testhead.glb", marks, ["--scale", "1"]),
            "ico": (base / "ico" / "ico.glb", ico_marks, ["--scale", "1"]),
            "uv": (base / "uv.obj", None, [])}
    for name, (mesh, m, extra) in jobs.items():
        d = base / f"out_{name}"
        d.mkdir()
        rc, path, cpu = _rig_cli(d, mesh, m, extra)
        out[name] = (charfile.load(path), rc, cpu)
    return out


MESHES = ("testhead", "ico", "uv")


@pytest.mark.parametrize("name", MESHES)
def test_rigged_character_passes_its_checks(rigged, name):
    c, rc, cpu = rigged[name]
    result = checks.run(c)
    assert all(ch.ok for ch in result), checks.report(result)
    assert rc == 0
    # the guarantees themselves, measured here again
    for jaw in (0.0, 6.25, 12.5, 25.0):
        v = c.evaluate({"jaw_rotation": jaw, "bilabial_occlusion": 100.0})
        gap = np.linalg.norm(v[c.landmarks["upper_lip_center"]] - v[c.landmarks["lower_lip_center"]])
        assert gap <= 0.5, (jaw, gap)


@pytest.mark.parametrize("name", MESHES)
def test_rig_builds_the_standard_set_and_is_quick(rigged, name):
    c, _rc, cpu = rigged[name]
    names = {p.name for p in c.parameters}
    speech = {"jaw_rotation", "mouth_width", "lip_rounding", "lip_protrusion",
              "bilabial_occlusion", "labiodental_occlusion", "tongue_tip_elevation"}
    assert speech | {"smile", "eyebrow_raise", "eyebrow_shape"} <= names
    order = [p.name for p in c.parameters]
    assert order.index("jaw_rotation") < order.index("bilabial_occlusion") < order.index(
        "labiodental_occlusion")
    for p in ("mouth", "upper_teeth", "lower_teeth", "tongue", "palate"):
        assert c.part_vertices(p).size > 0
    eyes = {"testhead": True, "ico": True, "uv": False}[name]
    assert ({"gaze_yaw", "gaze_pitch", "eyelid_closure", "eyelid_closure_left"} <= names) == eyes
    assert ({"neck_yaw", "neck_pitch", "neck_roll"} <= names) == (name == "ico")
    assert cpu < 10.0, f"rigging took {cpu:.1f} s of CPU"


def test_bilabial_targets_are_target_mode(rigged):
    c, _, _ = rigged["ico"]
    for name in ("bilabial_occlusion", "labiodental_occlusion", "tongue_tip_elevation"):
        assert all(not d.direct for d in c.param(name).deformators
                   if d.kind != "scaling"), name


def test_landmarks_from_the_surface_are_near_the_true_mouth(rigged):
    """The UV head was rigged with no landmarks: the lip line and corners were found on the
    surface; the opening is 31 mm wide at y = -32 mm."""
    c, _, _ = rigged["uv"]
    v = c.rest_vertices
    left, right = v[c.landmarks["mouth_corner_left"]], v[c.landmarks["mouth_corner_right"]]
    assert 26.0 < left[0] - right[0] < 36.0
    assert abs(0.5 * (left[1] + right[1]) + 32.0) < 2.5
    up, low = v[c.landmarks["upper_lip_center"]], v[c.landmarks["lower_lip_center"]]
    assert up[1] > low[1] and abs(up[0]) < 2 and abs(low[0]) < 2


def test_landmark_file_errors_are_clear(tmp_path):
    from olga.rig import landmarks
    from olga.rig.landmarks import LandmarkError

    v = np.zeros((4, 3), np.float32)
    bad = tmp_path / "l.json"
    for doc, what in (({"landmarks": {"chin": [0, 0]}}, "chin: expected [x, y, z]"),
                      ({"landmarks": {"chinn": [0, 0, 0]}}, "unknown landmark 'chinn'"),
                      ({"landmarks": {"chin": 9}}, "vertex 9 out of range"),
                      ({"unit": "cm", "landmarks": {}}, "unit 'cm'")):
        bad.write_text(json.dumps(doc))
        with pytest.raises(LandmarkError, match=re.escape(what)):
            landmarks.read(bad, v)
    bad.write_text("{nope")
    with pytest.raises(LandmarkError, match="not valid JSON"):
        landmarks.read(bad, v)
    bad.write_text('{"landmarks": {"chin": [NaN, 0, 0]}}')
    with pytest.raises(LandmarkError, match="not a finite position"):
        landmarks.read(bad, v)


def test_unit_guess_warns(capsys):
    from olga.importer import guess_scale

    assert guess_scale(150.0) == (1.0, None)
    f, warning = guess_scale(15.0)
    assert f == 10.0 and "cm" in warning
    f, warning = guess_scale(0.16)
    assert f == 1000.0 and "m " in warning
    f, warning = guess_scale(5000.0)
    assert f == 1.0 and "outside" in warning


def test_check_rig_command(rigged, tmp_path, capsys):
    c, _, _ = rigged["ico"]
    path = tmp_path / "ico.glb"
    c.save(path)
    assert olga_main(["check", str(path), "--rig"]) == 0
    out = capsys.readouterr().out
    assert "rig checks: all passed" in out and "lip-centre gap" in out


def test_check_rig_fails_a_broken_rig(rigged, tmp_path, capsys):
    """The checks are not a formality: a rig whose closure undoes only half the jaw fails."""
    c, _, _ = rigged["ico"]
    c = charfile.load(_save(c, tmp_path / "a.glb"))
    undo = c.param("bilabial_occlusion").deformators[0]
    undo.weights = undo.weights * 0.5
    undo.prepare()
    result = checks.run(c)
    failed = {ch.name for ch in result if not ch.ok}
    assert any("lip-centre gap" in n for n in failed) or any("interpenetration" in n
                                                               for n in failed), failed


def _save(c, path):
    c.save(path)
    return path


@pytest.mark.gl
@pytest.mark.parametrize("name", MESHES)
def test_speaks_with_closures_and_an_open_mouth(rigged, name, tmp_path):
    """"a papa, a baba, a mama" through the speech rules: the lips close at every /p b m/, and
    on every /a/ the open mouth shows the dark cavity and the teeth (rendered and counted)."""
    from PIL import Image

    from olga.render.camera import Camera
    from olga.render.offscreen import OffscreenView
    from olga.render.renderer import Renderer
    from olga.speech import rules, tracks, tts

    c, _, _ = rigged[name]
    try:
        u = tts.synthesize("a papa, a baba, a mama")
    except Exception as exc:  # noqa: BLE001 - no TTS on this machine
        pytest.skip(f"no speech synthesis: {exc}")
    tr = tracks(u)
    vs = rules.visual_segments(u)

    def pose(t):
        return {k: float(np.clip(tk.at(t), c.param(k).min, c.param(k).max))
                for k, tk in tr.items() if c.has_param(k)}

    closed = opened = 0
    v0 = c.rest_vertices
    lm = c.landmarks
    mouth = (v0[lm["mouth_corner_left"]] + v0[lm["mouth_corner_right"]]) / 2
    wh = 0.5 * np.linalg.norm(v0[lm["mouth_corner_left"]] - v0[lm["mouth_corner_right"]])
    with OffscreenView(320, 320) as view:
        r = Renderer(c)
        cam = Camera.preset("face", c, aspect=1.0)
        cam.target = mouth
        cam.distance *= 0.35
        for start, end, cls in zip(vs.starts, vs.ends, vs.classes, strict=True):
            t = 0.5 * (start + end)
            if cls == "bilabial":
                v = c.evaluate(pose(t))
                gap = np.linalg.norm(v[lm["upper_lip_center"]] - v[lm["lower_lip_center"]])
                assert gap <= 0.5, (t, gap)
                closed += 1
            elif cls == "a":
                v = c.evaluate(pose(t))
                r.update(v, c.normals(v))
                img = view.render(r, cam).astype(int)
                Image.fromarray(img.astype(np.uint8)).save(tmp_path / f"a_{opened}.png")
                # the camera looks at the mouth: dark cavity and white teeth in the middle
                mid = img[100:220, 80:240]
                dark = np.sum(mid.sum(axis=2) < 180)
                white = np.sum((mid.min(axis=2) > 185) & (np.ptp(mid, axis=2) < 40))
                assert dark > 300, (name, t, dark)
                assert white > 40, (name, t, white)
                opened += 1
        r.release()
    assert closed >= 6 and opened >= 3
    del wh
