"""Writing a character as glTF: the rest mesh any viewer shows (one primitive per part) and the
parameterisation in ``extras.olga`` (docs/character-format.md).  The animation exporters
(olga/export/) build their files from the same pieces (:func:`gltf_document`, :func:`add_mesh`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from olga.character import Character
from olga.charfile.gltf import ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, GltfBuffer
from olga.deform import PointRef
from olga.errors import OlgaError

FORMAT = "olga-character"
VERSION = 1


def _point_json(ref: PointRef | None):
    if ref is None:
        return None
    if ref.landmark is not None:
        return {"landmark": ref.landmark}
    if ref.vertex is not None:
        return {"vertex": int(ref.vertex)}
    assert ref.point is not None  # a PointRef is one of landmark, vertex, point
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
        "POSITION": b.add(rest, "VEC3", target=ARRAY_BUFFER, minmax=True),
        "NORMAL": b.add(normals, "VEC3", target=ARRAY_BUFFER),
    }
    if colors is not None:
        attributes["COLOR_0"] = b.add(colors, "VEC4", target=ARRAY_BUFFER)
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
                "indices": b.add(tris.reshape(-1).astype(np.uint32), "SCALAR", target=ELEMENT_ARRAY_BUFFER,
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
            entry: dict[str, Any] = {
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
                    else [float(c) for c in np.asarray(d.amount).reshape(-1)]
                )
            defs.append(entry)
        item: dict[str, Any] = {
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

