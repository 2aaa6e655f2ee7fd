"""Blendshape avatars: Olga's deformation baked into ARKit's 52 morph targets (out), and glTF
morph targets turned into ``morph`` deformators of Olga's standard parameters (in).

Out (``olga export face.glb --blendshapes arkit -o avatar.glb``): the 52 targets are the linear
basis that best reproduces Olga's own deformation (least squares over sampled poses) under the
mapping ``olga/export/tables/arkit.json`` (parameters -> ARKit weights), so any ARKit-driven
player moves the avatar as Olga's rules would; left/right pairs that the mapping drives alike
are split at the face's middle.  The file is a glTF 2.0 binary with the targets as sparse
accessors, ``mesh.extras.targetNames`` and the lip landmarks in ``extras.olga_avatar``.

In (:func:`import_avatar`): every morph target becomes a ``morph`` deformator; targets named
as ARKit's or Oculus's (``olga/export/tables/avatars.json``) drive Olga's standard parameters, the
rest become parameters of their own.  Bilabial closure is a target-mode morph (the lower lip
centre to the upper), so the lips close at /p b m/ whatever the jaw does.

Millimetres inside Olga; glTF files in metres (the avatar's root node scales by 0.001).
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np

from olga.errors import CharacterFileError, OlgaError

TABLES = Path(__file__).resolve().parent / "export" / "tables" / "avatars.json"


@lru_cache(maxsize=1)
def avatar_table() -> dict:
    """The mapping of blendshape names to Olga's parameters (data, checked)."""
    data = json.loads(TABLES.read_text(encoding="utf-8"))
    for system in ("arkit", "oculus"):
        for param, terms in data[system]["parameters"].items():
            for t in terms:
                if not isinstance(t.get("target"), str):
                    raise OlgaError(f"{TABLES}: {system}.{param}: every term needs a 'target'")
                if t.get("mode", "direct") not in ("direct", "target", "remaining"):
                    raise OlgaError(f"{TABLES}: {system}.{param}: mode {t['mode']!r}")
    return data


# =========================================================================== out: baking


def _sample_poses(c, rng, count=160) -> list[dict]:
    """Poses the basis is fitted on: each parameter alone at four values, the jaw with the
    closures, and random speech combinations."""
    poses: list[dict[str, float]] = [{}]
    for p in c.parameters:
        if p.group == "body":
            continue
        for f in (0.25, 0.5, 0.75, 1.0):
            if p.max > p.neutral:
                poses.append({p.name: p.neutral + f * (p.max - p.neutral)})
            if p.min < p.neutral:
                poses.append({p.name: p.neutral + f * (p.min - p.neutral)})
    if c.has_param("jaw_rotation"):
        jmax = c.param("jaw_rotation").max
        for j in np.linspace(0.2, 1.0, 5) * jmax:
            for occ in ("bilabial_occlusion", "labiodental_occlusion"):
                if c.has_param(occ):
                    for o in (50.0, 100.0):
                        poses.append({"jaw_rotation": j, occ: o})
            for _ in range(4):  # closed lips over random lip shapes
                poses.append({"jaw_rotation": j, "bilabial_occlusion": 100.0,
                              **{n: float(rng.uniform(0, 100)) for n in
                                 ("mouth_width", "lip_rounding", "lip_protrusion", "smile")
                                 if c.has_param(n) and rng.random() < 0.5}})
    speech = [n for n in ("jaw_rotation", "mouth_width", "lip_rounding", "lip_protrusion",
                          "smile", "bilabial_occlusion", "labiodental_occlusion")
              if c.has_param(n)]
    for _ in range(count):
        poses.append({n: float(rng.uniform(c.param(n).neutral, c.param(n).max)) for n in speech
                      if rng.random() < 0.6})
    return poses


def weights_of(poses: list[dict], names: list[str] | None = None) -> np.ndarray:
    """``(len(poses), 52)`` ARKit weights of parameter poses by the mapping of docs/export.md."""
    from olga.export import arkit

    table = arkit.table()
    out = []
    for pose in poses:
        w = arkit.weights(lambda n, pose=pose: np.array([pose.get(n, 0.0)]), 1, table)[0]
        out.append(w)
    return np.array(out)


