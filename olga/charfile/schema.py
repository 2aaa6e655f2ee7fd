"""Reading ``extras.olga`` and the mesh of a glTF document into a :class:`Character`, after
validating all of it: the parts and their primitives, landmarks, joints, parameters and their
deformators (one reader per kind), free metadata, and finally that the character evaluates to
finite vertices over its parameters' ranges (docs/character-format.md).
"""

from __future__ import annotations

import math

import numpy as np

from olga import deform
from olga.character import GROUPS, UNITS, Character, Joint, Parameter, Part
from olga.charfile.gltf import FLOAT, MAX_FILE_BYTES, UINT
from olga.charfile.reader import (
    MAX_ANGLE,
    MAX_COORD,
    MAX_FACTOR,
    MAX_NAME,
    MAX_VALUE,
    Reader,
    obj,
    short,
)
from olga.charfile.writer import FORMAT, VERSION
from olga.deform import Deformator, PointRef


def _morph_offsets(r, dd, dw, kind, count):
    """A morph's ``offsets``: a VEC3 float accessor, one finite offset (mm) per influenced
    vertex.  (The checks of the ``morph`` kind, in one place.)"""
    if kind != "morph":
        r.fail(f"{dw}.offsets", f"only a morph has offsets (this is a {kind})")
    if "offsets" not in dd:
        r.fail(dw, "a morph needs 'offsets' (an accessor of one [dx, dy, dz] mm per influenced "
                   "vertex)")
    off = r.accessor(r.get(dd, "offsets", int, dw), f"{dw}.offsets", ("VEC3",), (FLOAT,))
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


# --------------------------------------------------------------------------- deformators
#
# What each deformator kind reads beyond the common fields (type, name, influence, drive):
# one function per kind, registered in DEFORMATOR_READERS.  A new kind adds its reader here.


def _read_points(r: Reader, dd: dict, dw: str, point) -> dict:
    """Control points, axis and axes: what rotation, scaling, translation and pull share."""
    if "offsets" in dd:
        r.fail(f"{dw}.offsets", f"only a morph has offsets (this is a {dd.get('type')})")
    out = {role: point(dd[role], f"{dw}.{role}") for role in ("pivot", "prototype", "target")
           if role in dd}
    if "axis" in dd:
        out["axis"] = r.axis(dd["axis"], f"{dw}.axis")
    axes = dd.get("axes", [True, True, True])
    if not (isinstance(axes, list) and len(axes) == 3 and all(isinstance(c, bool) for c in axes)):
        r.fail(f"{dw}.axes", f"expected three booleans, got {short(axes)}")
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


