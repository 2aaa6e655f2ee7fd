"""The build scripts reproduce the committed character files byte for byte (geometry,
parameters, deformators, landmarks, joints, metadata), so the files in characters/ are what
the code in characters/parts/ builds."""

from __future__ import annotations

import runpy
from pathlib import Path

import pytest

from olga import charfile

CHARACTERS = Path(__file__).resolve().parents[1] / "characters"


@pytest.mark.parametrize("name", ["olga", "human", "testhead"])
def test_the_build_script_reproduces_the_committed_file(name, tmp_path):
    out = tmp_path / f"{name}.glb"
    script = runpy.run_path(str(CHARACTERS / f"build_{name}.py"), run_name="build")
    assert script["main"](["-o", str(out)]) == 0
    built, committed = out.read_bytes(), (CHARACTERS / f"{name}.glb").read_bytes()
    if built != committed:  # say what differs before failing
        a, b = charfile.load(out), charfile.load(CHARACTERS / f"{name}.glb")
        assert a.parameter_names == b.parameter_names
        assert a.n_vertices == b.n_vertices and a.landmarks == b.landmarks
    assert built == committed, f"characters/{name}.glb is not what build_{name}.py builds"


def test_no_builder_module_is_over_600_lines():
    for path in sorted((CHARACTERS / "parts").glob("*.py")):
        n = len(path.read_text(encoding="utf-8").splitlines())
        assert n <= 600, f"{path.name}: {n} lines"
