"""The editor's Tcl commands (``olga::edit::...``): rows of one command table, ``TABLE``.

The window adds nothing of its own: clicks, drags, menus, sliders and the console all run these
commands, so whatever the mouse does can be scripted.  Each function takes the
:class:`EditContext` first and its Tcl arguments as keywords (see ``olga.tclbridge``).

Units: millimetres, degrees, each parameter's own unit; pixels are the view's (Tk's: (0, 0) top
left), in a view of ``olga::edit::view size`` pixels.
"""

from __future__ import annotations

from pathlib import Path

from olga import toolkit
from olga.context import Context
from olga.errors import OlgaError
from olga.tclbridge import CommandTable, Interp

TABLE = CommandTable()
command = TABLE.command

MODE = "?-mode replace|add|remove?"


class EditContext(Context):
    """What a command acts on: the editor session, the interpreter, the window (None
    headless).  ``editor`` may be replaced (``olga::edit::open``).

    It is also the toolkit's :class:`olga.context.Context`: ``session`` is the editor's
    session on the character being edited, so ``olga::param``, ``olga::traj``, ``olga::say``,
    gestures ... act on the live edited character."""

    def __init__(self, editor, interp: Interp | None = None, window=None):
        super().__init__(None, interp, None)
        self.editor = editor
        self.window = window
        self.open_listeners: list = []

    @property
    def session(self):
        return self.editor.session if self.editor is not None else None

    @session.setter
    def session(self, value) -> None:  # Context.__init__ sets it; the editor owns it
        pass

    @property
    def e(self):
        if self.editor is None:
            raise OlgaError("no character open: olga::edit::open FILE")
        return self.editor


def full_table() -> CommandTable:
    """The toolkit's commands (``olga.toolkit.build_table``) plus the editor's after them; the
    toolkit's ``olga::character load`` opens the file for editing (``olga::edit::open``)."""
    table = toolkit.build_table()
    for row in TABLE:
        if row.func is not None and row.name not in table:
            table.add(row.name, row.spec, row.func, row.help, row.source)
    load = table.get("olga::character load")
    table.add(load.name, load.spec, character_load,
              "Open a character file for editing (as `olga::edit::open path`); returns the "
              "character's name.")
    return table


def character_load(ctx, path: str) -> str:
    edit_open(ctx, path)
    return ctx.e.character.name


def make_interp(editor, root=None, window=None, package: bool = True) -> Interp:
    """An interpreter with the toolkit's commands and the editor's acting on ``editor`` (and
    its session), the Tcl package ``olga`` loaded (gestures, expressions)."""
    ctx = EditContext(editor, None, window)
    interp = Interp(full_table(), ctx, root=root)
    ctx.interp = interp
    if editor is not None:
        editor.session.error_handler = lambda exc: interp.write("stderr", f"error: {exc}\n")
    if package:
        interp.load_package()
    return interp


# ---------------------------------------------------------------------------- files and undo


@command("olga::edit::open", "path ?-recover? ?-force?")
def edit_open(ctx, path: str, recover: bool = False, force: bool = False) -> str:
    """Open a character file or import a mesh (OBJ, PLY, STL, OFF, glTF ...) for editing.

    With unsaved edits it refuses unless `-force` (the window asks first); `-force` keeps them
    in the recovery file.  With `-recover`, a recovery file left by a crash is restored.
    Returns the file name."""
    from editor.model import EditorSession

    old = ctx.editor
    if old is not None and old.dirty and old.undo_stack and not force:
        raise OlgaError("there are unsaved edits: olga::edit::save first, or olga::edit::open "
                        "-force (they stay in the recovery file)")
    session = old.session if old is not None else None
    if old is not None:
        old.end_stroke()
        old.detach()
    try:
        new = EditorSession.open(Path(path), recover=recover, session=session)
    except Exception:
        if old is not None:  # the old character stays on stage
            old.attach()
        raise
    if old is not None and old.dirty and old.undo_stack:
        old.write_recovery()
    ctx.editor = new
    for listener in list(ctx.open_listeners):
        listener(ctx.editor)
    return str(path)


@command("olga::edit::save", "?path?")
def edit_save(ctx, path: str | None = None) -> str:
    """Save the character (atomically) to its file, or to `path` (Save As; `.glb`).

    An imported mesh has no character file yet: give `path`.  Saving removes the recovery
    file.  Returns the path written."""
    return str(ctx.e.save(path))


@command("olga::edit::info", "")
def edit_info(ctx) -> dict:
    """A dict: file, source, dirty, vertices, selected, parameter, deformator, undo, redo."""
    return ctx.e.info()


@command("olga::edit::undo", "")
def edit_undo(ctx) -> str:
    """Undo the last edit (unlimited); returns what it was."""
    return ctx.e.undo()


