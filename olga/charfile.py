"""The one-file character format: glTF 2.0 binary (.glb) with Olga's data in ``extras.olga``.

Any glTF viewer shows the character at rest: one mesh, one primitive per part (its material:
colour, double-sidedness), positions in millimetres under a root node scaled by 0.001.  The
parameterisation (parameters, deformators, joints, landmarks) is the versioned object
``extras.olga`` of the glTF root; influence lists are accessors into the same binary chunk.
docs/character-format.md is the reference.

Save is atomic (temporary file in the same folder, flush, fsync, rename).  Load never crashes
and never half-loads: every problem is one :class:`CharacterFileError` naming the file, the
place in it and what was expected.
"""

from __future__ import annotations

import json
import math
import struct
from pathlib import Path

import numpy as np

from olga import deform
from olga.character import GROUPS, UNITS, Character, Joint, Parameter, Part
from olga.deform import Deformator, PointRef
from olga.errors import CharacterFileError, OlgaError
from olga.fileio import atomic_write

FORMAT = "olga-character"
VERSION = 1

_MAGIC = 0x46546C67  # b"glTF"
_JSON = 0x4E4F534A
_BIN = 0x004E4942
_FLOAT, _UINT = 5126, 5125
_COMPONENTS = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}
_DTYPES = {_FLOAT: np.float32, _UINT: np.uint32, 5123: np.uint16, 5121: np.uint8}
_CTYPES = {np.dtype(t): c for c, t in _DTYPES.items()}


# =========================================================================== saving


