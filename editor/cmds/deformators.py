"""Deformators, their fields and control points, and landmarks:
``olga::edit::deformator ...``, ``drive``, ``amount``, ``axis``, ``axes``, ``pivot ...``,
``prototype ...``, ``target ...``, ``landmark ...``.

A command that changes the current parameter's deformators or their control points goes here."""

from __future__ import annotations

from olga.errors import OlgaError
from olga.tclbridge import CommandTable, Rows

ROWS = Rows()
command = ROWS.command


def register(table: CommandTable) -> None:
    """Add this module's rows to ``table``, in order."""
    ROWS.register(table)


@command("olga::edit::deformator add", "rotation|scaling|translation|pull ?-name text?")
def deformator_add(ctx, choice: str, name: str = "") -> int:
    """Add a deformator to the current parameter and make it current; returns its number.

    Its influence is the selection (weight 1) and its pivot the selection's centre.  It starts
    in direct mode (a rotation turns about +X by the parameter's range in degrees, a
    translation moves nothing) until a target is set."""
    ctx.e.add_deformator(choice, name)
    return ctx.e.current_def


@command("olga::edit::deformator delete", "?index?")
def deformator_delete(ctx, index: int | None = None) -> None:
    """Delete the current deformator (or number `index`) of the current parameter."""
    ctx.e.delete_deformator(index)


@command("olga::edit::deformator move", "index to")
def deformator_move(ctx, index: int, to: int) -> None:
    """Move deformator `index` of the current parameter to position `to` (order of application)."""
    ctx.e.move_deformator(index, to)


@command("olga::edit::deformator rename", "name")
def deformator_rename(ctx, name: str) -> None:
    """Name the current deformator."""
    ctx.e.rename_deformator(name)


@command("olga::edit::deformator type", "rotation|scaling|translation|pull")
def deformator_type(ctx, choice: str) -> None:
    """Change the current deformator's transformation type (completing what it needs)."""
    ctx.e.set_kind(choice)


@command("olga::edit::deformator current", "?index?")
def deformator_current(ctx, index: int | None = None):
    """Make deformator `index` of the current parameter current, or return its number."""
    e = ctx.e
    if index is not None:
        e.set_current(e.param().name, index)
    return "" if e.current_def is None else e.current_def


@command("olga::edit::deformator info", "")
def deformator_info(ctx) -> dict:
    """The current deformator: name, type, mode, influence size, pivot, prototype, target, axis,
    axes, amount, drive."""
    return ctx.e.describe_deformator()


@command("olga::edit::deformator list", "")
def deformator_list(ctx) -> list:
    """The deformators of the current parameter: `{type mode influence name} ...`."""
    out = []
    for d in ctx.e.param().deformators:
        out.append([d.kind, "direct" if d.direct else "target", int(d.indices.size), d.name])
    return out


@command("olga::edit::drive", "v0 v1")
def edit_drive(ctx, v0: float, v1: float) -> None:
    """The parameter interval mapped to activation 0..1 of the current deformator."""
    ctx.e.set_drive(v0, v1)


@command("olga::edit::amount", "value ?more ...?")
def edit_amount(ctx, value: float, more: list[float] | None = None) -> None:
    """Direct mode: the amount at activation 1, one angle in degrees (rotation) or three
    numbers (translation in mm, scaling factors).  Removes the target."""
    ctx.e.set_amount([value, *(more or [])])


@command("olga::edit::axis", "x ?y? ?z?")
def edit_axis(ctx, x: str, y: float | None = None, z: float | None = None) -> None:
    """The rotation axis (direction, any length), the translation or pull direction; `none`
    frees it (rotation in the plane of pivot, prototype and target)."""
    from olga.tclbridge import tcl_float

    if x == "none" and y is None:
        ctx.e.set_axis(None)
        return
    if y is None or z is None:
        raise OlgaError('wrong # args: should be "olga::edit::axis x y z" or "olga::edit::axis none"')
    ctx.e.set_axis([tcl_float(x), y, z])


