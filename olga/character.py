"""The character: a mesh, its ordered parameters, joints and landmarks.

Stored data (what the character file holds) is kept apart from derived data (normal solver,
landmark look-ups), which can be thrown away and rebuilt.

Conventions: millimetres, +Y up, the character looks towards +Z, +X is its left; degrees.
``rest_vertices (n, 3) float32``; ``triangles (m, 3) uint32`` grouped by part, each part owning
the slice ``triangles[first:first + count]``.

Evaluation order is the order of ``parameters``: face and articulation first (occlusions after
the parameters whose result they must correct), then body joints from the leaves to the root
(fingers, wrist, elbow, shoulder, ..., neck), so each joint carries what hangs from it.  Control
points are resolved on the current positions, so a parameter defined by a target reaches it
whatever the parameters before it did.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from olga import deform
from olga.deform import Deformator
from olga.errors import ParameterError
from olga.geometry import NormalSolver

UNITS = {"deg": "degrees", "%": "percent of the target position", "mm": "millimetres"}
GROUPS = ("speech", "face", "body", "other")


@dataclass
class Part:
    """A named group of triangles with one material.  ``color`` is linear RGBA (glTF
    baseColorFactor); ``two_sided`` parts are drawn from both sides (lips, inside of the mouth)."""

    name: str
    first: int
    count: int
    color: tuple[float, float, float, float] = (0.8, 0.8, 0.8, 1.0)
    two_sided: bool = False
    roughness: float = 0.6


@dataclass
class Parameter:
    """A control parameter: value range, neutral value, and the deformators it drives."""

    name: str
    unit: str = "%"
    min: float = 0.0
    max: float = 100.0
    neutral: float = 0.0
    group: str = "other"
    description: str = ""
    deformators: list[Deformator] = field(default_factory=list)
    joint: str | None = None

    def check_value(self, value) -> float:
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"parameter {self.name}: {value!r} is not a number") from None
        if not math.isfinite(v):
            raise ParameterError(f"parameter {self.name}: value {value!r} is not finite")
        if v < self.min - 1e-9 or v > self.max + 1e-9:
            raise ParameterError(
                f"parameter {self.name}: {v:g} is outside its range "
                f"[{self.min:g}, {self.max:g}] {self.unit}"
            )
        return v

    def clamp(self, value: float) -> float:
        return min(max(float(value), self.min), self.max)


@dataclass
class Joint:
    """A rotational joint: a pivot in the rest pose and its parent in the hierarchy.  Its axes
    are parameters (``Parameter.joint == name``) of direct-mode rotation deformators."""

    name: str
    pivot: tuple[float, float, float]
    parent: str | None = None


#: what :meth:`Character.replace` may change: the constructor's arguments
_FIELDS = frozenset({"name", "rest_vertices", "triangles", "parts", "parameters", "landmarks",
                     "joints", "vertex_colors", "metadata"})


class Character:
    """A mesh plus its ordered parameters and named landmarks.  See the module docstring."""

    def __init__(
        self,
        name: str,
        rest_vertices,
        triangles,
        parts: list[Part],
        parameters: list[Parameter] | None = None,
        landmarks: Mapping[str, int] | None = None,
        joints: list[Joint] | None = None,
        vertex_colors=None,
        metadata: Mapping | None = None,
        *,
        _checked: frozenset[int] = frozenset(),
    ):
        self.name = name
        self.rest_vertices = _rows(rest_vertices, np.float32, 3)
        self.triangles = _rows(triangles, np.uint32, 3)
        self.parts = list(parts)
        self.parameters = list(parameters or [])
        self.landmarks = dict(landmarks or {})
        self.joints = list(joints or [])
        self.vertex_colors = (
            None
            if vertex_colors is None
            else np.ascontiguousarray(vertex_colors, dtype=np.float32).reshape(-1, 4)
        )
        self.metadata = dict(metadata or {})
        problem = self.problem(_checked)
        if problem:
            raise ValueError(problem)
        self._by_name = {p.name: p for p in self.parameters}
        self._normals: NormalSolver | None = None
        self._rest4: np.ndarray | None = None
        self._plan = None  # (deformator ids, olga.deformplan.Plan)

    # ------------------------------------------------------------------ changed copies

    def replace(self, **changes) -> Character:
        """A new character equal to this one with ``changes`` (any constructor argument:
        ``name``, ``parameters``, ``landmarks``, ``parts``, ``joints``, ``vertex_colors``,
        ``metadata``, ``rest_vertices``, ``triangles``); checked like a new one (ValueError).

        Nothing of this character is modified (its lists and dicts are copied, arrays shared:
        no one writes them in place).  The derived data (normal solver, homogeneous rest
        positions) is kept when the mesh it depends on is unchanged, so an editor that makes a
        new character per edit does not rebuild it."""
        unknown = set(changes) - _FIELDS
        if unknown:
            raise TypeError(f"Character.replace: unknown field(s) {', '.join(sorted(unknown))}")
        # a deformator of this character was checked when it was made; its vertices are
        # checked again against the (maybe new) mesh
        checked = frozenset(id(d) for p in self.parameters for d in p.deformators)
        new = Character(
            changes.get("name", self.name),
            changes.get("rest_vertices", self.rest_vertices),
            changes.get("triangles", self.triangles),
            changes.get("parts", self.parts),
            changes.get("parameters", self.parameters),
            changes.get("landmarks", self.landmarks),
            changes.get("joints", self.joints),
            changes.get("vertex_colors", self.vertex_colors),
            changes.get("metadata", self.metadata),
            _checked=checked)
        if new.triangles is self.triangles:
            new._normals = self._normals  # it depends on the triangles only
        if new.rest_vertices is self.rest_vertices:
            new._rest4 = self._rest4
        return new

    def detached(self) -> Character:
        """A copy sharing this character's stored data (arrays, parameters) but none of its
        derived data (normal solver, caches): for work on another thread, e.g. writing a file
        while the editor goes on (the normal solver keeps state between calls)."""
        return Character(self.name, self.rest_vertices, self.triangles, self.parts,
                         self.parameters, self.landmarks, self.joints, self.vertex_colors,
                         self.metadata,
                         _checked=frozenset(id(d) for p in self.parameters for d in p.deformators))

    def with_parameters(self, parameters: list[Parameter],
                        landmarks: Mapping[str, int] | None = None) -> Character:
        """This character with other parameters (and landmarks): what an edit of the rig makes."""
        if landmarks is None:
            return self.replace(parameters=parameters)
        return self.replace(parameters=parameters, landmarks=landmarks)

    def with_parameter(self, parameter: Parameter) -> Character:
        """This character with the parameter of the same name replaced by ``parameter``."""
        self.param(parameter.name)
        return self.replace(parameters=[parameter if p.name == parameter.name else p
                                        for p in self.parameters])

    def with_parts(self, parts: list[Part]) -> Character:
        """This character with other parts (names, colours, materials; same triangles)."""
        return self.replace(parts=parts)

    # ------------------------------------------------------------------ files

    @classmethod
    def load(cls, path) -> Character:
        from olga import charfile

        return charfile.load(path)

    def save(self, path) -> None:
        from olga import charfile

        charfile.save(self, path)

    # ------------------------------------------------------------------ validation

    def problem(self, checked: frozenset[int] = frozenset()) -> str | None:
        """The first inconsistency as ``"where: what"``, or None.  The file loader reports the
        same checks with the file's name.  ``checked``: ids of deformators already checked
        (by :meth:`replace`, from the character they come from), whose own check is skipped."""
        n = len(self.rest_vertices)
        if not np.all(np.isfinite(self.rest_vertices)):
            return "vertices: coordinates must be finite"
        if self.triangles.size and int(self.triangles.max()) >= n:
            return f"triangles: vertex index {int(self.triangles.max())} out of range (n = {n})"
        end = 0
        for i, part in enumerate(self.parts):
            if part.first != end or part.count < 0:
                return f"parts[{i}]: triangles must follow each other (first {part.first}, expected {end})"
            end += part.count
        if end != len(self.triangles):
            return f"parts: cover {end} triangles of {len(self.triangles)}"
        for name, v in self.landmarks.items():
            if not 0 <= int(v) < n:
                return f"landmarks.{name}: vertex {v} out of range (n = {n})"
        names = set()
        joint_names = {j.name for j in self.joints}
        for i, p in enumerate(self.parameters):
            where = f"parameters[{i}] ({p.name})"
            if p.name in names:
                return f"{where}: duplicate parameter name"
            names.add(p.name)
            if p.unit not in UNITS:
                return f"{where}.unit: {p.unit!r}, expected one of {', '.join(UNITS)}"
            if not (math.isfinite(p.min) and math.isfinite(p.max) and p.min < p.max):
                return f"{where}: range [{p.min}, {p.max}] must be finite and increasing"
            if not p.min <= p.neutral <= p.max:
                return f"{where}.neutral: {p.neutral} outside [{p.min}, {p.max}]"
            if p.joint is not None and p.joint not in joint_names:
                return f"{where}.joint: no joint named {p.joint!r}"
            for j, d in enumerate(p.deformators):
                dw = f"{where}.deformators[{j}]"
                problem = None if id(d) in checked else deform.check(d)
                if problem:
                    return f"{dw}: {problem}"
                if d.indices.size and d.indices[-1] >= n:
                    return f"{dw}.influence: vertex {int(d.indices[-1])} out of range (n = {n})"
                for role in ("pivot", "prototype", "target"):
                    ref = getattr(d, role)
                    if ref is not None and ref.vertex is not None and not 0 <= ref.vertex < n:
                        return f"{dw}.{role}: vertex {ref.vertex} out of range (n = {n})"
        for i, joint in enumerate(self.joints):
            if joint.parent is not None and joint.parent not in joint_names:
                return f"joints[{i}] ({joint.name}).parent: no joint named {joint.parent!r}"
        return None

    # ------------------------------------------------------------------ look-ups

    @property
    def n_vertices(self) -> int:
        return len(self.rest_vertices)

    @property
    def parameter_names(self) -> list[str]:
        return [p.name for p in self.parameters]

    def param(self, name: str) -> Parameter:
        try:
            return self._by_name[name]
        except KeyError:
            raise ParameterError(
                f"character {self.name!r} has no parameter {name!r}"
                + _suggest(name, self._by_name)
            ) from None

    def has_param(self, name: str) -> bool:
        return name in self._by_name

    def part(self, name: str) -> Part:
        for p in self.parts:
            if p.name == name:
                return p
        raise ParameterError(f"character {self.name!r} has no part {name!r}")

    def part_vertices(self, name: str) -> np.ndarray:
        """Sorted vertex indices used by the triangles of part ``name``."""
        p = self.part(name)
        return np.unique(self.triangles[p.first : p.first + p.count])

    def neutral_values(self) -> dict[str, float]:
        return {p.name: p.neutral for p in self.parameters}

    def check_values(self, values: Mapping[str, float]) -> dict[str, float]:
        """Validated values for every parameter (neutral where missing)."""
        out = self.neutral_values()
        for name, value in values.items():
            out[name] = self.param(name).check_value(value)
        return out

    # ------------------------------------------------------------------ evaluation

    def evaluate(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """Deformed vertex positions ``(n, 3) float32`` (C-contiguous) for a mapping of
        parameter values.

        Missing parameters take their neutral value; unknown names, values outside the range,
        NaN and infinity raise :class:`ParameterError`.
        """
        return np.ascontiguousarray(self.evaluate_homogeneous(values)[:, :3])

    def evaluate_homogeneous(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """The same as :meth:`evaluate` in the working layout of the evaluation: homogeneous
        rows ``(n, 4) float32`` with w = 1.  The renderer uploads this array as it is (vertex
        stride 16 bytes), which saves the copy into ``(n, 3)``.

        Runs the evaluation plan (:mod:`olga.deformplan`: a vertex order in which influences
        are contiguous, built on first use and rebuilt when the deformators change); the
        result equals :meth:`evaluate_reference` to float32 rounding."""
        full = self.check_values(values or {})
        plan = self.plan()
        activations = [d.activation(full[p.name]) for p in self.parameters for d in p.deformators]
        return plan.evaluate(activations)

    def evaluate_reference(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """:meth:`evaluate_homogeneous` by the reference path: :func:`olga.deform.apply` per
        deformator in the file's vertex order (the baseline of ``olga bench deform`` and what
        the plan is tested against)."""
        full = self.check_values(values or {})
        if self._rest4 is None:
            self._rest4 = deform.homogeneous(self.rest_vertices)
        pos4 = self._rest4.copy()
        for p in self.parameters:
            value = full[p.name]
            for d in p.deformators:
                a = d.activation(value)
                if a != 0.0:
                    deform.apply(pos4, d, a)
        return pos4

    def plan(self):
        """The evaluation plan of the current deformators (derived data, cached; a new plan
        when a parameter or deformator object was replaced, or a deformator prepared again)."""
        key = (id(self.rest_vertices),
               *((id(d), d.version) for p in self.parameters for d in p.deformators))
        if self._plan is None or self._plan[0] != key:
            from olga.deformplan import plan_for

            deformators = [d for p in self.parameters for d in p.deformators]
            self._plan = (key, plan_for(self.rest_vertices, deformators))
        else:
            from olga.deformplan import remember

            remember(self._plan[1])
        return self._plan[1]

    def normals(self, vertices: np.ndarray) -> np.ndarray:
        """Smooth vertex normals ``(n, 3) float32`` of a deformed state."""
        if self._normals is None:
            self._normals = NormalSolver(self.triangles, self.n_vertices)
        return self._normals.normals(vertices)

    def landmark_positions(self, vertices: np.ndarray | None = None) -> dict[str, list[float]]:
        v = self.rest_vertices if vertices is None else vertices
        return {name: [float(c) for c in v[i]] for name, i in self.landmarks.items()}

    def bounds(self, vertices: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        v = self.rest_vertices if vertices is None else vertices
        return v.min(axis=0), v.max(axis=0)

    def summary(self) -> dict:
        """A JSON-able description: what ``olga check`` prints."""
        lo, hi = self.bounds()
        return {
            "name": self.name,
            "vertices": self.n_vertices,
            "triangles": len(self.triangles),
            "size_mm": [round(float(x), 2) for x in hi - lo],
            "parts": [
                {"name": p.name, "triangles": p.count, "two_sided": p.two_sided,
                 "color": [round(c, 4) for c in p.color]}
                for p in self.parts
            ],
            "landmarks": dict(self.landmarks),
            "joints": [{"name": j.name, "parent": j.parent} for j in self.joints],
            "parameters": [
                {
                    "name": p.name, "unit": p.unit, "min": p.min, "max": p.max,
                    "neutral": p.neutral, "group": p.group,
                    **({"joint": p.joint} if p.joint else {}),
                    "deformators": [
                        {"type": d.kind, "mode": "direct" if d.direct else "target",
                         "influence": int(d.indices.size), **({"name": d.name} if d.name else {})}
                        for d in p.deformators
                    ],
                }
                for p in self.parameters
            ],
        }


def _rows(a, dtype, width: int) -> np.ndarray:
    """``a`` as C-contiguous ``(k, width)`` rows of ``dtype``: the same array object when it
    already is one (so changed copies of a character share their mesh, see ``replace``)."""
    a = np.ascontiguousarray(a, dtype=dtype)
    return a if a.ndim == 2 and a.shape[1] == width else a.reshape(-1, width)


def _suggest(name: str, known) -> str:
    import difflib

    close = difflib.get_close_matches(name, list(known), n=3)
    return f" (did you mean {', '.join(close)}?)" if close else ""