def _read_deformator(r: Reader, dd, dw: str, n: int, point) -> Deformator:
    obj(r, dd, dw)
    kind = r.get(dd, "type", str, dw)
    reader = DEFORMATOR_READERS.get(kind)
    if reader is None or kind not in deform.KINDS:
        r.fail(f"{dw}.type", f"unknown deformator type {short(kind)}, expected one of "
                             f"{', '.join(k for k in deform.KINDS if k in DEFORMATOR_READERS)}")
    inf = r.get(dd, "influence", dict, dw)
    iw = f"{dw}.influence"
    indices = r.accessor(r.get(inf, "indices", int, iw), f"{iw}.indices", ("SCALAR",), (UINT,))
    weights = r.accessor(r.get(inf, "weights", int, iw), f"{iw}.weights", ("SCALAR",), (FLOAT,))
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
        r.fail(f"{dw}.drive", f"expected two different numbers, got {short(list(drive))}")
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
    r = Reader(path, doc, blob)
    asset = r.get(doc, "asset", dict, "")
    version = r.get(asset, "version", str, "asset")
    if not version.startswith("2."):
        r.fail("asset.version", f"glTF version {short(version)}, expected 2.x")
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
        r.fail(f"{ow}.unit", f"{short(unit)}: character files are in millimetres (\"mm\")")
    name = r.name(o, "name", ow)

    r.check_buffers()
    r.check_views()
    n_materials = r.check_materials()
    meshes = r.get(doc, "meshes", list, "")
    if len(meshes) != 1:
        r.fail("meshes", f"expected exactly one mesh, found {len(meshes)}")
    r.check_nodes(len(meshes))
    mesh = obj(r, meshes[0], "meshes[0]")
    prims = r.get(mesh, "primitives", list, "meshes[0]")
    part_defs = r.get(o, "parts", list, ow)

    vertices = None
    colors = None
    tri_blocks, parts = [], []
    named = {}
    for i, pd in enumerate(part_defs):
        pw = f"{ow}.parts[{i}]"
        obj(r, pd, pw)
        pname = r.name(pd, "name", pw)
        if pname in named:
            r.fail(f"{pw}.name", f"duplicate part name {pname!r}")
        named[pname] = (i, pd)
    prim_of_part = {}
    for k, prim in enumerate(prims):
        kw = f"meshes[0].primitives[{k}]"
        obj(r, prim, kw)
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
            vertices = r.accessor(pos_index, f"{kw}.attributes.POSITION", ("VEC3",), (FLOAT,))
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
                         (UINT, 5123, 5121))
        if idx.size % 3:
            r.fail(f"{kw}.indices", f"{idx.size} indices is not a whole number of triangles")
        if idx.size and int(idx.max()) >= len(vertices):
            r.fail(f"{kw}.indices", f"vertex index {int(idx.max())} out of range "
                                    f"(the mesh has {len(vertices)} vertices)")
        pname = r.get(r.get(prim, "extras", dict, kw), "part", str, f"{kw}.extras")
        if pname not in named:
            r.fail(f"{kw}.extras.part", f"part {short(pname)} is not listed in {ow}.parts")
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
            data = r.accessor(index, aw, ("VEC3",), (FLOAT,))
            if not np.all(np.isfinite(data)):
                r.fail(aw, "normals that are not finite")
        elif attr == "COLOR_0":
            colors = r.accessor(index, aw, ("VEC4",), (FLOAT,))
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
                r.fail(f"{where}.landmark", f"no landmark named {short(ln)}")
            return PointRef(vertex=landmarks[ln], landmark=ln)
        if "point" in value:
            return PointRef(point=r.vec3(value["point"], f"{where}.point"))
        r.fail(where, f"unknown kind of point {short(list(value))}")

    parameters = []
    seen: dict[str, int] = {}
    for i, pd in enumerate(r.get(o, "parameters", list, ow)):
        pw = f"{ow}.parameters[{i}]"
        obj(r, pd, pw)
        pname = r.unique_name(pd, pw, seen, i, "parameter")
        unit = r.get(pd, "unit", str, pw)
        if unit not in UNITS:
            r.fail(f"{pw}.unit", f"{short(unit)}, expected one of {', '.join(UNITS)}")
        group = r.get(pd, "group", str, pw, "other")
        if group not in GROUPS:
            r.fail(f"{pw}.group", f"{short(group)}, expected one of {', '.join(GROUPS)}")
        joint = r.get(pd, "joint", str, pw, None)
        if joint is not None and joint not in joint_names:
            r.fail(f"{pw}.joint", f"no joint named {short(joint)}")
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


def _read_joints(r: Reader, o: dict, ow: str) -> list[Joint]:
    """The joints: unique non-empty names, finite pivots, parents that exist and form trees."""
    joints: list[Joint] = []
    index: dict[str, int] = {}
    for i, jd in enumerate(r.get(o, "joints", list, ow, [])):
        jw = f"{ow}.joints[{i}]"
        obj(r, jd, jw)
        jname = r.unique_name(jd, jw, index, i, "joint")
        joints.append(Joint(name=jname, pivot=r.vec3(r.get(jd, "pivot", list, jw), f"{jw}.pivot"),
                            parent=r.get(jd, "parent", str, jw, None)))
    parent = {j.name: j.parent for j in joints}
    for i, j in enumerate(joints):
        if j.parent is not None and j.parent not in parent:
            r.fail(f"{ow}.joints[{i}].parent", f"no joint named {short(j.parent)}")
        seen, k = {j.name}, j.parent
        while k is not None:
            if k in seen:
                r.fail(f"{ow}.joints[{i}].parent", f"joint {j.name!r} is its own ancestor "
                                                   "(the joints must form a tree)")
            seen.add(k)
            k = parent[k]
    return joints


def _check_json_values(r: Reader, value, where: str, depth: int = 0) -> None:
    """Free JSON (``metadata``): numbers finite, so that saving it again is valid JSON."""
    if isinstance(value, float) and not math.isfinite(value):
        r.fail(where, f"expected a finite number, got {short(value)}")
    elif isinstance(value, dict):
        for k, v in value.items():
            _check_json_values(r, v, f"{where}.{k}", depth + 1)
    elif isinstance(value, list):
        for k, v in enumerate(value):
            _check_json_values(r, v, f"{where}[{k}]", depth + 1)


def _check_evaluation(r: Reader, character: Character, ow: str) -> None:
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
