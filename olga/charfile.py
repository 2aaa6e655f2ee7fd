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
import re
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
#
# The loader reads a file that may come from anywhere, so it validates the whole document
# before it builds anything: the GLB container, the JSON (nesting depth, number literals), every
# glTF object the file holds (buffers, buffer views, accessors with their min/max, materials,
# nodes, scenes, the mesh) and the Olga data (``extras.olga``).  Every problem is one
# CharacterFileError naming the file, the place in it and what was expected; an accepted file
# gives finite vertices and normals over the parameters' ranges.  The limits are below and in
# docs/reliability.md.

#: the largest character file read (bytes)
MAX_FILE_BYTES = 1 << 30
#: the largest JSON chunk (bytes)
MAX_JSON_BYTES = 64 << 20
#: the deepest nesting of JSON arrays and objects
MAX_DEPTH = 64
#: integer literals with more digits are read as (inexact) numbers, refused where an integer
#: is expected
MAX_INT_DIGITS = 18
#: mm: vertex positions, control points, joint pivots, translations (1 km either way)
MAX_COORD = 1.0e6
#: parameter ranges and drive intervals, in the parameter's unit
MAX_VALUE = 1.0e6
#: scaling factors at activation 1
MAX_FACTOR = 1.0e3
#: degrees of a direct rotation at activation 1
MAX_ANGLE = 1.0e4
#: characters of a name (part, parameter, joint, landmark, deformator, character)
MAX_NAME = 256
#: characters of a description
MAX_TEXT = 1 << 16
#: the smallest length of an axis (it is normalised)
MIN_AXIS = 1.0e-9

_ALPHA_MODES = ("OPAQUE", "MASK", "BLEND")
_TARGETS = (34962, 34963)


