"""The parameters of the character being edited, and its name and description.

Each change builds new :class:`~olga.character.Parameter` objects (and a new character) inside
an undoable step; a parameter is checked before it replaces the old one (unit, group, a finite
increasing range, the neutral value inside it), so the character is valid at every moment.
The order of the parameters is their evaluation order.  Which parameter (and deformator) is
current is the session's ``current_param`` and ``current_def``: a view choice, not an edit.
"""

from __future__ import annotations

import copy
import math
from typing import TYPE_CHECKING

from editor.checks import EditorError, check_index, check_name
from editor.history import copy_parameter
from olga.character import GROUPS, UNITS, Parameter

if TYPE_CHECKING:
    from editor.model import EditorSession


class Parameters:
    """Creating, changing, ordering and choosing parameters of an editor session."""

    def __init__(self, editor: EditorSession):
        self.editor = editor

    # ------------------------------------------------------------------ inside an edit

    def put(self, parameters: list[Parameter]) -> None:
        """Make ``parameters`` the character's (inside an edit)."""
        e = self.editor
        e.put_character(e.character.with_parameters(parameters))

    def replace(self, old: Parameter, new: Parameter) -> None:
        """Put ``new`` in the place of ``old`` (inside an edit)."""
        self.put([new if q is old else q for q in self.editor.character.parameters])

    # ------------------------------------------------------------------ the edits

    def create(self, name: str, unit: str = "%", min: float | None = None,
               max: float | None = None, neutral: float | None = None,
               group: str = "other", description: str = "") -> Parameter:
        """A new parameter at the end of the order, made current.  Defaults: range 0..100
        (%, mm) or 0..30 (deg), neutral at the minimum."""
        e = self.editor
        name = check_name(name, "parameter")
        if e.character.has_param(name):
            raise EditorError(f"there is already a parameter {name}")
        lo = 0.0 if min is None else float(min)
        hi = (30.0 if unit == "deg" else 100.0) if max is None else float(max)
        p = checked(Parameter(name, unit, lo, hi, lo if neutral is None else float(neutral),
                              group, description))
        with e.edits.edit(f"create parameter {name}"):
            self.put([*e.character.parameters, p])
            e.current_param, e.current_def = name, None
        return p

    def configure(self, name: str, **changes) -> Parameter:
        """Change ``unit``, ``min``, ``max``, ``neutral``, ``group``, ``description``."""
        e = self.editor
        p = e.param(name)
        changes = {k: v for k, v in changes.items() if v is not None}
        new = checked(copy_parameter(p, **changes))
        with e.edits.edit(f"configure parameter {p.name}"):
            self.replace(p, new)
        return new

    def rename(self, old: str, new: str) -> None:
        """Rename a parameter; the value shown stays."""
        e = self.editor
        p = e.param(old)
        new = check_name(new, "parameter")
        if new != old and e.character.has_param(new):
            raise EditorError(f"there is already a parameter {new}")
        held = e.session.require_mixer().base
        shown = {old: held[old]} if old in held else {}
        with e.edits.edit(f"rename parameter {old} to {new}"):
            self.replace(p, copy_parameter(p, name=new))
            if e.current_param == old:
                e.current_param = new
        if old in shown and old != new:
            e.session.set_value(new, shown[old])

    def delete(self, name: str) -> None:
        """Delete a parameter and its deformators."""
        e = self.editor
        p = e.param(name)
        with e.edits.edit(f"delete parameter {name}"):
            rest = [q for q in e.character.parameters if q is not p]
            self.put(rest)
            if e.current_param == name:
                e.current_param = rest[0].name if rest else None
                e.current_def = 0 if rest and rest[0].deformators else None

    def move(self, name: str, index: int) -> None:
        """Move a parameter to position ``index`` of the evaluation order (0 = first)."""
        e = self.editor
        p = e.param(name)
        params = [q for q in e.character.parameters if q is not p]
        index = check_index(index, len(params) + 1, f"position of parameter {name}")
        params.insert(index, p)
        with e.edits.edit(f"move parameter {name} to {index}"):
            self.put(params)

    def set_current(self, name: str | None, deformator: int | None = None) -> None:
        """Make a parameter (and one of its deformators) current: a view change, not an edit."""
        e = self.editor
        if name is None:
            e.current_param, e.current_def = None, None
        else:
            p = e.param(name)
            if deformator is None:
                deformator = 0 if p.deformators else None
            else:
                deformator = check_index(deformator, len(p.deformators), f"deformator of {name}")
            e.current_param, e.current_def = p.name, deformator
        e.notify("current")

    # ------------------------------------------------------------------ the character's own data

    def describe_character(self) -> dict:
        c = self.editor.character
        return {"name": c.name, "description": str(c.metadata.get("description", ""))}

    def set_character_info(self, name: str | None = None, description: str | None = None) -> dict:
        """Change the character's name or description (its metadata): one edit."""
        e = self.editor
        c = e.character
        new_name = c.name if name is None else check_name(name, "character")
        meta = copy.deepcopy(c.metadata)
        if description is not None:
            if description:
                meta["description"] = str(description)
            else:
                meta.pop("description", None)
        if new_name != c.name or meta != c.metadata:
            with e.edits.edit("character name and description"):
                e.put_character(c.replace(name=new_name, metadata=meta))
        return self.describe_character()


def checked(p: Parameter) -> Parameter:
    """``p``, or an :class:`EditorError` naming what is wrong with it."""
    if p.unit not in UNITS:
        raise EditorError(f"parameter {p.name}: unit {p.unit!r}, expected one of {', '.join(UNITS)}")
    if p.group not in GROUPS:
        raise EditorError(f"parameter {p.name}: group {p.group!r}, expected one of {', '.join(GROUPS)}")
    if not (math.isfinite(p.min) and math.isfinite(p.max) and p.min < p.max):
        raise EditorError(f"parameter {p.name}: range [{p.min:g}, {p.max:g}] must be finite and increasing")
    if not p.min <= p.neutral <= p.max:
        raise EditorError(f"parameter {p.name}: neutral value {p.neutral:g} outside [{p.min:g}, {p.max:g}]")
    return p
