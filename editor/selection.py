"""The selection and picking of an editor session: which vertices are selected, which parts
are shown, and what lies under a pixel of the view.

The selection is a mask ``(n,) bool`` on the session (``EditorSession.selection``); changing
it is an undoable step that does not make the session dirty.  Every ``select_*`` takes a mode:
``replace`` the selection, ``add`` to it or ``remove`` from it.  Hidden parts are neither
picked nor selected by ``all``/``invert``/rectangles.

Pixels are Tk's, (0, 0) top left, in a view of ``EditorSession.view_size`` pixels; picking
works on the shown pose (the deformed vertices), in millimetres.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from editor import meshops
from editor.checks import EditorError

if TYPE_CHECKING:
    from editor.model import EditorSession

MODES = ("replace", "add", "remove")


class Selection:
    """Selecting vertices and picking points of the mesh for an editor session."""

    def __init__(self, editor: EditorSession):
        self.editor = editor

    # ------------------------------------------------------------------ what is shown

    def visible_triangles(self) -> np.ndarray:
        """The triangles ``(k, 3) uint32`` of the shown parts."""
        c = self.editor.character
        hidden = self.editor.hidden
        blocks = [c.triangles[p.first:p.first + p.count] for p in c.parts if p.name not in hidden]
        return np.concatenate(blocks) if blocks else np.zeros((0, 3), dtype=np.uint32)

    def visible_mask(self) -> np.ndarray:
        """``(n,) bool``: the vertices of the shown parts."""
        mask = np.zeros(self.editor.n, dtype=bool)
        mask[self.visible_triangles().reshape(-1)] = True
        return mask

    # ------------------------------------------------------------------ selecting

    def apply(self, label: str, mask: np.ndarray, mode: str = "replace") -> int:
        """Combine ``mask (n,) bool`` with the selection by ``mode`` as one step; returns how
        many vertices are selected."""
        if mode not in MODES:
            raise EditorError(f"bad selection mode {mode!r}, expected one of {', '.join(MODES)}")
        e = self.editor
        mask = np.asarray(mask, dtype=bool)
        if mode == "add":
            new = e.selection | mask
        elif mode == "remove":
            new = e.selection & ~mask
        else:
            new = mask.copy()
        with e.edits.edit(label, document=False):
            e.selection = new
        return int(new.sum())

    def vertices(self, indices, mode: str = "replace") -> int:
        e = self.editor
        mask = np.zeros(e.n, dtype=bool)
        mask[[e.check_vertex(i) for i in indices]] = True
        return self.apply("select vertices", mask, mode)

    def all(self) -> int:
        return self.apply("select all", self.visible_mask())

    def none(self) -> int:
        return self.apply("select none", np.zeros(self.editor.n, dtype=bool))

    def invert(self) -> int:
        return self.apply("invert selection", self.visible_mask() & ~self.editor.selection)

    def part(self, name: str, mode: str = "replace") -> int:
        e = self.editor
        mask = np.zeros(e.n, dtype=bool)
        mask[e.character.part_vertices(name)] = True
        return self.apply(f"select part {name}", mask, mode)

    def influence(self, mode: str = "replace") -> int:
        """The vertices the current deformator moves."""
        e = self.editor
        d = e.deformator()
        mask = np.zeros(e.n, dtype=bool)
        mask[d.indices[d.weights > 0]] = True
        return self.apply("select influence", mask, mode)

    def grow(self, steps: int = 1) -> int:
        e = self.editor
        return self.apply("grow selection", meshops.grow(e.selection, e.edges(), steps))

    def shrink(self, steps: int = 1) -> int:
        e = self.editor
        return self.apply("shrink selection", meshops.shrink(e.selection, e.edges(), steps))

    def pick(self, x: float, y: float, mode: str = "replace") -> int | None:
        """Select the vertex nearest to where the ray through pixel (x, y) meets the mesh."""
        hit = self.hit(x, y)
        if hit is None:
            return None
        self.vertices([hit[2]], mode)
        return hit[2]

    def rect(self, x0: float, y0: float, x1: float, y1: float, mode: str = "replace",
             through: bool = False) -> int:
        """Select the vertices whose projection lies in the rectangle; unless ``through``, only
        those facing the camera."""
        e = self.editor
        cam = e.require_camera()
        w, h = e.view_size
        v = e.vertices()
        px = cam.project(v, w, h)
        mask = meshops.in_rectangle(px, x0, y0, x1, y1) & self.visible_mask()
        if not through:
            nrm = e.character.normals(v)
            facing = np.einsum("ij,ij->i", nrm, cam.eye[None, :] - v) > 0
            mask &= facing
        return self.apply("select rectangle", mask, mode)

    # ------------------------------------------------------------------ picking

    def ray(self, x: float, y: float):
        """``(origin (3,), direction (3,))`` of the ray through pixel (x, y)."""
        e = self.editor
        w, h = e.view_size
        return e.require_camera().ray(x, y, w, h)

    def hit(self, x: float, y: float):
        """``(point (3,), triangle, vertex)`` under pixel (x, y) on the shown pose, or None;
        ``triangle`` indexes :meth:`visible_triangles`."""
        o, d = self.ray(x, y)
        return meshops.pick(o, d, self.editor.vertices(), self.visible_triangles())

    def inside(self, x: float, y: float):
        """The point half-way through the mesh along the ray through pixel (x, y), or None."""
        o, d = self.ray(x, y)
        return meshops.pick_inside(o, d, self.editor.vertices(), self.visible_triangles())