@command("olga::edit::redo", "")
def edit_redo(ctx) -> str:
    """Redo the last undone edit; returns what it was."""
    return ctx.e.redo()


@command("olga::edit::history", "")
def edit_history(ctx) -> dict:
    """The undo and redo stacks, oldest first: `undo {...} redo {...}`."""
    return ctx.e.history()


@command("olga::edit::autosave", "")
def edit_autosave(ctx) -> str:
    """Write the recovery file now (the editor does it a short time after edits)."""
    return str(ctx.e.write_recovery())


@command("olga::edit::quit", "?-force?")
def edit_quit(ctx, force: bool = False) -> str:
    """Close the editor.  With unsaved edits it asks (the window), or refuses without
    `-force` (scripts); `-force` drops them and removes the recovery file."""
    e = ctx.e
    if ctx.window is not None:
        ctx.window.quit(force=force)
        return ""
    if e.dirty and not force:
        raise OlgaError("there are unsaved edits: olga::edit::save, or olga::edit::quit -force")
    e.discard_recovery()
    ctx.interp.exit_code = 0
    return ""


@command("olga::edit::character", "?-name text? ?-description text?")
def edit_character(ctx, name: str | None = None, description: str | None = None) -> dict:
    """Set or show the character's name and description (saved in its file; an undoable
    edit); returns them."""
    if name is None and description is None:
        return ctx.e.describe_character()
    return ctx.e.set_character_info(name, description)


# ---------------------------------------------------------------------------- parameters


@command("olga::edit::param create",
         "name ?-unit deg|%|mm? ?-min value? ?-max value? ?-neutral value? "
         "?-group speech|face|body|other?")
def param_create(ctx, name: str, unit: str = "%", min: float | None = None,
                 max: float | None = None, neutral: float | None = None,
                 group: str = "other") -> str:
    """Create a parameter at the end of the evaluation order and make it current.

    Defaults: range 0..100 (%, mm) or 0..30 (deg), neutral at the minimum."""
    ctx.e.create_parameter(name, unit, min, max, neutral, group)
    return name


@command("olga::edit::param configure",
         "name ?-unit deg|%|mm? ?-min value? ?-max value? ?-neutral value? "
         "?-group speech|face|body|other? ?-description text?")
def param_configure(ctx, name: str, unit: str | None = None, min: float | None = None,
                    max: float | None = None, neutral: float | None = None,
                    group: str | None = None, description: str | None = None) -> dict:
    """Change a parameter's unit, range, neutral value, group or description; returns them."""
    p = ctx.e.configure_parameter(name, unit=unit, min=min, max=max, neutral=neutral,
                                  group=group, description=description)
    return _param_dict(p)


@command("olga::edit::param rename", "old new")
def param_rename(ctx, old: str, new: str) -> str:
    """Rename a parameter."""
    ctx.e.rename_parameter(old, new)
    return new


@command("olga::edit::param delete", "name")
def param_delete(ctx, name: str) -> None:
    """Delete a parameter and its deformators."""
    ctx.e.delete_parameter(name)


@command("olga::edit::param move", "name index")
def param_move(ctx, name: str, index: int) -> list:
    """Move a parameter to position `index` of the evaluation order (0 first, -1 last);
    returns the new order."""
    ctx.e.move_parameter(name, index)
    return ctx.e.character.parameter_names


@command("olga::edit::param list", "")
def param_list(ctx) -> list:
    """The parameter names in evaluation order."""
    return ctx.e.character.parameter_names


@command("olga::edit::param info", "?name?")
def param_info(ctx, name: str | None = None) -> dict:
    """A parameter's unit, range, neutral value, group and deformator count (default: the
    current one)."""
    return _param_dict(ctx.e.param(name))


@command("olga::edit::param current", "?name? ?deformator?")
def param_current(ctx, name: str | None = None, deformator: int | None = None) -> str:
    """Make a parameter (and its deformator number `deformator`) current, or return the current
    one.  Not an edit."""
    if name is not None:
        ctx.e.set_current(name, deformator)
    return ctx.e.current_param or ""


def _param_dict(p) -> dict:
    return {"name": p.name, "unit": p.unit, "min": p.min, "max": p.max, "neutral": p.neutral,
            "group": p.group, "description": p.description, "deformators": len(p.deformators)}


# ---------------------------------------------------------------------------- values


@command("olga::edit::value", "name ?value?")
def edit_value(ctx, name: str, value: float | None = None) -> float:
    """Set (clamped to its range) or get a parameter's value shown: the slider.

    It is the session's held value (as `olga::param`, which works in the editor too; its
    trajectories stop).  Not an edit and not saved; the view shows its effect at once."""
    if value is not None:
        return ctx.e.set_value(name, value)
    return ctx.e.value(name)


