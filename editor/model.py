"""The editor's widget-free model: :class:`EditorSession`.

It holds the character being edited, the selection, the current parameter and deformator, a
preview pose and the view (camera, hidden parts).  Every change of the character or of the
selection is an *edit*: a step of the undo history, which records the complete editable state
before it (parameters with their deformators, landmarks, selection, current parameter and
deformator), so undo and redo restore the model exactly, whatever the edit did.  The mesh
itself (vertices, triangles, parts) is never edited.  A stroke of the brush (many dabs) is one
step.

Dirty tracking: every state of the character has an id; the session is dirty while the id
differs from that of the last save, so undoing back to the saved state is clean again.

Nothing is lost: :meth:`save` is atomic (``olga.charfile.save``); :meth:`autosave_due` and
:meth:`write_recovery` keep a recovery file (``FILE.olga-recovery`` next to the file, or under
``~/.cache/olga/recovery/`` where that folder cannot be written), written atomically a short time
after edits, removed by a save and by a clean quit; :meth:`EditorSession.open` restores it.

The deformators are always valid: a new one gets defaults that make it complete (a pivot at the
centre of the selection, direct mode with a neutral amount), and each change builds a new
``Deformator`` (which checks itself) before it replaces the old one, so the character can be
evaluated, drawn and saved at every moment.

Conventions: millimetres, degrees, +Y up, the character looks towards +Z, +X is its left.
Pixel coordinates are Tk's, in a view of ``view_size`` pixels.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import math
import os
import time
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from editor import meshops
from olga.character import GROUPS, UNITS, Character, Parameter
from olga.deform import KINDS, Deformator, PointRef
from olga.errors import OlgaError
from olga.session import Session

RECOVERY_SUFFIX = ".olga-recovery"
#: seconds after the last edit at which the recovery file is written
AUTOSAVE_DELAY = 2.0
MODES = ("replace", "add", "remove")
BRUSH_MODES = ("add", "subtract", "smooth")
#: how the brush measures distance from its centre
DISTANCES = ("surface", "straight")
ROLES = ("pivot", "prototype", "target")
_MIN_WEIGHT = 1e-4


class EditorError(OlgaError):
    """An editor action that cannot be done; the message says why and what to do."""


# ---------------------------------------------------------------------------- state copies


def copy_deformator(d: Deformator, **changes) -> Deformator:
    """A new deformator equal to ``d`` with ``changes`` (checked: invalid raises ValueError)."""
    changes.setdefault("indices", d.indices.copy())
    changes.setdefault("weights", d.weights.copy())
    return dataclasses.replace(d, **changes)


def copy_parameter(p: Parameter, **changes) -> Parameter:
    changes.setdefault("deformators", [copy_deformator(d) for d in p.deformators])
    return dataclasses.replace(p, **changes)


@dataclasses.dataclass
class State:
    """Everything an edit can change: what undo restores."""

    parameters: list[Parameter]
    landmarks: dict[str, int]
    selection: np.ndarray
    current_param: str | None
    current_def: int | None
    doc_id: int
    name: str = ""
    metadata: dict = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class Brush:
    """Brush settings: ``radius`` mm, ``strength`` in (0, 1], a falloff profile, the mode,
    whether it paints only selected vertices, and how distance is measured: ``surface``
    (along the mesh, so paint does not leak across a closed mouth) or ``straight``."""

    radius: float = 15.0
    strength: float = 0.5
    falloff: str = "smooth"
    mode: str = "add"
    selection_only: bool = False
    distance: str = "surface"


# ---------------------------------------------------------------------------- the session


class EditorSession:
    """The character being edited and everything the editor does to it.

    ``path``: the character file saves go to (None for an imported mesh: Save As);
    ``source``: the file that was opened (the mesh for an import)."""

    def __init__(self, character: Character, path: str | Path | None = None,
                 source: str | Path | None = None, session: Session | None = None):
        self._ids = itertools.count(1)
        self.character = character
        #: the toolkit's session on the character being edited: its mixer holds the pose shown
        #: (the sliders' values, and whatever olga::param, olga::traj, olga::say play)
        self.session = session if session is not None else Session()
        self.session.set_character(character, path)
        self.session.change_listeners.append(self._session_changed)
        self.path = Path(path) if path is not None else None
        self.source = Path(source) if source is not None else self.path
        n = character.n_vertices
        self.selection = np.zeros(n, dtype=bool)
        self.current_param: str | None = character.parameters[0].name if character.parameters else None
        self.current_def: int | None = (0 if character.parameters and character.parameters[0].deformators
                                        else None)
        self.doc_id = next(self._ids)
        self.saved_doc_id = self.doc_id if self.path is not None else -1
        self.undo_stack: list[tuple[str, State]] = []
        self.redo_stack: list[tuple[str, State]] = []
        self.brush = Brush(radius=round(0.06 * self._size(), 1) or 1.0)
        self._stroke: tuple[str, State] | None = None
        self.hidden: set[str] = set()
        self.wireframe = False
        self.overlay = "weights"
        self.brush_cursor: tuple[float, float, float] | None = None  # where the brush is
        self.view_size = (800, 600)
        self.listeners: list[Callable[[str], object]] = []
        self.last_edit: float | None = None
        self.recovered_doc_id = self.doc_id
        self._edges: np.ndarray | None = None
        self._mirror: np.ndarray | None = None
        self._eval_key = None
        self._eval: np.ndarray | None = None
        self.messages: list[str] = []

    # ------------------------------------------------------------------ opening

    @classmethod
    def open(cls, path, recover: bool | None = False, session: Session | None = None) -> EditorSession:
        """Open a character file (.glb) or import any mesh trimesh reads; ``session``: the
        toolkit session to put it on stage in (default: a new one).

        A recovery file left by a crash is restored when ``recover`` is True, ignored (and
        overwritten by the next autosave) when False; with None the caller asks first:
        :func:`recovery_for` tells whether there is one."""
        from olga import charfile

        path = Path(path).expanduser()
        if not path.exists():
            raise EditorError(f"{path}: no such file")
        if path.suffix.lower() == ".glb" and _is_olga_file(path):
            character = charfile.load(path)
            editor = cls(character, path, path, session)
        else:
            from olga.importer import import_mesh

            character, report = import_mesh(path)
            editor = cls(character, None, path, session)
            editor.messages += report.lines()
        rec = recovery_for(path)
        if rec is not None and recover:
            editor.restore_recovery(rec)
        elif rec is not None and recover is None:
            editor.messages.append(f"a recovery file exists: {rec}")
        return editor

    def restore_recovery(self, rec: Path) -> None:
        """Replace the character by the recovery file's (an undoable edit; dirty)."""
        from olga import charfile

        recovered = charfile.load(rec)
        if (recovered.n_vertices != self.character.n_vertices
                or not np.array_equal(recovered.triangles, self.character.triangles)):
            raise EditorError(f"{rec}: its mesh is not the mesh of {self.source}; not restored")
        meta = dict(recovered.metadata)
        info = meta.pop("olga_editor", {})
        with self._edit("restore recovery file"):
            self._set_character(recovered.parameters, recovered.landmarks, recovered.name, meta)
            self.current_param = info.get("current_param")
            if self.current_param is not None and not self.character.has_param(self.current_param):
                self.current_param = None
            self.current_def = None
            if self.current_param is not None:
                k = len(self.character.param(self.current_param).deformators)
                cd = info.get("current_def")
                self.current_def = cd if isinstance(cd, int) and 0 <= cd < k else (0 if k else None)
        save_path = info.get("path")
        if self.path is None and save_path:
            self.path = Path(save_path)
        self.messages.append(f"restored unsaved edits from {rec}")

    # ------------------------------------------------------------------ listeners

    def _session_changed(self) -> None:
        self.notify("values")

    def detach(self) -> None:
        """Stop listening to the session (another editor session takes it over)."""
        if self._session_changed in self.session.change_listeners:
            self.session.change_listeners.remove(self._session_changed)

    def attach(self) -> None:
        """Put this character back on stage and listen to the session again."""
        if self.session.character is not self.character:
            self.session.set_character(self.character, self.path)
        if self._session_changed not in self.session.change_listeners:
            self.session.change_listeners.append(self._session_changed)

    @property
    def camera(self):
        """The view's camera: the session's (so olga::camera moves the editor's view)."""
        return self.session.camera

    @camera.setter
    def camera(self, camera) -> None:
        self.session.camera = camera

    @property
    def values(self) -> dict[str, float]:
        """The pose shown: the session's parameter values (of its last tick or change)."""
        return self.session.values

    def notify(self, what: str) -> None:
        """Tell the listeners (the window) what changed: ``character``, ``selection``,
        ``values``, ``view``, ``current``, ``file``."""
        for listener in list(self.listeners):
            listener(what)

    # ------------------------------------------------------------------ undo

    def snapshot(self) -> State:
        c = self.character
        return State([copy_parameter(p) for p in c.parameters], dict(c.landmarks),
                     self.selection.copy(), self.current_param, self.current_def, self.doc_id,
                     c.name, copy.deepcopy(c.metadata))

    def _restore(self, s: State) -> None:
        self._set_character([copy_parameter(p) for p in s.parameters], dict(s.landmarks),
                            s.name, copy.deepcopy(s.metadata))
        self.selection = s.selection.copy()
        self.current_param, self.current_def = s.current_param, s.current_def
        self.doc_id = s.doc_id

    @contextmanager
    def _edit(self, label: str, document: bool = True):
        """One undoable step.  ``document``: whether it changes the character (selection-only
        steps do not make the session dirty).  An exception inside rolls the step back."""
        if self._stroke is not None and label != "stroke":
            self.end_stroke()
        before = self.snapshot()
        try:
            yield
        except BaseException:
            self._restore(before)
            raise
        if document:
            self.doc_id = next(self._ids)
            self.last_edit = time.monotonic()
        self.undo_stack.append((label, before))
        self.redo_stack.clear()
        self.notify("character" if document else "selection")

    def undo(self) -> str:
        """Undo the last step; returns its label."""
        self.end_stroke()
        if not self.undo_stack:
            raise EditorError("nothing to undo")
        label, state = self.undo_stack.pop()
        self.redo_stack.append((label, self.snapshot()))
        self._restore(state)
        self.last_edit = time.monotonic()
        self.notify("character")
        return label

    def redo(self) -> str:
        self.end_stroke()
        if not self.redo_stack:
            raise EditorError("nothing to redo")
        label, state = self.redo_stack.pop()
        self.undo_stack.append((label, self.snapshot()))
        self._restore(state)
        self.last_edit = time.monotonic()
        self.notify("character")
        return label

    def history(self) -> dict:
        return {"undo": [lb for lb, _ in self.undo_stack], "redo": [lb for lb, _ in self.redo_stack]}

    @property
    def dirty(self) -> bool:
        return self.doc_id != self.saved_doc_id

    # ------------------------------------------------------------------ the character

    def _set_character(self, parameters, landmarks, name: str | None = None,
                       metadata: dict | None = None) -> None:
        c = self.character
        self.character = Character(c.name if name is None else name, c.rest_vertices,
                                   c.triangles, c.parts, parameters, landmarks, c.joints,
                                   c.vertex_colors, c.metadata if metadata is None else metadata)
        if c._normals is not None:  # the mesh is the same: keep the normal solver
            self.character._normals = c._normals
        self._eval_key = None
        self.session.update_character(self.character)

    def _replace_parameters(self, parameters) -> None:
        self._set_character(parameters, dict(self.character.landmarks))

    def _size(self) -> float:
        lo, hi = self.character.bounds()
        return float(np.linalg.norm(hi - lo))

    @property
    def n(self) -> int:
        return self.character.n_vertices

    def vertices(self) -> np.ndarray:
        """The deformed vertices ``(n, 3) float32`` of the preview pose (cached)."""
        values = self.session.values
        key = (self.doc_id, tuple(values.items()))
        if key != self._eval_key:
            self._eval = self.character.evaluate(values)
            self._eval_key = key
        return self._eval

    def show_tick(self, vertices: np.ndarray, values: dict[str, float]) -> None:
        """The session ticked (the animation loop) to ``values``, deforming to ``vertices``:
        keep them as the shown pose rather than evaluating again."""
        self._eval = vertices
        self._eval_key = (self.doc_id, tuple(values.items()))

    def edges(self) -> np.ndarray:
        if self._edges is None:
            self._edges = meshops.edges(self.character.triangles)
        return self._edges

    def visible_triangles(self) -> np.ndarray:
        c = self.character
        blocks = [c.triangles[p.first:p.first + p.count] for p in c.parts if p.name not in self.hidden]
        return np.concatenate(blocks) if blocks else np.zeros((0, 3), dtype=np.uint32)

    def visible_mask(self) -> np.ndarray:
        mask = np.zeros(self.n, dtype=bool)
        mask[self.visible_triangles().reshape(-1)] = True
        return mask

    # ------------------------------------------------------------------ current parameter

    def param(self, name: str | None = None) -> Parameter:
        name = name if name is not None else self.current_param
        if name is None:
            raise EditorError("no current parameter: create one with olga::edit::param create NAME")
        return self.character.param(name)

    def deformator(self) -> Deformator:
        p = self.param()
        if self.current_def is None or not p.deformators:
            raise EditorError(f"parameter {p.name} has no current deformator: add one with "
                              "olga::edit::deformator add rotation|scaling|translation|pull")
        return p.deformators[self.current_def]

    def _put_deformator(self, d: Deformator) -> None:
        """Replace the current deformator (inside an edit)."""
        params = self.character.parameters
        p = self.param()
        i = params.index(p)
        defs = list(p.deformators)
        defs[self.current_def] = d
        params = list(params)
        params[i] = dataclasses.replace(p, deformators=defs)
        self._replace_parameters(params)

    def _change(self, label: str, **changes) -> Deformator:
        """Change fields of the current deformator as one edit."""
        d = self.deformator()
        with self._edit(label):
            try:
                new = copy_deformator(d, **changes)
            except ValueError as exc:
                raise EditorError(f"{self._where()}: {exc}") from None
            self._put_deformator(new)
        return new

    def _where(self) -> str:
        d = self.deformator()
        label = f" ({d.name})" if d.name else ""
        return f"parameter {self.current_param}, deformator {self.current_def}{label}"

    # ------------------------------------------------------------------ the character's own data

    def describe_character(self) -> dict:
        c = self.character
        return {"name": c.name, "description": str(c.metadata.get("description", ""))}

    def set_character_info(self, name: str | None = None, description: str | None = None) -> dict:
        """Change the character's name or description (its metadata): one edit."""
        c = self.character
        new_name = c.name if name is None else _check_name(name, "character")
        meta = copy.deepcopy(c.metadata)
        if description is not None:
            if description:
                meta["description"] = str(description)
            else:
                meta.pop("description", None)
        if new_name != c.name or meta != c.metadata:
            with self._edit("character name and description"):
                self._set_character(c.parameters, dict(c.landmarks), new_name, meta)
        return self.describe_character()

    # ------------------------------------------------------------------ parameters

    def create_parameter(self, name: str, unit: str = "%", min: float | None = None,
                         max: float | None = None, neutral: float | None = None,
                         group: str = "other", description: str = "") -> Parameter:
        name = _check_name(name, "parameter")
        if self.character.has_param(name):
            raise EditorError(f"there is already a parameter {name}")
        lo = 0.0 if min is None else float(min)
        hi = (30.0 if unit == "deg" else 100.0) if max is None else float(max)
        p = self._checked_param(Parameter(name, unit, lo, hi, lo if neutral is None else float(neutral),
                                          group, description))
        with self._edit(f"create parameter {name}"):
            self._replace_parameters([*self.character.parameters, p])
            self.current_param, self.current_def = name, None
        return p

    def _checked_param(self, p: Parameter) -> Parameter:
        if p.unit not in UNITS:
            raise EditorError(f"parameter {p.name}: unit {p.unit!r}, expected one of {', '.join(UNITS)}")
        if p.group not in GROUPS:
            raise EditorError(f"parameter {p.name}: group {p.group!r}, expected one of {', '.join(GROUPS)}")
        if not (math.isfinite(p.min) and math.isfinite(p.max) and p.min < p.max):
            raise EditorError(f"parameter {p.name}: range [{p.min:g}, {p.max:g}] must be finite and increasing")
        if not p.min <= p.neutral <= p.max:
            raise EditorError(f"parameter {p.name}: neutral value {p.neutral:g} outside [{p.min:g}, {p.max:g}]")
        return p

    def configure_parameter(self, name: str, **changes) -> Parameter:
        """Change ``unit``, ``min``, ``max``, ``neutral``, ``group``, ``description``."""
        p = self.param(name)
        changes = {k: v for k, v in changes.items() if v is not None}
        new = self._checked_param(copy_parameter(p, **changes))
        with self._edit(f"configure parameter {p.name}"):
            self._replace_parameters([new if q is p else q for q in self.character.parameters])
        return new

    def rename_parameter(self, old: str, new: str) -> None:
        p = self.param(old)
        new = _check_name(new, "parameter")
        if new != old and self.character.has_param(new):
            raise EditorError(f"there is already a parameter {new}")
        shown = self.session.mixer.base
        shown = {old: shown[old]} if old in shown else {}
        with self._edit(f"rename parameter {old} to {new}"):
            self._replace_parameters([copy_parameter(q, name=new) if q is p else q
                                      for q in self.character.parameters])
            if self.current_param == old:
                self.current_param = new
        if old in shown and old != new:
            self.session.set_value(new, shown[old])

    def delete_parameter(self, name: str) -> None:
        p = self.param(name)
        with self._edit(f"delete parameter {name}"):
            rest = [q for q in self.character.parameters if q is not p]
            self._replace_parameters(rest)
            if self.current_param == name:
                self.current_param = rest[0].name if rest else None
                self.current_def = 0 if rest and rest[0].deformators else None

    def move_parameter(self, name: str, index: int) -> None:
        """Move a parameter to position ``index`` of the evaluation order (0 = first)."""
        p = self.param(name)
        params = [q for q in self.character.parameters if q is not p]
        index = _index(index, len(params) + 1, f"position of parameter {name}")
        params.insert(index, p)
        with self._edit(f"move parameter {name} to {index}"):
            self._replace_parameters(params)

    def set_current(self, name: str | None, deformator: int | None = None) -> None:
        """Make a parameter (and one of its deformators) current: a view change, not an edit."""
        if name is None:
            self.current_param, self.current_def = None, None
        else:
            p = self.param(name)
            if deformator is None:
                deformator = 0 if p.deformators else None
            else:
                deformator = _index(deformator, len(p.deformators), f"deformator of {name}")
            self.current_param, self.current_def = p.name, deformator
        self.notify("current")

    # ------------------------------------------------------------------ deformators

    def add_deformator(self, kind: str, name: str = "") -> Deformator:
        """Add a deformator of ``kind`` to the current parameter; its influence is the selection
        (weight 1), its pivot the selection's centre; it starts in direct mode with an amount
        that moves nothing (rotation: the parameter's range in degrees about +X)."""
        if kind not in KINDS:
            raise EditorError(f"unknown deformator type {kind!r}, expected one of {', '.join(KINDS)}")
        p = self.param()
        idx = np.nonzero(self.selection)[0]
        centre = self._centre(idx)
        v0 = p.neutral if p.neutral < p.max else p.min
        drive = (v0, p.max)
        kw = {"pivot": PointRef.at(centre)} if kind in ("rotation", "scaling") else {}
        if kind == "rotation":
            kw.update(axis=(1.0, 0.0, 0.0), amount=float(p.max - v0) if p.unit == "deg" else 10.0)
        elif kind == "scaling":
            kw.update(amount=(1.0, 1.0, 1.0))
        elif kind == "translation":
            kw.update(amount=(0.0, 0.0, 0.0))
        else:  # pull: needs a target
            kw.update(target=PointRef.at(centre))
        d = Deformator(kind, idx, np.ones(idx.size, dtype=np.float32), drive=drive, name=name, **kw)
        with self._edit(f"add {kind} to {p.name}"):
            self._replace_parameters([copy_parameter(q, deformators=[*q.deformators, d]) if q is p else q
                                      for q in self.character.parameters])
            self.current_def = len(p.deformators)
        return d

    def _centre(self, idx: np.ndarray) -> tuple[float, float, float]:
        v = self.character.rest_vertices
        c = v[idx].mean(axis=0) if idx.size else (v.min(axis=0) + v.max(axis=0)) / 2.0
        return tuple(round(float(x), 3) for x in c)

    def delete_deformator(self, index: int | None = None) -> None:
        p = self.param()
        i = self.current_def if index is None else _index(index, len(p.deformators), f"deformator of {p.name}")
        if i is None:
            raise EditorError(f"parameter {p.name} has no deformator to delete")
        with self._edit(f"delete deformator {i} of {p.name}"):
            defs = [d for k, d in enumerate(p.deformators) if k != i]
            self._replace_parameters([copy_parameter(q, deformators=defs) if q is p else q
                                      for q in self.character.parameters])
            self.current_def = min(i, len(defs) - 1) if defs else None

    def move_deformator(self, index: int, to: int) -> None:
        p = self.param()
        i = _index(index, len(p.deformators), f"deformator of {p.name}")
        j = _index(to, len(p.deformators), f"position in {p.name}")
        defs = list(p.deformators)
        d = defs.pop(i)
        defs.insert(j, d)
        with self._edit(f"move deformator {i} of {p.name} to {j}"):
            self._replace_parameters([copy_parameter(q, deformators=defs) if q is p else q
                                      for q in self.character.parameters])
            self.current_def = j

    def rename_deformator(self, name: str) -> None:
        self._change(f"rename deformator to {name}", name=str(name))

    def set_kind(self, kind: str) -> Deformator:
        """Change the transformation type, completing what the new type needs."""
        if kind not in KINDS:
            raise EditorError(f"unknown deformator type {kind!r}, expected one of {', '.join(KINDS)}")
        d = self.deformator()
        kw: dict = {"kind": kind}
        if kind in ("rotation", "scaling") and d.pivot is None:
            kw["pivot"] = PointRef.at(self._centre(d.indices))
        if kind == "pull" and d.target is None:
            kw["target"] = PointRef.at(self._centre(d.indices))
        if d.direct or (kind == "pull" and d.target is None):
            kw["amount"] = {"rotation": 10.0, "scaling": (1.0, 1.0, 1.0),
                            "translation": (0.0, 0.0, 0.0), "pull": None}[kind]
            if kind == "rotation" and d.axis is None:
                kw["axis"] = (1.0, 0.0, 0.0)
        if kind != "pull" and d.target is not None and d.prototype is None:
            kw["prototype"] = PointRef(vertex=self._central_vertex(d))
        return self._change(f"type {kind}", **kw)

    def _central_vertex(self, d: Deformator) -> int:
        if d.indices.size == 0:
            raise EditorError(f"{self._where()}: set a prototype vertex first (olga::edit::prototype)")
        return int(d.indices[int(np.argmax(d.weights))])

    def set_drive(self, v0: float, v1: float) -> Deformator:
        return self._change(f"drive {v0:g} {v1:g}", drive=(float(v0), float(v1)))

    def set_amount(self, values: list[float]) -> Deformator:
        """Direct mode amount: one angle (rotation) or three numbers (translation mm, scaling
        factors) at activation 1."""
        d = self.deformator()
        if d.kind == "pull":
            raise EditorError(f"{self._where()}: a pull has no direct mode, it always has a target")
        vals = [float(v) for v in values]
        amount = vals[0] if d.kind == "rotation" and len(vals) == 1 else tuple(vals)
        if d.kind == "rotation" and d.axis is None:
            return self._change("amount", amount=amount, target=None, axis=(1.0, 0.0, 0.0))
        return self._change("amount", amount=amount, target=None)

    def set_axis(self, axis: list[float] | None) -> Deformator:
        d = self.deformator()
        if axis is None:
            if d.kind == "rotation" and d.direct:
                raise EditorError(f"{self._where()}: a direct rotation needs an axis")
            return self._change("axis none", axis=None)
        if len(axis) != 3:
            raise EditorError(f"an axis is three numbers, got {len(axis)}")
        return self._change("axis", axis=tuple(float(a) for a in axis))

    def set_axes(self, axes: list[bool]) -> Deformator:
        if len(axes) != 3:
            raise EditorError(f"scaling axes are three booleans (x y z), got {len(axes)}")
        return self._change("scaling axes", axes=tuple(bool(a) for a in axes))

    # ------------------------------------------------------------------ control points

    def set_point(self, role: str, vertex: int | None = None, point=None,
                  landmark: str | None = None) -> Deformator:
        """Set the pivot, prototype or target to a vertex, a fixed point (mm) or a landmark
        (target only in the paper, allowed for all)."""
        if role not in ROLES:
            raise EditorError(f"unknown control point {role!r}, expected one of {', '.join(ROLES)}")
        if landmark is not None:
            if landmark not in self.character.landmarks:
                raise EditorError(f"no landmark named {landmark!r}: name one with olga::edit::landmark set")
            ref = PointRef(vertex=int(self.character.landmarks[landmark]), landmark=landmark)
        elif vertex is not None:
            ref = PointRef(vertex=self._vertex(vertex))
        elif point is not None:
            p = [float(c) for c in point]
            if len(p) != 3 or not all(math.isfinite(c) for c in p):
                raise EditorError(f"a point is three finite numbers (mm), got {point!r}")
            ref = PointRef.at(p)
        else:
            raise EditorError(f"the {role} needs a vertex, a point or a landmark")
        d = self.deformator()
        kw: dict = {role: ref}
        if role == "target":
            kw["amount"] = None  # target mode: the target gives the amount
            if d.prototype is None and d.kind != "pull":
                kw["prototype"] = PointRef(vertex=self._central_vertex(d))
        return self._change(f"set {role}", **kw)

    def clear_point(self, role: str) -> Deformator:
        """Remove a control point.  Removing the target goes to direct mode (the amount the
        target gave at the rest pose is kept, so nothing jumps)."""
        d = self.deformator()
        if role == "target":
            if d.kind == "pull":
                raise EditorError(f"{self._where()}: a pull always needs a target")
            if d.direct:
                return d
            from olga import deform

            xp = deform.amount(d, deform.homogeneous(self.character.rest_vertices))
            kw: dict = {"target": None}
            if d.kind == "rotation":
                axis, angle = xp
                kw.update(axis=tuple(float(a) for a in axis), amount=math.degrees(angle))
            else:
                kw["amount"] = tuple(float(a) for a in xp)
            return self._change("target none (direct mode)", **kw)
        if role == "pivot" and d.kind in ("rotation", "scaling"):
            raise EditorError(f"{self._where()}: a {d.kind} needs a pivot")
        if role == "prototype" and not d.direct and d.kind != "pull":
            raise EditorError(f"{self._where()}: a {d.kind} with a target needs a prototype")
        return self._change(f"{role} none", **{role: None})

    def _vertex(self, v) -> int:
        i = int(v)
        if not 0 <= i < self.n:
            raise EditorError(f"vertex {i} out of range (the mesh has {self.n} vertices)")
        return i

    # ------------------------------------------------------------------ landmarks

    def set_landmark(self, name: str, vertex: int) -> None:
        """Name a vertex; control points that use the landmark move with it."""
        name = _check_name(name, "landmark")
        v = self._vertex(vertex)
        landmarks = dict(self.character.landmarks)
        landmarks[name] = v
        params = [self._retarget(p, name, v) for p in self.character.parameters]
        with self._edit(f"landmark {name} = vertex {v}"):
            self._set_character(params, landmarks)

    def delete_landmark(self, name: str) -> None:
        if name not in self.character.landmarks:
            raise EditorError(f"no landmark named {name!r}")
        landmarks = {k: v for k, v in self.character.landmarks.items() if k != name}
        params = [self._retarget(p, name, None) for p in self.character.parameters]
        with self._edit(f"delete landmark {name}"):
            self._set_character(params, landmarks)

    @staticmethod
    def _retarget(p: Parameter, name: str, vertex: int | None) -> Parameter:
        """``p`` with control points naming landmark ``name`` moved to ``vertex`` (None: they
        keep their vertex, without the name)."""
        defs = []
        for d in p.deformators:
            kw = {}
            for role in ROLES:
                ref = getattr(d, role)
                if ref is not None and ref.landmark == name:
                    kw[role] = (PointRef(vertex=ref.vertex) if vertex is None
                                else PointRef(vertex=vertex, landmark=name))
            defs.append(copy_deformator(d, **kw) if kw else d)
        return copy_parameter(p, deformators=defs)

    # ------------------------------------------------------------------ selection

    def _apply_selection(self, label: str, mask: np.ndarray, mode: str = "replace") -> int:
        if mode not in MODES:
            raise EditorError(f"bad selection mode {mode!r}, expected one of {', '.join(MODES)}")
        mask = np.asarray(mask, dtype=bool)
        if mode == "add":
            new = self.selection | mask
        elif mode == "remove":
            new = self.selection & ~mask
        else:
            new = mask.copy()
        with self._edit(label, document=False):
            self.selection = new
        return int(new.sum())

    def select_vertices(self, indices, mode: str = "replace") -> int:
        mask = np.zeros(self.n, dtype=bool)
        mask[[self._vertex(i) for i in indices]] = True
        return self._apply_selection("select vertices", mask, mode)

    def select_all(self) -> int:
        return self._apply_selection("select all", self.visible_mask())

    def select_none(self) -> int:
        return self._apply_selection("select none", np.zeros(self.n, dtype=bool))

    def select_invert(self) -> int:
        return self._apply_selection("invert selection", self.visible_mask() & ~self.selection)

    def select_part(self, name: str, mode: str = "replace") -> int:
        mask = np.zeros(self.n, dtype=bool)
        mask[self.character.part_vertices(name)] = True
        return self._apply_selection(f"select part {name}", mask, mode)

    def select_influence(self, mode: str = "replace") -> int:
        d = self.deformator()
        mask = np.zeros(self.n, dtype=bool)
        mask[d.indices[d.weights > 0]] = True
        return self._apply_selection("select influence", mask, mode)

    def grow_selection(self, steps: int = 1) -> int:
        return self._apply_selection("grow selection", meshops.grow(self.selection, self.edges(), steps))

    def shrink_selection(self, steps: int = 1) -> int:
        return self._apply_selection("shrink selection", meshops.shrink(self.selection, self.edges(), steps))

    def select_pick(self, x: float, y: float, mode: str = "replace") -> int | None:
        """Select the vertex nearest to where the ray through pixel (x, y) meets the mesh."""
        hit = self.pick(x, y)
        if hit is None:
            return None
        self.select_vertices([hit[2]], mode)
        return hit[2]

    def select_rect(self, x0: float, y0: float, x1: float, y1: float, mode: str = "replace",
                    through: bool = False) -> int:
        """Select the vertices whose projection lies in the rectangle; unless ``through``, only
        those facing the camera."""
        cam = self.require_camera()
        w, h = self.view_size
        v = self.vertices()
        px = cam.project(v, w, h)
        mask = meshops.in_rectangle(px, x0, y0, x1, y1) & self.visible_mask()
        if not through:
            nrm = self.character.normals(v)
            facing = np.einsum("ij,ij->i", nrm, cam.eye[None, :] - v) > 0
            mask &= facing
        return self._apply_selection("select rectangle", mask, mode)

    def selected(self) -> np.ndarray:
        return np.nonzero(self.selection)[0]

    # ------------------------------------------------------------------ picking

    def require_camera(self):
        if self.camera is None:
            self.reset_camera()
        return self.camera

    def reset_camera(self, preset: str = "face", yaw: float = 0.0) -> None:
        from olga.render.camera import Camera

        w, h = self.view_size
        self.camera = Camera.preset(preset, self.character, aspect=w / h)
        self.camera.yaw = yaw
        self.notify("view")

    def ray(self, x: float, y: float):
        w, h = self.view_size
        return self.require_camera().ray(x, y, w, h)

    def pick(self, x: float, y: float):
        """``(point (3,), triangle, vertex)`` under pixel (x, y) on the shown pose, or None."""
        o, d = self.ray(x, y)
        return meshops.pick(o, d, self.vertices(), self.visible_triangles())

    def pick_inside(self, x: float, y: float):
        o, d = self.ray(x, y)
        return meshops.pick_inside(o, d, self.vertices(), self.visible_triangles())

    def rest_point(self, vertex: int) -> tuple[float, float, float]:
        return tuple(float(c) for c in self.character.rest_vertices[vertex])

    # ------------------------------------------------------------------ weights

    def weights(self) -> np.ndarray:
        """The current deformator's weights, dense ``(n,) float32``."""
        d = self.deformator()
        w = np.zeros(self.n, dtype=np.float32)
        w[d.indices] = d.weights
        return w

    def _put_weights(self, dense: np.ndarray) -> None:
        w = np.clip(np.nan_to_num(np.asarray(dense, dtype=np.float32)), 0.0, 1.0)
        idx = np.nonzero(w >= _MIN_WEIGHT)[0]
        d = self.deformator()
        self._put_deformator(copy_deformator(d, indices=idx, weights=w[idx]))

    def set_weights(self, value: float) -> int:
        """Set the weight of every selected vertex to ``value`` in [0, 1] (0 removes them)."""
        value = float(value)
        if not 0.0 <= value <= 1.0:
            raise EditorError(f"a weight lies in [0, 1], got {value:g}")
        if not self.selection.any():
            raise EditorError("no vertices selected")
        w = self.weights()
        w[self.selection] = value
        with self._edit(f"set weights {value:g}"):
            self._put_weights(w)
        return int(self.selection.sum())

    def set_weight_list(self, pairs: dict[int, float]) -> None:
        """Set weights of some vertices (``{vertex: weight}``) as one edit."""
        w = self.weights()
        for v, x in pairs.items():
            w[self._vertex(v)] = float(x)
        with self._edit("set weights"):
            self._put_weights(w)

    def weights_falloff(self, centre, radius: float, falloff: str = "smooth") -> int:
        """Weights of the selected vertices (all vertices if none is selected) from their rest
        distance to ``centre``: falloff(d / radius).  Vertices outside the radius get 0."""
        radius = _positive(radius, "radius")
        c = np.asarray(centre, dtype=np.float64).reshape(3)
        dist = np.linalg.norm(self.character.rest_vertices - c, axis=1)
        f = _falloff(dist / radius, falloff)
        mask = self.selection if self.selection.any() else np.ones(self.n, dtype=bool)
        w = self.weights()
        w[mask] = f[mask]
        with self._edit(f"weights falloff r={radius:g}"):
            self._put_weights(w)
        return int((f[mask] > 0).sum())

    def configure_brush(self, radius=None, strength=None, falloff=None, mode=None, distance=None,
                        selection_only=None) -> Brush:
        b = self.brush
        if radius is not None:
            b.radius = _positive(radius, "brush radius")
        if strength is not None:
            s = float(strength)
            if not 0.0 < s <= 1.0:
                raise EditorError(f"brush strength lies in (0, 1], got {s:g}")
            b.strength = s
        if falloff is not None:
            _falloff(np.zeros(1), falloff)
            b.falloff = falloff
        if mode is not None:
            if mode not in BRUSH_MODES:
                raise EditorError(f"bad brush mode {mode!r}, expected one of {', '.join(BRUSH_MODES)}")
            b.mode = mode
        if selection_only is not None:
            b.selection_only = bool(selection_only)
        if distance is not None:
            if distance not in DISTANCES:
                raise EditorError(f"bad brush distance {distance!r}, expected surface or straight")
            b.distance = distance
        self.notify("brush")
        return b

    def begin_stroke(self) -> None:
        """Start a brush stroke: its dabs make one undo step (ended by :meth:`end_stroke`)."""
        self.end_stroke()
        self.deformator()
        self._stroke = ("brush stroke", self.snapshot())

    def end_stroke(self) -> bool:
        if self._stroke is None:
            return False
        label, before = self._stroke
        self._stroke = None
        if before.doc_id == self.doc_id:
            return False  # no dab changed anything
        self.undo_stack.append((label, before))
        self.redo_stack.clear()
        self.notify("character")
        return True

    def brush_distance(self, centre, seeds=None) -> np.ndarray:
        """Distance ``(n,) float64`` of every vertex of the shown pose from a brush centre
        ``(3,)`` mm, as the brush measures it (``inf`` where it cannot reach): over the surface
        from ``seeds`` (the corners of the triangle under the centre; default its nearest
        shown vertex), or in a straight line."""
        b = self.brush
        c = np.asarray(centre, dtype=np.float64).reshape(3)
        v = self.vertices()
        visible = self.visible_mask()
        if b.distance == "straight":
            dist = np.linalg.norm(v - c, axis=1)
            dist[~visible] = np.inf
            return dist
        if seeds is None:
            shown = np.nonzero(visible)[0]
            if shown.size == 0:
                return np.full(self.n, np.inf)
            seeds = shown[[int(np.argmin(np.linalg.norm(v[shown] - c, axis=1)))]]
        return meshops.surface_distance(v, self.edges(), c, seeds, b.radius, visible)

    def dab(self, centre, seeds=None) -> int:
        """One dab of the brush at ``centre (3,)`` mm (on the shown pose; the weights are
        painted on the vertices the brush covers there; ``seeds``: see
        :meth:`brush_distance`).  Returns how many vertices it touched."""
        b = self.brush
        dist = self.brush_distance(centre, seeds)
        f = meshops.falloff(np.minimum(dist / b.radius, 1.0), b.falloff) * np.float32(b.strength)
        if b.selection_only:
            f[~self.selection] = 0.0
        touched = f > 0
        if not touched.any():
            return 0
        w = self.weights()
        if b.mode == "add":
            w = w + f
        elif b.mode == "subtract":
            w = w - f
        else:
            w = w + f * (meshops.smooth(w, self.edges()) - w)
        single = self._stroke is None
        if single:
            self.begin_stroke()
        self._put_weights(w)
        self.doc_id = next(self._ids)
        self.last_edit = time.monotonic()
        if single:
            self.end_stroke()
        else:
            self.notify("weights")
        return int(touched.sum())

    def dab_pixel(self, x: float, y: float) -> int:
        """A dab where the ray through pixel (x, y) meets the mesh (0 if it misses)."""
        hit = self.pick(x, y)
        if hit is None:
            return 0
        return self.dab(hit[0], self.visible_triangles()[hit[1]])

    # ------------------------------------------------------------------ mirror

    def mirror_map(self) -> np.ndarray:
        if self._mirror is None:
            self._mirror = meshops.mirror_map(self.character.rest_vertices)
        return self._mirror

    def _mirror_vertex(self, v: int) -> int:
        m = int(self.mirror_map()[v])
        if m < 0:
            raise EditorError(f"vertex {v} has no mirror vertex (x -> -x): is the mesh symmetric?")
        return m

    def mirror_weights(self, source: str = "left") -> int:
        """Make the current deformator's weights symmetric: vertices on the other side take the
        weight of their mirror vertex on the ``source`` side (left is +X)."""
        if source not in ("left", "right"):
            raise EditorError(f"mirror from left or right, got {source!r}")
        m = self.mirror_map()
        x = self.character.rest_vertices[:, 0]
        w = self.weights()
        dest = (x < 0) if source == "left" else (x > 0)
        dest &= m >= 0
        w[dest] = w[m[dest]]
        with self._edit(f"mirror weights from {source}"):
            self._put_weights(w)
        return int(dest.sum())

    def _mirrored(self, d: Deformator) -> Deformator:
        m = self.mirror_map()
        src = d.indices[m[d.indices] >= 0]
        dest = m[src]
        w = np.zeros(self.n, dtype=np.float32)
        w[dest] = d.weights[np.searchsorted(d.indices, src)]
        idx = np.nonzero(w > 0)[0]

        def ref(r):
            if r is None:
                return None
            if r.vertex is not None:
                return PointRef(vertex=self._mirror_vertex(r.vertex))
            return PointRef.at(meshops.mirror_point(r.point))

        kw = dict(indices=idx, weights=w[idx], pivot=ref(d.pivot), prototype=ref(d.prototype),
                  target=ref(d.target), name=_mirror_name(d.name))
        if d.axis is not None:
            kw["axis"] = (meshops.mirror_axis(d.axis) if d.kind == "rotation"
                          else meshops.mirror_point(d.axis))
        if d.direct and d.kind == "translation":
            kw["amount"] = meshops.mirror_point(d.amount)
        return copy_deformator(d, **kw)

    def mirror_deformator(self) -> Deformator:
        """Add the mirror image (x -> -x) of the current deformator to its parameter."""
        p = self.param()
        new = self._mirrored(self.deformator())
        with self._edit(f"mirror deformator of {p.name}"):
            self._replace_parameters([copy_parameter(q, deformators=[*q.deformators, new])
                                      if q is p else q for q in self.character.parameters])
            self.current_def = len(p.deformators)
        return new

    def mirror_parameter(self, new_name: str) -> Parameter:
        """A new parameter right after the current one, every deformator mirrored (e.g. a
        left smile made into a right smile)."""
        p = self.param()
        new_name = _check_name(new_name, "parameter")
        if self.character.has_param(new_name):
            raise EditorError(f"there is already a parameter {new_name}")
        q = copy_parameter(p, name=new_name, deformators=[self._mirrored(d) for d in p.deformators])
        params = list(self.character.parameters)
        params.insert(params.index(p) + 1, q)
        with self._edit(f"mirror parameter {p.name} as {new_name}"):
            self._replace_parameters(params)
            self.current_param = new_name
            self.current_def = 0 if q.deformators else None
        return q

    # ------------------------------------------------------------------ preview pose

    def set_value(self, name: str, value: float) -> float:
        """The preview value of a parameter (clamped to its range); not an edit."""
        p = self.param(name)
        v = p.clamp(float(value))
        if self.session.mixer.base.get(p.name) != v or self.session.mixer.channels(p.name):
            self.session.set_value(p.name, v)  # the session tells the listeners
        return v

    def reset_values(self) -> None:
        """Every parameter at its neutral value; what plays (trajectories, speech) stops."""
        self.session.mixer.reset()
        self.session.changed()

    def value(self, name: str) -> float:
        p = self.param(name)
        return self.session.values.get(p.name, p.neutral)

    # ------------------------------------------------------------------ files

    def save(self, path: str | Path | None = None) -> Path:
        """Save to ``path`` (or the file it came from), atomically; the recovery file goes."""
        from olga import charfile

        self.end_stroke()
        if path is None:
            if self.path is None:
                raise EditorError(f"{self.source} was imported: save it as a character file "
                                  "(olga::edit::save FILE.glb)")
            path = self.path
        path = Path(path).expanduser()
        if path.suffix.lower() != ".glb":
            raise EditorError(f"{path}: a character file is glTF binary: use the .glb suffix")
        old_recovery = self.recovery_path()
        charfile.save(self.character, path)
        self.path = path
        self.saved_doc_id = self.doc_id
        for rec in {old_recovery, self.recovery_path()}:
            _unlink(rec)
        self.recovered_doc_id = self.doc_id
        self.notify("file")
        return path

    def recovery_path(self) -> Path:
        return recovery_path(self.path if self.path is not None else self.source)

    def autosave_due(self, now: float | None = None, delay: float = AUTOSAVE_DELAY) -> bool:
        """Whether the recovery file should be written now: unsaved edits not yet in it, the
        last one at least ``delay`` seconds ago (no stroke under way)."""
        if self._stroke is not None or self.recovered_doc_id == self.doc_id:
            return False
        if not self.dirty:
            return False
        now = time.monotonic() if now is None else now
        return self.last_edit is None or now - self.last_edit >= delay

    def autosave(self, now: float | None = None, delay: float = AUTOSAVE_DELAY) -> Path | None:
        """What the window's timer calls: write the recovery file when due (returns its path);
        when the edits were undone back to the saved state, remove the stale one instead."""
        if self._stroke is not None or self.recovered_doc_id == self.doc_id:
            return None
        now = time.monotonic() if now is None else now
        if self.last_edit is not None and now - self.last_edit < delay:
            return None
        if not self.dirty:
            self.discard_recovery()
            self.recovered_doc_id = self.doc_id
            return None
        return self.write_recovery()

    def write_recovery(self) -> Path:
        """Write the unsaved state to the recovery file (atomically)."""
        from olga import charfile

        c = self.character
        meta = dict(c.metadata)
        meta["olga_editor"] = {"source": str(self.source) if self.source else None,
                               "path": str(self.path) if self.path else None,
                               "current_param": self.current_param, "current_def": self.current_def,
                               "time": time.time()}
        kept = Character(c.name, c.rest_vertices, c.triangles, c.parts, c.parameters, c.landmarks,
                         c.joints, c.vertex_colors, meta)
        rec = self.recovery_path()
        try:
            charfile.atomic_write(rec, charfile.to_bytes(kept))
        except OSError:
            rec = _cache_recovery(self.path if self.path is not None else self.source)
            rec.parent.mkdir(parents=True, exist_ok=True)
            charfile.atomic_write(rec, charfile.to_bytes(kept))
        self.recovered_doc_id = self.doc_id
        return rec

    def discard_recovery(self) -> None:
        """Remove the recovery file (a clean quit: the user chose not to keep the edits)."""
        _unlink(self.recovery_path())
        _unlink(_cache_recovery(self.path if self.path is not None else self.source))

    # ------------------------------------------------------------------ description

    def info(self) -> dict:
        return {
            "file": str(self.path) if self.path else "",
            "source": str(self.source) if self.source else "",
            "dirty": self.dirty,
            "vertices": self.n,
            "selected": int(self.selection.sum()),
            "parameter": self.current_param or "",
            "deformator": "" if self.current_def is None else self.current_def,
            "undo": len(self.undo_stack),
            "redo": len(self.redo_stack),
        }

    def describe_deformator(self, d: Deformator | None = None) -> dict:
        d = d or self.deformator()

        def ref(r):
            if r is None:
                return ""
            if r.landmark is not None:
                return {"landmark": r.landmark, "vertex": r.vertex}
            if r.vertex is not None:
                return {"vertex": r.vertex}
            return {"point": [round(float(c), 4) for c in r.point]}

        amount = d.amount if d.amount is None or np.ndim(d.amount) == 0 else list(d.amount)
        return {"name": d.name, "type": d.kind, "mode": "direct" if d.direct else "target",
                "influence": int(d.indices.size), "pivot": ref(d.pivot),
                "prototype": ref(d.prototype), "target": ref(d.target),
                "axis": [round(float(a), 6) for a in d.axis] if d.axis is not None else "",
                "axes": [int(a) for a in d.axes], "amount": "" if amount is None else amount,
                "drive": list(d.drive)}

    def control_points(self) -> dict[str, tuple[float, float, float]]:
        """Where the current deformator's control points are on the shown pose."""
        try:
            d = self.deformator()
        except EditorError:
            return {}
        v = self.vertices()
        return {role: getattr(d, role).resolve(v) for role in ROLES if getattr(d, role) is not None}


