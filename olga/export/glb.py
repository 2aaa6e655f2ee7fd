"""``-o out.glb``: the character and its animation as one glTF 2.0 binary that any viewer plays.

The character's rest mesh is written by ``olga.charfile.add_mesh`` (the pieces of the character
file: materials per part, mm positions under a root node scaled 0.001), the take baked as
morph targets:

- each part that moves in the take (lips, lower teeth, tongue, skin ...) gets a node and a mesh
  of its own, holding only that part's vertices; the parts that never move share one more node;
- **one morph target per frame** ``k`` (at ``t = k / fps``) on each moving part: the pose
  minus the rest pose, as two sparse accessors (``POSITION`` and ``NORMAL`` deltas, mm and
  unit-vector differences) holding only the vertices that move (position or normal change
  above ``EPS``), sharing one index list; frames with the same parameter values share their
  accessors;
- **one animation**, one ``LINEAR`` sampler (input ``k / fps``) and a ``weights`` channel per
  moving node: the keyframe weights are the one-hot vectors ``e_k``, so between two keyframes
  the weights are ``(1 - s) e_k + s e_{k+1}``: linear interpolation between the two baked
  poses, exact at the keyframes;
- the sound in a WAV next to the file (``out.wav``), named in ``extras.olga.audio`` (glTF has
  no audio); the targets' names (``frame 0`` ...) in ``mesh.extras.targetNames``.

The weights output holds ``frames ** 2`` floats (a keyframe holds every target's weight):
4 bytes x (fps x seconds) ** 2, 2.25 MB at 30 s and 25 fps, next to about 48 MB of morph data
for Olga; it would dominate only past about ten minutes.  docs/export.md has the figures.

:func:`read` reads such a file back (the round-trip check).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from olga import charfile
from olga.errors import OlgaError
from olga.export.base import TakeExporter
from olga.export.take import Take, write_audio
from olga.fileio import atomic_write

#: a vertex moves in a frame when a coordinate of its position (mm) or of its unit normal
#: changes by more than this; the others keep their rest values (error below 1e-4 mm)
EPS = 1e-4
FORMAT = "olga-animation"
VERSION = 1


def _sparse(b: charfile.GltfBuffer, index_view: int, index_type: int, n: int,
            moving: np.ndarray, deltas: np.ndarray, minmax: bool) -> int:
    """A VEC3 float accessor of ``n`` elements, zero but for ``deltas (m, 3) float32`` at the
    elements ``moving (m,)``; returns its index."""
    acc = {
        "componentType": 5126, "count": int(n), "type": "VEC3",
        "sparse": {"count": int(moving.size),
                   "indices": {"bufferView": index_view, "componentType": index_type},
                   "values": {"bufferView": b.view(deltas)}},
    }
    if minmax:  # over all n elements: the zeros of the vertices that do not move count too
        lo, hi = deltas.min(axis=0), deltas.max(axis=0)
        if moving.size < n:
            lo, hi = np.minimum(lo, 0.0), np.maximum(hi, 0.0)
        acc["min"] = [float(c) for c in lo.astype(np.float32)]
        acc["max"] = [float(c) for c in hi.astype(np.float32)]
    b.accessors.append(acc)
    return len(b.accessors) - 1


def frame_deltas(take: Take, eps: float = EPS) -> tuple[list[int], list[tuple]]:
    """The poses of ``take``: ``pose_of (frames,)`` (frame -> pose; frames with the same
    parameter values share one) and per pose ``(moving (m,) vertex ids, position deltas
    (m, 3) float32 mm, normal deltas (m, 3) float32)`` against the rest pose."""
    character = take.character
    rest = character.rest_vertices
    rest_normals = character.normals(rest)
    pose_of: list[int] = []
    poses: list[tuple] = []
    seen: dict = {}
    for k in range(take.frames):
        key = take.values[k].tobytes()
        if key not in seen:
            seen[key] = len(poses)
            vertices = take.vertices(k)
            d_pos = (vertices - rest).astype(np.float32)
            d_nrm = (character.normals(vertices) - rest_normals).astype(np.float32)
            moving = np.flatnonzero((np.abs(d_pos).max(axis=1) > eps)
                                    | (np.abs(d_nrm).max(axis=1) > eps))
            poses.append((moving, d_pos[moving], d_nrm[moving]))
        pose_of.append(seen[key])
    return pose_of, poses


def _part_vertices(character, parts) -> np.ndarray:
    if not parts:
        return np.zeros(0, np.intp)
    return np.unique(np.concatenate(
        [character.triangles[p.first:p.first + p.count].reshape(-1) for p in parts]))


def animation_gltf(take: Take, audio_uri: str | None = None, eps: float = EPS):
    """``(doc, blob, figures)``: the glTF document and binary chunk of ``take``.

    Under the root node (``scale = 0.001``): one node per part that moves in the take, each
    with a mesh of that part's vertices alone (``olga.charfile.add_mesh``) and its morph
    targets, and one node with the parts that never move (no targets).  One animation, one
    sampler, a ``weights`` channel per moving node.  So a viewer keeps morph data only for the
    vertices of the moving parts, once.  ``mesh.extras.vertices`` is an accessor of the
    character's vertex ids each mesh holds (for :func:`read`)."""
    if take.frames < 1:
        raise OlgaError("nothing to export: the take has no frames")
    character = take.character
    pose_of, poses = frame_deltas(take, eps)
    moved = np.zeros(character.n_vertices, bool)
    for moving, _, _ in poses:
        moved[moving] = True
    parts = [p for p in character.parts if p.count]
    animated = [p for p in parts if moved[_part_vertices(character, [p])].any()] or parts[:1]
    still = [p for p in parts if p not in animated]

    b = charfile.GltfBuffer()
    doc = charfile.gltf_document(character, b)
    k = take.frames
    times = b.add(take.times.astype(np.float32), "SCALAR", minmax=True)
    weights = b.add(np.eye(k, dtype=np.float32).reshape(-1), "SCALAR")
    nodes: list[dict] = []
    channels: list[dict] = []
    for part in animated:
        ids = _part_vertices(character, [part])
        mesh = charfile.add_mesh(doc, character, b, [part], ids, part.name)
        _morph(doc["meshes"][mesh], b, ids, character.n_vertices, pose_of, poses)
        doc["meshes"][mesh]["extras"]["vertices"] = b.add(ids.astype(np.uint32), "SCALAR")
        channels.append({"sampler": 0, "target": {"node": 1 + len(nodes), "path": "weights"}})
        nodes.append({"name": part.name, "mesh": mesh})
    if still:
        ids = _part_vertices(character, still)
        mesh = charfile.add_mesh(doc, character, b, still, ids, f"{character.name} (still)")
        doc["meshes"][mesh]["extras"] = {"vertices": b.add(ids.astype(np.uint32), "SCALAR")}
        nodes.append({"name": doc["meshes"][mesh]["name"], "mesh": mesh})
    doc["scenes"] = [{"name": character.name, "nodes": [0]}]
    doc["nodes"] = [{"name": character.name, "scale": [0.001, 0.001, 0.001],
                     "children": list(range(1, 1 + len(nodes)))}] + nodes
    doc["animations"] = [{
        "name": "speech" if take.utterances else "animation",
        "samplers": [{"input": times, "output": weights, "interpolation": "LINEAR"}],
        "channels": channels,
    }]
    doc["buffers"] = [{"byteLength": b.size}]
    olga = {"format": FORMAT, "version": VERSION, "character": character.name,
            "fps": take.fps, "frames": k, "duration": take.duration, "unit": "mm"}
    if take.text:
        olga["text"] = take.text
    rate = take.sound.sample_rate
    if audio_uri is not None and rate is not None:  # a WAV was written: the take has sound
        olga["audio"] = {"uri": audio_uri, "mimeType": "audio/wav", "start": 0.0,
                         "sampleRate": int(rate)}
    doc["extras"] = {"olga": olga}
    figures = {"moving": [int(poses[i][0].size) for i in pose_of], "poses": len(poses),
               "animated_vertices": int(sum(_part_vertices(character, [p]).size
                                            for p in animated)),
               "animated_parts": len(animated)}
    return doc, b.blob(), figures