@command("olga::edit::axes", "x y z")
def edit_axes(ctx, x: bool, y: bool, z: bool) -> None:
    """Scaling: which axes scale (booleans)."""
    ctx.e.set_axes([x, y, z])


# ---------------------------------------------------------------------------- control points


def _add(name: str, spec: str, func, help: str) -> None:
    ROWS.command(name, spec, help)(func)


def _point_command(role: str) -> None:
    tcl = f"olga::edit::{role}"

    def vertex(ctx, index: int) -> None:
        ctx.e.set_point(role, vertex=index)

    def point(ctx, x: float, y: float, z: float) -> None:
        ctx.e.set_point(role, point=(x, y, z))

    def landmark(ctx, name: str) -> None:
        ctx.e.set_point(role, landmark=name)

    def pick(ctx, px: float, py: float, inside: bool = False, surface: bool = False):
        e = ctx.e
        if inside:
            p = e.pick_inside(px, py)
            if p is None:
                raise OlgaError(f"pixel {px:g} {py:g} is not on the mesh")
            e.set_point(role, point=p)
            return [float(c) for c in p]
        hit = e.pick(px, py)
        if hit is None:
            raise OlgaError(f"pixel {px:g} {py:g} is not on the mesh")
        if surface:
            e.set_point(role, point=hit[0])
            return [float(c) for c in hit[0]]
        e.set_point(role, vertex=hit[2])
        return hit[2]

    def clear(ctx) -> None:
        ctx.e.clear_point(role)

    def get(ctx):
        d = ctx.e.deformator()
        ref = getattr(d, role)
        pos = ctx.e.control_points().get(role)
        return "" if ref is None else {**ctx.e.describe_deformator()[role],
                                       "position": [round(c, 4) for c in pos]}

    what = {"pivot": "the point of no movement of rotations and scalings",
            "prototype": "the vertex that acts as role model: it is moved onto the target",
            "target": "where the prototype goes at full activation (target mode)"}[role]
    _add(f"{tcl} vertex", "index", vertex, f"Set the {role} ({what}) to a vertex.")
    _add(f"{tcl} point", "x y z", point, f"Set the {role} to a fixed point (mm).")
    _add(f"{tcl} landmark", "name", landmark,
              f"Set the {role} to a landmark's vertex (it follows the landmark).")
    _add(f"{tcl} pick", "px py ?-inside? ?-surface?", pick,
              f"Set the {role} to the vertex under pixel (px, py); `-surface`: the surface point "
              "there; `-inside`: the point half-way through the mesh along that ray.  Returns "
              "the vertex or point.")
    _add(f"{tcl} clear", "", clear,
              f"Remove the {role}" + (" (direct mode: the amount the target gave is kept)."
                                      if role == "target" else "."))
    _add(f"{tcl} get", "", get, f"The {role}: vertex, landmark or point, and its position "
              "on the shown pose.")


for _role in ("pivot", "prototype", "target"):
    _point_command(_role)


# ---------------------------------------------------------------------------- landmarks


@command("olga::edit::landmark set", "name vertex")
def landmark_set(ctx, name: str, vertex: int) -> None:
    """Name a vertex as a landmark (control points naming it follow)."""
    ctx.e.set_landmark(name, vertex)


@command("olga::edit::landmark pick", "name px py")
def landmark_pick(ctx, name: str, px: float, py: float) -> int:
    """Name the vertex under pixel (px, py); returns it."""
    hit = ctx.e.pick(px, py)
    if hit is None:
        raise OlgaError(f"pixel {px:g} {py:g} is not on the mesh")
    ctx.e.set_landmark(name, hit[2])
    return hit[2]


@command("olga::edit::landmark delete", "name")
def landmark_delete(ctx, name: str) -> None:
    """Remove a landmark (control points keep its vertex)."""
    ctx.e.delete_landmark(name)


@command("olga::edit::landmark list", "")
def landmark_list(ctx) -> dict:
    """Landmarks: `name vertex ...`."""
    return dict(ctx.e.character.landmarks)
