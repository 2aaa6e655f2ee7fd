"""The rigger's working data: the mesh's parts as blocks of one vertex array (editable before
the character is built), the report to the user, and small mesh maths of the stages
(``subdivide``, the lip line as curves).  Millimetres; +Y up, the face looks towards +Z."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from olga.character import Character
from olga.errors import OlgaError
from olga.rig.landmarks import Landmark
from olga.rig.surface import components


class RigError(OlgaError):
    """A mesh or landmarks the rigger cannot work with (the message says what and where)."""


@dataclass
class RigReport:
    """What the rigger did, for the user to confirm."""

    landmarks: dict[str, Landmark] = field(default_factory=dict)
    mouth: str = ""
    notes: list[str] = field(default_factory=list)
    seconds: float = 0.0

    def lines(self) -> list[str]:
        from olga.rig.landmarks import describe

        return (["landmarks (how each was placed):", *describe(self.landmarks),
                 f"mouth: {self.mouth}"] + [f"note: {n}" for n in self.notes]
                + [f"rigged in {self.seconds:.1f} s"])


@dataclass
class Part:
    name: str
    v: np.ndarray
    f: np.ndarray
    color: tuple = (0.8, 0.8, 0.8, 1.0)
    two_sided: bool = False
    roughness: float = 0.6
    role: str = "skin"   # skin, lip, eye, lid, mouth (templates), other
    vc: np.ndarray | None = None  # (k, 4) vertex colours, if the mesh had them


class Model:
    """Parts as blocks of one vertex array (the builder's layout), editable before building."""

    def __init__(self, character: Character):
        self.parts: list[Part] = []
        v = character.rest_vertices.astype(np.float64)
        for p in character.parts:
            tri = character.triangles[p.first:p.first + p.count].astype(np.int64)
            used = np.unique(tri)
            remap = np.full(len(v), -1, np.int64)
            remap[used] = np.arange(len(used))
            vc = (None if character.vertex_colors is None
                  else character.vertex_colors[used].astype(np.float32))
            pv, pf = v[used].copy(), remap[tri]
            # one vertex per position (a UV seam or a per-face export would split the surface)
            key = np.round(pv / max(float(np.ptp(pv)) * 1e-7, 1e-9)).astype(np.int64)
            _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
            inv = inv.reshape(-1)
            if len(first) < len(pv):
                pv, pf = pv[first], inv[pf]
                vc = None if vc is None else vc[first]
                pf = pf[(pf[:, 0] != pf[:, 1]) & (pf[:, 1] != pf[:, 2]) & (pf[:, 0] != pf[:, 2])]
            self.parts.append(Part(p.name, pv, pf, p.color, p.two_sided, p.roughness, vc=vc))

    def split_pieces(self, share: float = 0.25) -> list[str]:
        """Detached pieces of a part (eyeballs exported in one mesh with the skin) smaller than
        ``share`` of its vertices become parts of their own; returns their names."""
        out: list[str] = []
        for part in list(self.parts):
            labels = components(len(part.v), part.f)
            counts = np.bincount(labels)
            if len(counts) < 2:
                continue
            main = int(np.argmax(counts))
            for k in np.flatnonzero((counts < share * len(part.v)) & (counts >= 4)):
                keep = labels == k
                remap = np.full(len(part.v), -1, np.int64)
                remap[keep] = np.arange(int(keep.sum()))
                fk = keep[part.f].all(axis=1)
                piece = Part(f"{part.name}_piece{len(out) + 1}", part.v[keep], remap[part.f[fk]],
                              part.color, part.two_sided, part.roughness,
                              vc=None if part.vc is None else part.vc[keep])
                self.add(piece)
                out.append(piece.name)
            rest = labels == main
            rest |= ~np.isin(labels, np.flatnonzero((counts < share * len(part.v))
                                                    & (counts >= 4)))
            remap = np.full(len(part.v), -1, np.int64)
            remap[rest] = np.arange(int(rest.sum()))
            fr = rest[part.f].all(axis=1)
            part.f = remap[part.f[fr]]
            part.v = part.v[rest]
            part.vc = None if part.vc is None else part.vc[rest]
        return out

    def add(self, part: Part) -> Part:
        names = {p.name for p in self.parts}
        base, k = part.name, 2
        while part.name in names:
            part.name = f"{base}_{k}"
            k += 1
        self.parts.append(part)
        return part

    def offsets(self) -> dict[str, int]:
        out, n = {}, 0
        for p in self.parts:
            out[p.name] = n
            n += len(p.v)
        return out

    def arrays(self):
        off = self.offsets()
        v = np.concatenate([p.v for p in self.parts])
        f = np.concatenate([p.f + off[p.name] for p in self.parts])
        return v, f

    def block(self, name) -> np.ndarray:
        off = self.offsets()[name]
        p = next(p for p in self.parts if p.name == name)
        return np.arange(off, off + len(p.v))

    def part(self, name) -> Part:
        return next(p for p in self.parts if p.name == name)


def subdivide(v, f, extra=None):
    """One midpoint subdivision of every face (4 faces each); shared edges share midpoints."""
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    e.sort(axis=1)
    uniq, inv = np.unique(e, axis=0, return_inverse=True)
    mid = len(v) + inv.reshape(3, -1).T  # (m, 3): midpoints of edges 01, 12, 20
    nv = np.vstack([v, 0.5 * (v[uniq[:, 0]] + v[uniq[:, 1]])])
    if extra is not None:
        extra = np.vstack([extra, 0.5 * (extra[uniq[:, 0]] + extra[uniq[:, 1]])])
    a, b, c = f[:, 0], f[:, 1], f[:, 2]
    ab, bc, ca = mid[:, 0], mid[:, 1], mid[:, 2]
    nf = np.concatenate([np.stack([a, ab, ca], 1), np.stack([ab, b, bc], 1),
                         np.stack([ca, bc, c], 1), np.stack([ab, bc, ca], 1)])
    return nv, nf, extra


def lip_curve(points: np.ndarray):
    """y(x) and z(x) of the lip line through the right corner, the centre and the left corner
    (a parabola in each)."""
    xs, ys, zs = points[:, 0], points[:, 1], points[:, 2]
    cy = np.polyfit(xs, ys, 2)
    cz = np.polyfit(xs, zs, 2)
    lo, hi = float(xs.min()), float(xs.max())
    # beyond the corners the line goes on level (a parabola would climb up the cheeks)
    return ((lambda x: np.polyval(cy, np.clip(x, lo, hi))),
            (lambda x: np.polyval(cz, np.clip(x, lo, hi))))

