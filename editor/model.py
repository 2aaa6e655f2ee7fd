"""The editor's widget-free model: :class:`EditorSession`, a façade over its parts.

It holds the character being edited, the selection, the current parameter and deformator, a
preview pose and the view (camera, hidden parts); what the editor does to them lives in one
module per concern, each a part of the session that it delegates to:

==========================  =====================  ==============================================
part (attribute)            module                 what
==========================  =====================  ==============================================
``edits``                   ``editor.history``     undo/redo steps, strokes, dirty tracking
``selecting``               ``editor.selection``   the selection, shown parts, picking pixels
``params``                  ``editor.parameters``  parameters, the character's name/description
``defs``                    ``editor.deformators`` deformators and their control points
``marks``                   ``editor.landmarks``   landmarks
``painting``                ``editor.brush``       weights: set, falloff, the brush
``mirroring``               ``editor.mirror``      left/right mirroring
``files``                   ``editor.files``       opening, saving, the recovery file
==========================  =====================  ==============================================

A new editor action goes into the part it belongs to (or a new part module), gets a one-line
method here, and a Tcl command in ``editor.commands``.  Every change of the character or of
the selection is an edit (``with self.edits.edit(label): ...``), which makes it undoable; the
character is replaced, never written in place: :meth:`EditorSession.put_character` is the one
place a new character goes on stage.

Conventions: millimetres, degrees, +Y up, the character looks towards +Z, +X is its left.
Pixel coordinates are Tk's, in a view of ``view_size`` pixels.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from editor import meshops
from editor.brush import BRUSH_MODES, DISTANCES, Brush, Weights
from editor.checks import EditorError
from editor.deformators import ROLES, Deformators
from editor.files import (
    AUTOSAVE_DELAY,
    AUTOSAVE_INTERVAL,
    RECOVERY_SUFFIX,
    FileChangedError,
    Files,
    clean_stale_temporaries,
    discard_recovery_for,
    open_character,
    recovery_for,
    recovery_path,
)
from editor.history import History, State, copy_deformator, copy_parameter
from editor.landmarks import Landmarks
from editor.mirror import Mirror
from editor.parameters import Parameters
from editor.selection import MODES, Selection
from olga.character import Character, Parameter
from olga.deform import Deformator
from olga.session import Session

__all__ = ["AUTOSAVE_DELAY", "AUTOSAVE_INTERVAL", "BRUSH_MODES", "FileChangedError", "DISTANCES", "MODES", "RECOVERY_SUFFIX", "ROLES",
           "Brush", "EditorError", "EditorSession", "State", "copy_deformator", "copy_parameter",
           "discard_recovery_for", "recovery_for", "recovery_path"]


class EditorSession:
    """The character being edited and everything the editor does to it.

    ``path``: the character file saves go to (None for an imported mesh: Save As);
    ``source``: the file that was opened (the mesh for an import)."""

    def __init__(self, character: Character, path: str | Path | None = None,
                 source: str | Path | None = None, session: Session | None = None):
        self.character = character
        #: the toolkit's session on the character being edited: its mixer holds the pose shown
        #: (the sliders' values, and whatever olga::param, olga::traj, olga::say play)
        self.session = session if session is not None else Session()
        self.session.set_character(character, path)
        self.session.change_listeners.append(self._session_changed)
        self.path = Path(path) if path is not None else None
        self.source = Path(source) if source is not None else self.path
        self.selection = np.zeros(character.n_vertices, dtype=bool)
        first = character.parameters[0] if character.parameters else None
        self.current_param: str | None = first.name if first else None
        self.current_def: int | None = 0 if first and first.deformators else None
        self.hidden: set[str] = set()
        self.wireframe = False
        self.overlay = "weights"
        self.brush_cursor: tuple[float, float, float] | None = None  # where the brush is
        self.view_size = (800, 600)
        self.listeners: list[Callable[[str], object]] = []
        self.messages: list[str] = []
        #: why a recovery file asked for could not be restored (None: no problem)
        self.recovery_problem: str | None = None
        self._edges: np.ndarray | None = None
        self._eval_key: tuple | None = None
        self._eval: np.ndarray | None = None
        # the parts
        self.edits = History(self)
        self.selecting = Selection(self)
        self.params = Parameters(self)
        self.defs = Deformators(self)
        self.marks = Landmarks(self)
        self.painting = Weights(self, Brush(radius=round(0.06 * self.size(), 1) or 1.0))
        self.mirroring = Mirror(self)
        self.files = Files(self)

    # ------------------------------------------------------------------ opening

    @classmethod
    def open(cls, path, recover: bool | None = False, session: Session | None = None,
             scale: float | None = None) -> EditorSession:
        """Open a character file (.glb) or import any mesh trimesh reads; ``session``: the
        toolkit session to put it on stage in (default: a new one).

        A recovery file a crashed editor left is restored when ``recover`` is True (one that
        cannot be read is reported in ``messages`` and ``recovery_problem`` and kept: the file
        opens as saved), left alone when False; with None the caller asks first
        (:func:`recovery_for` finds it) and ``messages`` say how to restore it.  Temporary
        files that killed editors left next to the file are removed.  ``scale``: the factor
        from an imported mesh's units to mm (default: guessed from its width, with a warning)."""
        path = Path(path).expanduser()
        if not path.exists():
            raise EditorError(f"{path}: no such file")
        character, is_character_file, messages = open_character(path, scale)
        editor = cls(character, path if is_character_file else None, path, session)
        editor.messages += messages
        # the normal solver (scipy) is what writing a character file needs first: load it now,
        # not in the middle of the first autosave
        character.normals(character.rest_vertices)
        for tmp in clean_stale_temporaries(path):
            editor.messages.append(f"removed {tmp.name}, left by an editor killed while writing")
        rec = recovery_for(path)
        if rec is not None and recover:
            editor.files.recover_leftovers(path)
        elif rec is not None and recover is None:
            editor.messages.append(
                f"a recovery file exists: {rec} (unsaved edits of an editor that did not close "
                f"properly): restore it with olga edit {path} --recover (or olga::edit::open "
                "FILE -recover), ignore it with --no-recover")
        return editor

    # ------------------------------------------------------------------ the session and listeners

    def _session_changed(self) -> None:
        self.notify("values")

    def detach(self) -> None:
        """Stop listening to the session (another editor session takes it over)."""
        if self._session_changed in self.session.change_listeners:
            self.session.change_listeners.remove(self._session_changed)
        self.files.release()

    def attach(self) -> None:
        """Put this character back on stage and listen to the session again."""
        self.files.hold()
        if self.session.character is not self.character:
            self.session.set_character(self.character, self.path)
        if self._session_changed not in self.session.change_listeners:
            self.session.change_listeners.append(self._session_changed)

    def notify(self, what: str) -> None:
        """Tell the listeners (the window) what changed: ``character``, ``selection``,
        ``values``, ``view``, ``current``, ``file``, ``weights``, ``brush``."""
        for listener in list(self.listeners):
            listener(what)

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

    # ------------------------------------------------------------------ the character

    def put_character(self, character: Character) -> None:
        """Make ``character`` (a changed copy of the one edited) the character shown and
        edited; inside an edit, so that it can be undone."""
        old = self.character
        self.character = character
        if character.triangles is not old.triangles or character.rest_vertices is not old.rest_vertices:
            self._edges = None
            self.mirroring.forget()
        self._eval_key = None
        self.session.update_character(character)

    @property
    def n(self) -> int:
        return self.character.n_vertices

    def size(self) -> float:
        """The diagonal of the rest mesh's bounding box, mm."""
        lo, hi = self.character.bounds()
        return float(np.linalg.norm(hi - lo))

    def check_vertex(self, v) -> int:
        """``v`` as a vertex number of the mesh, or an :class:`EditorError`."""
        i = int(v)
        if not 0 <= i < self.n:
            raise EditorError(f"vertex {i} out of range (the mesh has {self.n} vertices)")
        return i

    def vertices(self) -> np.ndarray:
        """The deformed vertices ``(n, 3) float32`` of the preview pose (cached)."""
        values = self.session.values
        key = (self.edits.doc_id, tuple(values.items()))
        if key != self._eval_key or self._eval is None:
            self._eval = self.character.evaluate(values)
            self._eval_key = key
        return self._eval

    def show_tick(self, vertices: np.ndarray, values: dict[str, float]) -> None:
        """The session ticked (the animation loop) to ``values``, deforming to ``vertices``:
        keep them as the shown pose rather than evaluating again."""
        self._eval = vertices
        self._eval_key = (self.edits.doc_id, tuple(values.items()))

    def edges(self) -> np.ndarray:
        """The mesh's unique edges ``(e, 2)`` (cached)."""
        if self._edges is None:
            self._edges = meshops.edges(self.character.triangles)
        return self._edges

    def rest_point(self, vertex: int) -> tuple[float, float, float]:
        x, y, z = (float(c) for c in self.character.rest_vertices[vertex])
        return x, y, z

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

    # ------------------------------------------------------------------ the view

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

    # ------------------------------------------------------------------ preview pose (not edits)

    def set_value(self, name: str, value: float) -> float:
        """The preview value of a parameter (clamped to its range); not an edit."""
        p = self.param(name)
        v = p.clamp(float(value))
        mixer = self.session.require_mixer()
        if mixer.base.get(p.name) != v or mixer.channels(p.name):
            self.session.set_value(p.name, v)  # the session tells the listeners
        return v

    def reset_values(self) -> None:
        """Every parameter at its neutral value; what plays (trajectories, speech) stops."""
        self.session.require_mixer().reset()
        self.session.changed()

    def value(self, name: str) -> float:
        p = self.param(name)
        return self.session.values.get(p.name, p.neutral)

    # ------------------------------------------------------------------ history (editor.history)

    @property
    def undo_stack(self) -> list[tuple[str, State]]:
        return self.edits.undo_stack

    @property
    def redo_stack(self) -> list[tuple[str, State]]:
        return self.edits.redo_stack

    @property
    def doc_id(self) -> int:
        return self.edits.doc_id

    @property
    def dirty(self) -> bool:
        return self.edits.dirty

    def snapshot(self) -> State:
        return self.edits.snapshot()

    def undo(self) -> str:
        return self.edits.undo()

    def redo(self) -> str:
        return self.edits.redo()

    def history(self) -> dict:
        return self.edits.labels()

    # ------------------------------------------------------------------ parameters (editor.parameters)

    def param(self, name: str | None = None) -> Parameter:
        """The parameter ``name`` (default: the current one)."""
        name = name if name is not None else self.current_param
        if name is None:
            raise EditorError("no current parameter: create one with olga::edit::param create NAME")
        return self.character.param(name)

    def create_parameter(self, name: str, unit: str = "%", min: float | None = None,
                         max: float | None = None, neutral: float | None = None,
                         group: str = "other", description: str = "") -> Parameter:
        return self.params.create(name, unit, min, max, neutral, group, description)

    def configure_parameter(self, name: str, **changes) -> Parameter:
        return self.params.configure(name, **changes)

    def rename_parameter(self, old: str, new: str) -> None:
        self.params.rename(old, new)

    def delete_parameter(self, name: str) -> None:
        self.params.delete(name)

    def move_parameter(self, name: str, index: int) -> None:
        self.params.move(name, index)

    def set_current(self, name: str | None, deformator: int | None = None) -> None:
        self.params.set_current(name, deformator)

    def describe_character(self) -> dict:
        return self.params.describe_character()

    def set_character_info(self, name: str | None = None, description: str | None = None) -> dict:
        return self.params.set_character_info(name, description)

    # ------------------------------------------------------------------ deformators (editor.deformators)

    def deformator(self) -> Deformator:
        """The current deformator of the current parameter."""
        return self.defs.current()

    def add_deformator(self, kind: str, name: str = "") -> Deformator:
        return self.defs.add(kind, name)

    def delete_deformator(self, index: int | None = None) -> None:
        self.defs.delete(index)

    def move_deformator(self, index: int, to: int) -> None:
        self.defs.move(index, to)

    def rename_deformator(self, name: str) -> None:
        self.defs.rename(name)

    def set_kind(self, kind: str) -> Deformator:
        return self.defs.set_kind(kind)

    def set_drive(self, v0: float, v1: float) -> Deformator:
        return self.defs.set_drive(v0, v1)

    def set_amount(self, values: list[float]) -> Deformator:
        return self.defs.set_amount(values)

    def set_axis(self, axis: list[float] | None) -> Deformator:
        return self.defs.set_axis(axis)

    def set_axes(self, axes: list[bool]) -> Deformator:
        return self.defs.set_axes(axes)

    def set_point(self, role: str, vertex: int | None = None, point=None,
                  landmark: str | None = None) -> Deformator:
        return self.defs.set_point(role, vertex, point, landmark)

    def clear_point(self, role: str) -> Deformator:
        return self.defs.clear_point(role)

    def control_points(self) -> dict[str, tuple[float, float, float]]:
        return self.defs.control_points()

    def describe_deformator(self, d: Deformator | None = None) -> dict:
        return self.defs.describe(d)

    # ------------------------------------------------------------------ landmarks (editor.landmarks)

    def set_landmark(self, name: str, vertex: int) -> None:
        self.marks.set(name, vertex)

    def delete_landmark(self, name: str) -> None:
        self.marks.delete(name)

    # ------------------------------------------------------------------ selection (editor.selection)

    def selected(self) -> np.ndarray:
        """The selected vertex numbers, sorted."""
        return np.nonzero(self.selection)[0]

    def visible_triangles(self) -> np.ndarray:
        return self.selecting.visible_triangles()

    def visible_mask(self) -> np.ndarray:
        return self.selecting.visible_mask()

    def select_vertices(self, indices, mode: str = "replace") -> int:
        return self.selecting.vertices(indices, mode)

    def select_all(self) -> int:
        return self.selecting.all()

    def select_none(self) -> int:
        return self.selecting.none()

    def select_invert(self) -> int:
        return self.selecting.invert()

    def select_part(self, name: str, mode: str = "replace") -> int:
        return self.selecting.part(name, mode)

    def select_influence(self, mode: str = "replace") -> int:
        return self.selecting.influence(mode)

    def grow_selection(self, steps: int = 1) -> int:
        return self.selecting.grow(steps)

    def shrink_selection(self, steps: int = 1) -> int:
        return self.selecting.shrink(steps)

    def select_pick(self, x: float, y: float, mode: str = "replace") -> int | None:
        return self.selecting.pick(x, y, mode)

    def select_rect(self, x0: float, y0: float, x1: float, y1: float, mode: str = "replace",
                    through: bool = False) -> int:
        return self.selecting.rect(x0, y0, x1, y1, mode, through)

    def ray(self, x: float, y: float):
        return self.selecting.ray(x, y)

    def pick(self, x: float, y: float):
        """``(point (3,), triangle, vertex)`` under pixel (x, y) on the shown pose, or None."""
        return self.selecting.hit(x, y)

    def pick_inside(self, x: float, y: float):
        return self.selecting.inside(x, y)

    # ------------------------------------------------------------------ weights and brush (editor.brush)

    @property
    def brush(self) -> Brush:
        return self.painting.brush

    def weights(self) -> np.ndarray:
        """The current deformator's weights, dense ``(n,) float32``."""
        return self.painting.get()

    def set_weights(self, value: float) -> int:
        return self.painting.set_selected(value)

    def set_weight_list(self, pairs: dict[int, float]) -> None:
        self.painting.set_some(pairs)

    def weights_falloff(self, centre, radius: float, falloff: str = "smooth") -> int:
        return self.painting.falloff(centre, radius, falloff)

    def configure_brush(self, radius=None, strength=None, falloff=None, mode=None, distance=None,
                        selection_only=None) -> Brush:
        return self.painting.configure(radius, strength, falloff, mode, distance, selection_only)

    def begin_stroke(self) -> None:
        self.painting.begin_stroke()

    def end_stroke(self) -> bool:
        return self.edits.end_stroke()

    def brush_distance(self, centre, seeds=None) -> np.ndarray:
        return self.painting.distance(centre, seeds)

    def dab(self, centre, seeds=None) -> int:
        return self.painting.dab(centre, seeds)

    def dab_pixel(self, x: float, y: float) -> int:
        return self.painting.dab_pixel(x, y)

    # ------------------------------------------------------------------ mirror (editor.mirror)

    def mirror_map(self) -> np.ndarray:
        return self.mirroring.map()

    def mirror_weights(self, source: str = "left") -> int:
        return self.mirroring.weights(source)

    def mirror_deformator(self) -> Deformator:
        return self.mirroring.deformator()

    def mirror_parameter(self, new_name: str) -> Parameter:
        return self.mirroring.parameter(new_name)

    # ------------------------------------------------------------------ files (editor.files)

    def save(self, path: str | Path | None = None, force: bool = False) -> Path:
        return self.files.save(path, force)

    def changed_on_disk(self) -> bool:
        return self.files.changed_on_disk()

    def reload(self) -> None:
        """Load the file from disk again as one undoable edit (the edits before it stay in the
        history); the file's state is the saved state then.  A file whose mesh changed cannot
        be reloaded so: :class:`EditorError` (open it again)."""
        if self.path is None:
            raise EditorError(f"{self.source} was imported: there is no character file to reload")
        disk, is_character_file, _ = open_character(self.path)
        if (not is_character_file or disk.n_vertices != self.n
                or not np.array_equal(disk.triangles, self.character.triangles)
                or not np.array_equal(disk.rest_vertices, self.character.rest_vertices)):
            raise EditorError(f"{self.path}: its mesh changed on disk: open it again "
                              "(olga::edit::open -force FILE; your edits stay in the recovery file)")
        with self.edits.edit("reload from disk"):
            self.put_character(self.character.replace(
                name=disk.name, parameters=disk.parameters, landmarks=disk.landmarks,
                parts=disk.parts, joints=disk.joints, vertex_colors=disk.vertex_colors,
                metadata=disk.metadata))
            if self.current_param is not None and not self.character.has_param(self.current_param):
                self.current_param = None
            if self.current_param is None:
                self.current_def = None
            else:
                k = len(self.character.param(self.current_param).deformators)
                self.current_def = None if not k else min(self.current_def or 0, k - 1)
        self.edits.mark_saved()
        self.files.reloaded()
        self.files.autosave(delay=0.0)  # saved state: this editor's recovery file goes
        self.notify("file")

    def recovery_path(self) -> Path:
        return self.files.recovery_path()

    def autosave_due(self, now: float | None = None, delay: float | None = None) -> bool:
        return self.files.autosave_due(now, delay)

    def autosave(self, now: float | None = None, delay: float | None = None) -> Path | None:
        return self.files.autosave(now, delay)

    def write_recovery(self) -> Path:
        return self.files.write_recovery()

    def discard_recovery(self) -> None:
        self.files.discard_recovery()

    def restore_recovery(self, rec: Path) -> None:
        self.files.restore_recovery(rec)