class GltfBuffer:
    """Accumulates the binary chunk, its buffer views and accessors (glTF buffer 0).

    ``add(array, kind)`` stores ``array`` (float32, uint32, uint16 or uint8; any other dtype is
    stored as uint32) in a buffer view of its own, padded to 4 bytes, and returns the index of
    an accessor of type ``kind`` ("SCALAR", "VEC3", "VEC4") over it; ``view(array)`` stores it
    and returns the buffer view's index alone (for sparse accessors).
    """

    def __init__(self):
        self.chunks: list[bytes] = []
        self.size = 0
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def view(self, array: np.ndarray, target: int | None = None) -> int:
        data = np.ascontiguousarray(array).tobytes()
        view = {"buffer": 0, "byteOffset": self.size, "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.views.append(view)
        pad = (-len(data)) % 4
        self.chunks.append(data + b"\0" * pad)
        self.size += len(data) + pad
        return len(self.views) - 1

    def add(self, array: np.ndarray, kind: str, target: int | None = None, minmax=False) -> int:
        array = np.ascontiguousarray(array)
        ctype = _CTYPES.get(array.dtype, _UINT)
        if ctype == _UINT:
            array = array.astype(np.uint32, copy=False)
        acc = {
            "bufferView": self.view(array, target),
            "componentType": ctype,
            "count": int(array.shape[0]) if kind != "SCALAR" else int(array.size),
            "type": kind,
        }
        if minmax:
            flat = array.reshape(acc["count"], -1)
            acc["min"] = [float(x) for x in flat.min(axis=0)]
            acc["max"] = [float(x) for x in flat.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def blob(self) -> bytes:
        return b"".join(self.chunks)


def _point_json(ref: PointRef | None):
    if ref is None:
        return None
    if ref.landmark is not None:
        return {"landmark": ref.landmark}
    if ref.vertex is not None:
        return {"vertex": int(ref.vertex)}
    return {"point": [float(c) for c in ref.point]}


def mesh_gltf(character: Character, b: GltfBuffer) -> dict:
    """The glTF document of ``character``'s rest mesh, its data added to ``b``: one scene, one
    node (``scale = 0.001``: mm to metres) with one mesh (:func:`add_mesh` of every part).  The
    ``buffers`` entry is left to the caller (the buffer may still grow)."""
    doc = gltf_document(character, b)
    doc["scenes"] = [{"name": character.name, "nodes": [0]}]
    doc["nodes"] = [{"name": character.name, "mesh": 0, "scale": [0.001, 0.001, 0.001]}]
    add_mesh(doc, character, b)
    return doc


def gltf_document(character: Character, b: GltfBuffer) -> dict:
    """An empty glTF document whose accessors and buffer views are ``b``'s."""
    from olga import __version__

    return {
        "asset": {"version": "2.0", "generator": f"olga {__version__}"},
        "scene": 0,
        "scenes": [],
        "nodes": [],
        "meshes": [],
        "materials": [],
        "accessors": b.accessors,
        "bufferViews": b.views,
    }


def add_mesh(doc: dict, character: Character, b: GltfBuffer, parts=None,
             vertices: np.ndarray | None = None, name: str | None = None) -> int:
    """Add a mesh of the rest pose to ``doc`` (its data to ``b``) and return its index: one
    primitive per non-empty part of ``parts`` (default: all, in order), all sharing the
    POSITION, NORMAL (of the whole mesh) and COLOR_0 accessors, one material per part.
    ``vertices (m,)``: the vertex ids the mesh holds (default all; they must include every
    vertex of those parts' triangles, which are renumbered to their place in it)."""
    rest = character.rest_vertices
    normals = character.normals(rest)
    colors = character.vertex_colors
    remap = None
    if vertices is not None:
        vertices = np.asarray(vertices, np.intp)
        rest, normals = rest[vertices], normals[vertices]
        colors = colors[vertices] if colors is not None else None
        remap = np.full(character.n_vertices, -1, np.int64)
        remap[vertices] = np.arange(vertices.size)
    attributes = {
        "POSITION": b.add(rest, "VEC3", target=34962, minmax=True),
        "NORMAL": b.add(normals, "VEC3", target=34962),
    }
    if colors is not None:
        attributes["COLOR_0"] = b.add(colors, "VEC4", target=34962)
    materials, primitives = doc["materials"], []
    for part in character.parts if parts is None else parts:
        tris = character.triangles[part.first : part.first + part.count]
        if not len(tris):
            continue
        if remap is not None:
            tris = remap[tris]
            if tris.min() < 0:
                raise OlgaError(f"part {part.name!r} uses vertices the mesh does not hold")
        materials.append(
            {
                "name": part.name,
                "pbrMetallicRoughness": {
                    "baseColorFactor": [float(c) for c in part.color],
                    "metallicFactor": 0.0,
                    "roughnessFactor": float(part.roughness),
                },
                "doubleSided": bool(part.two_sided),
                **({"alphaMode": "BLEND"} if part.color[3] < 1.0 else {}),
            }
        )
        primitives.append(
            {
                "attributes": attributes,
                "indices": b.add(tris.reshape(-1).astype(np.uint32), "SCALAR", target=34963,
                                 minmax=True),
                "material": len(materials) - 1,
                "mode": 4,
                "extras": {"part": part.name},
            }
        )
    doc["meshes"].append({"name": name or character.name, "primitives": primitives})
    return len(doc["meshes"]) - 1


def to_gltf(character: Character) -> tuple[dict, bytes]:
    """The glTF JSON document and binary chunk for ``character``: :func:`mesh_gltf` plus the
    parameterisation in ``extras.olga``."""
    b = GltfBuffer()
    doc = mesh_gltf(character, b)
    parts = [
        {"name": p.name, "triangles": int(p.count), "color": [float(c) for c in p.color],
         "two_sided": bool(p.two_sided), "roughness": float(p.roughness)}
        for p in character.parts
    ]
    parameters = []
    for p in character.parameters:
        defs = []
        for d in p.deformators:
            entry = {
                "type": d.kind,
                "influence": {
                    "indices": b.add(d.indices.astype(np.uint32), "SCALAR"),
                    "weights": b.add(d.weights.astype(np.float32), "SCALAR"),
                },
                "drive": [float(d.drive[0]), float(d.drive[1])],
            }
            if d.name:
                entry["name"] = d.name
            for role in ("pivot", "prototype", "target"):
                ref = _point_json(getattr(d, role))
                if ref is not None:
                    entry[role] = ref
            if d.axis is not None:
                entry["axis"] = [float(c) for c in d.axis]
            if tuple(d.axes) != (True, True, True):
                entry["axes"] = [bool(c) for c in d.axes]
            if d.offsets is not None:
                entry["offsets"] = b.add(d.offsets.astype(np.float32), "VEC3")
            if d.amount is not None:
                entry["amount"] = (
                    float(np.asarray(d.amount).reshape(-1)[0])
                    if d.kind == "rotation"
                    else [float(c) for c in d.amount]
                )
            defs.append(entry)
        item = {
            "name": p.name, "unit": p.unit, "min": float(p.min), "max": float(p.max),
            "neutral": float(p.neutral), "group": p.group, "deformators": defs,
        }
        if p.description:
            item["description"] = p.description
        if p.joint:
            item["joint"] = p.joint
        parameters.append(item)
    olga = {
        "format": FORMAT,
        "version": VERSION,
        "name": character.name,
        "unit": "mm",
        "parts": parts,
        "landmarks": {k: int(v) for k, v in character.landmarks.items()},
        "joints": [
            {"name": j.name, "pivot": [float(c) for c in j.pivot],
             **({"parent": j.parent} if j.parent else {})}
            for j in character.joints
        ],
        "parameters": parameters,
    }
    if character.metadata:
        olga["metadata"] = character.metadata
    doc["buffers"] = [{"byteLength": b.size}]
    doc["extras"] = {"olga": olga}
    return doc, b.blob()


def to_bytes(character: Character) -> bytes:
    return glb_bytes(*to_gltf(character))


def glb_bytes(doc: dict, blob: bytes) -> bytes:
    """The GLB container (header, JSON chunk, binary chunk) of a glTF document and its binary
    chunk."""
    text = json.dumps(doc, separators=(",", ":"), allow_nan=False).encode()
    text += b" " * ((-len(text)) % 4)
    total = 12 + 8 + len(text) + 8 + len(blob)
    return b"".join(
        [
            struct.pack("<III", _MAGIC, 2, total),
            struct.pack("<II", len(text), _JSON),
            text,
            struct.pack("<II", len(blob), _BIN),
            blob,
        ]
    )


def save(character: Character, path) -> None:
    """Save ``character`` to ``path`` (.glb), atomically."""
    path = Path(path)
    if path.suffix.lower() != ".glb":
        raise CharacterFileError(path, "", "a character file is glTF binary: use the .glb suffix")
    try:
        atomic_write(path, to_bytes(character))
    except (OSError, OlgaError) as exc:
        reason = getattr(exc, "strerror", None) or exc
        raise CharacterFileError(path, "", f"cannot write: {reason}") from None


# =========================================================================== loading


class _Reader:
    """Typed access to the parsed JSON with exact locations in every error."""

    def __init__(self, path, doc, blob):
        self.path = path
        self.doc = doc
        self.blob = blob

    def fail(self, where: str, message: str):
        raise CharacterFileError(self.path, where, message)

    def get(self, obj, key, types, where, default=...):
        if not isinstance(obj, dict):
            self.fail(where, "expected a JSON object")
        if key not in obj:
            if default is ...:
                self.fail(f"{where}.{key}" if where else key, "missing")
            return default
        value = obj[key]
        if isinstance(value, bool) and bool not in _as_tuple(types):
            self.fail(f"{where}.{key}", f"expected {_type_names(types)}, got a boolean")
        if not isinstance(value, types):
            self.fail(f"{where}.{key}" if where else key,
                      f"expected {_type_names(types)}, got {type(value).__name__}")
        return value

    def number(self, obj, key, where, default=...):
        v = self.get(obj, key, (int, float), where, default)
        if v is not default and not math.isfinite(v):
            self.fail(f"{where}.{key}", f"expected a finite number, got {v}")
        return v

    def vec3(self, value, where):
        if (
            not isinstance(value, list)
            or len(value) != 3
            or not all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in value)
            or not all(math.isfinite(c) for c in value)
        ):
            self.fail(where, f"expected three finite numbers, got {_short(value)}")
        return tuple(float(c) for c in value)

    def accessor(self, index, where, kinds, ctypes) -> np.ndarray:
        accessors = self.doc.get("accessors")
        if not isinstance(accessors, list):
            self.fail("accessors", "missing or not a list")
        if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(accessors):
            self.fail(where, f"accessor index {_short(index)} out of range (0..{len(accessors) - 1})")
        aw = f"accessors[{index}]"
        acc = accessors[index]
        kind = self.get(acc, "type", str, aw)
        if kind not in kinds:
            self.fail(f"{aw}.type", f"expected {' or '.join(kinds)}, got {kind!r}")
        ctype = self.get(acc, "componentType", int, aw)
        if ctype not in ctypes:
            self.fail(f"{aw}.componentType", f"expected one of {ctypes}, got {ctype}")
        count = self.get(acc, "count", int, aw)
        if count < 0:
            self.fail(f"{aw}.count", "must not be negative")
        if "sparse" in acc:
            self.fail(f"{aw}.sparse", "sparse accessors are not supported")
        offset = self.get(acc, "byteOffset", int, aw, 0)
        vi = self.get(acc, "bufferView", int, aw)
        views = self.doc.get("bufferViews")
        if not isinstance(views, list) or not 0 <= vi < len(views):
            self.fail(f"{aw}.bufferView", f"buffer view {vi} does not exist")
        vw = f"bufferViews[{vi}]"
        view = views[vi]
        if self.get(view, "buffer", int, vw) != 0:
            self.fail(f"{vw}.buffer", "only the GLB binary chunk (buffer 0) is supported")
        voff = self.get(view, "byteOffset", int, vw, 0)
        vlen = self.get(view, "byteLength", int, vw)
        if "byteStride" in view:
            self.fail(f"{vw}.byteStride", "interleaved buffer views are not supported")
        dtype = np.dtype(_DTYPES[ctype])
        n = count * _COMPONENTS[kind]
        need = offset + n * dtype.itemsize
        if voff < 0 or vlen < 0 or offset < 0 or need > vlen or voff + vlen > len(self.blob):
            self.fail(aw, f"data ({need} bytes at {voff + offset}) lies outside its buffer "
                          f"view or the binary chunk ({len(self.blob)} bytes)")
        if (voff + offset) % dtype.itemsize:
            self.fail(aw, "data is not aligned to its component size")
        data = np.frombuffer(self.blob, dtype=dtype, count=n, offset=voff + offset)
        return data.reshape(count, _COMPONENTS[kind]) if kind != "SCALAR" else data.copy()


def _morph_offsets(r, dd, dw, kind, count):
    """A morph's ``offsets``: a VEC3 float accessor, one finite offset (mm) per influenced
    vertex.  (The checks of the ``morph`` kind, in one place.)"""
    if kind != "morph":
        r.fail(f"{dw}.offsets", f"only a morph has offsets (this is a {kind})")
    if "offsets" not in dd:
        r.fail(dw, "a morph needs 'offsets' (an accessor of one [dx, dy, dz] mm per influenced "
                   "vertex)")
    off = r.accessor(r.get(dd, "offsets", int, dw), f"{dw}.offsets", ("VEC3",), (_FLOAT,))
    if len(off) != count:
        r.fail(f"{dw}.offsets", f"{len(off)} offsets for {count} influenced vertices")
    if not np.all(np.isfinite(off)):
        bad = int(np.argwhere(~np.isfinite(off))[0][0])
        r.fail(f"{dw}.offsets", f"offset {bad} is not finite")
    if off.size and np.abs(off).max() > 1e5:
        r.fail(f"{dw}.offsets", "offsets larger than 100 m")
    for role in ("pivot", "axis", "amount"):
        if role in dd:
            r.fail(f"{dw}.{role}", "a morph has no pivot, axis or amount (its offsets are the "
                                   "amount)")
    return off.copy()


def _as_tuple(t):
    return t if isinstance(t, tuple) else (t,)


def _type_names(types) -> str:
    names = {int: "an integer", float: "a number", str: "a string", list: "a list",
             dict: "an object", bool: "a boolean"}
    return " or ".join(dict.fromkeys(names.get(t, t.__name__) for t in _as_tuple(types)))


def _short(value) -> str:
    text = json.dumps(value) if not isinstance(value, float) or math.isfinite(value) else str(value)
    return text if len(text) <= 40 else text[:37] + "..."


def parse_glb(path, data: bytes) -> tuple[dict, bytes]:
    """Split a GLB file into its JSON document and binary chunk, checking the container."""
    if len(data) < 12:
        raise CharacterFileError(path, "", f"truncated: {len(data)} bytes, not even a GLB header")
    magic, version, length = struct.unpack_from("<III", data, 0)
    if magic != _MAGIC:
        raise CharacterFileError(path, "", "not a glTF binary (.glb) file (bad magic number)")
    if version != 2:
        raise CharacterFileError(path, "", f"GLB container version {version}, expected 2")
    if length != len(data):
        raise CharacterFileError(
            path, "", f"truncated or padded: header says {length} bytes, file has {len(data)}"
        )
    pos, chunks = 12, []
    while pos < len(data):
        if pos + 8 > len(data):
            raise CharacterFileError(path, f"chunk {len(chunks)}", "truncated chunk header")
        clen, ctype = struct.unpack_from("<II", data, pos)
        if pos + 8 + clen > len(data):
            raise CharacterFileError(path, f"chunk {len(chunks)}",
                                     f"chunk of {clen} bytes runs past the end of the file")
        chunks.append((ctype, data[pos + 8 : pos + 8 + clen]))
        pos += 8 + clen
    if not chunks or chunks[0][0] != _JSON:
        raise CharacterFileError(path, "chunk 0", "the first chunk must be JSON")
    try:
        doc = json.loads(chunks[0][1].decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CharacterFileError(path, "JSON chunk", f"not valid JSON: {exc}") from None
    if not isinstance(doc, dict):
        raise CharacterFileError(path, "JSON chunk", "the document must be a JSON object")
    blob = chunks[1][1] if len(chunks) > 1 and chunks[1][0] == _BIN else b""
    return doc, blob


def load(path) -> Character:
    """Load a character from a .glb file.  Raises :class:`CharacterFileError` for anything
    that is not a complete, valid Olga character."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise CharacterFileError(path, "", f"cannot read: {exc.strerror or exc}") from None
    doc, blob = parse_glb(path, data)
    return from_gltf(path, doc, blob)


def from_gltf(path, doc: dict, blob: bytes) -> Character:
    r = _Reader(path, doc, blob)
    asset = r.get(doc, "asset", dict, "")
    version = r.get(asset, "version", str, "asset")
    if not version.startswith("2."):
        r.fail("asset.version", f"glTF version {version!r}, expected 2.x")
    extras = doc.get("extras")
    if not isinstance(extras, dict) or "olga" not in extras:
        r.fail("extras.olga", "no Olga character data: this is a plain glTF model; "
                              "turn it into a character with `olga import`")
    o = r.get(extras, "olga", dict, "extras")
    ow = "extras.olga"
    if r.get(o, "format", str, ow) != FORMAT:
        r.fail(f"{ow}.format", f"expected {FORMAT!r}")
    v = r.get(o, "version", int, ow)
    if v != VERSION:
        r.fail(f"{ow}.version", f"format version {v}, this Olga reads version {VERSION}")
    name = r.get(o, "name", str, ow)

    meshes = r.get(doc, "meshes", list, "")
    if len(meshes) != 1:
        r.fail("meshes", f"expected exactly one mesh, found {len(meshes)}")
    prims = r.get(meshes[0], "primitives", list, "meshes[0]")
    part_defs = r.get(o, "parts", list, ow)
    materials = doc.get("materials", [])
    if not isinstance(materials, list):
        r.fail("materials", "expected a list")

    vertices = None
    colors = None
    tri_blocks, parts = [], []
    named = {}
    for i, pd in enumerate(part_defs):
        pw = f"{ow}.parts[{i}]"
        pname = r.get(pd, "name", str, pw)
        if pname in named:
            r.fail(f"{pw}.name", f"duplicate part name {pname!r}")
        named[pname] = (i, pd)
    prim_of_part = {}
    for k, prim in enumerate(prims):
        kw = f"meshes[0].primitives[{k}]"
        attrs = r.get(prim, "attributes", dict, kw)
        if r.get(prim, "mode", int, kw, 4) != 4:
            r.fail(f"{kw}.mode", "only triangle lists (mode 4) are supported")
        pos_index = r.get(attrs, "POSITION", int, f"{kw}.attributes")
        if vertices is None:
            vertices = r.accessor(pos_index, f"{kw}.attributes.POSITION", ("VEC3",), (_FLOAT,))
            if not np.all(np.isfinite(vertices)):
                bad = int(np.argwhere(~np.isfinite(vertices))[0][0])
                r.fail(f"accessors[{pos_index}]", f"vertex {bad} has a coordinate that is not finite")
            if "COLOR_0" in attrs:
                colors = r.accessor(attrs["COLOR_0"], f"{kw}.attributes.COLOR_0", ("VEC4",), (_FLOAT,))
                if len(colors) != len(vertices):
                    r.fail(f"{kw}.attributes.COLOR_0", "must have one colour per vertex")
            first_pos = pos_index
        elif pos_index != first_pos:
            r.fail(f"{kw}.attributes.POSITION", "all parts must share one vertex array")
        idx = r.accessor(r.get(prim, "indices", int, kw), f"{kw}.indices", ("SCALAR",),
                         (_UINT, 5123, 5121))
        if idx.size % 3:
            r.fail(f"{kw}.indices", f"{idx.size} indices is not a whole number of triangles")
        if idx.size and int(idx.max()) >= len(vertices):
            r.fail(f"{kw}.indices", f"vertex index {int(idx.max())} out of range "
                                    f"(the mesh has {len(vertices)} vertices)")
        pname = r.get(r.get(prim, "extras", dict, kw), "part", str, f"{kw}.extras")
        if pname not in named:
            r.fail(f"{kw}.extras.part", f"part {pname!r} is not listed in {ow}.parts")
        prim_of_part[pname] = idx.reshape(-1, 3).astype(np.uint32)
    if vertices is None:
        r.fail("meshes[0].primitives", "the mesh has no primitives")

    first = 0
    for pname, (i, pd) in named.items():
        pw = f"{ow}.parts[{i}]"
        tris = prim_of_part.get(pname, np.zeros((0, 3), np.uint32))
        count = r.get(pd, "triangles", int, pw)
        if count != len(tris):
            r.fail(f"{pw}.triangles", f"says {count}, its primitive has {len(tris)}")
        color = r.get(pd, "color", list, pw)
        if len(color) != 4 or not all(
            isinstance(c, (int, float)) and not isinstance(c, bool) and 0 <= c <= 1 for c in color
        ):
            r.fail(f"{pw}.color", f"expected four numbers in [0, 1], got {_short(color)}")
        parts.append(
            Part(
                name=pname, first=first, count=count, color=tuple(float(c) for c in color),
                two_sided=bool(r.get(pd, "two_sided", bool, pw, False)),
                roughness=float(r.number(pd, "roughness", pw, 0.6)),
            )
        )
        tri_blocks.append(tris)
        first += count
    triangles = np.concatenate(tri_blocks) if tri_blocks else np.zeros((0, 3), np.uint32)
    n = len(vertices)

    landmarks = {}
    for lname, vi in r.get(o, "landmarks", dict, ow, {}).items():
        lw = f"{ow}.landmarks.{lname}"
        if not isinstance(vi, int) or isinstance(vi, bool) or not 0 <= vi < n:
            r.fail(lw, f"expected a vertex index in 0..{n - 1}, got {_short(vi)}")
        landmarks[lname] = vi

    joints = []
    for i, jd in enumerate(r.get(o, "joints", list, ow, [])):
        jw = f"{ow}.joints[{i}]"
        joints.append(Joint(
            name=r.get(jd, "name", str, jw),
            pivot=r.vec3(r.get(jd, "pivot", list, jw), f"{jw}.pivot"),
            parent=r.get(jd, "parent", str, jw, None),
        ))

    def point(value, where):
        if not isinstance(value, dict) or len(value) != 1:
            r.fail(where, "expected one of {\"vertex\": i}, {\"landmark\": name}, {\"point\": [x, y, z]}")
        if "vertex" in value:
            vi = value["vertex"]
            if not isinstance(vi, int) or isinstance(vi, bool) or not 0 <= vi < n:
                r.fail(f"{where}.vertex", f"expected a vertex index in 0..{n - 1}, got {_short(vi)}")
            return PointRef(vertex=vi)
        if "landmark" in value:
            ln = value["landmark"]
            if ln not in landmarks:
                r.fail(f"{where}.landmark", f"no landmark named {_short(ln)}")
            return PointRef(vertex=landmarks[ln], landmark=ln)
        if "point" in value:
            return PointRef(point=r.vec3(value["point"], f"{where}.point"))
        r.fail(where, f"unknown kind of point {_short(list(value))}")

    parameters = []
    for i, pd in enumerate(r.get(o, "parameters", list, ow)):
        pw = f"{ow}.parameters[{i}]"
        unit = r.get(pd, "unit", str, pw)
        if unit not in UNITS:
            r.fail(f"{pw}.unit", f"{unit!r}, expected one of {', '.join(UNITS)}")
        group = r.get(pd, "group", str, pw, "other")
        if group not in GROUPS:
            r.fail(f"{pw}.group", f"{group!r}, expected one of {', '.join(GROUPS)}")
        defs = []
        for j, dd in enumerate(r.get(pd, "deformators", list, pw)):
            dw = f"{pw}.deformators[{j}]"
            kind = r.get(dd, "type", str, dw)
            if kind not in deform.KINDS:
                r.fail(f"{dw}.type", f"unknown deformator type {kind!r}, expected one of "
                                     f"{', '.join(deform.KINDS)}")
            inf = r.get(dd, "influence", dict, dw)
            iw = f"{dw}.influence"
            indices = r.accessor(r.get(inf, "indices", int, iw), f"{iw}.indices", ("SCALAR",),
                                 (_UINT,))
            weights = r.accessor(r.get(inf, "weights", int, iw), f"{iw}.weights", ("SCALAR",),
                                 (_FLOAT,))
            if indices.size != weights.size:
                r.fail(iw, f"{indices.size} indices but {weights.size} weights")
            if indices.size and int(indices.max()) >= n:
                r.fail(iw, f"vertex {int(indices.max())} out of range (the mesh has {n} vertices)")
            if indices.size and np.any(np.diff(indices.astype(np.int64)) <= 0):
                r.fail(iw, "indices must be sorted and unique")
            if not np.all(np.isfinite(weights)) or np.any((weights < 0) | (weights > 1)):
                r.fail(iw, "weights must lie in [0, 1]")
            drive = r.get(dd, "drive", list, dw, [0.0, 100.0])
            if (len(drive) != 2 or not all(isinstance(c, (int, float)) and not isinstance(c, bool)
                                           and math.isfinite(c) for c in drive)
                    or drive[0] == drive[1]):
                r.fail(f"{dw}.drive", f"expected two different finite numbers, got {_short(drive)}")
            refs = {role: point(dd[role], f"{dw}.{role}") for role in ("pivot", "prototype", "target")
                    if role in dd}
            axis = r.vec3(dd["axis"], f"{dw}.axis") if "axis" in dd else None
            axes = dd.get("axes", [True, True, True])
            if not (isinstance(axes, list) and len(axes) == 3 and all(isinstance(c, bool) for c in axes)):
                r.fail(f"{dw}.axes", f"expected three booleans, got {_short(axes)}")
            offsets = None
            if kind == "morph" or "offsets" in dd:
                offsets = _morph_offsets(r, dd, dw, kind, indices.size)
            amount = None
            if "amount" in dd:
                amount = (r.number(dd, "amount", dw) if kind == "rotation"
                          else r.vec3(dd["amount"], f"{dw}.amount"))
            try:
                defs.append(Deformator(
                    kind=kind, indices=indices.astype(np.int64), weights=weights,
                    axis=axis, axes=tuple(axes), amount=amount, offsets=offsets,
                    drive=(float(drive[0]), float(drive[1])),
                    name=r.get(dd, "name", str, dw, ""), **refs,
                ))
            except ValueError as exc:
                r.fail(dw, str(exc))
        pmin = r.number(pd, "min", pw)
        pmax = r.number(pd, "max", pw)
        neutral = r.number(pd, "neutral", pw)
        if not pmin < pmax:
            r.fail(pw, f"range [{pmin}, {pmax}] must be increasing")
        if not pmin <= neutral <= pmax:
            r.fail(f"{pw}.neutral", f"{neutral} lies outside [{pmin}, {pmax}]")
        parameters.append(Parameter(
            name=r.get(pd, "name", str, pw), unit=unit, min=float(pmin), max=float(pmax),
            neutral=float(neutral), group=group,
            description=r.get(pd, "description", str, pw, ""),
            deformators=defs, joint=r.get(pd, "joint", str, pw, None),
        ))
    metadata = r.get(o, "metadata", dict, ow, {})
    try:
        return Character(
            name=name, rest_vertices=vertices.copy(), triangles=triangles, parts=parts,
            parameters=parameters, landmarks=landmarks, joints=joints,
            vertex_colors=None if colors is None else colors.copy(), metadata=metadata,
        )
    except ValueError as exc:
        where, _, what = str(exc).partition(": ")
        r.fail(f"{ow}.{where}", what or str(exc))
