"""The corrupted-character corpus: a seeded list of damaged character files.

A small character (two parts, vertex colours, every deformator kind in direct and target mode,
control points of every shape, a joint chain, landmarks, metadata) is saved, and each variant
damages it one way:

- ``case``: the named cases of issue 11 (deep JSON, huge integer literals, NaN/Inf in metadata,
  a bad unit, bad colours and roughness, joint cycles, duplicate and empty names, axes that cannot
  be normalised, control points of the wrong shape, unused glTF objects with bad fields, ...);
  each must be refused, at a place in the file;
- ``value``: one JSON value anywhere in the document replaced by a hostile one (NaN, Inf, 1e308,
  an integer literal of 400 or 5,000 digits, a wrong type, -1, 2^31, a list, an object, unicode);
- ``blob``: a value of the binary chunk replaced by NaN, Inf, a huge or negative number;
- ``bytes``: random byte flips and truncations of the whole file.

:func:`corpus` returns ``(label, kind, file bytes)``; JSON is written by :func:`glb`, which can
write what Python's ``json`` refuses to (integer literals over 4,300 digits).
"""

from __future__ import annotations

import copy
import json
import random
import re
import struct

import numpy as np

from olga import charfile
from olga.build import CharacterBuilder

BIG = "@@BIG@@"  # stands for an integer literal of 5,000 digits in the written JSON
HUGE = 10**400  # an integer literal beyond float range


