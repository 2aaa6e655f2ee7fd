"""Rigging from landmarks: ``olga::edit::rig ...`` (the Rig wizard of the window drives these).

The landmarks of :mod:`olga.rig.landmarks` are placed by clicks (``rig mark``), found on the
surface or from proportions (``rig auto``), and ``rig run`` builds the whole standard parameter
set (:mod:`olga.rig.rigger`), writes the character file and opens it for editing."""

from __future__ import annotations

from pathlib import Path

from olga.tclbridge import CommandTable, Rows

ROWS = Rows()
command = ROWS.command


def register(table: CommandTable) -> None:
    """Add this module's rows to ``table``, in order."""
    ROWS.register(table)


def marks_of(ctx) -> dict:
    """The landmarks placed so far for the character being edited (kept on the context, so they
    survive undo and are dropped when another file is opened)."""
    e = ctx.e
    store = getattr(ctx, "_rig_marks", None)
    if store is None or store[0] is not e:
        store = (e, {})
        ctx._rig_marks = store
    return store[1]


def _known(name: str) -> None:
    from editor.checks import EditorError
    from olga.rig.landmarks import NAMES, OPTIONAL

    if name not in NAMES and name not in OPTIONAL:
        raise EditorError(f"unknown landmark {name!r}; known: {', '.join([*NAMES, *OPTIONAL])}")


@command("olga::edit::rig names")
def rig_names(ctx) -> dict:
    """The landmarks the rigger asks for, in the wizard's order, with where each goes."""
    from olga.rig.landmarks import NAMES

    return dict(NAMES)


@command("olga::edit::rig mark", "name px py")
def rig_mark(ctx, name: str, px: float, py: float) -> list:
    """Place landmark `name` on the surface point under pixel (px, py) (a click); returns the
    point (mm)."""
    from editor.checks import EditorError
    from olga.rig.landmarks import Landmark

    _known(name)
    hit = ctx.e.pick(px, py)
    if hit is None:
        raise EditorError(f"no surface under pixel ({px:g}, {py:g}) for {name}")
    point = [float(c) for c in hit[0]]
    marks_of(ctx)[name] = Landmark(name, __import__("numpy").array(point), "click")
    return [round(c, 3) for c in point]


@command("olga::edit::rig point", "name x y z")
def rig_point(ctx, name: str, x: float, y: float, z: float) -> None:
    """Place landmark `name` at a point in mm (as a landmark file would)."""
    import math

    import numpy as np

    from editor.checks import EditorError
    from olga.rig.landmarks import Landmark

    _known(name)
    if not all(math.isfinite(c) and abs(c) < 1e7 for c in (x, y, z)):
        raise EditorError(f"{name}: expected a finite point in mm")
    marks_of(ctx)[name] = Landmark(name, np.array([x, y, z], float), "file")


@command("olga::edit::rig clear", "?name?")
def rig_clear(ctx, name: str | None = None) -> None:
    """Forget one placed landmark, or all."""
    marks = marks_of(ctx)
    if name is None:
        marks.clear()
    else:
        marks.pop(name, None)


@command("olga::edit::rig auto")
def rig_auto(ctx) -> dict:
    """Place every landmark not placed yet: the lip line and the mouth corners from the surface
    (a face looking along +Z), the rest from proportions; placed ones are kept.  Returns
    `name {x y z source}` of all."""
    from olga.rig.landmarks import complete

    e = ctx.e
    marks = marks_of(ctx)
    allm = complete(e.character.rest_vertices, e.character.triangles, marks)
    marks.update({k: m for k, m in allm.items() if k not in marks})
    return rig_list(ctx)


@command("olga::edit::rig list")
def rig_list(ctx) -> dict:
    """The landmarks placed: `name {x y z source}`."""
    return {k: [*(round(float(c), 3) for c in m.point), m.source]
            for k, m in marks_of(ctx).items()}


@command("olga::edit::rig run", "?-o path?")
def rig_run(ctx, o: str | None = None) -> str:
    """Rig the mesh being edited from the landmarks (missing ones found as by `rig auto`):
    the standard parameter set, a mouth inside, the checks; writes the character file (`-o`,
    default `<mesh>.rigged.glb` next to the mesh) and opens it.  Returns the checks' report."""
    from editor.cmds.files import edit_open
    from olga.rig import checks
    from olga.rig.rigger import rig

    e = ctx.e
    source = Path(e.source) if getattr(e, "source", None) else Path("face.glb")
    out = Path(o) if o else source.with_name(source.stem + ".rigged.glb")
    rigged, report = rig(e.character, dict(marks_of(ctx)), name=e.character.name)
    rigged.save(out)
    result = checks.run(rigged)
    edit_open(ctx, str(out), force=True)
    return "\n".join([f"wrote {out}", *report.lines(), checks.report(result)])
