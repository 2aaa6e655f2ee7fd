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
