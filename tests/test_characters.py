"""The characters built from code (characters/build_*.py): each script reproduces its committed
file, the files load and pass the Khronos glTF validator, and every rule and gesture that drives
Olga can drive the human face (the same speech and face parameter names, units and ranges)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess

import charchecks as cc
import numpy as np
import pytest

from olga import charfile

BUILT = ("olga", "human")


@pytest.mark.parametrize("name", BUILT)
def test_build_script_reproduces_the_committed_file(name, tmp_path):
    module = cc.build_module(name)
    out = tmp_path / f"{name}.glb"
    module.main(["-o", str(out)])
    committed = cc.CHARACTERS / f"{name}.glb"
    if out.read_bytes() == committed.read_bytes():
        return
    a, b = charfile.load(out), charfile.load(committed)  # at least identical arrays
    assert np.array_equal(a.rest_vertices, b.rest_vertices)
    assert np.array_equal(a.triangles, b.triangles)
    assert a.landmarks == b.landmarks
    assert a.parameter_names == b.parameter_names
    for p, q in zip(a.parameters, b.parameters, strict=True):
        for d, e in zip(p.deformators, q.deformators, strict=True):
            assert np.array_equal(d.indices, e.indices) and np.array_equal(d.weights, e.weights)


@pytest.mark.parametrize("name", BUILT)
def test_character_file_loads(name):
    c = charfile.load(cc.CHARACTERS / f"{name}.glb")
    assert c.problem() is None
    assert c.name == name
    c.evaluate({p.name: p.max for p in c.parameters})


@pytest.mark.parametrize("name", BUILT)
def test_character_file_passes_the_khronos_validator(name):
    node = shutil.which("node")
    modules = cc.ROOT / ".tools/gltf/node_modules"
    if not node or not (modules / "gltf-validator").exists():
        pytest.skip("the Khronos glTF validator is not installed (make setup)")
    env = dict(os.environ, NODE_PATH=str(modules))
    run = subprocess.run([node, str(cc.ROOT / "tools/validate_gltf.js"),
                          str(cc.CHARACTERS / f"{name}.glb")],
                         capture_output=True, text=True, env=env, timeout=120)
    report = json.loads(run.stdout)
    assert report["issues"]["numErrors"] == 0, report["issues"]["messages"][:5]


def test_human_has_every_speech_and_face_parameter_of_olga():
    olga = charfile.load(cc.CHARACTERS / "olga.glb")
    human = charfile.load(cc.CHARACTERS / "human.glb")
    for p in olga.parameters:
        if p.group in ("speech", "face") or p.name.startswith("neck"):
            q = human.param(p.name)
            assert (q.unit, q.min, q.max, q.neutral, q.group) == (
                p.unit, p.min, p.max, p.neutral, p.group), p.name
    needed = {n for n in olga.landmarks if not n.startswith(("hand", "wrist", "elbow"))}
    assert needed <= set(human.landmarks)


@pytest.fixture(scope="module")
def visemes():
    return cc.script("viseme_sheet")


@pytest.mark.parametrize("name", BUILT)
def test_visemes_read(name, visemes):
    """The target articulation of the rule tables' classes (as on docs/images/*-visemes.png)
    shows what a speechreader looks for: /i:/ spread, /u:/ rounded and protruded, /a/ open,
    /p/ closed, /f/ lower lip on the upper incisors, /l/ tongue tip on the palate."""
    c = charfile.load(cc.CHARACTERS / f"{name}.glb")

    def values(mnemonic):
        return visemes.values_for(c, visemes.targets(mnemonic)[1])

    rest = cc.mouth(c, {})
    i, u, a = (cc.mouth(c, values(m)) for m in ("i:", "u:", "a"))
    assert i["width"] >= 1.3 * rest["width"], (i, rest)
    assert u["width"] <= 0.65 * rest["width"] and u["forward"] >= 9.0, (u, rest)
    assert i["width"] >= 2.0 * u["width"]
    assert a["gap"] >= 12.0 and a["gap"] >= 2.5 * i["gap"], (a, i)
    assert cc.mouth(c, values("p"))["gap"] <= cc.TOL
    v = c.evaluate(values("f"))
    assert np.linalg.norm(cc.point(c, v, "upper_incisor_edge")
                          - cc.point(c, v, "lower_lip_center")) <= cc.TOL
    v = c.evaluate(values("l"))
    assert np.linalg.norm(cc.point(c, v, "tongue_tip") - cc.point(c, v, "palate_target")) <= cc.TOL


def test_viseme_targets_are_the_rule_tables(visemes):
    from olga.speech.rules import PARAMETERS, target_table

    cls, target = visemes.targets("u:")
    assert cls == "u" and list(target) == list(PARAMETERS)
    assert np.array_equal(np.array(list(target.values())), target_table()["u"], equal_nan=True)
    assert visemes.targets("_::")[0] == "rest"
    c = charfile.load(cc.CHARACTERS / "human.glb")
    values = visemes.values_for(c, visemes.targets("p")[1])  # undefined -> neutral
    assert values["mouth_width"] == c.param("mouth_width").neutral
    assert values["bilabial_occlusion"] == 100.0


def test_sheet_layout_is_gl_free():
    from olga.render import sheet

    tiles = [np.full((30, 40, 3), k * 40, np.uint8) for k in range(5)]
    image = sheet.grid(tiles, [f"t{k}" for k in range(5)], 3, title="title")
    assert image.size[0] == 3 * 40 and image.size[1] > 2 * 30
    assert np.asarray(image)[-1, 0].tolist() == [120, 120, 120]  # tile 3 starts row 2
    table = sheet.table([("row", [(tiles[0], "a"), (tiles[1], None)])], header_width=50)
    assert table.size == (50 + 2 * 40, 30 + 4)
    assert sheet.side_by_side(tiles[:2], gap=2).size == (82, 30)
