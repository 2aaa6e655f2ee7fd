"""The one file: round trip, atomic save, Khronos validation, clear errors for bad files."""

import json
import os
import shutil
import struct
import subprocess
from pathlib import Path

import corrupt
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from olga import charfile
from olga.errors import CharacterFileError
from olga.paths import CHARACTERS, ROOT

HEAD = CHARACTERS / "testhead.glb"


@pytest.fixture(scope="module")
def head():
    return charfile.load(HEAD)


def test_save_load_evaluate_identical(head, tmp_path):
    out = tmp_path / "copy.glb"
    charfile.save(head, out)
    again = charfile.load(out)
    values = {p.name: 0.6 * p.max for p in head.parameters}
    assert again.evaluate(values).tobytes() == head.evaluate(values).tobytes()
    assert again.summary() == head.summary()
    assert out.read_bytes() == charfile.to_bytes(again)  # stable bytes


def test_build_script_reproduces_the_test_head(tmp_path):
    import runpy

    out = tmp_path / "testhead.glb"
    runpy.run_path(str(CHARACTERS / "build_testhead.py"), run_name="build")["main"](["-o", str(out)])
    assert out.read_bytes() == HEAD.read_bytes()


def test_crash_during_save_keeps_the_old_file(head, tmp_path, monkeypatch):
    out = tmp_path / "c.glb"
    charfile.save(head, out)
    before = out.read_bytes()

    def boom(*a):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", boom)
    with pytest.raises(CharacterFileError, match="No space left"):
        charfile.save(head, out)
    assert out.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["c.glb"]  # no temporary left behind


def test_killed_writer_never_leaves_a_half_file(head, tmp_path):
    """A writer process killed at random moments: the file is always the old or the new one."""
    import signal
    import sys
    import time

    out = tmp_path / "c.glb"
    charfile.save(head, out)
    old = out.read_bytes()
    script = (
        "import sys; from olga import charfile\n"
        "c = charfile.load(sys.argv[1]); c.name = 'renamed'\n"
        "while True: charfile.save(c, sys.argv[2])\n"
    )
    rng = np.random.default_rng(0)
    for _ in range(5):
        p = subprocess.Popen([sys.executable, "-c", script, str(HEAD), str(out)])
        time.sleep(0.3 + rng.uniform(0, 0.4))
        p.send_signal(signal.SIGKILL)
        p.wait()
        data = out.read_bytes()
        loaded = charfile.load(out)
        assert data == old or loaded.name == "renamed"


def validator():
    node = shutil.which("node")
    mod = ROOT / ".tools/gltf/node_modules/gltf-validator"
    if not node or not mod.exists():
        pytest.fail("the Khronos glTF validator is not installed: run `make setup`")
    return node


@pytest.mark.parametrize("name", sorted(p.name for p in CHARACTERS.glob("*.glb")))
def test_character_files_pass_the_khronos_validator(name):
    node = validator()
    env = dict(os.environ, NODE_PATH=str(ROOT / ".tools/gltf/node_modules"))
    run = subprocess.run([node, str(ROOT / "tools/validate_gltf.js"), str(CHARACTERS / name)],
                         capture_output=True, text=True, env=env, timeout=120)
    report = json.loads(run.stdout)
    errors = [m for m in report["issues"]["messages"] if m["severity"] == 0]
    assert report["issues"]["numErrors"] == 0, errors
    assert report["issues"]["numWarnings"] == 0, report["issues"]["messages"]


# ----------------------------------------------------------------- bad files


def edit_json(path, out, change):
    doc, blob = charfile.parse_glb(path, path.read_bytes())
    change(doc)
    text = json.dumps(doc).encode()
    text += b" " * ((-len(text)) % 4)
    data = b"".join([struct.pack("<III", 0x46546C67, 2, 28 + len(text) + len(blob)),
                     struct.pack("<II", len(text), 0x4E4F534A), text,
                     struct.pack("<II", len(blob), 0x004E4942), blob])
    out.write_bytes(data)
    return out


def params(doc):
    return doc["extras"]["olga"]["parameters"]


