"""Drawing only what changed: which rectangle of a kept picture the moved vertices can alter.

GL-free (numpy only).  The renderer (:meth:`olga.render.renderer.Renderer.draw` with
``keep_picture`` / ``changes_only``) keeps a :class:`KeptPicture` of what it drew, and before
the next draw asks :meth:`KeptPicture.changed_rect` which rectangle to clear and draw again,
scissored.  A pixel outside that rectangle is covered by no triangle with a moved corner (nor
by its outline's hull), before or after, so its fragments, and its colour, are the same.

Conventions: positions and normals ``(n, 3) float32`` per GPU vertex; triangles ``(m, 3)``
GPU vertex numbers; rectangles ``(x, y, w, h)`` in window pixels, y up (GL's window
coordinates); matrices ``(4, 4)`` for column vectors.
"""

from __future__ import annotations

import numpy as np

#: a rectangle with nothing in it: nothing changed
NOTHING = (0, 0, 0, 0)


class KeptPicture:
    """What a kept picture was drawn with (``drawn_with``: camera matrices, size, settings, as
    the renderer compares them), and copies of the positions and normals it showed."""

    def __init__(self, drawn_with: tuple, positions: np.ndarray, normals: np.ndarray):
        self.drawn_with = drawn_with
        self.positions = positions.copy()  # copies: the caller may change its arrays in place
        self.normals = normals.copy()

    def changed_rect(self, drawn_with: tuple, positions: np.ndarray, normals: np.ndarray,
                     triangles: np.ndarray, regions: dict[bytes, np.ndarray],
                     clip_from_world: np.ndarray, width: int, height: int, margin: float
                     ) -> tuple[int, int, int, int] | None:
        """The rectangle that the change from this picture to ``positions`` and ``normals``
        can alter: :data:`NOTHING` when nothing moved (or only outside the view), None when
        the whole view must be drawn (drawn with something else, or a moved vertex behind the
        eye).  It holds the corners of every triangle with a moved corner, before and after,
        widened by ``margin`` pixels (the outline's push and the rasteriser's rounding).
        ``regions``: a cache, moved vertices -> the vertices of their triangles (the same
        parameters move the same vertices frame after frame)."""
        if drawn_with != self.drawn_with:
            return None
        old_pos, old_dir = self.positions, self.normals
        differs = positions != old_pos
        differs |= normals != old_dir
        # the columns or-ed: a tenth of the time of ``.any(axis=1)`` on 100,000 rows
        moved = np.flatnonzero(differs[:, 0] | differs[:, 1] | differs[:, 2])
        if not len(moved):
            return NOTHING
        key = moved.tobytes()
        around = regions.get(key)
        if around is None:
            mask = np.zeros(len(positions), dtype=bool)
            mask[moved] = True
            touched = mask[triangles].any(axis=1)
            around = np.unique(triangles[touched]).astype(np.int64)
            if len(regions) >= 8:
                regions.pop(next(iter(regions)))
            regions[key] = around
        points = np.concatenate([np.take(positions, around, axis=0),
                                 np.take(old_pos, around, axis=0)]).astype(np.float64)
        m = np.asarray(clip_from_world, np.float64)
        clip = points @ m[[0, 1, 3], :3].T + m[[0, 1, 3], 3]
        w = clip[:, 2]
        if not (w > 1e-6 * max(float(np.abs(w).max()), 1e-30)).all():
            return None  # behind the eye: the projected box would not hold the triangles
        x = (clip[:, 0] / w * 0.5 + 0.5) * width
        y = (clip[:, 1] / w * 0.5 + 0.5) * height
        x0 = max(int(np.floor(x.min() - margin)), 0)
        y0 = max(int(np.floor(y.min() - margin)), 0)
        x1 = min(int(np.ceil(x.max() + margin)), width)
        y1 = min(int(np.ceil(y.max() + margin)), height)
        if x1 <= x0 or y1 <= y0:
            return NOTHING  # the changes are all outside the view
        return (x0, y0, x1 - x0, y1 - y0)
