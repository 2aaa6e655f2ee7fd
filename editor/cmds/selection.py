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


# ------------------------------------------------------------ by geometry (mm, rest positions)


def _geometry(ctx, label: str, mask, mode: str, part: str | None) -> int:
    import numpy as np

    e = ctx.e
    mask = np.asarray(mask, bool)
    if part is not None:
        if part not in {p.name for p in e.character.parts}:
            from editor.checks import EditorError

            raise EditorError(f"no part named {part!r}")
        inside = np.zeros(e.n, bool)
        inside[e.character.part_vertices(part)] = True
        mask = mask & inside
    return e.selecting.apply(label, mask, mode)


def _finite(*values) -> None:
    import math

    from editor.checks import EditorError

    for v in values:
        if not math.isfinite(v) or abs(v) > 1e7:
            raise EditorError(f"expected a finite coordinate in mm, got {v!r}")


@command("olga::edit::select box", f"x0 y0 z0 x1 y1 z1 {MODE} ?-part name?")
def select_box(ctx, x0: float, y0: float, z0: float, x1: float, y1: float, z1: float,
               mode: str = "replace", part: str | None = None) -> int:
    """Select the vertices whose rest position lies in the box between two corners (mm), of
    one part with `-part`; returns how many are selected."""
    import numpy as np

    _finite(x0, y0, z0, x1, y1, z1)
    v = ctx.e.character.rest_vertices
    lo, hi = np.minimum((x0, y0, z0), (x1, y1, z1)), np.maximum((x0, y0, z0), (x1, y1, z1))
    return _geometry(ctx, "select box", np.all((v >= lo) & (v <= hi), axis=1), mode, part)


@command("olga::edit::select sphere", f"x y z -radius mm {MODE} ?-part name?")
def select_sphere(ctx, x: float, y: float, z: float, radius: float, mode: str = "replace",
                  part: str | None = None) -> int:
    """Select the vertices within `radius` mm of a point (rest positions)."""
    import numpy as np

    from editor import checks

    _finite(x, y, z)
    r = checks.positive(radius, "radius")
    v = ctx.e.character.rest_vertices
    return _geometry(ctx, "select sphere", np.linalg.norm(v - (x, y, z), axis=1) <= r, mode,
                     part)


@command("olga::edit::select plane", f"x y z nx ny nz {MODE} ?-part name?")
def select_plane(ctx, x: float, y: float, z: float, nx: float, ny: float, nz: float,
                 mode: str = "replace", part: str | None = None) -> int:
    """Select the vertices on the side of the plane through (x, y, z) mm that its normal
    (nx, ny, nz) points to (rest positions), e.g. below a lip line:
    `select plane 0 -37 0 0 -1 0 -part skin`."""
    import numpy as np

    from editor.checks import EditorError

    _finite(x, y, z, nx, ny, nz)
    n = np.array([nx, ny, nz], float)
    if np.linalg.norm(n) < 1e-12:
        raise EditorError("the plane's normal must not be zero")
    v = ctx.e.character.rest_vertices.astype(np.float64)
    return _geometry(ctx, "select plane", (v - (x, y, z)) @ n >= 0.0, mode, part)


@command("olga::edit::vertex get", "index ?-pose?")
def vertex_get(ctx, index: int, pose: bool = False) -> list:
    """A vertex's position in mm: at rest, or with `-pose` in the pose shown."""
    e = ctx.e
    i = e.check_vertex(index)
    v = e.character.evaluate(e.values) if pose else e.character.rest_vertices
    return [round(float(c), 4) for c in v[i]]