CASES = [
    ("truncated", lambda p, o: o.write_bytes(p.read_bytes()[:1000]), "", "truncated"),
    ("not glTF", lambda p, o: o.write_bytes(b"solid cube\nendsolid\n"), "", "not a glTF binary"),
    ("wrong version", lambda p, o: edit_json(p, o, lambda d: d["extras"]["olga"].update(version=9)),
     "extras.olga.version", "format version 9"),
    ("glTF 1", lambda p, o: edit_json(p, o, lambda d: d["asset"].update(version="1.0")),
     "asset.version", "expected 2.x"),
    ("index out of range", lambda p, o: edit_json(
        p, o, lambda d: d["extras"]["olga"]["landmarks"].update(chin=10**7)),
     "extras.olga.landmarks.chin", "vertex index"),
    ("unknown deformator type", lambda p, o: edit_json(
        p, o, lambda d: params(d)[1]["deformators"][0].update(type="twist")),
     "extras.olga.parameters[1].deformators[0].type", "unknown deformator type 'twist'"),
    ("missing vertex", lambda p, o: edit_json(
        p, o, lambda d: params(d)[3]["deformators"][0].update(prototype={"vertex": 999999})),
     "extras.olga.parameters[3].deformators[0].prototype.vertex", "vertex index"),
    ("plain glTF", lambda p, o: edit_json(p, o, lambda d: d.pop("extras")), "extras.olga",
     "olga import"),
    ("bad range", lambda p, o: edit_json(p, o, lambda d: params(d)[0].update(min=50)),
     "extras.olga.parameters[0]", "increasing"),
    ("morph without offsets", lambda p, o: edit_json(
        p, o, lambda d: params(d)[1]["deformators"][0].update(type="morph")),
     "extras.olga.parameters[1].deformators[0]", "a morph needs 'offsets'"),
    ("offsets on a rotation", lambda p, o: edit_json(
        p, o, lambda d: params(d)[1]["deformators"][0].update(offsets=0)),
     "extras.olga.parameters[1].deformators[0].offsets", "only a morph has offsets"),
]


@pytest.mark.parametrize("label, corrupt, where, message", CASES, ids=[c[0] for c in CASES])
def test_bad_files_give_one_clear_error(tmp_path, label, corrupt, where, message):
    bad = tmp_path / "bad.glb"
    corrupt(HEAD, bad)
    with pytest.raises(CharacterFileError) as err:
        charfile.load(bad)
    assert err.value.where == where
    assert message in err.value.message
    assert str(bad) in str(err.value)


def write_blob_patch(tmp_path, offset, value):
    data = bytearray(HEAD.read_bytes())
    data[offset:offset + len(value)] = value
    out = tmp_path / "patched.glb"
    out.write_bytes(bytes(data))
    return out


def blob_start():
    data = HEAD.read_bytes()
    jlen = struct.unpack_from("<I", data, 12)[0]
    return 20 + jlen + 8


def accessor_offset(where):
    doc, _ = charfile.parse_glb(HEAD, HEAD.read_bytes())
    acc = doc["accessors"][where]
    view = doc["bufferViews"][acc["bufferView"]]
    return blob_start() + view.get("byteOffset", 0) + acc.get("byteOffset", 0)


def test_nan_coordinates_are_reported(tmp_path):
    bad = write_blob_patch(tmp_path, accessor_offset(0) + 12 * 7, struct.pack("<f", float("nan")))
    with pytest.raises(CharacterFileError, match="vertex 7 has a coordinate that is not finite"):
        charfile.load(bad)


def test_weights_outside_unit_interval_are_reported(tmp_path):
    doc, _ = charfile.parse_glb(HEAD, HEAD.read_bytes())
    acc = params(doc)[0]["deformators"][0]["influence"]["weights"]
    bad = write_blob_patch(tmp_path, accessor_offset(acc), struct.pack("<f", 1.5))
    with pytest.raises(CharacterFileError) as err:
        charfile.load(bad)
    assert err.value.where == "extras.olga.parameters[0].deformators[0].influence"
    assert "[0, 1]" in err.value.message


def test_the_corrupted_file_corpus_is_refused_at_a_place_or_valid(tmp_path):
    """Issue 11: ≥ 2,000 seeded variants (every named case, hostile values anywhere in the JSON,
    NaN/Inf/huge values in the binary chunk, byte flips and truncations): each is refused with one
    CharacterFileError naming the file and the place, or accepted and then valid (finite over the
    parameters' ranges, saves and loads again).  The named cases must all be refused."""
    items = corrupt.corpus()
    assert len(items) >= 2000
    assert sum(kind == "case" for _, kind, _ in items) >= 140
    result = corrupt.run(items, tmp_path)
    assert result["failures"] == []
    assert result["counts"]["refused"] > 0.9 * len(items)