def base_character():
    b = CharacterBuilder("fuzz")
    cube = np.array([[x, y, z] for x in (0, 10) for y in (0, 10) for z in (0, 10)], float)
    faces = [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
             [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    colors = np.tile([0.8, 0.6, 0.5, 1.0], (8, 1))
    b.add_part("box", cube, faces, (0.8, 0.6, 0.5, 1.0), vertex_colors=colors)
    quad = np.array([[0, 20, 0], [10, 20, 0], [10, 30, 0], [0, 30, 0]], float)
    b.add_part("flap", quad, [[0, 1, 2], [0, 2, 3]], (0.2, 0.3, 0.9, 0.5), two_sided=True,
               roughness=0.3)
    b.landmark("tip", 10)
    b.landmark("corner", 7)
    b.joint("root", (5, 0, 5))
    b.joint("hinge", (5, 20, 0), parent="root")
    p = b.parameter("lift", "mm", -10, 10, 0, "face", "moves the flap up")
    b.deformator(p, "translation", [8, 9, 10, 11], [1, 1, 0.5, 0.5], amount=(0, 1, 0),
                 drive=(0, 1), name="up")
    p = b.parameter("turn", "deg", -30, 30, 0, "body", joint="hinge")
    b.deformator(p, "rotation", [8, 9, 10, 11], axis=(1, 0, 0), amount=1.0, pivot=(5, 20, 0),
                 drive=(0, 1))
    p = b.parameter("reach", "%", 0, 100, 0, "speech")
    b.deformator(p, "rotation", [8, 9, 10, 11], pivot="corner", prototype="tip",
                 target=(5, 40, 10))
    p = b.parameter("grow", "%", 0, 100, 0)
    b.deformator(p, "scaling", [4, 5, 6, 7], [1, 0.5, 0.5, 1], pivot=(5, 5, 5), prototype=7,
                 target=(12, 12, 12), axes=(True, True, False))
    p = b.parameter("stretch", "%", -100, 100, 0)
    b.deformator(p, "scaling", [0, 1, 2, 3], pivot=(5, 5, 5), amount=(1.5, 1.0, 1.0))
    p = b.parameter("slide", "%", 0, 100, 0)
    b.deformator(p, "translation", [8, 9], prototype="tip", target=(0, 25, 5), axis=(0, 0, 1))
    p = b.parameter("pinch", "%", 0, 100, 0)
    b.deformator(p, "pull", [0, 1, 2], [0.2, 0.4, 0.6], target="corner")
    b.metadata.update({"author": "test", "numbers": [1, 2.5, {"deep": [3]}]})
    return b.build()


def base_files():
    """``(doc, blob)`` of the base character."""
    return charfile.to_gltf(base_character())


def glb(doc, blob: bytes) -> bytes:
    """A GLB file of ``doc`` and ``blob``, written with NaN/Infinity literals and :data:`BIG`
    (valid or not: that is the point)."""
    text = json.dumps(doc, separators=(",", ":"), allow_nan=True)
    text = text.replace(json.dumps(BIG), "9" * 5000)
    text = re.sub(r'"@@DEEP(\d+)@@"', lambda m: "[" * int(m[1]) + "0" + "]" * int(m[1]), text)
    text = text.encode()
    text += b" " * ((-len(text)) % 4)
    blob = blob + b"\0" * ((-len(blob)) % 4)
    total = 12 + 8 + len(text) + 8 + len(blob)
    return b"".join([struct.pack("<III", 0x46546C67, 2, total),
                     struct.pack("<II", len(text), 0x4E4F534A), text,
                     struct.pack("<II", len(blob), 0x004E4942), blob])


def _at(doc, path):
    for k in path:
        doc = doc[k]
    return doc


def _set(doc, path, value):
    _at(doc, path[:-1])[path[-1]] = value


def _paths(value, path=()):
    """Every path to a leaf or container in a JSON value."""
    yield path
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _paths(v, (*path, k))
    elif isinstance(value, list):
        for k, v in enumerate(value):
            yield from _paths(v, (*path, k))


HOSTILE = [float("nan"), float("inf"), float("-inf"), 1e308, -1e308, HUGE, -HUGE, BIG, 2**31,
           2**64, -1, 0, 1e-320, "", "x", "\u00e9\u4e2d\U0001f600", None, True, False, [], [1],
           [None], {}, {"a": 1}, [1e308, 1e308, 1e308], [0, 0, 0], 0.5, 7]

OLGA = ("extras", "olga")


def _nest(depth):
    """Stands for ``depth`` nested lists in the written JSON."""
    return f"@@DEEP{depth}@@"


def named_cases(doc, blob):
    """``(label, doc, blob)``: each case of issue 11 items 1 and 2, and more of their kind."""
    P = (*OLGA, "parameters")
    cases = []

    def edit(label, *edits, blob_=None):
        d = copy.deepcopy(doc)
        for path, value in edits:
            if value is _DELETE:
                del _at(d, path[:-1])[path[-1]]
            else:
                _set(d, path, value)
        cases.append((label, d, blob if blob_ is None else blob_))

    # item 1: foreign exceptions
    for depth in (65, 200, 1000, 5000, 100000):
        edit(f"JSON nested {depth} deep in metadata", ((*OLGA, "metadata", "deep"), _nest(depth)))
    edit("JSON nested 1000 deep at the root", (("deep",), _nest(1000)))
    for where in ("min", "max", "neutral"):
        edit(f"5000-digit integer as {where}", ((*P, 0, where), BIG))
        edit(f"integer beyond float range as {where}", ((*P, 0, where), HUGE))
    edit("integer beyond float range as roughness", ((*OLGA, "parts", 0, "roughness"), HUGE))
    edit("integer beyond float range in a point", ((*P, 2, "deformators", 0, "target", "point"),
                                                   [HUGE, 0, 0]))
    edit("integer beyond float range in an axis", ((*P, 1, "deformators", 0, "axis"), [HUGE, 0, 0]))
    edit("integer beyond float range as amount", ((*P, 1, "deformators", 0, "amount"), HUGE))
    edit("integer beyond float range in drive", ((*P, 0, "deformators", 0, "drive"), [0, HUGE]))
    edit("integer beyond float range in a joint pivot", ((*OLGA, "joints", 0, "pivot"), [0, HUGE, 0]))
    edit("5000-digit integer as an accessor index",
         ((*P, 0, "deformators", 0, "influence", "indices"), BIG))
    edit("5000-digit integer as a landmark", ((*OLGA, "landmarks", "tip"), BIG))
    edit("landmark given as a list in a control point",
         ((*P, 2, "deformators", 0, "pivot"), {"landmark": [1]}))
    edit("landmark given as an object in a control point",
         ((*P, 2, "deformators", 0, "pivot"), {"landmark": {"a": 1}}))
    edit("vertex given as a list in a control point",
         ((*P, 2, "deformators", 0, "pivot"), {"vertex": [1]}))
    edit("control point with two kinds", ((*P, 2, "deformators", 0, "pivot"),
                                          {"vertex": 1, "point": [0, 0, 0]}))
    edit("control point of unknown kind", ((*P, 2, "deformators", 0, "pivot"), {"bone": 1}))
    edit("control point as a list", ((*P, 2, "deformators", 0, "pivot"), [0, 0, 0]))
    # item 2: invalid data accepted
    for bad in (float("nan"), float("inf"), float("-inf")):
        edit(f"{bad} in metadata", ((*OLGA, "metadata", "x"), bad))
        edit(f"{bad} deep in metadata", ((*OLGA, "metadata", "numbers", 2, "deep", 0), bad))
        edit(f"{bad} as a parameter minimum", ((*P, 0, "min"), bad))
        edit(f"{bad} as a vertex colour", ((*OLGA, "parts", 0, "color", 1), bad))
    for unit in ("cm", "m", 3, None, "", "MM"):
        edit(f"unit {unit!r}", ((*OLGA, "unit"), unit))
    for rough in (-1, 100, -1e308, 1.0000001, float("nan")):
        edit(f"roughness {rough}", ((*OLGA, "parts", 1, "roughness"), rough))
    for color in ([1, 1, 1], [0.5, 0.5, 0.5, 2], [-0.1, 0, 0, 1], [0, 0, 0, float("nan")], "red"):
        edit(f"part colour {color}", ((*OLGA, "parts", 0, "color"), color))
    edit("joint parent cycle", ((*OLGA, "joints", 0, "parent"), "hinge"))
    edit("joint is its own parent", ((*OLGA, "joints", 1, "parent"), "hinge"))
    edit("joint parent missing", ((*OLGA, "joints", 1, "parent"), "nowhere"))
    edit("duplicate joint names", ((*OLGA, "joints", 1, "name"), "root"))
    edit("empty joint name", ((*OLGA, "joints", 0, "name"), ""))
    edit("empty parameter name", ((*P, 3, "name"), ""))
    edit("blank parameter name", ((*P, 3, "name"), "   "))
    edit("parameter name with a newline", ((*P, 3, "name"), "a\nb"))
    edit("parameter name of 10,000 characters", ((*P, 3, "name"), "x" * 10000))
    edit("duplicate parameter names", ((*P, 3, "name"), "lift"))
    edit("empty part name", ((*OLGA, "parts", 0, "name"), ""))
    edit("empty landmark name", ((*OLGA, "landmarks", ""), 3))
    edit("empty character name", ((*OLGA, "name"), ""))
    edit("parameter joint missing", ((*P, 1, "joint"), "nowhere"))
    for axis in ([1e308, 1e308, 1e308], [0, 0, 0], [1e-200, 0, 0], [1, 0], [1, 0, float("nan")],
                 [1e7, 0, 0], "x"):
        edit(f"axis {axis}", ((*P, 1, "deformators", 0, "axis"), axis))
        edit(f"translation axis {axis}", ((*P, 5, "deformators", 0, "axis"), axis))
    edit("scaling factor 1e308", ((*P, 4, "deformators", 0, "amount"), [1e308, 1, 1]))
    edit("translation of 1e308 mm", ((*P, 0, "deformators", 0, "amount"), [0, 1e308, 0]))
    edit("rotation of 1e308 degrees", ((*P, 1, "deformators", 0, "amount"), 1e308))
    edit("drive of two equal values", ((*P, 0, "deformators", 0, "drive"), [1, 1]))
    edit("drive of nearly equal values", ((*P, 0, "deformators", 0, "drive"), [0, 1e-300]))
    edit("parameter range of 1e308", ((*P, 0, "max"), 1e308))
    edit("parameter range reversed", ((*P, 0, "min"), 20))
    edit("axes of three numbers", ((*P, 3, "deformators", 0, "axes"), [1, 1, 0]))
    edit("description of a million characters", ((*P, 0, "description"), "d" * 1_000_000))
    # unused glTF fields
    edit("material colour NaN", (("materials", 0, "pbrMetallicRoughness", "baseColorFactor"),
                                 [float("nan"), 0, 0, 1]))
    edit("material roughness 100", (("materials", 0, "pbrMetallicRoughness", "roughnessFactor"), 100))
    edit("material metallic -1", (("materials", 0, "pbrMetallicRoughness", "metallicFactor"), -1))
    edit("material alpha mode", (("materials", 0, "alphaMode"), "GLASS"))
    edit("material double-sided 'yes'", (("materials", 0, "doubleSided"), "yes"))
    edit("material as a list", (("materials", 0), [1]))
    edit("primitive material out of range", (("meshes", 0, "primitives", 0, "material"), 99))
    edit("node scale NaN", (("nodes", 0, "scale"), [float("nan"), 1, 1]))
    edit("node scale 1e308", (("nodes", 0, "scale"), [1e308, 1, 1]))
    edit("node mesh out of range", (("nodes", 0, "mesh"), 5))
    edit("node child is itself", (("nodes", 0, "children"), [0]))
    edit("node rotation not unit", (("nodes", 0, "rotation"), [0, 0, 0, 2]))
    edit("scene node out of range", (("scenes", 0, "nodes"), [7]))
    edit("default scene out of range", (("scene",), 3))
    edit("accessor min wrong", (("accessors", 0, "min"), [-1000, 0, 0]))
    edit("accessor min NaN", (("accessors", 0, "min"), [float("nan"), 0, 0]))
    edit("accessor max of two numbers", (("accessors", 0, "max"), [1, 2]))
    edit("accessor max as a string", (("accessors", 0, "max"), "big"))
    edit("indices accessor max wrong", (("accessors", 3, "max"), [10**6]))
    edit("buffer byteLength 2^31", (("buffers", 0, "byteLength"), 2**31))
    edit("buffer byteLength 0", (("buffers", 0, "byteLength"), 0))
    edit("buffer with a uri", (("buffers", 0, "uri"), "data.bin"))
    edit("two buffers", (("buffers",), [{"byteLength": 8}, {"byteLength": 8}]))
    edit("buffer view byteLength 2^31", (("bufferViews", 0, "byteLength"), 2**31))
    edit("buffer view byteOffset -4", (("bufferViews", 1, "byteOffset"), -4))
    edit("buffer view target 7", (("bufferViews", 0, "target"), 7))
    edit("buffer view of buffer 1", (("bufferViews", 0, "buffer"), 1))
    edit("accessor count 2^31", (("accessors", 0, "count"), 2**31))
    edit("accessor count -1", (("accessors", 0, "count"), -1))
    edit("accessor component type 5130", (("accessors", 5, "componentType"), 5130))
    edit("accessor type MAT4", (("accessors", 5, "type"), "MAT4"))
    edit("accessor sparse", (("accessors", 5, "sparse"), {"count": 1}))
    edit("unused accessor out of its view", (("accessors",), doc["accessors"] + [
        {"bufferView": 0, "componentType": 5126, "count": 10**6, "type": "VEC3"}]))
    edit("NORMAL accessor of wrong count", (("meshes", 0, "primitives", 0, "attributes", "NORMAL"), 3))
    edit("primitive morph targets", (("meshes", 0, "primitives", 0, "targets"), [{}]))
    edit("asset version 1.0", (("asset", "version"), "1.0"))
    edit("asset generator a number", (("asset", "generator"), 5))
    edit("no asset", (("asset",), _DELETE))
    edit("no parameters", ((*OLGA, "parameters"), _DELETE))
    # the binary chunk
    colors = doc["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"]
    for value in (float("nan"), -0.5, 2.0, float("inf")):
        edit(f"COLOR_0 value {value}", blob_=patch_blob(doc, blob, colors, 1, value))
    normals = doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"]
    edit("NORMAL value NaN", blob_=patch_blob(doc, blob, normals, 4, float("nan")))
    position = doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
    for value in (float("nan"), float("inf"), 3e38, -1e7):
        edit(f"vertex coordinate {value}", blob_=patch_blob(doc, blob, position, 5, value))
    weights = doc["extras"]["olga"]["parameters"][0]["deformators"][0]["influence"]["weights"]
    for value in (float("nan"), -1.0, 1.5):
        edit(f"weight {value}", blob_=patch_blob(doc, blob, weights, 0, value))
    indices = doc["meshes"][0]["primitives"][0]["indices"]
    edit("triangle index out of range", blob_=patch_blob(doc, blob, indices, 2, 999, "<I"))
    infl = doc["extras"]["olga"]["parameters"][0]["deformators"][0]["influence"]["indices"]
    edit("influence index out of range", blob_=patch_blob(doc, blob, infl, 3, 2**31, "<I"))
    edit("influence indices unsorted", blob_=patch_blob(doc, blob, infl, 0, 11, "<I"))
    return cases


_DELETE = object()


def patch_blob(doc, blob: bytes, accessor: int, element: int, value, fmt="<f") -> bytes:
    """``blob`` with component ``element`` of an accessor's data replaced by ``value``."""
    acc = doc["accessors"][accessor]
    view = doc["bufferViews"][acc["bufferView"]]
    at = view.get("byteOffset", 0) + acc.get("byteOffset", 0) + 4 * element
    out = bytearray(blob)
    struct.pack_into(fmt, out, at, value)
    return bytes(out)


def corpus(seed: int = 11, values: int = 1500, blobs: int = 150, flips: int = 300):
    """The seeded corpus: ``(label, kind, bytes)`` for every named case, then ``values`` JSON
    value replacements, ``blobs`` binary patches and ``flips`` byte-level corruptions."""
    rng = random.Random(seed)
    doc, blob = base_files()
    out = [(label, "case", glb(d, b)) for label, d, b in named_cases(doc, blob)]
    paths = [p for p in _paths(doc) if p]
    for _ in range(values):
        path = rng.choice(paths)
        value = rng.choice(HOSTILE)
        d = copy.deepcopy(doc)
        _set(d, path, copy.deepcopy(value))
        label = "/".join(map(str, path)) + f" = {str(value)[:20]}"
        out.append((label, "value", glb(d, blob)))
    floats = [i for i, a in enumerate(doc["accessors"]) if a["componentType"] == 5126]
    for _ in range(blobs):
        acc = rng.choice(floats)
        n = doc["accessors"][acc]["count"] * {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[
            doc["accessors"][acc]["type"]]
        if n == 0:
            continue
        k = rng.randrange(n)
        value = rng.choice([float("nan"), float("inf"), -float("inf"), 3e38, -3e38, 1e7, -1.0, 2.0])
        out.append((f"accessor {acc}[{k}] = {value}", "blob", glb(doc, patch_blob(doc, blob, acc, k, value))))
    raw = glb(doc, blob)
    for _ in range(flips):
        data = bytearray(raw)
        how = rng.choice(["flip", "truncate", "json"])
        if how == "flip":
            for _ in range(rng.randint(1, 20)):
                data[rng.randrange(len(data))] = rng.randrange(256)
        elif how == "truncate":
            data = data[: rng.randrange(len(data))]
        else:
            jlen = struct.unpack_from("<I", data, 12)[0]
            for _ in range(rng.randint(1, 10)):
                data[20 + rng.randrange(jlen)] = ord(rng.choice('0123456789{}[]",:-.eE tfn'))
        out.append((how, "bytes", bytes(data)))
    return out


# ---------------------------------------------------------------------------- running it

CONTAINER = ("truncated", "not a glTF binary", "GLB container", "padded", "chunk")


def check(label: str, kind: str, data: bytes, folder) -> str:
    """Load one variant; the outcome: ``refused`` (one CharacterFileError naming the place),
    ``accepted`` (and then valid: finite over the ranges, saves and loads again), or a failure
    ``foreign: ...``, ``no place: ...``, ``silently accepted: ...``, ``invalid accepted: ...``."""
    path = folder / "x.glb"
    path.write_bytes(data)
    try:
        character = charfile.load(path)
    except charfile.CharacterFileError as exc:
        if not str(exc).startswith(str(path)):
            return f"no place: {exc}"
        if not exc.where and not any(w in exc.message for w in CONTAINER):
            return f"no place: {exc}"
        return "refused"
    except Exception as exc:  # noqa: BLE001 - what the fuzzer looks for
        return f"foreign: {type(exc).__name__}: {str(exc)[:200]}"
    if kind == "case":
        return "silently accepted"
    try:
        with np.errstate(all="ignore"):
            for values in ({}, {p.name: p.min for p in character.parameters},
                           {p.name: p.max for p in character.parameters}):
                v = character.evaluate(values)
                if not (np.isfinite(v).all() and np.isfinite(character.normals(v)).all()):
                    return "invalid accepted: not finite"
        again = charfile.from_gltf("again.glb", *charfile.parse_glb("again.glb",
                                                                    charfile.to_bytes(character)))
        if again.summary() != character.summary():
            return "invalid accepted: does not survive a save"
    except Exception as exc:  # noqa: BLE001
        return f"invalid accepted: {type(exc).__name__}: {exc}"
    return "accepted"


def run(items, folder) -> dict:
    """Outcomes of :func:`check` over ``items``: counts by outcome and the failures."""
    counts: dict[str, int] = {}
    failures = []
    for label, kind, data in items:
        outcome = check(label, kind, data, folder)
        key = outcome.split(":")[0]
        counts[key] = counts.get(key, 0) + 1
        if key not in ("refused", "accepted"):
            failures.append((label, outcome))
    return {"counts": counts, "failures": failures}


if __name__ == "__main__":  # figures for docs/reliability.md: python tests/corrupt.py
    import tempfile
    import time
    from pathlib import Path

    t0 = time.perf_counter()
    items = corpus()
    with tempfile.TemporaryDirectory() as tmp:
        result = run(items, Path(tmp))
    print(f"{len(items)} variants in {time.perf_counter() - t0:.1f} s: {result['counts']}")
    for label, outcome in result["failures"]:
        print(f"  {label}: {outcome}")