def bake_arkit(c, seed: int = 0) -> tuple[np.ndarray, dict]:
    """``(targets (52, n, 3) float32 mm, figures)``: the least-squares linear ARKit basis of
    character ``c``'s deformation; figures hold the fit's errors on the viseme poses."""
    from olga.export import arkit

    names = arkit.table()["names"]
    rng = np.random.default_rng(seed)
    poses = _sample_poses(c, rng)
    rest = c.evaluate({}).astype(np.float64)
    W = weights_of(poses)
    D = np.stack([c.evaluate(p).astype(np.float64) - rest for p in poses])  # (S, n, 3)
    active = np.flatnonzero(np.abs(W).sum(axis=0) > 0)
    T = np.zeros((len(names), c.n_vertices, 3))
    # closed lips matter most (a viewer must see /p b m/ closed): those poses weigh 10 times
    # as much; a closure is representable exactly (mouthClose = -jawOpen on the lips)
    rows = np.array([10.0 if p.get("bilabial_occlusion", 0.0) >= 99.0 else 1.0 for p in poses])
    sol, *_ = np.linalg.lstsq(W[:, active] * rows[:, None],
                              D.reshape(len(poses), -1) * rows[:, None], rcond=None)
    T[active] = sol.reshape(len(active), c.n_vertices, 3)
    # left/right pairs driven alike: each half of the face to its own side
    x = rest[:, 0]
    side = np.clip((x + 2.0) / 4.0, 0.0, 1.0)[:, None]
    for k, name in enumerate(names):
        if name.endswith("Left"):
            j = names.index(name[:-4] + "Right")
            if np.allclose(W[:, k], W[:, j]):
                both = T[k] + T[j]
                T[k], T[j] = both * side, both * (1.0 - side)
    figures = {"fitted_on": len(poses), "active_targets": int(active.size),
               "viseme_error_mm": viseme_errors(c, T.astype(np.float32), rest),
               "viseme_error_outside_mm": viseme_errors(c, T.astype(np.float32), rest, True)}
    return T.astype(np.float32), figures


def viseme_poses(c) -> dict[str, dict]:
    """The target articulation of each phoneme class of the rule tables (undefined -> neutral)."""
    from olga.speech import rules

    out = {}
    for cls, row in rules.target_table().items():
        pose = {n: float(v) for n, v in zip(rules.PARAMETERS, row, strict=True)
                if np.isfinite(v) and c.has_param(n)}
        out[cls] = pose
    return out


INSIDE = ("mouth", "upper_teeth", "lower_teeth", "tongue", "palate")


def viseme_errors(c, T, rest=None, outside: bool = False) -> dict[str, float]:
    """Largest vertex error (mm) of the basis ``T`` against ``c``'s own deformation, per viseme
    pose (``outside``: only the vertices not inside the mouth: skin, lips, eyes)."""
    rest = c.evaluate({}).astype(np.float64) if rest is None else rest
    mask = np.ones(c.n_vertices, bool)
    if outside:
        for p in c.parts:
            if p.name in INSIDE:
                mask[c.part_vertices(p.name)] = False
    out = {}
    for cls, pose in viseme_poses(c).items():
        w = weights_of([pose])[0]
        approx = rest + np.tensordot(w, T.astype(np.float64), axes=1)
        out[cls] = float(np.linalg.norm(approx - c.evaluate(pose), axis=1)[mask].max())
    return out


def avatar_document(c, T: np.ndarray, names: list[str]):
    """``(doc, buffer)``: the glTF document of ``c``'s rest mesh with the morph targets ``T``
    (sparse POSITION deltas; ``mesh.extras.targetNames``), its data in the buffer, which the
    caller may still add to (an animation) before :func:`finish`."""
    from olga import charfile
    from olga.export.glb import _sparse

    b = charfile.GltfBuffer()
    doc = charfile.mesh_gltf(c, b)
    n = c.n_vertices
    index_dtype, index_type = (np.uint16, 5123) if n <= 65535 else (np.uint32, 5125)
    targets = []
    for k in range(len(names)):
        moving = np.flatnonzero(np.abs(T[k]).max(axis=1) > 1e-4)
        if not moving.size:
            moving = np.zeros(1, np.int64)
        view = b.view(moving.astype(index_dtype))
        targets.append({"POSITION": _sparse(b, view, index_type, n, moving,
                                            T[k][moving].astype(np.float32), True)})
    mesh = doc["meshes"][0]
    for prim in mesh["primitives"]:
        prim["targets"] = [dict(t) for t in targets]
    mesh["weights"] = [0.0] * len(names)
    mesh["extras"] = {"targetNames": list(names)}
    lm = {k: int(v) for k, v in c.landmarks.items()
          if k in ("upper_lip_center", "lower_lip_center", "mouth_corner_left",
                   "mouth_corner_right")}
    doc["extras"] = {"olga_avatar": {"from": c.name, "blendshapes": "arkit", "landmarks": lm}}
    return doc, b