@pytest.mark.parametrize("label", ["JSON nested 1000 deep in metadata", "5000-digit integer as min",
                                   "landmark given as a list in a control point",
                                   "axis [1e+308, 1e+308, 1e+308]", "joint parent cycle",
                                   "unit 'cm'", "COLOR_0 value nan", "buffer byteLength 2^31"])
def test_named_cases_name_their_place(tmp_path, label):
    doc, blob = corrupt.base_files()
    cases = {name: (d, b) for name, d, b in corrupt.named_cases(doc, blob)}
    path = tmp_path / "bad.glb"
    path.write_bytes(corrupt.glb(*cases[label]))
    with pytest.raises(CharacterFileError) as err:
        charfile.load(path)
    assert err.value.where, str(err.value)
    assert str(err.value).startswith(f"{path} at {err.value.where}: ")


def test_the_base_of_the_corpus_loads(tmp_path):
    path = tmp_path / "base.glb"
    path.write_bytes(corrupt.glb(*corrupt.base_files()))
    assert corrupt.check("base", "value", path.read_bytes(), tmp_path) == "accepted"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_random_corruption_of_the_test_head_is_refused_at_a_place_or_valid(tmp_path_factory, data):
    raw = bytearray(HEAD.read_bytes())
    how = data.draw(st.sampled_from(["flip", "truncate", "json"]))
    if how == "flip":
        for _ in range(data.draw(st.integers(1, 20))):
            i = data.draw(st.integers(0, len(raw) - 1))
            raw[i] = data.draw(st.integers(0, 255))
    elif how == "truncate":
        raw = raw[: data.draw(st.integers(0, len(raw) - 1))]
    else:  # damage the JSON chunk, keeping its length
        jlen = struct.unpack_from("<I", raw, 12)[0]
        for _ in range(data.draw(st.integers(1, 10))):
            i = data.draw(st.integers(20, 20 + jlen - 1))
            raw[i] = ord(data.draw(st.sampled_from(list('0123456789{}[]",:-.eE tfn'))))
    outcome = corrupt.check(how, "bytes", bytes(raw), Path(tmp_path_factory.mktemp("c")))
    assert outcome in ("refused", "accepted")


def test_morph_round_trip_and_bad_offsets(tmp_path):
    """A morph saves and loads bit for bit; offsets of the wrong count or not finite are refused
    with the place."""
    from olga.build import CharacterBuilder

    b = CharacterBuilder("m")
    rng = np.random.default_rng(0)
    b.add_part("skin", rng.normal(size=(30, 3)) * 10, np.array([[0, 1, 2], [2, 3, 4]]))
    p = b.parameter("x")
    b.deformator(p, "morph", np.arange(4, 24), np.full(20, 0.5), offsets=rng.normal(size=(20, 3)))
    c = b.build()
    path = tmp_path / "m.glb"
    c.save(path)
    c2 = charfile.load(path)
    assert np.array_equal(c2.evaluate({"x": 70}), c.evaluate({"x": 70}))
    assert np.array_equal(c2.param("x").deformators[0].offsets, c.param("x").deformators[0].offsets)
    doc, blob = charfile.parse_glb(path, path.read_bytes())
    acc = params(doc)[0]["deformators"][0]["offsets"]
    bad = tmp_path / "bad.glb"
    edit_json(path, bad, lambda d: d["accessors"][acc].update(count=19))
    with pytest.raises(CharacterFileError) as err:
        charfile.load(bad)
    assert err.value.where == "extras.olga.parameters[0].deformators[0].offsets"
    assert "19 offsets for 20 influenced vertices" in err.value.message
    view = doc["bufferViews"][doc["accessors"][acc]["bufferView"]]
    data = bytearray(path.read_bytes())
    blob_at = len(data) - len(blob)
    off = blob_at + view.get("byteOffset", 0)
    data[off:off + 4] = struct.pack("<f", float("nan"))
    bad.write_bytes(bytes(data))
    with pytest.raises(CharacterFileError, match="offset 0 is not finite"):
        charfile.load(bad)