def _morph(mesh: dict, b: charfile.GltfBuffer, ids: np.ndarray, n_vertices: int,
           pose_of: list[int], poses: list[tuple]) -> None:
    """Give ``mesh`` (one primitive over the vertices ``ids``) a morph target per frame: the
    poses restricted to its vertices, renumbered; a pose that does not move it shares one
    zero accessor."""
    n = ids.size
    local = np.full(n_vertices, -1, np.int64)
    local[ids] = np.arange(n)
    index_dtype, index_type = (np.uint16, 5123) if n <= 65535 else (np.uint32, 5125)
    written, zero = [], None
    for moving, d_pos, d_nrm in poses:
        mine = local[moving] >= 0
        if not mine.any():
            if zero is None:  # a sparse accessor needs one element: a zero delta
                view = b.view(np.zeros(1, index_dtype))
                nil = np.zeros((1, 3), np.float32)
                zero = {"POSITION": _sparse(b, view, index_type, n, np.zeros(1), nil, True),
                        "NORMAL": _sparse(b, view, index_type, n, np.zeros(1), nil, False)}
            written.append(zero)
            continue
        index = local[moving[mine]]
        view = b.view(index.astype(index_dtype))
        written.append({"POSITION": _sparse(b, view, index_type, n, index, d_pos[mine], True),
                        "NORMAL": _sparse(b, view, index_type, n, index, d_nrm[mine], False)})
    mesh["primitives"][0]["targets"] = [dict(written[i]) for i in pose_of]
    mesh["weights"] = [0.0] * len(pose_of)
    mesh["extras"] = {"targetNames": [f"frame {i}" for i in range(len(pose_of))]}