def finish(doc: dict, b) -> tuple[dict, bytes]:
    doc["buffers"] = [{"byteLength": b.size}]
    doc["accessors"], doc["bufferViews"] = b.accessors, b.views
    return doc, b.blob()


def avatar_gltf(c, T: np.ndarray, names: list[str]) -> tuple[dict, bytes]:
    """The glTF document and binary chunk of ``c``'s rest mesh with the morph targets ``T``."""
    return finish(*avatar_document(c, T, names))


def export_arkit(c, path) -> dict:
    """Write ``c`` as an ARKit avatar (see the module docstring); returns the figures."""
    from olga import charfile
    from olga.export import arkit
    from olga.fileio import atomic_write

    names = arkit.table()["names"]
    T, figures = bake_arkit(c)
    doc, blob = avatar_gltf(c, T, names)
    atomic_write(Path(path), charfile.glb_bytes(doc, blob))
    figures["bytes"] = Path(path).stat().st_size
    return figures


# =========================================================================== in: importing


def read_morph_gltf(path) -> dict | None:
    """The morph targets of a glTF binary as a mesh Olga can take: ``{"vertices" (n, 3) mm,
    "parts": [(name, faces, rgba)], "targets": {name: (n, 3) mm deltas}, "landmarks": {...}}``,
    or None when the file has no morph targets.  Nodes' transforms are applied; metres -> mm."""
    from olga import charfile

    path = Path(path)
    data = path.read_bytes()
    doc, blob = charfile.parse_glb(path, data)
    meshes = doc.get("meshes", [])
    if not any(p.get("targets") for m in meshes for p in m.get("primitives", [])):
        return None
    accessors = doc.get("accessors", [])
    views = doc.get("bufferViews", [])
    sizes = {5126: (np.float32, 4), 5125: (np.uint32, 4), 5123: (np.uint16, 2),
             5121: (np.uint8, 1)}
    comps = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}

    def raw(view_index, ctype, count, ncomp, offset=0):
        vw = views[view_index]
        dt, _ = sizes[ctype]
        start = vw.get("byteOffset", 0) + offset
        return np.frombuffer(blob, dtype=dt, count=count * ncomp, offset=start).reshape(count,
                                                                                       ncomp)

    def accessor(i):
        a = accessors[i]
        nc = comps[a["type"]]
        out = (raw(a["bufferView"], a["componentType"], a["count"], nc, a.get("byteOffset", 0))
               .astype(np.float64) if "bufferView" in a else np.zeros((a["count"], nc)))
        if "sparse" in a:
            s = a["sparse"]
            idx = raw(s["indices"]["bufferView"], s["indices"]["componentType"], s["count"], 1,
                      s["indices"].get("byteOffset", 0)).reshape(-1).astype(np.int64)
            val = raw(s["values"]["bufferView"], a["componentType"], s["count"], nc,
                      s["values"].get("byteOffset", 0)).astype(np.float64)
            out = out.copy()
            out[idx] = val
        return out

    def matrix(node):
        if "matrix" in node:
            return np.array(node["matrix"], float).reshape(4, 4).T
        m = np.eye(4)
        t = node.get("translation", [0, 0, 0])
        r = node.get("rotation", [0, 0, 0, 1])
        s = node.get("scale", [1, 1, 1])
        x, y, z, w = r
        rot = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        m[:3, :3] = rot * np.asarray(s, float)
        m[:3, 3] = t
        return m

    nodes = doc.get("nodes", [])
    scene = doc.get("scenes", [{}])[doc.get("scene", 0)] if doc.get("scenes") else {
        "nodes": list(range(len(nodes)))}
    verts: list[np.ndarray] = []  # (k, 3) mm per POSITION accessor
    parts: list[tuple[str, np.ndarray, tuple, bool]] = []  # name, faces, rgba, double-sided
    targets: dict[str, list[tuple[int, np.ndarray]]] = {}  # name -> (first vertex, deltas)
    base = 0
    materials = doc.get("materials", [])
    found_landmarks = {}

    def visit(ni, parent):
        nonlocal base
        node = nodes[ni]
        m = parent @ matrix(node)
        if "mesh" in node:
            mesh = meshes[node["mesh"]]
            names = mesh.get("extras", {}).get("targetNames", [])
            shared = {}
            for k, prim in enumerate(mesh.get("primitives", [])):
                if prim.get("mode", 4) != 4:
                    continue
                pos_i = prim["attributes"]["POSITION"]
                if pos_i not in shared:
                    p = accessor(pos_i)
                    shared[pos_i] = base
                    verts.append((p @ m[:3, :3].T + m[:3, 3]) * 1000.0)
                    for t, tgt in enumerate(prim.get("targets", [])):
                        if "POSITION" not in tgt:
                            continue
                        name = names[t] if t < len(names) else f"target_{t}"
                        d = accessor(tgt["POSITION"]) @ m[:3, :3].T * 1000.0
                        full = targets.setdefault(name, [])
                        full.append((base, d))
                    base += len(p)
                off = shared[pos_i]
                idx = (accessor(prim["indices"]).reshape(-1).astype(np.int64)
                       if "indices" in prim else np.arange(len(verts[-1])))
                mat = materials[prim["material"]] if "material" in prim else {}
                rgba = mat.get("pbrMetallicRoughness", {}).get("baseColorFactor", [0.8, 0.8,
                                                                                   0.8, 1.0])
                pname = prim.get("extras", {}).get("part") or f"{mesh.get('name', 'mesh')}_{k}"
                parts.append((pname, idx.reshape(-1, 3) + off, tuple(rgba), mat.get(
                    "doubleSided", False)))
        for ch in node.get("children", []):
            visit(ch, m)

    for ni in scene.get("nodes", []):
        visit(ni, np.eye(4))
    v = np.concatenate(verts)
    full = {}
    for name, blocks in targets.items():
        d = np.zeros_like(v)
        for start, delta in blocks:
            d[start:start + len(delta)] = delta
        full[name] = d
    extra = doc.get("extras", {}).get("olga_avatar", {})
    for k, vi in extra.get("landmarks", {}).items():
        if isinstance(vi, int) and 0 <= vi < len(v):
            found_landmarks[k] = vi
    return {"vertices": v, "parts": parts, "targets": full, "landmarks": found_landmarks}


