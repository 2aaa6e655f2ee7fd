"""Parameters and the pose shown: ``olga::edit::param ...``, ``olga::edit::value``,
``olga::edit::values ...``.

A command that creates, changes or orders parameters, or sets preview values, goes here."""

from __future__ import annotations

from olga.tclbridge import CommandTable, Rows

ROWS = Rows()
command = ROWS.command


def register(table: CommandTable) -> None:
    """Add this module's rows to ``table``, in order."""
    ROWS.register(table)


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
