"""Left/right mirroring (x -> -x) in an editor session: symmetric weights, the mirror image of
a deformator, a mirrored copy of a parameter (a left smile made into a right smile).

The mirror map pairs every vertex with the vertex at its mirror position (-1 where the mesh is
not symmetric); it is derived from the rest mesh and cached.  Left is +X (the character's
left).  Names are mirrored too: ``..._left`` <-> ``..._right``, ``..._l`` <-> ``..._r``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from editor import checks, meshops
from editor.checks import EditorError
from editor.history import copy_deformator, copy_parameter
from olga.character import Parameter
from olga.deform import Deformator, PointRef

if TYPE_CHECKING:
    from editor.model import EditorSession


class Mirror:
    """Mirror operations of an editor session."""

    def __init__(self, editor: EditorSession):
        self.editor = editor
        self._map: np.ndarray | None = None

    def forget(self) -> None:
        """The mesh changed: the map is rebuilt when next needed."""
        self._map = None

    def map(self) -> np.ndarray:
        """``(n,) int64``: each vertex's mirror vertex, -1 where there is none."""
        if self._map is None:
            self._map = meshops.mirror_map(self.editor.character.rest_vertices)
        return self._map

    def vertex(self, v: int) -> int:
        m = int(self.map()[v])
        if m < 0:
            raise EditorError(f"vertex {v} has no mirror vertex (x -> -x): is the mesh symmetric?")
        return m

    def weights(self, source: str = "left") -> int:
        """Make the current deformator's weights symmetric: vertices on the other side take the
        weight of their mirror vertex on the ``source`` side (left is +X)."""
        e = self.editor
        if source not in ("left", "right"):
            raise EditorError(f"mirror from left or right, got {source!r}")
        m = self.map()
        x = e.character.rest_vertices[:, 0]
        w = e.weights()
        dest = (x < 0) if source == "left" else (x > 0)
        dest &= m >= 0
        w[dest] = w[m[dest]]
        with e.edits.edit(f"mirror weights from {source}"):
            e.painting.put(w)
        return int(dest.sum())

    def mirrored(self, d: Deformator) -> Deformator:
        """The mirror image of ``d``: influence, control points, axis, amount and name."""
        m = self.map()
        src = d.indices[m[d.indices] >= 0]
        dest = m[src]
        w = np.zeros(self.editor.n, dtype=np.float32)
        w[dest] = d.weights[np.searchsorted(d.indices, src)]
        idx = np.nonzero(w > 0)[0]

        def ref(r):
            if r is None:
                return None
            if r.vertex is not None:
                return PointRef(vertex=self.vertex(r.vertex))
            return PointRef.at(meshops.mirror_point(r.point))

        kw = dict(indices=idx, weights=w[idx], pivot=ref(d.pivot), prototype=ref(d.prototype),
                  target=ref(d.target), name=mirror_name(d.name))
        if d.axis is not None:
            kw["axis"] = (meshops.mirror_axis(d.axis) if d.kind == "rotation"
                          else meshops.mirror_point(d.axis))
        if d.direct and d.kind == "translation":
            kw["amount"] = meshops.mirror_point(d.amount)
        return copy_deformator(d, **kw)

    def deformator(self) -> Deformator:
        """Add the mirror image (x -> -x) of the current deformator to its parameter."""
        e = self.editor
        p = e.param()
        new = self.mirrored(e.deformator())
        with e.edits.edit(f"mirror deformator of {p.name}"):
            e.params.replace(p, copy_parameter(p, deformators=[*p.deformators, new]))
            e.current_def = len(p.deformators)
        return new

    def parameter(self, new_name: str) -> Parameter:
        """A new parameter right after the current one, every deformator mirrored."""
        e = self.editor
        p = e.param()
        new_name = checks.check_name(new_name, "parameter")
        if e.character.has_param(new_name):
            raise EditorError(f"there is already a parameter {new_name}")
        q = copy_parameter(p, name=new_name, deformators=[self.mirrored(d) for d in p.deformators])
        params = list(e.character.parameters)
        params.insert(params.index(p) + 1, q)
        with e.edits.edit(f"mirror parameter {p.name} as {new_name}"):
            e.params.put(params)
            e.current_param = new_name
            e.current_def = 0 if q.deformators else None
        return q


def mirror_name(name: str) -> str:
    """``jaw_left`` -> ``jaw_right``, ``x_l`` -> ``x_r``; others get ``_mirror``."""
    for a, b in (("left", "right"), ("right", "left"), ("_l", "_r"), ("_r", "_l")):
        if name.endswith(a):
            return name[: -len(a)] + b
    return name + "_mirror" if name else ""
