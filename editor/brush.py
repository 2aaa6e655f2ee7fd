"""Weights of the current deformator: set from the selection, from a falloff around a point,
or painted with the brush.

Weights lie in [0, 1]; a vertex whose weight falls below ``MIN_WEIGHT`` leaves the influence.
A brush stroke (many dabs) is one undo step.  The brush measures distance over the surface
(so paint does not leak across a closed mouth) or in a straight line.

Units: millimetres (radius, centres), strength per dab in (0, 1].
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from editor import checks, meshops
from editor.checks import EditorError
from editor.history import copy_deformator

if TYPE_CHECKING:
    from editor.model import EditorSession

BRUSH_MODES = ("add", "subtract", "smooth")
#: how the brush measures distance from its centre
DISTANCES = ("surface", "straight")
MIN_WEIGHT = 1e-4


@dataclasses.dataclass
class Brush:
    """Brush settings: ``radius`` mm, ``strength`` in (0, 1], a falloff profile, the mode,
    whether it paints only selected vertices, and how distance is measured: ``surface``
    (along the mesh, so paint does not leak across a closed mouth) or ``straight``."""

    radius: float = 15.0
    strength: float = 0.5
    falloff: str = "smooth"
    mode: str = "add"
    selection_only: bool = False
    distance: str = "surface"


class Weights:
    """The current deformator's weights and the brush that paints them."""

    def __init__(self, editor: EditorSession, brush: Brush):
        self.editor = editor
        self.brush = brush

    # ------------------------------------------------------------------ reading and writing

    def get(self) -> np.ndarray:
        """The current deformator's weights, dense ``(n,) float32``."""
        e = self.editor
        d = e.deformator()
        w = np.zeros(e.n, dtype=np.float32)
        w[d.indices] = d.weights
        return w

    def put(self, dense: np.ndarray) -> None:
        """Make ``dense (n,)`` (clipped to [0, 1]) the current deformator's weights (inside
        an edit)."""
        e = self.editor
        w = np.clip(np.nan_to_num(np.asarray(dense, dtype=np.float32)), 0.0, 1.0)
        idx = np.nonzero(w >= MIN_WEIGHT)[0]
        e.defs.put(copy_deformator(e.deformator(), indices=idx, weights=w[idx]))

    def set_selected(self, value: float) -> int:
        """Set the weight of every selected vertex to ``value`` in [0, 1] (0 removes them)."""
        e = self.editor
        value = float(value)
        if not 0.0 <= value <= 1.0:
            raise EditorError(f"a weight lies in [0, 1], got {value:g}")
        if not e.selection.any():
            raise EditorError("no vertices selected")
        w = self.get()
        w[e.selection] = value
        with e.edits.edit(f"set weights {value:g}"):
            self.put(w)
        return int(e.selection.sum())

    def set_some(self, pairs: dict[int, float]) -> None:
        """Set weights of some vertices (``{vertex: weight}``) as one edit."""
        e = self.editor
        w = self.get()
        for v, x in pairs.items():
            w[e.check_vertex(v)] = float(x)
        with e.edits.edit("set weights"):
            self.put(w)

    def falloff(self, centre, radius: float, falloff: str = "smooth") -> int:
        """Weights of the selected vertices (all vertices if none is selected) from their rest
        distance to ``centre``: falloff(d / radius).  Vertices outside the radius get 0."""
        e = self.editor
        radius = checks.positive(radius, "radius")
        c = np.asarray(centre, dtype=np.float64).reshape(3)
        dist = np.linalg.norm(e.character.rest_vertices - c, axis=1)
        f = checks.falloff(dist / radius, falloff)
        mask = e.selection if e.selection.any() else np.ones(e.n, dtype=bool)
        w = self.get()
        w[mask] = f[mask]
        with e.edits.edit(f"weights falloff r={radius:g}"):
            self.put(w)
        return int((f[mask] > 0).sum())

    # ------------------------------------------------------------------ the brush

    def configure(self, radius=None, strength=None, falloff=None, mode=None, distance=None,
                  selection_only=None) -> Brush:
        b = self.brush
        if radius is not None:
            b.radius = checks.positive(radius, "brush radius")
        if strength is not None:
            s = float(strength)
            if not 0.0 < s <= 1.0:
                raise EditorError(f"brush strength lies in (0, 1], got {s:g}")
            b.strength = s
        if falloff is not None:
            checks.falloff(np.zeros(1), falloff)
            b.falloff = falloff
        if mode is not None:
            if mode not in BRUSH_MODES:
                raise EditorError(f"bad brush mode {mode!r}, expected one of {', '.join(BRUSH_MODES)}")
            b.mode = mode
        if selection_only is not None:
            b.selection_only = bool(selection_only)
        if distance is not None:
            if distance not in DISTANCES:
                raise EditorError(f"bad brush distance {distance!r}, expected surface or straight")
            b.distance = distance
        self.editor.notify("brush")
        return b

    def begin_stroke(self) -> None:
        """Start a brush stroke: its dabs make one undo step (ended by ``end_stroke``)."""
        e = self.editor
        e.edits.end_stroke()
        e.deformator()
        e.edits.begin_stroke("brush stroke")

    def distance(self, centre, seeds=None) -> np.ndarray:
        """Distance ``(n,) float64`` of every vertex of the shown pose from a brush centre
        ``(3,)`` mm, as the brush measures it (``inf`` where it cannot reach): over the surface
        from ``seeds`` (the corners of the triangle under the centre; default its nearest
        shown vertex), or in a straight line."""
        e = self.editor
        b = self.brush
        c = np.asarray(centre, dtype=np.float64).reshape(3)
        v = e.vertices()
        visible = e.visible_mask()
        if b.distance == "straight":
            dist = np.linalg.norm(v - c, axis=1)
            dist[~visible] = np.inf
            return dist
        if seeds is None:
            shown = np.nonzero(visible)[0]
            if shown.size == 0:
                return np.full(e.n, np.inf)
            seeds = shown[[int(np.argmin(np.linalg.norm(v[shown] - c, axis=1)))]]
        return meshops.surface_distance(v, e.edges(), c, seeds, b.radius, visible)

    def dab(self, centre, seeds=None) -> int:
        """One dab of the brush at ``centre (3,)`` mm (on the shown pose; the weights are
        painted on the vertices the brush covers there; ``seeds``: see :meth:`distance`).
        Returns how many vertices it touched."""
        e = self.editor
        b = self.brush
        dist = self.distance(centre, seeds)
        f = meshops.falloff(np.minimum(dist / b.radius, 1.0), b.falloff) * np.float32(b.strength)
        if b.selection_only:
            f[~e.selection] = 0.0
        touched = f > 0
        if not touched.any():
            return 0
        w = self.get()
        if b.mode == "add":
            w = w + f
        elif b.mode == "subtract":
            w = w - f
        else:
            w = w + f * (meshops.smooth(w, e.edges()) - w)
        single = e.edits.stroke is None
        if single:
            self.begin_stroke()
        self.put(w)
        e.edits.changed()
        if single:
            e.edits.end_stroke()
        else:
            e.notify("weights")
        e.files.changed()  # a long stroke is autosaved as it goes
        return int(touched.sum())

    def dab_pixel(self, x: float, y: float) -> int:
        """A dab where the ray through pixel (x, y) meets the mesh (0 if it misses)."""
        e = self.editor
        hit = e.pick(x, y)
        if hit is None:
            return 0
        return self.dab(hit[0], e.visible_triangles()[hit[1]])