def _guess_lips(v, targets, close: str, jaw: str) -> dict[str, int]:
    """Lip centres of an avatar that does not name them: the lower lip centre moves most in the
    closing shape; the upper is the vertex (moved little by the jaw) nearest to where the closing
    shape takes the lower lip over the open jaw."""
    if close not in targets or jaw not in targets:
        return {}
    dc, dj = targets[close], targets[jaw]
    size = np.linalg.norm(dc, axis=1)
    # the lower lip's edge: the top of the region the closing shape moves most, in the middle
    cand = np.flatnonzero(size > 0.5 * size.max())
    mid = np.median(v[cand, 0])
    low = int(cand[np.argmax(v[cand, 1] - 2.0 * np.abs(v[cand, 0] - mid))])
    where = v[low] + dj[low] + dc[low]
    still = np.linalg.norm(dj, axis=1) < 0.2 * np.linalg.norm(dj[low])
    cand = np.flatnonzero(still)
    up = int(cand[np.argmin(np.linalg.norm(v[cand] - where, axis=1))])
    return {"lower_lip_center": low, "upper_lip_center": up}


def import_avatar(path, name: str | None = None):
    """``(Character, notes)`` of a glTF with morph targets, or None when it has none."""
    from olga.character import Character, Parameter, Part
    from olga.deform import Deformator, PointRef

    data = read_morph_gltf(path)
    if data is None:
        return None
    v, targets = data["vertices"], data["targets"]
    if not np.all(np.isfinite(v)) or any(not np.all(np.isfinite(d)) for d in targets.values()):
        raise CharacterFileError(path, "accessors", "positions or morph targets not finite")
    notes = []
    parts, tris, first, seen = [], [], 0, set()
    for pname, faces, rgba, two in data["parts"]:
        base, k = pname, 2
        while pname in seen:
            pname, k = f"{base}_{k}", k + 1
        seen.add(pname)
        r, g, b, a = (float(c) for c in rgba)
        parts.append(Part(pname, first, len(faces), (r, g, b, a), bool(two)))
        tris.append(faces)
        first += len(faces)
    lm = dict(data["landmarks"])
    table = avatar_table()
    system: str | None = max(("arkit", "oculus"),
                             key=lambda s: len(set(targets) & set(table[s]["names"])))
    if not set(targets) & set(table[system]["names"]):
        system = None
    if system and not {"upper_lip_center", "lower_lip_center"} <= set(lm):
        lm.update(_guess_lips(v, targets, table[system]["closing"], table[system]["opening"]))
    params, used = [], set()

    def morph(tname, d, **kw):
        idx = np.flatnonzero(np.abs(d).max(axis=1) > 1e-6)
        if not idx.size:
            return None
        return Deformator("morph", idx, np.ones(idx.size, np.float32), offsets=d[idx],
                          name=tname, **kw)

    if system:
        notes.append(f"{len(set(targets) & set(table[system]['names']))} of the "
                     f"{len(targets)} morph targets are {system} blendshapes: they drive "
                     "Olga's standard parameters")
        for param, terms in table[system]["parameters"].items():
            spec = table["units"][param]
            live = [t for t in terms if t["target"] in targets]
            if not live:
                continue
            defs = []
            for t in live:
                d = targets[t["target"]] * t.get("gain", 1.0)
                drive = (float(t.get("from", 0.0)), float(t["to"]))
                mode = t.get("mode", "direct")
                prototype: PointRef | None = None
                target: PointRef | None = None
                lower_lip: int | None = None  # target mode: the prototype vertex
                if mode == "target":
                    low, up = lm.get("lower_lip_center"), lm.get("upper_lip_center")
                    if low is None or up is None or np.abs(d[low]).max() < 1e-6:
                        notes.append(f"{param}: no lip landmarks, {t['target']} in direct mode")
                    else:
                        lower_lip = low
                        prototype = PointRef(vertex=low, landmark="lower_lip_center")
                        target = PointRef(vertex=up, landmark="upper_lip_center")
                elif mode == "remaining":  # closes what is still open: its own end as target
                    pv = int(np.argmax(np.linalg.norm(d, axis=1)))
                    prototype, target = PointRef(vertex=pv), PointRef.at(v[pv] + d[pv])
                dd = morph(t["target"], d, drive=drive, prototype=prototype, target=target)
                if dd is not None:
                    defs.append(dd)
                    used.add(t["target"])
                if dd is not None and lower_lip is not None:
                    # what a linear shape cannot reach over a turned jaw: the lower lip's
                    # region moved the rest of the way (weights: the closing shape's own size)
                    size = np.linalg.norm(d, axis=1)
                    w = np.clip(size / max(size[lower_lip], 1e-9), 0.0, 1.0)
                    idx = np.flatnonzero(w > 0.01)
                    defs.append(Deformator("translation", idx, w[idx].astype(np.float32),
                                           prototype=prototype, target=target,
                                           name=f"{t['target']}: the rest of the way"))
            params.append(Parameter(param, spec["unit"], float(spec["min"]), float(spec["max"]),
                                    0.0, spec["group"], f"{system} blendshapes: "
                                    + ", ".join(t["target"] for t in live), defs))
    for tname, d in targets.items():
        if tname in used:
            continue
        dd = morph(tname, d)
        if dd is None:
            continue
        pn = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in tname)
        params.append(Parameter(f"morph_{pn}", "%", 0.0, 100.0, 0.0, "other",
                                f"morph target {tname!r}", [dd]))
    c = Character(name or Path(path).stem, v.astype(np.float32),
                  np.concatenate(tris).astype(np.uint32), parts, params, lm,
                  metadata={"avatar": {"source": str(path), "blendshapes": system,
                                       "targets": len(targets)}})
    return c, notes
