"""The mesh's parts: ``olga::edit::part color``, ``part split``, ``faces delete``.

A command that changes which triangles a part has, or a part's material, goes here; the
character is replaced by a changed copy (``Character.replace``) inside one undoable edit."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from olga.tclbridge import CommandTable, Rows

ROWS = Rows()
command = ROWS.command


def register(table: CommandTable) -> None:
    """Add this module's rows to ``table``, in order."""
    ROWS.register(table)


def _selected_faces(e, part: str | None):
    """``(m,) bool``: the triangles whose three vertices are selected (of one part)."""
    from editor.checks import EditorError

    if not e.selection.any():
        raise EditorError("no vertices selected")
    c = e.character
    sel = e.selection[c.triangles].all(axis=1)
    if part is not None:
        p = c.part(part)
        mask = np.zeros(len(c.triangles), bool)
        mask[p.first:p.first + p.count] = True
        sel &= mask
    return sel


def _rebuild(c, moved: np.ndarray, new_part=None):
    """Triangles and parts without the ``moved`` triangles (and, with ``new_part``, those
    triangles as that part at the end)."""
    tris, parts, first = [], [], 0
    for p in c.parts:
        block = np.arange(p.first, p.first + p.count)
        keep = block[~moved[block]]
        tris.append(c.triangles[keep])
        parts.append(replace(p, first=first, count=len(keep)))
        first += len(keep)
    if new_part is not None:
        tris.append(c.triangles[moved])
        parts.append(replace(new_part, first=first, count=int(moved.sum())))
    return np.concatenate(tris), parts


@command("olga::edit::part color", "name r g b ?a?")
def part_color(ctx, name: str, r: float, g: float, b: float, a: float = 1.0) -> None:
    """Set a part's colour (linear RGBA, each in 0..1), e.g. a dark mouth cavity:
    `part color mouth 0.16 0.03 0.04`."""
    import math

    from editor.checks import EditorError

    e = ctx.e
    e.character.part(name)
    for v in (r, g, b, a):
        if not math.isfinite(v) or not 0.0 <= v <= 1.0:
            raise EditorError(f"a colour component lies in [0, 1], got {v!r}")
    parts = [replace(p, color=(r, g, b, a)) if p.name == name else p for p in e.character.parts]
    with e.edits.edit(f"part color {name}"):
        e.put_character(e.character.with_parts(parts))
    e.notify("view")


@command("olga::edit::part split", "name ?-source part? ?-color rgba?")
def part_split(ctx, name: str, source: str | None = None, color: list[float] | None = None) -> int:
    """Move the triangles whose vertices are all selected (of part `-source` only, if given)
    into a new part `name` (e.g. the lips out of the skin, to colour them: `-color {0.6 0.15
    0.15}`); returns how many."""
    from editor.checks import EditorError

    e = ctx.e
    c = e.character
    if name in {p.name for p in c.parts}:
        raise EditorError(f"a part named {name!r} exists already")
    moved = _selected_faces(e, source)
    if not moved.any():
        raise EditorError("no triangle has all three vertices selected")
    src = next(p for p in c.parts if moved[p.first:p.first + p.count].any())
    col = src.color if color is None else tuple(float(x) for x in color)
    if len(col) == 3:
        col = (*col, 1.0)
    if len(col) != 4 or not all(0.0 <= x <= 1.0 for x in col):
        raise EditorError("-color is r g b ?a?, each in [0, 1]")
    tris, parts = _rebuild(c, moved, replace(src, name=name, color=col))
    with e.edits.edit(f"part split {name}"):
        e.put_character(c.replace(triangles=tris, parts=parts))
    e.notify("view")
    return int(moved.sum())


@command("olga::edit::faces delete", "?-part name?")
def faces_delete(ctx, part: str | None = None) -> int:
    """Delete the triangles whose vertices are all selected (of one part with `-part`); the
    vertices stay (deformators keep their numbers).  Returns how many were deleted."""
    from editor.checks import EditorError

    e = ctx.e
    moved = _selected_faces(e, part)
    if not moved.any():
        raise EditorError("no triangle has all three vertices selected")
    tris, parts = _rebuild(e.character, moved)
    with e.edits.edit("faces delete"):
        e.put_character(e.character.replace(triangles=tris, parts=parts))
    e.notify("view")
    return int(moved.sum())