class _Reader:
    """Typed access to the parsed JSON with exact locations in every error."""

    def __init__(self, path, doc, blob):
        self.path = path
        self.doc = doc
        self.blob = blob
        self.buffer_length = len(blob)
        self._accessors: dict[int, tuple] = {}

    def fail(self, where: str, message: str):
        raise CharacterFileError(self.path, where, message)

    @staticmethod
    def at(where: str, key) -> str:
        if isinstance(key, int):
            return f"{where}[{key}]"
        return f"{where}.{key}" if where else str(key)

    def get(self, obj, key, types, where, default=...):
        if not isinstance(obj, dict):
            self.fail(where, f"expected a JSON object, got {_kind(obj)}")
        if key not in obj:
            if default is ...:
                self.fail(self.at(where, key), "missing")
            return default
        value = obj[key]
        if isinstance(value, bool) and bool not in _as_tuple(types):
            self.fail(self.at(where, key), f"expected {_type_names(types)}, got a boolean")
        if not isinstance(value, types):
            self.fail(self.at(where, key), f"expected {_type_names(types)}, got {_kind(value)}")
        return value

    def items(self, obj, key, where, default=...) -> list:
        """A list member, each item checked by the caller."""
        return self.get(obj, key, list, where, default)

    def integer(self, obj, key, where, lo=0, hi=2**53, default=...):
        v = self.get(obj, key, int, where, default)
        if v is not default and not lo <= v <= hi:
            self.fail(self.at(where, key), f"{v} is outside {lo}..{hi}")
        return v

    def number(self, obj, key, where, lo=-MAX_VALUE, hi=MAX_VALUE, default=...):
        v = self.get(obj, key, (int, float), where, default)
        if v is not default:
            self.check_number(v, self.at(where, key), lo, hi)
        return v

    def check_number(self, v, where, lo, hi):
        if not math.isfinite(v):
            self.fail(where, f"expected a finite number, got {_short(v)}"
                             + (" (or a number beyond float range)" if math.isinf(v) else ""))
        if not lo <= v <= hi:
            self.fail(where, f"{_short(v)} is outside [{lo:g}, {hi:g}]")
        return float(v)

    def numbers(self, value, where, n, lo=-MAX_COORD, hi=MAX_COORD) -> tuple:
        """``n`` finite numbers within [lo, hi]."""
        if (
            not isinstance(value, list)
            or len(value) != n
            or not all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in value)
        ):
            self.fail(where, f"expected {n} numbers, got {_short(value)}")
        for k, c in enumerate(value):
            if not math.isfinite(c):
                self.fail(where, f"expected {n} finite numbers, got {_short(value)}")
            if not lo <= c <= hi:
                self.fail(where, f"component {k}, {_short(c)}, is outside [{lo:g}, {hi:g}]")
        return tuple(float(c) for c in value)

    def vec3(self, value, where):
        return self.numbers(value, where, 3)

    def axis(self, value, where):
        """A direction: three finite numbers whose length is not zero (it is normalised)."""
        ax = self.numbers(value, where, 3)
        length = math.sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2])
        if not MIN_AXIS <= length < math.inf:
            self.fail(where, f"axis {_short(value)} cannot be normalised (length {length:g})")
        return ax

    def name(self, obj, key, where, default=..., limit=MAX_NAME):
        v = self.get(obj, key, str, where, default)
        if v is not default and v is not None:
            self.check_name(v, self.at(where, key), limit)
        return v

    def check_name(self, v, where, limit=MAX_NAME):
        if not isinstance(v, str):
            self.fail(where, f"expected a name (a string), got {_kind(v)}")
        if not v.strip():
            self.fail(where, "a name must not be empty")
        if len(v) > limit:
            self.fail(where, f"a name of {len(v)} characters (at most {limit})")
        if any(ord(c) < 32 for c in v):
            self.fail(where, f"control characters in the name {_short(v)}")
        return v

    def text(self, obj, key, where, default=""):
        v = self.get(obj, key, str, where, default)
        if len(v) > MAX_TEXT:
            self.fail(self.at(where, key), f"{len(v)} characters (at most {MAX_TEXT})")
        return v

    def index(self, value, where, count: int, what: str) -> int:
        if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value < count:
            span = f"0..{count - 1}" if count else f"there are no {what}s"
            self.fail(where, f"{what} index {_short(value)} out of range ({span})")
        return value

    # ------------------------------------------------------------------ the glTF objects

    def check_buffers(self):
        buffers = self.items(self.doc, "buffers", "", [])
        if not buffers:
            if self.doc.get("bufferViews"):
                self.fail("buffers", "buffer views but no buffer")
            return
        if len(buffers) != 1:
            self.fail("buffers", f"expected one buffer (the GLB binary chunk), found {len(buffers)}")
        if "uri" in _obj(self, buffers[0], "buffers[0]"):
            self.fail("buffers[0].uri", "the buffer of a .glb file is its binary chunk, not a uri")
        length = self.integer(buffers[0], "byteLength", "buffers[0]", 1, MAX_FILE_BYTES)
        if not length <= len(self.blob) <= length + 3:
            self.fail("buffers[0].byteLength",
                      f"says {length} bytes, the binary chunk has {len(self.blob)}")
        self.buffer_length = length

    def check_views(self):
        for i, view in enumerate(self.items(self.doc, "bufferViews", "", [])):
            vw = f"bufferViews[{i}]"
            _obj(self, view, vw)
            if self.integer(view, "buffer", vw, 0, 2**31) != 0:
                self.fail(f"{vw}.buffer", "only the GLB binary chunk (buffer 0) is supported")
            off = self.integer(view, "byteOffset", vw, 0, MAX_FILE_BYTES, 0)
            length = self.integer(view, "byteLength", vw, 0, MAX_FILE_BYTES)
            if off + length > self.buffer_length:
                self.fail(vw, f"{length} bytes at {off} run past the binary chunk "
                              f"({self.buffer_length} bytes)")
            if "byteStride" in view:
                self.fail(f"{vw}.byteStride", "interleaved buffer views are not supported")
            target = self.get(view, "target", int, vw, None)
            if target is not None and target not in _TARGETS:
                self.fail(f"{vw}.target", f"{target}, expected 34962 (vertices) or 34963 (indices)")

    def check_accessors(self):
        """Every accessor, used or not: its header, that its data lies in its buffer view, and
        min/max (when given) equal to the data's."""
        for i, acc in enumerate(self.items(self.doc, "accessors", "", [])):
            data = self.accessor(i, f"accessors[{i}]")
            aw = f"accessors[{i}]"
            for key, fn in (("min", np.min), ("max", np.max)):
                if key not in acc:
                    continue
                width = 1 if data.ndim == 1 else data.shape[1]
                declared = self.numbers(acc[key], f"{aw}.{key}", width, -math.inf, math.inf)
                if len(data) == 0:
                    continue
                with np.errstate(invalid="ignore"):
                    actual = fn(data.reshape(len(data), width), axis=0)
                if not np.array_equal(np.asarray(declared), actual.astype(np.float64)):
                    self.fail(f"{aw}.{key}", f"{_short(list(declared))} is not the "
                                             f"{'minimum' if key == 'min' else 'maximum'} of the data")

    def accessor(self, index, where, kinds=tuple(_COMPONENTS), ctypes=tuple(_DTYPES)) -> np.ndarray:
        """The data of accessor ``index`` (referred to at ``where``), which must be of one of
        ``kinds`` and ``ctypes``.  Read once: later calls get the same (read-only) array."""
        accessors = self.get(self.doc, "accessors", list, "")
        self.index(index, where, len(accessors), "accessor")
        if index not in self._accessors:
            self._accessors[index] = self._read_accessor(index)
        kind, ctype, data = self._accessors[index]
        if kind not in kinds:
            self.fail(where, f"accessor {index} is {kind}, expected {' or '.join(kinds)}")
        if ctype not in ctypes:
            self.fail(where, f"accessor {index} has component type {ctype}, expected one of "
                             f"{list(ctypes)}")
        return data

    def _read_accessor(self, index):
        aw = f"accessors[{index}]"
        acc = _obj(self, self.doc["accessors"][index], aw)
        kind = self.get(acc, "type", str, aw)
        if kind not in _COMPONENTS:
            self.fail(f"{aw}.type", f"{_short(kind)}, expected one of {', '.join(_COMPONENTS)}")
        ctype = self.get(acc, "componentType", int, aw)
        if ctype not in _DTYPES:
            self.fail(f"{aw}.componentType", f"{ctype}, expected one of {sorted(_DTYPES)}")
        self.get(acc, "normalized", bool, aw, False)
        count = self.integer(acc, "count", aw, 0, MAX_FILE_BYTES)
        if "sparse" in acc:
            self.fail(f"{aw}.sparse", "sparse accessors are not supported")
        offset = self.integer(acc, "byteOffset", aw, 0, MAX_FILE_BYTES, 0)
        views = self.get(self.doc, "bufferViews", list, "")
        vi = self.index(self.get(acc, "bufferView", int, aw), f"{aw}.bufferView", len(views),
                        "buffer view")
        vw = f"bufferViews[{vi}]"
        view = _obj(self, views[vi], vw)
        if self.get(view, "buffer", int, vw) != 0:
            self.fail(f"{vw}.buffer", "only the GLB binary chunk (buffer 0) is supported")
        voff = self.integer(view, "byteOffset", vw, 0, MAX_FILE_BYTES, 0)
        vlen = self.integer(view, "byteLength", vw, 0, MAX_FILE_BYTES)
        if "byteStride" in view:
            self.fail(f"{vw}.byteStride", "interleaved buffer views are not supported")
        dtype = np.dtype(_DTYPES[ctype])
        n = count * _COMPONENTS[kind]
        need = offset + n * dtype.itemsize
        if need > vlen or voff + vlen > len(self.blob):
            self.fail(aw, f"data ({need} bytes at {voff + offset}) lies outside its buffer "
                          f"view or the binary chunk ({len(self.blob)} bytes)")
        if (voff + offset) % dtype.itemsize:
            self.fail(aw, "data is not aligned to its component size")
        data = np.frombuffer(self.blob, dtype=dtype, count=n, offset=voff + offset)
        return kind, ctype, data.reshape(count, _COMPONENTS[kind]) if kind != "SCALAR" else data

    def check_materials(self) -> int:
        materials = self.items(self.doc, "materials", "", [])
        for i, m in enumerate(materials):
            mw = f"materials[{i}]"
            _obj(self, m, mw)
            self.get(m, "name", str, mw, "")
            pbr = self.get(m, "pbrMetallicRoughness", dict, mw, {})
            pw = f"{mw}.pbrMetallicRoughness"
            if "baseColorFactor" in pbr:
                self.numbers(pbr["baseColorFactor"], f"{pw}.baseColorFactor", 4, 0.0, 1.0)
            self.number(pbr, "metallicFactor", pw, 0.0, 1.0, 1.0)
            self.number(pbr, "roughnessFactor", pw, 0.0, 1.0, 1.0)
            if "emissiveFactor" in m:
                self.numbers(m["emissiveFactor"], f"{mw}.emissiveFactor", 3, 0.0, 1.0)
            mode = self.get(m, "alphaMode", str, mw, "OPAQUE")
            if mode not in _ALPHA_MODES:
                self.fail(f"{mw}.alphaMode", f"{_short(mode)}, expected one of {', '.join(_ALPHA_MODES)}")
            self.number(m, "alphaCutoff", mw, 0.0, math.inf, 0.5)
            self.get(m, "doubleSided", bool, mw, False)
        return len(materials)

    def check_nodes(self, n_meshes: int):
        nodes = self.items(self.doc, "nodes", "", [])
        parent = {}
        for i, node in enumerate(nodes):
            nw = f"nodes[{i}]"
            _obj(self, node, nw)
            self.get(node, "name", str, nw, "")
            if "mesh" in node:
                self.index(node["mesh"], f"{nw}.mesh", n_meshes, "mesh")
            for k, child in enumerate(self.items(node, "children", nw, [])):
                self.index(child, f"{nw}.children[{k}]", len(nodes), "node")
                if child in parent or child == i:
                    self.fail(f"{nw}.children[{k}]", f"node {child} has more than one parent "
                                                     "(the nodes must form trees)")
                parent[child] = i
            for key, width, lo, hi in (("translation", 3, -MAX_COORD, MAX_COORD),
                                       ("scale", 3, -MAX_COORD, MAX_COORD),
                                       ("rotation", 4, -1.0, 1.0),
                                       ("matrix", 16, -MAX_COORD, MAX_COORD)):
                if key in node:
                    self.numbers(node[key], f"{nw}.{key}", width, lo, hi)
            if "rotation" in node and abs(math.hypot(*node["rotation"]) - 1.0) > 1e-3:
                self.fail(f"{nw}.rotation", "a rotation quaternion must have unit length")
            if "matrix" in node and any(k in node for k in ("translation", "rotation", "scale")):
                self.fail(nw, "a node has either a matrix or translation/rotation/scale, not both")
        for start in range(len(nodes)):  # no cycles through children
            seen, k = set(), start
            while k in parent:
                if k in seen:
                    self.fail(f"nodes[{start}]", "the node hierarchy has a cycle")
                seen.add(k)
                k = parent[k]
        scenes = self.items(self.doc, "scenes", "", [])
        for i, scene in enumerate(scenes):
            sw = f"scenes[{i}]"
            _obj(self, scene, sw)
            for k, root in enumerate(self.items(scene, "nodes", sw, [])):
                self.index(root, f"{sw}.nodes[{k}]", len(nodes), "node")
                if root in parent:
                    self.fail(f"{sw}.nodes[{k}]", f"node {root} is a child, not a root")
        if "scene" in self.doc:
            self.index(self.doc["scene"], "scene", len(scenes), "scene")