class AnimationGlbExporter(TakeExporter):
    """An animation as a GLB file, its sound (when the take has one) in a WAV file beside it
    (``x.glb`` / ``x.arkit.glb`` -> ``x.wav``) that the document names.  A subclass gives
    ``build(take, audio_uri) -> (doc, blob, figures)`` and ``describe(take, figures, size)``,
    the figures of the line :meth:`write` returns."""

    def wav_path(self, path: Path) -> Path:
        return path.with_name(path.name[: -len(self.suffix)] + ".wav")

    def build(self, take: Take, audio_uri: str | None) -> tuple[dict, bytes, dict]:
        raise NotImplementedError

    def describe(self, take: Take, figures: dict, size: int) -> str:
        raise NotImplementedError

    def write(self, take: Take, path: Path) -> str:
        path = Path(path)
        wav = self.wav_path(path) if take.audio() is not None else None
        doc, blob, figures = self.build(take, wav.name if wav is not None else None)
        atomic_write(path, charfile.glb_bytes(doc, blob))
        if wav is not None:
            write_audio(take, wav)
        size = path.stat().st_size
        return (f"{path}: {take.frames} frames at {take.fps:g} fps = {take.duration:.2f} s, "
                + self.describe(take, figures, size)
                + (f"; sound in {wav}" if wav is not None else ""))


class GlbExporter(AnimationGlbExporter):
    suffix = ".glb"
    description = "glTF 2.0 binary: the mesh, one morph target per frame, a weights animation"

    def companions(self, path: Path) -> list[Path]:
        return [Path(path).with_suffix(".wav")]

    def build(self, take: Take, audio_uri: str | None) -> tuple[dict, bytes, dict]:
        return animation_gltf(take, audio_uri)

    def describe(self, take: Take, figures: dict, size: int) -> str:
        return (f"{figures['poses']} poses; {figures['animated_parts']} parts, "
                f"{figures['animated_vertices']} of {take.character.n_vertices} vertices "
                f"animated, at most {max(figures['moving'])} moving in a frame; "
                f"{size / 1024:.0f} KiB ({size / take.duration / 1024:.0f} KiB/s)")


