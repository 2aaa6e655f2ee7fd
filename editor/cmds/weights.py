"""Weights, the brush and mirroring: ``olga::edit::weights ...``, ``brush``,
``stroke ...``, ``mirror ...``.

A command that sets, paints, copies or mirrors weights goes here; the model side is
``editor.brush`` and ``editor.mirror``."""

from __future__ import annotations

from olga.tclbridge import CommandTable, Rows

ROWS = Rows()
command = ROWS.command


def register(table: CommandTable) -> None:
    """Add this module's rows to ``table``, in order."""
    ROWS.register(table)


@command("olga::edit::weights set", "value")
def weights_set(ctx, value: float) -> int:
    """Set the current deformator's weight of every selected vertex (0 removes them)."""
    return ctx.e.set_weights(value)


@command("olga::edit::weights falloff", "x y z -radius mm ?-falloff smooth|linear|constant|sphere?")
def weights_falloff(ctx, x: float, y: float, z: float, radius: float,
                    falloff: str = "smooth") -> int:
    """Weights of the selected vertices (all if none) from their distance to a point:
    1 at the point, 0 at `radius` and beyond."""
    return ctx.e.weights_falloff((x, y, z), radius, falloff)


@command("olga::edit::weights get", "?vertex?")
def weights_get(ctx, vertex: int | None = None):
    """The weight of one vertex, or `vertex weight ...` of the whole influence."""
    w = ctx.e.weights()
    if vertex is not None:
        return float(w[ctx.e.check_vertex(vertex)])
    d = ctx.e.deformator()
    return {int(i): round(float(x), 6) for i, x in zip(d.indices, d.weights, strict=True)}


@command("olga::edit::brush",
         "?-radius mm? ?-strength s? ?-falloff smooth|linear|constant|sphere? "
         "?-mode add|subtract|smooth? ?-selection bool? ?-distance surface|straight?")
def edit_brush(ctx, radius: float | None = None, strength: float | None = None,
               falloff: str | None = None, mode: str | None = None,
               selection: bool | None = None, distance: str | None = None) -> dict:
    """Set or show the brush: radius (mm), strength (0..1 per dab), falloff, mode, whether it
    paints only selected vertices, and how it measures distance.

    `-distance surface` (the default) measures along the mesh from the point under the brush
    (Dijkstra over the edges), so painting the upper lip does not reach the lower lip across a
    closed mouth; `-distance straight` measures in a straight line (through gaps)."""
    b = ctx.e.configure_brush(radius, strength, falloff, mode, selection_only=selection,
                              distance=distance)
    return {"radius": b.radius, "strength": b.strength, "falloff": b.falloff, "mode": b.mode,
            "selection": b.selection_only, "distance": b.distance}


@command("olga::edit::stroke begin", "")
def stroke_begin(ctx) -> None:
    """Start a brush stroke: its dabs are one undo step."""
    ctx.e.begin_stroke()


@command("olga::edit::stroke dab", "x y z")
def stroke_dab(ctx, x: float, y: float, z: float) -> int:
    """One dab of the brush centred at a point (mm); returns how many vertices it touched."""
    return ctx.e.dab((x, y, z))


@command("olga::edit::stroke pixel", "px py")
def stroke_pixel(ctx, px: float, py: float) -> int:
    """One dab where the ray through pixel (px, py) meets the mesh (0 on a miss)."""
    return ctx.e.dab_pixel(px, py)


@command("olga::edit::stroke end", "")
def stroke_end(ctx) -> int:
    """End the stroke; returns 1 if it changed anything."""
    return int(ctx.e.end_stroke())


# ---------------------------------------------------------------------------- mirror


@command("olga::edit::mirror weights", "?-source left|right?")
def mirror_weights(ctx, source: str = "left") -> int:
    """Make the current deformator's weights left/right symmetric (x -> -x), copying from one
    side (left is +X, the character's left)."""
    return ctx.e.mirror_weights(source)


@command("olga::edit::mirror deformator", "")
def mirror_deformator(ctx) -> int:
    """Add the mirror image of the current deformator to its parameter; returns its number."""
    ctx.e.mirror_deformator()
    return ctx.e.current_def


@command("olga::edit::mirror parameter", "newname")
def mirror_parameter(ctx, newname: str) -> str:
    """A new parameter after the current one with every deformator mirrored (x -> -x)."""
    ctx.e.mirror_parameter(newname)
    return newname


@command("olga::edit::weights put", "pairs")
def weights_put(ctx, pairs: dict) -> int:
    """Set the current deformator's weights from a dict `{vertex weight ...}` (weights in
    [0, 1]; 0 removes a vertex; the others keep theirs), as one edit; e.g. weights computed
    by a script from `vertex get`.  Returns how many were set."""
    import math

    from editor.checks import EditorError

    out = {}
    for k, x in pairs.items():
        try:
            vi, w = int(k), float(x)
        except (TypeError, ValueError):
            raise EditorError(f"expected vertex weight pairs, got {k!r} {x!r}") from None
        if not math.isfinite(w) or not 0.0 <= w <= 1.0:
            raise EditorError(f"vertex {vi}: a weight lies in [0, 1], got {x!r}")
        out[vi] = w
    ctx.e.set_weight_list(out)
    return len(out)


@command("olga::edit::weights copy", "parameter ?index? ?-scale s?")
def weights_copy(ctx, parameter: str, index: int = 0, scale: float = 1.0) -> int:
    """Give the current deformator the weights of deformator `index` of `parameter` (times
    `scale`, clipped to [0, 1]), e.g. an "undo the jaw" rotation with the jaw's own weights:
    `weights copy jaw_rotation 0`.  Returns how many vertices it influences."""
    import math

    import numpy as np

    from editor.checks import EditorError

    e = ctx.e
    if not e.character.has_param(parameter):
        raise EditorError(f"no parameter named {parameter!r}")
    defs = e.character.param(parameter).deformators
    if not 0 <= index < len(defs):
        raise EditorError(f"parameter {parameter} has {len(defs)} deformator(s), no index {index}")
    if not math.isfinite(scale) or scale < 0:
        raise EditorError(f"-scale must be a finite number >= 0, got {scale!r}")
    src = defs[index]
    w = np.zeros(e.n, np.float32)
    w[src.indices] = src.weights * np.float32(scale)
    with e.edits.edit(f"weights copy {parameter} {index}"):
        e.painting.put(w)
    return int(np.count_nonzero(e.weights()))