def _obj(r: _Reader, value, where) -> dict:
    if not isinstance(value, dict):
        r.fail(where, f"expected a JSON object, got {_kind(value)}")
    return value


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


def _kind(value) -> str:
    """What a JSON value is, with the value when it is short (``a number, 1e+400``)."""
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, float):
        return f"a number, {_short(value)}"
    if isinstance(value, int):
        return f"an integer, {value}"
    return {str: "a string", list: "a list", dict: "an object", type(None): "null"}.get(
        type(value), type(value).__name__)


def _short(value) -> str:
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, str):
        return repr(value) if len(value) <= 40 else repr(value[:36]) + "..."
    try:
        text = json.dumps(value, allow_nan=True)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _parse_int(s: str):
    """JSON integer literals: too long ones become floats (possibly inf), refused with their
    place wherever an integer or a bounded number is expected, instead of Python's int()
    limit of 4,300 digits or an OverflowError later."""
    return int(s) if len(s) - (s[0] == "-") <= MAX_INT_DIGITS else float(s)


_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"', re.DOTALL)


def json_depth(text: bytes) -> int:
    """The deepest nesting of arrays and objects in JSON ``text`` (strings skipped)."""
    b = np.frombuffer(_STRING.sub(b'""', text), dtype=np.uint8)
    if not b.size:
        return 0
    step = ((b == 0x5B) | (b == 0x7B)).astype(np.int32) - ((b == 0x5D) | (b == 0x7D))
    return int(np.cumsum(step).max())