EXPORTER = GlbExporter()


# --------------------------------------------------------------------------- reading back


@dataclass
class Animation:
    """An animation file read back, in the character's vertex numbering: ``rest (n, 3)
    float32`` mm and ``rest_normals``, the dense morph ``targets`` (``(frames, n, 3)`` position
    deltas) and ``normal_targets``, the animation's ``times (frames,)`` and ``weights
    (frames, frames)``, the document ``doc``."""

    doc: dict
    rest: np.ndarray
    rest_normals: np.ndarray
    targets: np.ndarray
    normal_targets: np.ndarray
    times: np.ndarray
    weights: np.ndarray

    def pose(self, k: int) -> np.ndarray:
        """``(n, 3) float32``: the vertices of keyframe ``k`` (its weights applied)."""
        return (self.rest + np.tensordot(self.weights[k], self.targets, 1)).astype(np.float32)

    def normals(self, k: int) -> np.ndarray:
        return (self.rest_normals
                + np.tensordot(self.weights[k], self.normal_targets, 1)).astype(np.float32)


def _accessor(doc: dict, blob: bytes, index: int) -> np.ndarray:
    """Accessor ``index`` as an ``(count, components)`` array, sparse substitution applied."""
    acc = doc["accessors"][index]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc["type"]]
    dtypes = {5126: np.float32, 5125: np.uint32, 5123: np.uint16, 5121: np.uint8}

    def view(i, dtype, count, offset=0):
        v = doc["bufferViews"][i]
        return np.frombuffer(blob, dtype, count, v.get("byteOffset", 0) + offset)

    count = acc["count"]
    if "bufferView" in acc:
        out = view(acc["bufferView"], dtypes[acc["componentType"]], count * width,
                   acc.get("byteOffset", 0)).reshape(count, width).copy()
    else:
        out = np.zeros((count, width), dtypes[acc["componentType"]])
    sparse = acc.get("sparse")
    if sparse:
        m = sparse["count"]
        idx = view(sparse["indices"]["bufferView"], dtypes[sparse["indices"]["componentType"]], m,
                   sparse["indices"].get("byteOffset", 0))
        out[idx] = view(sparse["values"]["bufferView"], out.dtype, m * width,
                        sparse["values"].get("byteOffset", 0)).reshape(m, width)
    return out


def read(path) -> Animation:
    """Read an animation file written by :class:`GlbExporter`: every mesh's vertices put back
    at their ids (``mesh.extras.vertices``), the targets of the meshes the animation drives."""
    path = Path(path)
    doc, blob = charfile.parse_glb(path, path.read_bytes())
    animation = doc["animations"][0]
    sampler = animation["samplers"][animation["channels"][0]["sampler"]]
    times = _accessor(doc, blob, sampler["input"])[:, 0]
    weights = _accessor(doc, blob, sampler["output"]).reshape(times.size, -1)
    ids = {m: _accessor(doc, blob, mesh["extras"]["vertices"])[:, 0].astype(np.intp)
           for m, mesh in enumerate(doc["meshes"])}
    n = 1 + max(int(i.max()) for i in ids.values())
    rest, rest_normals = np.zeros((n, 3), np.float32), np.zeros((n, 3), np.float32)
    for m, mesh in enumerate(doc["meshes"]):
        attrs = mesh["primitives"][0]["attributes"]
        rest[ids[m]] = _accessor(doc, blob, attrs["POSITION"])
        rest_normals[ids[m]] = _accessor(doc, blob, attrs["NORMAL"])
    dense = np.zeros((2, times.size, n, 3), np.float32)
    for channel in animation["channels"]:
        m = doc["nodes"][channel["target"]["node"]]["mesh"]
        for k, target in enumerate(doc["meshes"][m]["primitives"][0]["targets"]):
            dense[0, k, ids[m]] = _accessor(doc, blob, target["POSITION"])
            dense[1, k, ids[m]] = _accessor(doc, blob, target["NORMAL"])
    return Animation(doc, rest, rest_normals, dense[0], dense[1], times, weights)