@command("olga::edit::values reset", "")
def values_reset(ctx) -> None:
    """Every parameter back to its neutral value (the rest pose); what plays (trajectories,
    speech) stops."""
    if ctx.interp is not None and "olga::stop" in ctx.interp.table:
        ctx.interp.table.get("olga::stop").func(ctx)  # the sound too, not only the face
    ctx.e.reset_values()


@command("olga::edit::values get", "")
def values_get(ctx) -> dict:
    """The preview value of every parameter."""
    e = ctx.e
    return {p.name: e.value(p.name) for p in e.character.parameters}


# ---------------------------------------------------------------------------- deformators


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
    TABLE.add(f"{tcl} vertex", "index", vertex, f"Set the {role} ({what}) to a vertex.")
    TABLE.add(f"{tcl} point", "x y z", point, f"Set the {role} to a fixed point (mm).")
    TABLE.add(f"{tcl} landmark", "name", landmark,
              f"Set the {role} to a landmark's vertex (it follows the landmark).")
    TABLE.add(f"{tcl} pick", "px py ?-inside? ?-surface?", pick,
              f"Set the {role} to the vertex under pixel (px, py); `-surface`: the surface point "
              "there; `-inside`: the point half-way through the mesh along that ray.  Returns "
              "the vertex or point.")
    TABLE.add(f"{tcl} clear", "", clear,
              f"Remove the {role}" + (" (direct mode: the amount the target gave is kept)."
                                      if role == "target" else "."))
    TABLE.add(f"{tcl} get", "", get, f"The {role}: vertex, landmark or point, and its position "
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


# ---------------------------------------------------------------------------- selection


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


# ---------------------------------------------------------------------------- weights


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
        return float(w[ctx.e._vertex(vertex)])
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


# ---------------------------------------------------------------------------- the view


@command("olga::edit::view size", "?width? ?height?")
def view_size(ctx, width: int | None = None, height: int | None = None) -> list:
    """The view size in pixels that pixel arguments refer to (the window sets it)."""
    e = ctx.e
    if width is not None:
        if height is None or width < 1 or height < 1:
            raise OlgaError("a view size is two positive integers: width height")
        e.view_size = (int(width), int(height))
        e.notify("view")
    return list(e.view_size)


@command("olga::edit::view preset", "face|body ?-yaw degrees?")
def view_preset(ctx, choice: str, yaw: float = 0.0) -> dict:
    """Frame the character ("face" or "body"), seen from `yaw` degrees (90: from its left)."""
    ctx.e.reset_camera(choice, yaw)
    return ctx.e.camera.as_dict()


@command("olga::edit::view orbit", "dyaw dpitch")
def view_orbit(ctx, dyaw: float, dpitch: float) -> dict:
    """Turn the camera about the target by degrees of yaw and pitch."""
    cam = ctx.e.require_camera()
    cam.orbit(dyaw, dpitch)
    ctx.e.notify("view")
    return cam.as_dict()


@command("olga::edit::view zoom", "factor")
def view_zoom(ctx, factor: float) -> dict:
    """Move closer by `factor` (> 1 closer)."""
    cam = ctx.e.require_camera()
    cam.zoom(factor)
    ctx.e.notify("view")
    return cam.as_dict()


@command("olga::edit::view pan", "dx dy")
def view_pan(ctx, dx: float, dy: float) -> dict:
    """Move the view by `dx` right and `dy` up, in view heights."""
    cam = ctx.e.require_camera()
    cam.pan(dx, dy)
    ctx.e.notify("view")
    return cam.as_dict()


@command("olga::edit::view get", "")
def view_get(ctx) -> dict:
    """The camera: target, distance, yaw, pitch, fov."""
    return ctx.e.require_camera().as_dict()


@command("olga::edit::view project", "vertex")
def view_project(ctx, vertex: int) -> list:
    """The pixel (x y) where a vertex of the shown pose appears."""
    e = ctx.e
    w, h = e.view_size
    px = e.require_camera().project(e.vertices()[e._vertex(vertex)], w, h)[0]
    return [round(float(px[0]), 2), round(float(px[1]), 2)]


@command("olga::edit::part show", "name")
def part_show(ctx, name: str) -> None:
    """Show a part."""
    ctx.e.character.part(name)
    ctx.e.hidden.discard(name)
    ctx.e.notify("view")


@command("olga::edit::part hide", "name")
def part_hide(ctx, name: str) -> None:
    """Hide a part (hidden parts are neither drawn nor picked nor painted)."""
    ctx.e.character.part(name)
    ctx.e.hidden.add(name)
    ctx.e.notify("view")


@command("olga::edit::part list", "")
def part_list(ctx) -> dict:
    """Parts: `name shown ...` (1 shown, 0 hidden)."""
    return {p.name: int(p.name not in ctx.e.hidden) for p in ctx.e.character.parts}


@command("olga::edit::wireframe", "?on?")
def edit_wireframe(ctx, on: bool | None = None) -> bool:
    """Draw the triangle edges over the surface (set or get)."""
    if on is not None:
        ctx.e.wireframe = bool(on)
        ctx.e.notify("view")
    return ctx.e.wireframe


OVERLAYS = ("weights", "selection", "none")


@command("olga::edit::overlay", "?what?")
def edit_overlay(ctx, what: str | None = None) -> str:
    """What the mesh colours show: `weights` (the current deformator's weights, dark blue low
    to yellow high (viridis), weight 0 uncoloured, the selection tinted white), `selection`
    (only the selection) or `none`."""
    if what is not None:
        if what not in OVERLAYS:
            raise OlgaError(f'bad overlay "{what}": must be weights, selection, or none')
        ctx.e.overlay = what
        ctx.e.notify("view")
    return ctx.e.overlay


@command("olga::edit::screenshot", "path")
def edit_screenshot(ctx, path: str) -> str:
    """Write the window (view, panels and console) as a PNG (needs the window)."""
    if ctx.window is None:
        raise OlgaError("olga::edit::screenshot needs the editor window")
    return str(ctx.window.screenshot(Path(path)))


@command("olga::edit::bench slider", "name ?frames?")
def bench_slider(ctx, name: str, frames: int = 120) -> float:
    """Move parameter `name`'s slider `frames` times, each drawn at once (deform, normals,
    upload, draw, swap); returns the updates per second (needs the window)."""
    if ctx.window is None:
        raise OlgaError("olga::edit::bench slider needs the editor window")
    return round(ctx.window.measure_slider(name, frames), 1)


@command("olga::edit::render", "path ?-width px? ?-height px?")
def edit_render(ctx, path: str, width: int = 800, height: int = 600) -> str:
    """Render the shown pose offscreen (EGL) to a PNG, with the view's camera and overlays."""
    from olga.render.offscreen import OffscreenView
    from olga.render.renderer import Renderer

    e = ctx.e
    with OffscreenView(width, height) as view:
        r = Renderer(e.character)
        apply_view_state(e, r)
        view.render(r, e.require_camera())
        view.save_png(path)
        r.release()
    return path


def apply_view_state(e, renderer) -> None:
    """Give a renderer the editor's current pose, overlay, markers, hidden parts, wireframe."""
    v = e.vertices()
    renderer.update(v, e.character.normals(v))
    for p in e.character.parts:
        renderer.set_part_visible(p.name, p.name not in e.hidden)
    renderer.set_wireframe(e.wireframe)
    renderer.set_overlay_colors(overlay_colors(e))
    renderer.set_markers(markers(e))


#: marker colours (linear RGB) and sizes of the control points
MARKER_STYLE = {"pivot": ((1.0, 0.15, 0.0), 14.0), "prototype": ((0.0, 0.45, 1.0), 12.0),
                "target": ((0.9, 0.0, 0.55), 14.0)}


def overlay_colors(e):
    """The overlay the view shows: the current deformator's weights by the colour map (weight
    0 uncoloured), the selection tinted light (``editor.colors``); None when nothing shows."""
    import numpy as np

    from editor.colors import weight_colors

    if e.overlay == "none":
        return None
    w = np.zeros(e.n, dtype=np.float32)
    if e.overlay == "weights" and e.current_def is not None:
        w = e.weights()
    sel = e.selection
    if not (sel.any() or (w > 0).any()):
        return None
    return weight_colors(w, sel)


def markers(e) -> list:
    """The control points of the current deformator, and the brush under the mouse (a
    translucent disc as wide as the brush at that depth)."""
    out = []
    for role, pos in e.control_points().items():
        rgb, size = MARKER_STYLE[role]
        out.append((pos, rgb, size))
    if e.brush_cursor is not None and e.camera is not None:
        import math

        import numpy as np

        cam = e.camera
        depth = float(np.linalg.norm(np.asarray(e.brush_cursor) - cam.eye))
        per_mm = e.view_size[1] / (2.0 * depth * math.tan(math.radians(cam.fov) / 2.0))
        out.append((e.brush_cursor, (1.0, 1.0, 1.0, 0.22), min(255.0, 2.0 * e.brush.radius * per_mm)))
    return out


def markdown_table() -> str:
    """The command list of ``docs/editor.md`` (a test checks that the doc has every command)."""
    lines = ["| command | what it does |", "|---|---|"]
    for r in TABLE:
        if r.source == "python" and r.name.startswith("olga::edit"):
            usage = r.usage.replace("|", "\\|")
            lines.append(f"| `{usage}` | {r.summary.replace('|', chr(92) + '|')} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":  # pragma: no cover
    print(markdown_table(), end="")