def parse_json(path, text: bytes):
    """The JSON chunk, with limits on size and nesting; NaN and Infinity literals (which
    Python's json accepts) are read as floats and refused later with their place."""
    if len(text) > MAX_JSON_BYTES:
        raise CharacterFileError(path, "JSON chunk", f"{len(text)} bytes (at most {MAX_JSON_BYTES})")
    depth = json_depth(text)
    if depth > MAX_DEPTH:
        raise CharacterFileError(path, "JSON chunk", f"nested {depth} levels deep (at most {MAX_DEPTH})")
    try:
        return json.loads(text.decode("utf-8"), parse_int=_parse_int, parse_constant=float)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CharacterFileError(path, "JSON chunk", f"not valid JSON: {exc}") from None
    except RecursionError:
        raise CharacterFileError(path, "JSON chunk", "nested too deep") from None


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
    doc = parse_json(path, chunks[0][1])
    if not isinstance(doc, dict):
        raise CharacterFileError(path, "JSON chunk", "the document must be a JSON object")
    blob = chunks[1][1] if len(chunks) > 1 and chunks[1][0] == _BIN else b""
    return doc, blob


def load(path) -> Character:
    """Load a character from a .glb file.  Raises :class:`CharacterFileError` for anything
    that is not a complete, valid Olga character."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise CharacterFileError(path, "", f"{size} bytes: larger than any character file "
                                               f"this Olga reads ({MAX_FILE_BYTES} bytes)")
        data = path.read_bytes()
    except OSError as exc:
        raise CharacterFileError(path, "", f"cannot read: {exc.strerror or exc}") from None
    doc, blob = parse_glb(path, data)
    return from_gltf(path, doc, blob)


# --------------------------------------------------------------------------- deformators
#
# What each deformator kind reads beyond the common fields (type, name, influence, drive):
# one function per kind, registered in DEFORMATOR_READERS.  A new kind adds its reader here.


def _read_points(r: _Reader, dd: dict, dw: str, point) -> dict:
    """Control points, axis and axes: what rotation, scaling, translation and pull share."""
    if "offsets" in dd:
        r.fail(f"{dw}.offsets", f"only a morph has offsets (this is a {dd.get('type')})")
    out = {role: point(dd[role], f"{dw}.{role}") for role in ("pivot", "prototype", "target")
           if role in dd}
    if "axis" in dd:
        out["axis"] = r.axis(dd["axis"], f"{dw}.axis")
    axes = dd.get("axes", [True, True, True])
    if not (isinstance(axes, list) and len(axes) == 3 and all(isinstance(c, bool) for c in axes)):
        r.fail(f"{dw}.axes", f"expected three booleans, got {_short(axes)}")
    out["axes"] = tuple(axes)
    return out


def _read_rotation(r, dd, dw, point, count) -> dict:
    out = _read_points(r, dd, dw, point)
    if "amount" in dd:
        out["amount"] = r.number(dd, "amount", dw, -MAX_ANGLE, MAX_ANGLE)
    return out


def _read_scaling(r, dd, dw, point, count) -> dict:
    out = _read_points(r, dd, dw, point)
    if "amount" in dd:
        out["amount"] = r.numbers(dd["amount"], f"{dw}.amount", 3, -MAX_FACTOR, MAX_FACTOR)
    return out


def _read_translation(r, dd, dw, point, count) -> dict:
    out = _read_points(r, dd, dw, point)
    if "amount" in dd:
        out["amount"] = r.vec3(dd["amount"], f"{dw}.amount")
    return out


def _read_morph(r, dd, dw, point, count) -> dict:
    """Per-vertex offsets (see :func:`_morph_offsets`), optional prototype and target points."""
    out = {"offsets": _morph_offsets(r, dd, dw, "morph", count)}
    for role in ("prototype", "target"):
        if role in dd:
            out[role] = point(dd[role], f"{dw}.{role}")
    return out


#: deformator kind -> reader(reader, json object, where, point, influence count) -> Deformator
#: keywords
DEFORMATOR_READERS = {
    "rotation": _read_rotation,
    "scaling": _read_scaling,
    "translation": _read_translation,
    "pull": _read_translation,
    "morph": _read_morph,
}


def _read_deformator(r: _Reader, dd, dw: str, n: int, point) -> Deformator:
    _obj(r, dd, dw)
    kind = r.get(dd, "type", str, dw)
    reader = DEFORMATOR_READERS.get(kind)
    if reader is None or kind not in deform.KINDS:
        r.fail(f"{dw}.type", f"unknown deformator type {_short(kind)}, expected one of "
                             f"{', '.join(k for k in deform.KINDS if k in DEFORMATOR_READERS)}")
    inf = r.get(dd, "influence", dict, dw)
    iw = f"{dw}.influence"
    indices = r.accessor(r.get(inf, "indices", int, iw), f"{iw}.indices", ("SCALAR",), (_UINT,))
    weights = r.accessor(r.get(inf, "weights", int, iw), f"{iw}.weights", ("SCALAR",), (_FLOAT,))
    if indices.size != weights.size:
        r.fail(iw, f"{indices.size} indices but {weights.size} weights")
    if indices.size and int(indices.max()) >= n:
        r.fail(iw, f"vertex {int(indices.max())} out of range (the mesh has {n} vertices)")
    if indices.size and np.any(np.diff(indices.astype(np.int64)) <= 0):
        r.fail(iw, "indices must be sorted and unique")
    if not np.all(np.isfinite(weights)) or np.any((weights < 0) | (weights > 1)):
        r.fail(iw, "weights must lie in [0, 1]")
    drive = r.get(dd, "drive", list, dw, [0.0, 100.0])
    drive = r.numbers(drive, f"{dw}.drive", 2, -MAX_VALUE, MAX_VALUE)
    if abs(drive[1] - drive[0]) < 1e-6 * max(1.0, abs(drive[0]), abs(drive[1])):
        r.fail(f"{dw}.drive", f"expected two different numbers, got {_short(list(drive))}")
    dname = r.get(dd, "name", str, dw, "")
    if dname:
        r.check_name(dname, f"{dw}.name")
    fields = reader(r, dd, dw, point, int(indices.size))
    try:
        return Deformator(kind=kind, indices=indices.astype(np.int64), weights=weights.copy(),
                          drive=drive, name=dname, **fields)
    except ValueError as exc:
        r.fail(dw, str(exc))


# --------------------------------------------------------------------------- the document


def from_gltf(path, doc: dict, blob: bytes) -> Character:
    """The character of a parsed glTF document, after validating all of it."""
    r = _Reader(path, doc, blob)
    asset = r.get(doc, "asset", dict, "")
    version = r.get(asset, "version", str, "asset")
    if not version.startswith("2."):
        r.fail("asset.version", f"glTF version {_short(version)}, expected 2.x")
    for key in ("generator", "copyright", "minVersion"):
        r.get(asset, key, str, "asset", "")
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
    unit = r.get(o, "unit", str, ow, "mm")
    if unit != "mm":
        r.fail(f"{ow}.unit", f"{_short(unit)}: character files are in millimetres (\"mm\")")
    name = r.name(o, "name", ow)

    r.check_buffers()
    r.check_views()
    n_materials = r.check_materials()
    meshes = r.get(doc, "meshes", list, "")
    if len(meshes) != 1:
        r.fail("meshes", f"expected exactly one mesh, found {len(meshes)}")
    r.check_nodes(len(meshes))
    mesh = _obj(r, meshes[0], "meshes[0]")
    prims = r.get(mesh, "primitives", list, "meshes[0]")
    part_defs = r.get(o, "parts", list, ow)

    vertices = None
    colors = None
    tri_blocks, parts = [], []
    named = {}
    for i, pd in enumerate(part_defs):
        pw = f"{ow}.parts[{i}]"
        _obj(r, pd, pw)
        pname = r.name(pd, "name", pw)
        if pname in named:
            r.fail(f"{pw}.name", f"duplicate part name {pname!r}")
        named[pname] = (i, pd)
    prim_of_part = {}
    for k, prim in enumerate(prims):
        kw = f"meshes[0].primitives[{k}]"
        _obj(r, prim, kw)
        attrs = r.get(prim, "attributes", dict, kw)
        if r.get(prim, "mode", int, kw, 4) != 4:
            r.fail(f"{kw}.mode", "only triangle lists (mode 4) are supported")
        if "material" in prim:
            r.index(prim["material"], f"{kw}.material", n_materials, "material")
        if "targets" in prim:
            r.fail(f"{kw}.targets", "a character file has no morph targets (its deformation is "
                                    "extras.olga)")
        pos_index = r.get(attrs, "POSITION", int, f"{kw}.attributes")
        if vertices is None:
            vertices = r.accessor(pos_index, f"{kw}.attributes.POSITION", ("VEC3",), (_FLOAT,))
            if not np.all(np.isfinite(vertices)):
                bad = int(np.argwhere(~np.isfinite(vertices))[0][0])
                r.fail(f"accessors[{pos_index}]", f"vertex {bad} has a coordinate that is not finite")
            if vertices.size and float(np.abs(vertices).max()) > MAX_COORD:
                bad = int(np.argwhere(np.abs(vertices) > MAX_COORD)[0][0])
                r.fail(f"accessors[{pos_index}]", f"vertex {bad} lies more than {MAX_COORD:g} mm "
                                                  "from the origin on an axis")
            first_attrs = attrs
        elif attrs != first_attrs:
            r.fail(f"{kw}.attributes", "all parts must share one vertex array (the same "
                                       "attributes as primitive 0)")
        idx = r.accessor(r.get(prim, "indices", int, kw), f"{kw}.indices", ("SCALAR",),
                         (_UINT, 5123, 5121))
        if idx.size % 3:
            r.fail(f"{kw}.indices", f"{idx.size} indices is not a whole number of triangles")
        if idx.size and int(idx.max()) >= len(vertices):
            r.fail(f"{kw}.indices", f"vertex index {int(idx.max())} out of range "
                                    f"(the mesh has {len(vertices)} vertices)")
        pname = r.get(r.get(prim, "extras", dict, kw), "part", str, f"{kw}.extras")
        if pname not in named:
            r.fail(f"{kw}.extras.part", f"part {_short(pname)} is not listed in {ow}.parts")
        if pname in prim_of_part:
            r.fail(f"{kw}.extras.part", f"part {pname!r} has two primitives")
        prim_of_part[pname] = idx.reshape(-1, 3).astype(np.uint32)
    if vertices is None:
        r.fail("meshes[0].primitives", "the mesh has no primitives")
    n = len(vertices)
    for attr, index in first_attrs.items():
        aw = f"meshes[0].primitives[0].attributes.{attr}"
        data = r.accessor(index, aw)
        if len(data) != n:
            r.fail(aw, f"{len(data)} values for {n} vertices")
        if attr == "NORMAL":
            data = r.accessor(index, aw, ("VEC3",), (_FLOAT,))
            if not np.all(np.isfinite(data)):
                r.fail(aw, "normals that are not finite")
        elif attr == "COLOR_0":
            colors = r.accessor(index, aw, ("VEC4",), (_FLOAT,))
            if not np.all(np.isfinite(colors)) or np.any((colors < 0) | (colors > 1)):
                bad = int(np.argwhere(~((colors >= 0) & (colors <= 1)))[0][0])
                r.fail(aw, f"vertex {bad}: colour components must lie in [0, 1]")

    first = 0
    for pname, (i, pd) in named.items():
        pw = f"{ow}.parts[{i}]"
        tris = prim_of_part.get(pname, np.zeros((0, 3), np.uint32))
        count = r.integer(pd, "triangles", pw, 0, MAX_FILE_BYTES)
        if count != len(tris):
            r.fail(f"{pw}.triangles", f"says {count}, its primitive has {len(tris)}")
        color = r.numbers(r.get(pd, "color", list, pw), f"{pw}.color", 4, 0.0, 1.0)
        parts.append(
            Part(
                name=pname, first=first, count=count, color=color,
                two_sided=bool(r.get(pd, "two_sided", bool, pw, False)),
                roughness=r.number(pd, "roughness", pw, 0.0, 1.0, 0.6) * 1.0,
            )
        )
        tri_blocks.append(tris)
        first += count
    triangles = np.concatenate(tri_blocks) if tri_blocks else np.zeros((0, 3), np.uint32)

    landmarks = {}
    for lname, vi in r.get(o, "landmarks", dict, ow, {}).items():
        lw = f"{ow}.landmarks.{lname}"
        r.check_name(lname, f"{ow}.landmarks", MAX_NAME)
        landmarks[lname] = r.index(vi, lw, n, "vertex")

    joints = _read_joints(r, o, ow)
    joint_names = {j.name for j in joints}

    def point(value, where):
        if not isinstance(value, dict) or len(value) != 1:
            r.fail(where, "expected one of {\"vertex\": i}, {\"landmark\": name}, {\"point\": [x, y, z]}")
        if "vertex" in value:
            return PointRef(vertex=r.index(value["vertex"], f"{where}.vertex", n, "vertex"))
        if "landmark" in value:
            ln = value["landmark"]
            if not isinstance(ln, str) or ln not in landmarks:
                r.fail(f"{where}.landmark", f"no landmark named {_short(ln)}")
            return PointRef(vertex=landmarks[ln], landmark=ln)
        if "point" in value:
            return PointRef(point=r.vec3(value["point"], f"{where}.point"))
        r.fail(where, f"unknown kind of point {_short(list(value))}")

    parameters = []
    seen = {}
    for i, pd in enumerate(r.get(o, "parameters", list, ow)):
        pw = f"{ow}.parameters[{i}]"
        _obj(r, pd, pw)
        pname = r.name(pd, "name", pw)
        if pname in seen:
            r.fail(f"{pw}.name", f"duplicate parameter name {pname!r} (also parameters[{seen[pname]}])")
        seen[pname] = i
        unit = r.get(pd, "unit", str, pw)
        if unit not in UNITS:
            r.fail(f"{pw}.unit", f"{_short(unit)}, expected one of {', '.join(UNITS)}")
        group = r.get(pd, "group", str, pw, "other")
        if group not in GROUPS:
            r.fail(f"{pw}.group", f"{_short(group)}, expected one of {', '.join(GROUPS)}")
        joint = r.get(pd, "joint", str, pw, None)
        if joint is not None and joint not in joint_names:
            r.fail(f"{pw}.joint", f"no joint named {_short(joint)}")
        defs = [_read_deformator(r, dd, f"{pw}.deformators[{j}]", n, point)
                for j, dd in enumerate(r.get(pd, "deformators", list, pw))]
        pmin = r.number(pd, "min", pw)
        pmax = r.number(pd, "max", pw)
        neutral = r.number(pd, "neutral", pw)
        if not pmin < pmax:
            r.fail(pw, f"range [{pmin}, {pmax}] must be increasing")
        if not pmin <= neutral <= pmax:
            r.fail(f"{pw}.neutral", f"{neutral} lies outside [{pmin}, {pmax}]")
        parameters.append(Parameter(
            name=pname, unit=unit, min=float(pmin), max=float(pmax),
            neutral=float(neutral), group=group,
            description=r.text(pd, "description", pw), deformators=defs, joint=joint,
        ))
    metadata = r.get(o, "metadata", dict, ow, {})
    _check_json_values(r, metadata, f"{ow}.metadata")
    r.check_accessors()  # the rest of them, and min/max
    try:
        character = Character(
            name=name, rest_vertices=vertices.copy(), triangles=triangles, parts=parts,
            parameters=parameters, landmarks=landmarks, joints=joints,
            vertex_colors=None if colors is None else colors.copy(), metadata=metadata,
        )
    except ValueError as exc:
        where, _, what = str(exc).partition(": ")
        r.fail(f"{ow}.{where}", what or str(exc))
    _check_evaluation(r, character, ow)
    return character


def _read_joints(r: _Reader, o: dict, ow: str) -> list[Joint]:
    """The joints: unique non-empty names, finite pivots, parents that exist and form trees."""
    joints, index = [], {}
    for i, jd in enumerate(r.get(o, "joints", list, ow, [])):
        jw = f"{ow}.joints[{i}]"
        _obj(r, jd, jw)
        jname = r.name(jd, "name", jw)
        if jname in index:
            r.fail(f"{jw}.name", f"duplicate joint name {jname!r} (also joints[{index[jname]}])")
        index[jname] = i
        joints.append(Joint(name=jname, pivot=r.vec3(r.get(jd, "pivot", list, jw), f"{jw}.pivot"),
                            parent=r.get(jd, "parent", str, jw, None)))
    parent = {j.name: j.parent for j in joints}
    for i, j in enumerate(joints):
        if j.parent is not None and j.parent not in parent:
            r.fail(f"{ow}.joints[{i}].parent", f"no joint named {_short(j.parent)}")
        seen, k = {j.name}, j.parent
        while k is not None:
            if k in seen:
                r.fail(f"{ow}.joints[{i}].parent", f"joint {j.name!r} is its own ancestor "
                                                   "(the joints must form a tree)")
            seen.add(k)
            k = parent[k]
    return joints


def _check_json_values(r: _Reader, value, where: str, depth: int = 0) -> None:
    """Free JSON (``metadata``): numbers finite, so that saving it again is valid JSON."""
    if isinstance(value, float) and not math.isfinite(value):
        r.fail(where, f"expected a finite number, got {_short(value)}")
    elif isinstance(value, dict):
        for k, v in value.items():
            _check_json_values(r, v, f"{where}.{k}", depth + 1)
    elif isinstance(value, list):
        for k, v in enumerate(value):
            _check_json_values(r, v, f"{where}[{k}]", depth + 1)


def _check_evaluation(r: _Reader, character: Character, ow: str) -> None:
    """Evaluating at neutral and with every parameter at either end of its range gives finite
    vertices and normals; else the parameter that breaks it is named."""
    def finite(values) -> bool:
        with np.errstate(all="ignore"):
            v = character.evaluate(values)
            return bool(np.isfinite(v).all() and np.isfinite(character.normals(v)).all())

    lows = {p.name: p.min for p in character.parameters}
    highs = {p.name: p.max for p in character.parameters}
    for label, values in (("the neutral pose", {}), ("every parameter at its minimum", lows),
                          ("every parameter at its maximum", highs)):
        if finite(values):
            continue
        for i, p in enumerate(character.parameters):
            for end in (p.min, p.max):
                if not finite({p.name: end}):
                    r.fail(f"{ow}.parameters[{i}]", f"at {end:g} {p.unit} parameter {p.name!r} "
                                                    "moves vertices to coordinates that are not "
                                                    "finite")
        r.fail(f"{ow}.parameters", f"{label} gives vertex coordinates that are not finite")
