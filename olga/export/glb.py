"""``-o out.glb``: the character and its animation as one glTF 2.0 binary that any viewer plays.

The document is the character's rest mesh as ``olga.charfile.mesh_gltf`` writes it (one node
scaled 0.001: mm to metres; a primitive per part) plus the take baked as morph targets:

- **one morph target per frame** ``k`` (at ``t = k / fps``): the pose minus the rest pose, as
  two sparse accessors (``POSITION`` and ``NORMAL`` deltas, mm and unit-vector differences)
  holding only the vertices that move (position or normal change above ``EPS``), sharing one
  index list; frames with the same parameter values share their accessors;
- **one animation** whose sampler (``LINEAR``, input ``k / fps``) drives the node's ``weights``
  with the one-hot vectors ``e_k``: between two keyframes the weights are ``(1 - s) e_k +
  s e_{k+1}``, which is linear interpolation between the two baked poses, exact at the
  keyframes;
- the sound in a WAV next to the file (``out.wav``), named in ``extras.olga.audio`` (glTF has
  no audio), and the targets' names (``frame 0`` ...) in ``mesh.extras.targetNames``.

The weights output has ``frames ** 2`` floats (a keyframe holds every target's weight), so the
file grows quadratically with the length of the take: about 4 bytes x (25 fps x seconds) ** 2,
e.g. 225 kB of the size at 30 s.  See docs/export.md for the figures.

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
    vertices ``moving (m,)``; returns its index."""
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


def morph_targets(take: Take, b: charfile.GltfBuffer, eps: float = EPS) -> tuple[list, dict]:
    """The morph targets of every frame of ``take`` (``[{"POSITION": i, "NORMAL": j}, ...]``),
    their data added to ``b``, and figures (moving vertices per frame, distinct poses)."""
    character = take.character
    rest = character.rest_vertices.astype(np.float32)
    rest_normals = character.normals(rest)
    n = rest.shape[0]
    index_dtype, index_type = (np.uint16, 5123) if n <= 65535 else (np.uint32, 5125)
    targets, moving_counts, seen = [], [], {}
    for k in range(take.frames):
        key = take.values[k].tobytes()
        if key in seen:  # the same pose as an earlier frame: the same accessors
            targets.append(dict(targets[seen[key]]))
            moving_counts.append(moving_counts[seen[key]])
            continue
        seen[key] = k
        vertices = take.vertices(k)
        d_pos = (vertices - rest).astype(np.float32)
        d_nrm = (character.normals(vertices) - rest_normals).astype(np.float32)
        moves = (np.abs(d_pos).max(axis=1) > eps) | (np.abs(d_nrm).max(axis=1) > eps)
        moving = np.flatnonzero(moves)
        if not moving.size:  # a sparse accessor needs one element: a zero delta
            moving = np.zeros(1, np.intp)
        index_view = b.view(moving.astype(index_dtype))
        targets.append({
            "POSITION": _sparse(b, index_view, index_type, n, moving, d_pos[moving], True),
            "NORMAL": _sparse(b, index_view, index_type, n, moving, d_nrm[moving], False),
        })
        moving_counts.append(int(moves.sum()))
    return targets, {"moving": moving_counts, "poses": len(seen)}


def animation_gltf(take: Take, audio_uri: str | None = None, eps: float = EPS):
    """``(doc, blob, figures)``: the glTF document and binary chunk of ``take``."""
    if take.frames < 1:
        raise OlgaError("nothing to export: the take has no frames")
    b = charfile.GltfBuffer()
    doc = charfile.mesh_gltf(take.character, b)
    targets, figures = morph_targets(take, b, eps)
    mesh = doc["meshes"][0]
    for primitive in mesh["primitives"]:
        primitive["targets"] = targets
    k = take.frames
    mesh["weights"] = [0.0] * k
    mesh["extras"] = {"targetNames": [f"frame {i}" for i in range(k)]}
    times = b.add(take.times.astype(np.float32), "SCALAR", minmax=True)
    weights = b.add(np.eye(k, dtype=np.float32).reshape(-1), "SCALAR")
    doc["animations"] = [{
        "name": "speech" if take.utterances else "animation",
        "samplers": [{"input": times, "output": weights, "interpolation": "LINEAR"}],
        "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}],
    }]
    doc["buffers"] = [{"byteLength": b.size}]
    olga = {"format": FORMAT, "version": VERSION, "character": take.character.name,
            "fps": take.fps, "frames": k, "duration": take.duration, "unit": "mm"}
    if take.text:
        olga["text"] = take.text
    if audio_uri is not None:
        olga["audio"] = {"uri": audio_uri, "mimeType": "audio/wav", "start": 0.0,
                         "sampleRate": int(take.sound.sample_rate)}
    doc["extras"] = {"olga": olga}
    return doc, b.blob(), figures


class GlbExporter(TakeExporter):
    suffix = ".glb"
    description = "glTF 2.0 binary: the mesh, one morph target per frame, a weights animation"

    def write(self, take: Take, path: Path) -> str:
        path = Path(path)
        wav = write_audio(take, path.with_suffix(".wav"))
        doc, blob, figures = animation_gltf(take, wav.name if wav is not None else None)
        atomic_write(path, charfile.glb_bytes(doc, blob))
        size = path.stat().st_size
        moving = figures["moving"]
        return (f"{path}: {take.frames} frames at {take.fps:g} fps = {take.duration:.2f} s, "
                f"{figures['poses']} poses, {max(moving)} of {take.character.n_vertices} "
                f"vertices move; {size / 1024:.0f} KiB ({size / take.duration / 1024:.0f} "
                f"KiB/s)" + (f"; sound in {wav}" if wav is not None else ""))


EXPORTER = GlbExporter()


# --------------------------------------------------------------------------- reading back


@dataclass
class Animation:
    """An animation file read back: ``rest (n, 3) float32`` mm and ``rest_normals``, the dense
    morph ``targets`` (``(frames, n, 3)`` position deltas) and ``normal_targets``, the
    animation's ``times (frames,)`` and ``weights (frames, frames)``, the document ``doc``."""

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
    """Read an animation file written by :class:`GlbExporter` (first primitive's targets)."""
    path = Path(path)
    doc, blob = charfile.parse_glb(path, path.read_bytes())
    primitive = doc["meshes"][0]["primitives"][0]
    attrs = primitive["attributes"]
    targets = primitive.get("targets", [])
    sampler = doc["animations"][0]["samplers"][0]
    times = _accessor(doc, blob, sampler["input"])[:, 0]
    weights = _accessor(doc, blob, sampler["output"]).reshape(times.size, -1)
    return Animation(
        doc, _accessor(doc, blob, attrs["POSITION"]), _accessor(doc, blob, attrs["NORMAL"]),
        np.stack([_accessor(doc, blob, t["POSITION"]) for t in targets]),
        np.stack([_accessor(doc, blob, t["NORMAL"]) for t in targets]), times, weights)
