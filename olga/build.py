"""Building characters from code: parts, parameters, deformators and landmarks.

The scripts in ``characters/`` and the importer use :class:`CharacterBuilder`; it assembles one
vertex array with each part's vertices in one block, so a part's vertex indices are a contiguous
range (which also makes influences on whole parts cheap to evaluate).

Units: millimetres, degrees; +Y up, the character looks towards +Z, +X is its left.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np

from olga.character import Character, Joint, Parameter, Part
from olga.deform import Deformator, PointRef
from olga.maths import vec3

RGBA = tuple[float, float, float, float]


@dataclass
class PartBlock:
    """Where a part landed: its vertex range and triangle count."""

    name: str
    start: int
    stop: int

    @property
    def indices(self) -> np.ndarray:
        return np.arange(self.start, self.stop)


class CharacterBuilder:
    def __init__(self, name: str):
        self.name = name
        self._vertices: list[np.ndarray] = []
        self._triangles: list[np.ndarray] = []
        self._colors: list[np.ndarray | None] = []
        self.parts: list[Part] = []
        self.blocks: dict[str, PartBlock] = {}
        self.parameters: list[Parameter] = []
        self.landmarks: dict[str, int] = {}
        self.joints: list[Joint] = []
        self.metadata: dict = {}
        self._n = 0
        self._m = 0

    # ------------------------------------------------------------------ geometry

    @property
    def n_vertices(self) -> int:
        return self._n

    def add_part(self, name, vertices, faces, color=(0.8, 0.8, 0.8, 1.0), two_sided=False,
                 roughness=0.6, vertex_colors=None) -> PartBlock:
        """Append a part; ``vertices (k, 3)`` mm, ``faces (f, 3)`` indices into ``vertices``."""
        if name in self.blocks:
            raise ValueError(f"part {name!r} added twice")
        v = np.asarray(vertices, dtype=np.float32).reshape(-1, 3)
        f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        block = PartBlock(name, self._n, self._n + len(v))
        self._vertices.append(v)
        self._triangles.append((f + self._n).astype(np.uint32))
        self._colors.append(None if vertex_colors is None
                            else np.asarray(vertex_colors, dtype=np.float32).reshape(-1, 4))
        self.parts.append(Part(name, self._m, len(f), cast(RGBA, tuple(float(c) for c in color)),
                               bool(two_sided), float(roughness)))
        self.blocks[name] = block
        self._n += len(v)
        self._m += len(f)
        return block

    def add_mesh(self, name, mesh, **kw) -> PartBlock:
        """Append a trimesh.Trimesh as a part."""
        return self.add_part(name, mesh.vertices, mesh.faces, **kw)

    def vertices(self) -> np.ndarray:
        """All vertices so far, ``(n, 3) float32`` (a fresh array)."""
        return np.concatenate(self._vertices) if self._vertices else np.zeros((0, 3), np.float32)

    def block(self, name: str) -> PartBlock:
        return self.blocks[name]

    # ------------------------------------------------------------------ rigging

    def landmark(self, name: str, vertex: int) -> int:
        self.landmarks[name] = int(vertex)
        return int(vertex)

    def nearest(self, point, part: str | None = None) -> int:
        """The vertex nearest to ``point`` (optionally within one part)."""
        v = self.vertices()
        lo, hi = (0, len(v)) if part is None else (self.blocks[part].start, self.blocks[part].stop)
        d = np.linalg.norm(v[lo:hi] - np.asarray(point, dtype=np.float32), axis=1)
        return lo + int(np.argmin(d))

    def parameter(self, name, unit="%", min=0.0, max=100.0, neutral=0.0, group="other",
                  description="", joint=None) -> Parameter:
        p = Parameter(name, unit, float(min), float(max), float(neutral), group, description,
                      [], joint)
        self.parameters.append(p)
        return p

    def joint(self, name, pivot, parent=None) -> Joint:
        j = Joint(name, vec3(pivot), parent)
        self.joints.append(j)
        return j

    @staticmethod
    def influence(indices, weights=None) -> tuple[np.ndarray, np.ndarray]:
        """Sorted unique indices with their weights; zero weights dropped."""
        idx = np.asarray(indices, dtype=np.int64).reshape(-1)
        w = np.ones(idx.size, np.float32) if weights is None else np.asarray(weights, np.float32)
        w = np.clip(w.reshape(-1), 0.0, 1.0)
        order = np.argsort(idx, kind="stable")
        idx, w = idx[order], w[order]
        keep = np.ones(idx.size, bool)
        keep[1:] = idx[1:] != idx[:-1]
        idx, w = idx[keep], w[keep]
        nz = w > 0
        return idx[nz], w[nz]

    def deformator(self, parameter: Parameter, kind, indices, weights=None, **kw) -> Deformator:
        offsets = kw.pop("offsets", None)
        if offsets is not None:  # a morph: its offsets follow the influence's order
            raw = np.asarray(indices, dtype=np.int64).reshape(-1)
            off = np.asarray(offsets, np.float32).reshape(-1, 3)
            if len(off) != raw.size:
                raise ValueError(f"{raw.size} indices but {len(off)} offsets")
            idx, w = self.influence(indices, weights)
            first = {int(i): k for k, i in reversed(list(enumerate(raw)))}
            kw["offsets"] = off[[first[int(i)] for i in idx]]
        else:
            idx, w = self.influence(indices, weights)
        for role in ("pivot", "prototype", "target"):
            ref = kw.get(role)
            if ref is None or isinstance(ref, PointRef):
                continue
            if isinstance(ref, (int, np.integer)):
                kw[role] = PointRef(vertex=int(ref))
            elif isinstance(ref, str):
                kw[role] = PointRef(vertex=self.landmarks[ref], landmark=ref)
            else:
                kw[role] = PointRef.at(ref)
        d = Deformator(kind, idx, w, **kw)
        parameter.deformators.append(d)
        return d

    # ------------------------------------------------------------------ result

    def build(self) -> Character:
        colors = None
        if any(c is not None for c in self._colors):
            colors = np.concatenate([
                c if c is not None else np.tile([self.parts[i].color], (len(self._vertices[i]), 1))
                for i, c in enumerate(self._colors)
            ]).astype(np.float32)
        return Character(
            self.name,
            self.vertices(),
            np.concatenate(self._triangles) if self._triangles else np.zeros((0, 3), np.uint32),
            self.parts,
            self.parameters,
            self.landmarks,
            self.joints,
            colors,
            self.metadata,
        )