# ---------------------------------------------------------------------------- helpers


def recovery_path(path) -> Path:
    """Where the recovery file of ``path`` lives: next to it."""
    path = Path(path).expanduser().absolute()
    return path.with_name(path.name + RECOVERY_SUFFIX)


def _cache_recovery(path) -> Path:
    """The fallback place of the recovery file: ``~/.cache/olga/recovery/``."""
    path = Path(path).expanduser().absolute()
    key = hashlib.sha1(str(path).encode()).hexdigest()[:16]
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "olga" / "recovery"
    return base / f"{path.name}.{key}{RECOVERY_SUFFIX}"


def discard_recovery_for(path) -> list[Path]:
    """Remove the recovery files left for ``path`` (the user declined to restore them);
    returns those removed."""
    removed = []
    for rec in (recovery_path(path), _cache_recovery(path)):
        if rec.exists():
            _unlink(rec)
            removed.append(rec)
    return removed


def recovery_for(path) -> Path | None:
    """The recovery file left for ``path`` (next to it, or in the cache), or None."""
    for rec in (recovery_path(path), _cache_recovery(path)):
        if rec.exists():
            return rec
    return None


def _is_olga_file(path: Path) -> bool:
    """Whether a .glb is an Olga character (else it is imported as a plain glTF mesh)."""
    from olga import charfile

    try:
        doc, _ = charfile.parse_glb(path, path.read_bytes())
    except Exception:
        return False
    return "olga" in (doc.get("extras") or {})


def _unlink(path: Path) -> None:
    try:
        path.unlink()
    except FileNotFoundError:
        pass


def _check_name(name: str, what: str) -> str:
    name = str(name).strip()
    if not name or any(c.isspace() for c in name) or any(c in name for c in "{}[]$\"\\"):
        raise EditorError(f"{what} name {name!r}: use letters, digits, _ and - (no spaces)")
    return name


def _index(i, n: int, what: str) -> int:
    i = int(i)
    if i < 0:
        i += n
    if not 0 <= i < n:
        raise EditorError(f"{what}: index {i} out of range (0 .. {n - 1})")
    return i


def _positive(x, what: str) -> float:
    x = float(x)
    if not (math.isfinite(x) and x > 0):
        raise EditorError(f"{what} must be a positive number of mm, got {x:g}")
    return x


def _falloff(t, kind: str) -> np.ndarray:
    try:
        return meshops.falloff(t, kind)
    except ValueError as exc:
        raise EditorError(str(exc)) from None


def _mirror_name(name: str) -> str:
    for a, b in (("left", "right"), ("right", "left"), ("_l", "_r"), ("_r", "_l")):
        if name.endswith(a):
            return name[: -len(a)] + b
    return name + "_mirror" if name else ""
