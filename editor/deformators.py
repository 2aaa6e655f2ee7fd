"""The deformators of the current parameter and their control points.

The deformators are always valid: a new one gets defaults that make it complete (a pivot at
the centre of the selection, direct mode with an amount that moves nothing), and each change
builds a new :class:`~olga.deform.Deformator` (which checks itself) before it replaces the old
one, so the character can be evaluated, drawn and saved at every moment.

Control points (``ROLES``): the pivot, the prototype and the target, each a vertex, a fixed
point (mm) or a landmark's vertex.  A target puts the deformator in target mode (the target
gives the amount); without one it is in direct mode (``amount``: degrees for a rotation, mm for
a translation, factors for a scaling, at activation 1).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from editor.checks import EditorError, check_index
from editor.history import copy_deformator, copy_parameter
from olga.deform import KINDS, Deformator, PointRef

if TYPE_CHECKING:
    from editor.model import EditorSession

ROLES = ("pivot", "prototype", "target")


class Deformators:
    """Adding, changing and ordering the current parameter's deformators."""

    def __init__(self, editor: EditorSession):
        self.editor = editor

    # ------------------------------------------------------------------ the current one

    def current(self) -> Deformator:
        e = self.editor
        p = e.param()
        if e.current_def is None or not p.deformators:
            raise EditorError(f"parameter {p.name} has no current deformator: add one with "
                              "olga::edit::deformator add rotation|scaling|translation|pull")
        return p.deformators[e.current_def]

    def put(self, d: Deformator) -> None:
        """Replace the current deformator by ``d`` (inside an edit)."""
        e = self.editor
        p = e.param()
        assert e.current_def is not None
        defs = list(p.deformators)
        defs[e.current_def] = d
        e.params.replace(p, copy_parameter(p, deformators=defs))

    def change(self, label: str, **changes) -> Deformator:
        """Change fields of the current deformator as one edit."""
        d = self.current()
        with self.editor.edits.edit(label):
            try:
                new = copy_deformator(d, **changes)
            except ValueError as exc:
                raise EditorError(f"{self.where()}: {exc}") from None
            self.put(new)
        return new

    def where(self) -> str:
        """``parameter P, deformator I (name)``: for messages."""
        e = self.editor
        d = self.current()
        label = f" ({d.name})" if d.name else ""
        return f"parameter {e.current_param}, deformator {e.current_def}{label}"

    # ------------------------------------------------------------------ adding and ordering

    def add(self, kind: str, name: str = "") -> Deformator:
        """Add a deformator of ``kind`` to the current parameter; its influence is the selection
        (weight 1), its pivot the selection's centre; it starts in direct mode with an amount
        that moves nothing (rotation: the parameter's range in degrees about +X)."""
        e = self.editor
        if kind not in KINDS:
            raise EditorError(f"unknown deformator type {kind!r}, expected one of {', '.join(KINDS)}")
        p = e.param()
        idx = np.nonzero(e.selection)[0]
        centre = self.centre(idx)
        v0 = p.neutral if p.neutral < p.max else p.min
        drive = (v0, p.max)
        kw: dict = {"pivot": PointRef.at(centre)} if kind in ("rotation", "scaling") else {}
        if kind == "rotation":
            kw.update(axis=(1.0, 0.0, 0.0), amount=float(p.max - v0) if p.unit == "deg" else 10.0)
        elif kind == "scaling":
            kw.update(amount=(1.0, 1.0, 1.0))
        elif kind == "translation":
            kw.update(amount=(0.0, 0.0, 0.0))
        else:  # pull: needs a target
            kw.update(target=PointRef.at(centre))
        d = Deformator(kind, idx, np.ones(idx.size, dtype=np.float32), drive=drive, name=name, **kw)
        with e.edits.edit(f"add {kind} to {p.name}"):
            e.params.replace(p, copy_parameter(p, deformators=[*p.deformators, d]))
            e.current_def = len(p.deformators)
        return d

    def centre(self, idx: np.ndarray) -> tuple[float, float, float]:
        """The rest centre of vertices ``idx`` (of the mesh when empty), mm rounded to µm."""
        v = self.editor.character.rest_vertices
        c = v[idx].mean(axis=0) if idx.size else (v.min(axis=0) + v.max(axis=0)) / 2.0
        x, y, z = (round(float(x), 3) for x in c)
        return x, y, z

    def delete(self, index: int | None = None) -> None:
        e = self.editor
        p = e.param()
        i = e.current_def if index is None else check_index(index, len(p.deformators),
                                                             f"deformator of {p.name}")
        if i is None:
            raise EditorError(f"parameter {p.name} has no deformator to delete")
        with e.edits.edit(f"delete deformator {i} of {p.name}"):
            defs = [d for k, d in enumerate(p.deformators) if k != i]
            e.params.replace(p, copy_parameter(p, deformators=defs))
            e.current_def = min(i, len(defs) - 1) if defs else None

    def move(self, index: int, to: int) -> None:
        e = self.editor
        p = e.param()
        i = check_index(index, len(p.deformators), f"deformator of {p.name}")
        j = check_index(to, len(p.deformators), f"position in {p.name}")
        defs = list(p.deformators)
        d = defs.pop(i)
        defs.insert(j, d)
        with e.edits.edit(f"move deformator {i} of {p.name} to {j}"):
            e.params.replace(p, copy_parameter(p, deformators=defs))
            e.current_def = j

    # ------------------------------------------------------------------ fields

    def rename(self, name: str) -> None:
        self.change(f"rename deformator to {name}", name=str(name))

    def set_kind(self, kind: str) -> Deformator:
        """Change the transformation type, completing what the new type needs."""
        if kind not in KINDS:
            raise EditorError(f"unknown deformator type {kind!r}, expected one of {', '.join(KINDS)}")
        d = self.current()
        kw: dict = {"kind": kind}
        if kind in ("rotation", "scaling") and d.pivot is None:
            kw["pivot"] = PointRef.at(self.centre(d.indices))
        if kind == "pull" and d.target is None:
            kw["target"] = PointRef.at(self.centre(d.indices))
        if d.direct or (kind == "pull" and d.target is None):
            kw["amount"] = {"rotation": 10.0, "scaling": (1.0, 1.0, 1.0),
                            "translation": (0.0, 0.0, 0.0), "pull": None}[kind]
            if kind == "rotation" and d.axis is None:
                kw["axis"] = (1.0, 0.0, 0.0)
        if kind != "pull" and d.target is not None and d.prototype is None:
            kw["prototype"] = PointRef(vertex=self.central_vertex(d))
        return self.change(f"type {kind}", **kw)

    def central_vertex(self, d: Deformator) -> int:
        """The vertex of ``d``'s influence with the largest weight (a default prototype)."""
        if d.indices.size == 0:
            raise EditorError(f"{self.where()}: set a prototype vertex first (olga::edit::prototype)")
        return int(d.indices[int(np.argmax(d.weights))])

    def set_drive(self, v0: float, v1: float) -> Deformator:
        return self.change(f"drive {v0:g} {v1:g}", drive=(float(v0), float(v1)))

    def set_amount(self, values: list[float]) -> Deformator:
        """Direct mode amount: one angle (rotation) or three numbers (translation mm, scaling
        factors) at activation 1."""
        d = self.current()
        if d.kind == "pull":
            raise EditorError(f"{self.where()}: a pull has no direct mode, it always has a target")
        vals = [float(v) for v in values]
        amount = vals[0] if d.kind == "rotation" and len(vals) == 1 else tuple(vals)
        if d.kind == "rotation" and d.axis is None:
            return self.change("amount", amount=amount, target=None, axis=(1.0, 0.0, 0.0))
        return self.change("amount", amount=amount, target=None)

    def set_axis(self, axis: list[float] | None) -> Deformator:
        d = self.current()
        if axis is None:
            if d.kind == "rotation" and d.direct:
                raise EditorError(f"{self.where()}: a direct rotation needs an axis")
            return self.change("axis none", axis=None)
        if len(axis) != 3:
            raise EditorError(f"an axis is three numbers, got {len(axis)}")
        return self.change("axis", axis=tuple(float(a) for a in axis))

    def set_axes(self, axes: list[bool]) -> Deformator:
        if len(axes) != 3:
            raise EditorError(f"scaling axes are three booleans (x y z), got {len(axes)}")
        return self.change("scaling axes", axes=tuple(bool(a) for a in axes))

    # ------------------------------------------------------------------ control points

    def set_point(self, role: str, vertex: int | None = None, point=None,
                  landmark: str | None = None) -> Deformator:
        """Set the pivot, prototype or target to a vertex, a fixed point (mm) or a landmark
        (target only in the paper, allowed for all)."""
        e = self.editor
        if role not in ROLES:
            raise EditorError(f"unknown control point {role!r}, expected one of {', '.join(ROLES)}")
        if landmark is not None:
            if landmark not in e.character.landmarks:
                raise EditorError(f"no landmark named {landmark!r}: name one with olga::edit::landmark set")
            ref = PointRef(vertex=int(e.character.landmarks[landmark]), landmark=landmark)
        elif vertex is not None:
            ref = PointRef(vertex=e.check_vertex(vertex))
        elif point is not None:
            p = [float(c) for c in point]
            if len(p) != 3 or not all(math.isfinite(c) for c in p):
                raise EditorError(f"a point is three finite numbers (mm), got {point!r}")
            ref = PointRef.at(p)
        else:
            raise EditorError(f"the {role} needs a vertex, a point or a landmark")
        d = self.current()
        kw: dict = {role: ref}
        if role == "target":
            kw["amount"] = None  # target mode: the target gives the amount
            if d.prototype is None and d.kind != "pull":
                kw["prototype"] = PointRef(vertex=self.central_vertex(d))
        return self.change(f"set {role}", **kw)

    def clear_point(self, role: str) -> Deformator:
        """Remove a control point.  Removing the target goes to direct mode (the amount the
        target gave at the rest pose is kept, so nothing jumps)."""
        d = self.current()
        if role == "target":
            if d.kind == "pull":
                raise EditorError(f"{self.where()}: a pull always needs a target")
            if d.direct:
                return d
            from olga import deform

            xp = deform.amount(d, deform.homogeneous(self.editor.character.rest_vertices))
            kw: dict = {"target": None}
            if d.kind == "rotation":
                axis, angle = xp
                kw.update(axis=tuple(float(a) for a in axis), amount=math.degrees(angle))
            else:
                kw["amount"] = tuple(float(a) for a in xp)
            return self.change("target none (direct mode)", **kw)
        if role == "pivot" and d.kind in ("rotation", "scaling"):
            raise EditorError(f"{self.where()}: a {d.kind} needs a pivot")
        if role == "prototype" and not d.direct and d.kind != "pull":
            raise EditorError(f"{self.where()}: a {d.kind} with a target needs a prototype")
        return self.change(f"{role} none", **{role: None})

    def control_points(self) -> dict[str, tuple[float, float, float]]:
        """Where the current deformator's control points are on the shown pose."""
        try:
            d = self.current()
        except EditorError:
            return {}
        v = self.editor.vertices()
        return {role: getattr(d, role).resolve(v) for role in ROLES if getattr(d, role) is not None}

    # ------------------------------------------------------------------ description

    def describe(self, d: Deformator | None = None) -> dict:
        """What ``olga::edit::deformator info`` returns."""
        d = d or self.current()

        def ref(r):
            if r is None:
                return ""
            if r.landmark is not None:
                return {"landmark": r.landmark, "vertex": r.vertex}
            if r.vertex is not None:
                return {"vertex": r.vertex}
            return {"point": [round(float(c), 4) for c in r.point]}

        amount = (d.amount if d.amount is None or np.ndim(d.amount) == 0
                  else [float(c) for c in np.asarray(d.amount).reshape(-1)])
        return {"name": d.name, "type": d.kind, "mode": "direct" if d.direct else "target",
                "influence": int(d.indices.size), "pivot": ref(d.pivot),
                "prototype": ref(d.prototype), "target": ref(d.target),
                "axis": [round(float(a), 6) for a in d.axis] if d.axis is not None else "",
                "axes": [int(a) for a in d.axes], "amount": "" if amount is None else amount,
                "drive": list(d.drive)}
