"""Landmarks: named vertices of the character (``chin``, ``mouth_corner_left`` ...).

A control point may name a landmark; it then follows the landmark when it is moved to another
vertex, and keeps its vertex (without the name) when the landmark is deleted.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from editor.checks import EditorError, check_name
from editor.deformators import ROLES
from editor.history import copy_deformator, copy_parameter
from olga.character import Parameter
from olga.deform import PointRef

if TYPE_CHECKING:
    from editor.model import EditorSession


class Landmarks:
    """Naming and removing landmarks of an editor session."""

    def __init__(self, editor: EditorSession):
        self.editor = editor

    def set(self, name: str, vertex: int) -> None:
        """Name a vertex; control points that use the landmark move with it."""
        e = self.editor
        name = check_name(name, "landmark")
        v = e.check_vertex(vertex)
        landmarks = dict(e.character.landmarks)
        landmarks[name] = v
        params = [retarget(p, name, v) for p in e.character.parameters]
        with e.edits.edit(f"landmark {name} = vertex {v}"):
            e.put_character(e.character.with_parameters(params, landmarks))

    def delete(self, name: str) -> None:
        e = self.editor
        if name not in e.character.landmarks:
            raise EditorError(f"no landmark named {name!r}")
        landmarks = {k: v for k, v in e.character.landmarks.items() if k != name}
        params = [retarget(p, name, None) for p in e.character.parameters]
        with e.edits.edit(f"delete landmark {name}"):
            e.put_character(e.character.with_parameters(params, landmarks))


def retarget(p: Parameter, name: str, vertex: int | None) -> Parameter:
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
