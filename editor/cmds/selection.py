"""The selection: ``olga::edit::select ...``.

A command that selects vertices (by pixel, rectangle, number, part, influence, geometry ...)
goes here; the model side is ``editor.selection``."""

from __future__ import annotations

from olga.tclbridge import CommandTable, Rows

ROWS = Rows()
command = ROWS.command

MODE = "?-mode replace|add|remove?"


def register(table: CommandTable) -> None:
    """Add this module's rows to ``table``, in order."""
    ROWS.register(table)


@command("olga::edit::select pick", f"px py {MODE}")
def select_pick(ctx, px: float, py: float, mode: str = "replace"):
    """Select the vertex nearest to where the ray through pixel (px, py) meets the mesh;
    returns it ("" on a miss)."""
    v = ctx.e.select_pick(px, py, mode)
    return "" if v is None else v


@command("olga::edit::select rect", f"x0 y0 x1 y1 {MODE} ?-through?")
def select_rect(ctx, x0: float, y0: float, x1: float, y1: float, mode: str = "replace",
                through: bool = False) -> int:
    """Select the vertices inside a rectangle of the view (facing the camera unless
    `-through`); returns how many are selected."""
    return ctx.e.select_rect(x0, y0, x1, y1, mode, through)


@command("olga::edit::select vertices", f"indices {MODE}")
def select_vertices(ctx, indices: list[int], mode: str = "replace") -> int:
    """Select vertices by number."""
    return ctx.e.select_vertices(indices, mode)


@command("olga::edit::select part", f"name {MODE}")
def select_part(ctx, name: str, mode: str = "replace") -> int:
    """Select the vertices of a part."""
    return ctx.e.select_part(name, mode)


@command("olga::edit::select influence", MODE)
def select_influence(ctx, mode: str = "replace") -> int:
    """Select the vertices the current deformator moves."""
    return ctx.e.select_influence(mode)


@command("olga::edit::select grow", "?steps?")
def select_grow(ctx, steps: int = 1) -> int:
    """Grow the selection by rings of mesh neighbours."""
    return ctx.e.grow_selection(steps)


@command("olga::edit::select shrink", "?steps?")
def select_shrink(ctx, steps: int = 1) -> int:
    """Shrink the selection by rings of mesh neighbours."""
    return ctx.e.shrink_selection(steps)


@command("olga::edit::select all", "")
def select_all(ctx) -> int:
    """Select every vertex of the shown parts."""
    return ctx.e.select_all()


@command("olga::edit::select none", "")
def select_none(ctx) -> int:
    """Clear the selection."""
    return ctx.e.select_none()


@command("olga::edit::select invert", "")
def select_invert(ctx) -> int:
    """Select the shown vertices that are not selected, and only those."""
    return ctx.e.select_invert()


@command("olga::edit::select get", "")
def select_get(ctx) -> list:
    """The selected vertex numbers."""
    return [int(i) for i in ctx.e.selected()]
