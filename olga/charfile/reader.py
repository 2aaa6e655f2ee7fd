"""Typed, located access to a parsed glTF document and the checks of its glTF objects
(buffers, buffer views, accessors with their min/max, materials, nodes, scenes).

A character file may come from anywhere, so every value is checked where it is read: each
problem is one :class:`CharacterFileError` naming the file, the place in the document
(``accessors[3].count``) and what was expected.  The limits are here and in
docs/reliability.md.
"""

from __future__ import annotations

import json
import math
from typing import NoReturn

import numpy as np

from olga.charfile.gltf import (
    ARRAY_BUFFER,
    COMPONENTS,
    DTYPES,
    ELEMENT_ARRAY_BUFFER,
    MAX_FILE_BYTES,
)
from olga.errors import CharacterFileError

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
_TARGETS = (ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER)


class Reader:
    """Typed access to the parsed JSON with exact locations in every error."""

    def __init__(self, path, doc, blob):
        self.path = path
        self.doc = doc
        self.blob = blob
        self.buffer_length = len(blob)
        self._accessors: dict[int, tuple] = {}

    def fail(self, where: str, message: str) -> NoReturn:
        raise CharacterFileError(self.path, where, message)

    @staticmethod
    def at(where: str, key) -> str:
        if isinstance(key, int):
            return f"{where}[{key}]"
        return f"{where}.{key}" if where else str(key)

    def get(self, obj, key, types, where, default=...):
        if not isinstance(obj, dict):
            self.fail(where, f"expected a JSON object, got {kind_of(obj)}")
        if key not in obj:
            if default is ...:
                self.fail(self.at(where, key), "missing")
            return default
        value = obj[key]
        if isinstance(value, bool) and bool not in _as_tuple(types):
            self.fail(self.at(where, key), f"expected {_type_names(types)}, got a boolean")
        if not isinstance(value, types):
            self.fail(self.at(where, key), f"expected {_type_names(types)}, got {kind_of(value)}")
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
            self.fail(where, f"expected a finite number, got {short(v)}"
                             + (" (or a number beyond float range)" if math.isinf(v) else ""))
        if not lo <= v <= hi:
            self.fail(where, f"{short(v)} is outside [{lo:g}, {hi:g}]")
        return float(v)

    def numbers(self, value, where, n, lo=-MAX_COORD, hi=MAX_COORD) -> tuple:
        """``n`` finite numbers within [lo, hi]."""
        if (
            not isinstance(value, list)
            or len(value) != n
            or not all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in value)
        ):
            self.fail(where, f"expected {n} numbers, got {short(value)}")
        for k, c in enumerate(value):
            if not math.isfinite(c):
                self.fail(where, f"expected {n} finite numbers, got {short(value)}")
            if not lo <= c <= hi:
                self.fail(where, f"component {k}, {short(c)}, is outside [{lo:g}, {hi:g}]")
        return tuple(float(c) for c in value)

    def vec3(self, value, where):
        return self.numbers(value, where, 3)

    def axis(self, value, where):
        """A direction: three finite numbers whose length is not zero (it is normalised)."""
        ax = self.numbers(value, where, 3)
        length = math.sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2])
        if not MIN_AXIS <= length < math.inf:
            self.fail(where, f"axis {short(value)} cannot be normalised (length {length:g})")
        return ax

    def name(self, obj, key, where, default=..., limit=MAX_NAME):
        v = self.get(obj, key, str, where, default)
        if v is not default and v is not None:
            self.check_name(v, self.at(where, key), limit)
        return v

    def unique_name(self, item: dict, where: str, seen: dict[str, int], i: int, what: str) -> str:
        """The name of list item ``i`` (a ``what``: parameter, joint) at ``where``, refused when
        an earlier item has it (``seen``: name -> index, updated)."""
        name = self.name(item, "name", where)
        if name in seen:
            self.fail(f"{where}.name", f"duplicate {what} name {name!r} (also {what}s[{seen[name]}])")
        seen[name] = i
        return name

    def check_name(self, v, where, limit=MAX_NAME):
        if not isinstance(v, str):
            self.fail(where, f"expected a name (a string), got {kind_of(v)}")
        if not v.strip():
            self.fail(where, "a name must not be empty")
        if len(v) > limit:
            self.fail(where, f"a name of {len(v)} characters (at most {limit})")
        if any(ord(c) < 32 for c in v):
            self.fail(where, f"control characters in the name {short(v)}")
        return v

    def text(self, obj, key, where, default=""):
        v = self.get(obj, key, str, where, default)
        if len(v) > MAX_TEXT:
            self.fail(self.at(where, key), f"{len(v)} characters (at most {MAX_TEXT})")
        return v

    def index(self, value, where, count: int, what: str) -> int:
        if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value < count:
            span = f"0..{count - 1}" if count else f"there are no {what}s"
            self.fail(where, f"{what} index {short(value)} out of range ({span})")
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
        if "uri" in obj(self, buffers[0], "buffers[0]"):
            self.fail("buffers[0].uri", "the buffer of a .glb file is its binary chunk, not a uri")
        length = self.integer(buffers[0], "byteLength", "buffers[0]", 1, MAX_FILE_BYTES)
        if not length <= len(self.blob) <= length + 3:
            self.fail("buffers[0].byteLength",
                      f"says {length} bytes, the binary chunk has {len(self.blob)}")
        self.buffer_length = length

    def check_views(self):
        for i, view in enumerate(self.items(self.doc, "bufferViews", "", [])):
            vw = f"bufferViews[{i}]"
            obj(self, view, vw)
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
                    self.fail(f"{aw}.{key}", f"{short(list(declared))} is not the "
                                             f"{'minimum' if key == 'min' else 'maximum'} of the data")

    def accessor(self, index, where, kinds=tuple(COMPONENTS), ctypes=tuple(DTYPES)) -> np.ndarray:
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
        acc = obj(self, self.doc["accessors"][index], aw)
        kind = self.get(acc, "type", str, aw)
        if kind not in COMPONENTS:
            self.fail(f"{aw}.type", f"{short(kind)}, expected one of {', '.join(COMPONENTS)}")
        ctype = self.get(acc, "componentType", int, aw)
        if ctype not in DTYPES:
            self.fail(f"{aw}.componentType", f"{ctype}, expected one of {sorted(DTYPES)}")
        self.get(acc, "normalized", bool, aw, False)
        count = self.integer(acc, "count", aw, 0, MAX_FILE_BYTES)
        if "sparse" in acc:
            self.fail(f"{aw}.sparse", "sparse accessors are not supported")
        offset = self.integer(acc, "byteOffset", aw, 0, MAX_FILE_BYTES, 0)
        views = self.get(self.doc, "bufferViews", list, "")
        vi = self.index(self.get(acc, "bufferView", int, aw), f"{aw}.bufferView", len(views),
                        "buffer view")
        vw = f"bufferViews[{vi}]"
        view = obj(self, views[vi], vw)
        if self.get(view, "buffer", int, vw) != 0:
            self.fail(f"{vw}.buffer", "only the GLB binary chunk (buffer 0) is supported")
        voff = self.integer(view, "byteOffset", vw, 0, MAX_FILE_BYTES, 0)
        vlen = self.integer(view, "byteLength", vw, 0, MAX_FILE_BYTES)
        if "byteStride" in view:
            self.fail(f"{vw}.byteStride", "interleaved buffer views are not supported")
        dtype = np.dtype(DTYPES[ctype])
        n = count * COMPONENTS[kind]
        need = offset + n * dtype.itemsize
        if need > vlen or voff + vlen > len(self.blob):
            self.fail(aw, f"data ({need} bytes at {voff + offset}) lies outside its buffer "
                          f"view or the binary chunk ({len(self.blob)} bytes)")
        if (voff + offset) % dtype.itemsize:
            self.fail(aw, "data is not aligned to its component size")
        data = np.frombuffer(self.blob, dtype=dtype, count=n, offset=voff + offset)
        return kind, ctype, data.reshape(count, COMPONENTS[kind]) if kind != "SCALAR" else data

    def check_materials(self) -> int:
        materials = self.items(self.doc, "materials", "", [])
        for i, m in enumerate(materials):
            mw = f"materials[{i}]"
            obj(self, m, mw)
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
                self.fail(f"{mw}.alphaMode", f"{short(mode)}, expected one of {', '.join(_ALPHA_MODES)}")
            self.number(m, "alphaCutoff", mw, 0.0, math.inf, 0.5)
            self.get(m, "doubleSided", bool, mw, False)
        return len(materials)

    def check_nodes(self, n_meshes: int):
        nodes = self.items(self.doc, "nodes", "", [])
        parent = {}
        for i, node in enumerate(nodes):
            nw = f"nodes[{i}]"
            obj(self, node, nw)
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
            obj(self, scene, sw)
            for k, root in enumerate(self.items(scene, "nodes", sw, [])):
                self.index(root, f"{sw}.nodes[{k}]", len(nodes), "node")
                if root in parent:
                    self.fail(f"{sw}.nodes[{k}]", f"node {root} is a child, not a root")
        if "scene" in self.doc:
            self.index(self.doc["scene"], "scene", len(scenes), "scene")


def obj(r: Reader, value, where) -> dict:
    if not isinstance(value, dict):
        r.fail(where, f"expected a JSON object, got {kind_of(value)}")
    return value


def _as_tuple(t):
    return t if isinstance(t, tuple) else (t,)


def _type_names(types) -> str:
    names = {int: "an integer", float: "a number", str: "a string", list: "a list",
             dict: "an object", bool: "a boolean"}
    return " or ".join(dict.fromkeys(names.get(t, t.__name__) for t in _as_tuple(types)))


def kind_of(value) -> str:
    """What a JSON value is, with the value when it is short (``a number, 1e+400``)."""
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, float):
        return f"a number, {short(value)}"
    if isinstance(value, int):
        return f"an integer, {value}"
    return {str: "a string", list: "a list", dict: "an object", type(None): "null"}.get(
        type(value), type(value).__name__)


def short(value) -> str:
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, str):
        return repr(value) if len(value) <= 40 else repr(value[:36]) + "..."
    try:
        text = json.dumps(value, allow_nan=True)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."

