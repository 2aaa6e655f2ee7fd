"""The undo history of an editor session: every edit is a step that records the complete
editable state before it, so undo and redo restore the model exactly, whatever the edit did.

A :class:`State` is a private copy of what an edit can change: the character's parameters
(with their deformators), landmarks, name, metadata and parts, the mesh arrays (shared, never
written in place: an edit of the mesh replaces them), the selection, and the current parameter
and deformator.  A brush stroke (many dabs) is one step: :meth:`History.begin_stroke` keeps
the state before its first dab and :meth:`History.end_stroke` makes the step.

Dirty tracking: every state of the character has an id (``doc_id``); the session is dirty while
it differs from that of the last save, so undoing back to the saved state is clean again.
The history is unlimited.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import time
from contextlib import contextmanager
from typing import TYPE_CHECKING

import numpy as np

from editor.checks import EditorError
from olga.character import Joint, Parameter, Part
from olga.deform import Deformator

if TYPE_CHECKING:
    from editor.model import EditorSession


def copy_deformator(d: Deformator, **changes) -> Deformator:
    """A new deformator equal to ``d`` with ``changes`` (checked: invalid raises ValueError)."""
    changes.setdefault("indices", d.indices.copy())
    changes.setdefault("weights", d.weights.copy())
    return dataclasses.replace(d, **changes)


def copy_parameter(p: Parameter, **changes) -> Parameter:
    """A new parameter equal to ``p`` with ``changes``, its deformators copied."""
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
    parts: list[Part] = dataclasses.field(default_factory=list)
    #: the mesh: ``rest_vertices``, ``triangles``, ``vertex_colors`` (shared arrays)
    mesh: tuple = ()
    joints: list[Joint] = dataclasses.field(default_factory=list)


class History:
    """The undo and redo stacks of an :class:`~editor.model.EditorSession` and its dirty state.

    ``undo_stack`` and ``redo_stack`` hold ``(label, State)``, oldest first."""

    def __init__(self, editor: EditorSession):
        self.editor = editor
        self._ids = itertools.count(1)
        self.doc_id = next(self._ids)
        self.saved_doc_id = self.doc_id if editor.path is not None else -1
        self.undo_stack: list[tuple[str, State]] = []
        self.redo_stack: list[tuple[str, State]] = []
        self.stroke: tuple[str, State] | None = None
        #: ``time.monotonic()`` of the last change of the character (None: none yet)
        self.last_edit: float | None = None

    @property
    def dirty(self) -> bool:
        return self.doc_id != self.saved_doc_id

    def changed(self) -> None:
        """The character changed (an edit, a dab): a new document id, now."""
        self.doc_id = next(self._ids)
        self.last_edit = time.monotonic()

    def mark_saved(self) -> None:
        self.saved_doc_id = self.doc_id

    # ------------------------------------------------------------------ states

    def snapshot(self) -> State:
        e = self.editor
        c = e.character
        return State([copy_parameter(p) for p in c.parameters], dict(c.landmarks),
                     e.selection.copy(), e.current_param, e.current_def, self.doc_id,
                     c.name, copy.deepcopy(c.metadata), [dataclasses.replace(p) for p in c.parts],
                     (c.rest_vertices, c.triangles, c.vertex_colors),
                     [dataclasses.replace(j) for j in c.joints])

    def restore(self, s: State) -> None:
        e = self.editor
        c = e.character
        rest, triangles, colors = s.mesh or (c.rest_vertices, c.triangles, c.vertex_colors)
        e.put_character(c.replace(
            name=s.name, parameters=[copy_parameter(p) for p in s.parameters],
            landmarks=dict(s.landmarks), metadata=copy.deepcopy(s.metadata),
            parts=[dataclasses.replace(p) for p in s.parts] or c.parts,
            joints=[dataclasses.replace(j) for j in s.joints] if s.mesh else c.joints,
            rest_vertices=rest, triangles=triangles, vertex_colors=colors))
        e.selection = s.selection.copy()
        e.current_param, e.current_def = s.current_param, s.current_def
        self.doc_id = s.doc_id

    # ------------------------------------------------------------------ steps

    @contextmanager
    def edit(self, label: str, document: bool = True):
        """One undoable step.  ``document``: whether it changes the character (selection-only
        steps do not make the session dirty).  An exception inside rolls the step back."""
        if self.stroke is not None and label != "stroke":
            self.end_stroke()
        before = self.snapshot()
        try:
            yield
        except BaseException:
            self.restore(before)
            raise
        if document:
            self.changed()
        self.undo_stack.append((label, before))
        self.redo_stack.clear()
        self.editor.notify("character" if document else "selection")
        if document:
            self.editor.files.changed()

    def undo(self) -> str:
        """Undo the last step; returns its label."""
        return self._move(self.undo_stack, self.redo_stack, "undo")

    def redo(self) -> str:
        """Redo the last undone step; returns its label."""
        return self._move(self.redo_stack, self.undo_stack, "redo")

    def _move(self, source: list, dest: list, what: str) -> str:
        self.end_stroke()
        if not source:
            raise EditorError(f"nothing to {what}")
        label, state = source.pop()
        dest.append((label, self.snapshot()))
        self.restore(state)
        self.last_edit = time.monotonic()
        self.editor.notify("character")
        self.editor.files.changed()
        return label

    def labels(self) -> dict:
        """``{"undo": [...], "redo": [...]}``: the steps' labels, oldest first."""
        return {"undo": [lb for lb, _ in self.undo_stack], "redo": [lb for lb, _ in self.redo_stack]}

    # ------------------------------------------------------------------ strokes

    def begin_stroke(self, label: str = "brush stroke") -> None:
        """Start a stroke: the changes until :meth:`end_stroke` are one step."""
        self.end_stroke()
        self.stroke = (label, self.snapshot())

    def end_stroke(self) -> bool:
        """End the stroke; returns whether it changed anything (then it is a step)."""
        if self.stroke is None:
            return False
        label, before = self.stroke
        self.stroke = None
        if before.doc_id == self.doc_id:
            return False  # no dab changed anything
        self.undo_stack.append((label, before))
        self.redo_stack.clear()
        self.editor.notify("character")
        return True
