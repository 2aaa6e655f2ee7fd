"""Deformators: the central entity of the parametric surface-deformation scheme.

A deformator transforms its own vertices (an influence list of vertex indices with weights in
[0, 1]) by one of four transformation types, or (the fifth kind, ``morph``) by its own offset per
vertex, as a blendshape does.  Its *amount* Xp is computed from control points so
that the prototype point comes as close to the target point as the transformation allows
(**target mode**), or is given per unit of the parameter (**direct mode**, e.g. jaw rotation in
degrees).  Each influenced vertex i is then transformed by Xi = Xp * A * wi, where A is the
activation.  See docs/deformation.md for the definitions, including *pull*, which the paper names
but does not define.

Conventions
-----------
- positions: millimetres; evaluation works on homogeneous rows ``(n, 4) float32`` (w = 1),
  modified in place by :func:`apply`.
- angles: degrees in data, radians inside the maths.
- Control points (:class:`PointRef`) are resolved against the *current* positions, after every
  deformator applied before this one.  This is what makes parameter combinations predictable.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from olga.maths import Vec3, vec3

KINDS = ("rotation", "scaling", "translation", "pull", "morph")


_EPS = 1e-9
#: the largest multiple of its offsets a morph takes in target mode
MORPH_MAX = 1.5


@dataclass(frozen=True)
class PointRef:
    """A control point: a vertex (follows the mesh as it deforms), or a fixed point in mm.

    ``landmark`` keeps the name a point was given by in the file; the character resolves it to
    ``vertex`` when it is built.
    """

    vertex: int | None = None
    point: Vec3 | None = None
    landmark: str | None = None

    def __post_init__(self):
        if (self.vertex is None) == (self.point is None):
            raise ValueError("a control point is either a vertex or a fixed point")

    @classmethod
    def at(cls, xyz) -> PointRef:
        return cls(point=vec3(xyz))

    def resolve(self, positions: np.ndarray) -> Vec3:
        """The point's current position (a 3-tuple of floats, mm)."""
        if self.vertex is not None:
            row = positions[self.vertex]
            return (float(row[0]), float(row[1]), float(row[2]))
        if self.point is None:  # __post_init__ refuses it; a field assigned since can do it
            raise ValueError("a control point with neither a vertex nor a point")
        return self.point


_VERSIONS = itertools.count(1)  # Deformator.version: unique over all deformators


@dataclass
class Deformator:
    """One transformation of a set of vertices.

    kind
        ``rotation`` (about ``axis`` through ``pivot``), ``scaling`` (per axis about ``pivot``,
        only the axes in ``axes``), ``translation`` (optionally along ``axis`` only) or ``pull``
        (towards the target, optionally along ``axis`` only); ``morph``: each vertex moves by
        its ``offsets`` row times A * wi (in target mode times the multiple of the offsets that
        brings the prototype closest to the target).
    indices, weights
        The influence: ``(k,) int64`` sorted unique vertex indices, ``(k,) float32`` in [0, 1].
    pivot, prototype, target
        Control points.  ``target`` None means direct mode: ``amount`` gives Xp.
    amount
        Direct mode only: degrees (rotation), ``(3,)`` mm (translation) or ``(3,)`` factors
        (scaling) at activation 1.
    offsets
        Morph only: ``(k, 3) float32`` mm, one per influenced vertex (a blendshape's deltas).
    drive
        The parameter interval ``(v0, v1)`` mapped to activation 0..1: A = (v - v0) / (v1 - v0),
        clamped to [0, 1] in target mode (a target cannot be passed) and free in direct mode.
    """

    kind: str
    indices: np.ndarray
    weights: np.ndarray
    pivot: PointRef | None = None
    prototype: PointRef | None = None
    target: PointRef | None = None
    axis: Vec3 | None = None
    axes: tuple[bool, bool, bool] = (True, True, True)
    amount: float | Vec3 | None = None
    drive: tuple[float, float] = (0.0, 100.0)
    name: str = ""
    offsets: np.ndarray | None = None
    # derived, rebuilt by prepare() (which __post_init__ calls): never saved
    #: the influence as a slice when it is contiguous, else ``indices``
    _index: slice | np.ndarray = field(init=False, repr=False, compare=False)
    _w1: NDArray[np.float32] = field(init=False, repr=False, compare=False)  # (k,)
    _w4: NDArray[np.float32] = field(init=False, repr=False, compare=False)  # (k, 4), w = 0
    _rigid: bool = field(default=False, init=False, repr=False, compare=False)
    _direct_xp: object = field(default=None, init=False, repr=False, compare=False)
    _off4: NDArray[np.float32] | None = field(default=None, init=False, repr=False,
                                              compare=False)  # morph: (k, 4) weighted offsets
    _proto_row: int = field(default=-1, init=False, repr=False, compare=False)
    #: bumped by every :meth:`prepare`: derived data (evaluation plans) made from this
    #: deformator is stale when its version moved (weights or points changed in place)
    version: int = field(default=0, init=False, repr=False, compare=False)

    def __post_init__(self):
        self.indices = np.asarray(self.indices, dtype=np.int64).reshape(-1)
        self.weights = np.asarray(self.weights, dtype=np.float32).reshape(-1)
        if self.offsets is not None:
            self.offsets = np.asarray(self.offsets, dtype=np.float32).reshape(-1, 3)
        problem = check(self)
        if problem:
            raise ValueError(problem)
        self.prepare()

    @property
    def direct(self) -> bool:
        return self.target is None

    def prepare(self) -> None:
        """Build the derived evaluation data (contiguous slice when possible, weight column)."""
        self.version = next(_VERSIONS)
        idx = self.indices
        if idx.size and idx[-1] - idx[0] + 1 == idx.size:
            self._index = slice(int(idx[0]), int(idx[-1]) + 1)
        else:
            self._index = idx
        self._w1 = self.weights.astype(np.float32)
        self._w4 = np.zeros((idx.size, 4), dtype=np.float32)
        self._w4[:, :3] = self._w1[:, None]
        self._rigid = bool(np.all(self.weights == 1.0))
        if self.kind == "morph":
            if self.offsets is None:
                raise ValueError(_check_morph(self) or "a morph needs offsets")
            self._off4 = np.zeros((idx.size, 4), dtype=np.float32)
            self._off4[:, :3] = self.offsets * self._w1[:, None]
            if self.prototype is not None and self.prototype.vertex is not None:
                k = int(np.searchsorted(idx, self.prototype.vertex))
                self._proto_row = k if k < idx.size and idx[k] == self.prototype.vertex else -1
            return
        if self.direct and self.kind == "rotation":
            if self.axis is None:
                raise ValueError("a direct rotation needs an axis")
            angle = math.radians(float(np.asarray(self.amount).reshape(-1)[0]))
            self._direct_xp = (_unit(self.axis), angle)
        elif self.direct:
            self._direct_xp = tuple(float(c) for c in np.asarray(self.amount).reshape(-1))

    def activation(self, value: float) -> float:
        v0, v1 = self.drive
        a = (value - v0) / (v1 - v0)
        if not self.direct or self.kind == "morph":  # a blendshape's weight is 0..1
            a = min(max(a, 0.0), 1.0)
        return a


def check(d: Deformator) -> str | None:
    """What is wrong with a deformator's definition, or None.  (Vertex ranges are checked by the
    character, which knows how many vertices there are.)"""
    if d.kind not in KINDS:
        return f"unknown deformator type {d.kind!r}, expected one of {', '.join(KINDS)}"
    if d.indices.shape != d.weights.shape:
        return f"influence has {d.indices.size} indices but {d.weights.size} weights"
    if d.indices.size and (np.any(np.diff(d.indices) <= 0) or d.indices[0] < 0):
        return "influence indices must be non-negative, sorted and unique"
    if not np.all(np.isfinite(d.weights)) or np.any(d.weights < 0) or np.any(d.weights > 1):
        return "influence weights must lie in [0, 1]"
    v0, v1 = d.drive
    if not (np.isfinite(v0) and np.isfinite(v1)) or v0 == v1:
        return f"drive interval {d.drive} must be two different finite values"
    if d.axis is not None:
        ax = np.asarray(d.axis, dtype=np.float64)
        if ax.shape != (3,) or not np.all(np.isfinite(ax)) or np.linalg.norm(ax) < 1e-12:
            return f"axis {d.axis} must be a non-zero 3-vector"
    if d.kind == "morph":
        return _check_morph(d)
    if d.offsets is not None:
        return f"only a morph has offsets (this is a {d.kind})"
    if d.kind in ("rotation", "scaling") and d.pivot is None:
        return f"a {d.kind} needs a pivot"
    if d.direct:
        if d.kind == "pull":
            return "a pull needs a target point (pull has no direct mode)"
        if d.amount is None:
            return "a deformator without a target needs an amount (direct mode)"
        if d.kind == "rotation":
            if d.axis is None:
                return "a direct rotation needs an axis"
            if not np.isfinite(float(np.asarray(d.amount).reshape(-1)[0])) or np.size(d.amount) != 1:
                return "a rotation amount is one angle in degrees"
        elif np.shape(d.amount) != (3,) or not np.all(np.isfinite(d.amount)):
            return f"a {d.kind} amount is a 3-vector"
    elif d.prototype is None and d.kind != "pull":
        return f"a {d.kind} with a target needs a prototype point"
    return None


def _check_morph(d: Deformator) -> str | None:
    """A morph: one offset (mm) per influenced vertex; in target mode the prototype is one of
    its vertices with a non-zero offset."""
    if d.offsets is None:
        return "a morph needs offsets (one [dx, dy, dz] in mm per influenced vertex)"
    if d.offsets.shape != (d.indices.size, 3):
        return (f"a morph needs one offset per influenced vertex: {d.indices.size} vertices, "
                f"{d.offsets.shape[0]} offsets")
    if not np.all(np.isfinite(d.offsets)) or (d.offsets.size and np.abs(d.offsets).max() > 1e5):
        return "morph offsets must be finite and under 100 m"
    if d.pivot is not None or d.axis is not None or d.amount is not None:
        return "a morph has no pivot, axis or amount (its offsets are the amount)"
    if d.target is not None:
        if d.prototype is None or d.prototype.vertex is None:
            return "a morph with a target needs a prototype vertex"
        k = int(np.searchsorted(d.indices, d.prototype.vertex))
        if k >= d.indices.size or d.indices[k] != d.prototype.vertex:
            return "a morph's prototype must be one of its influenced vertices"
        if float(np.linalg.norm(d.offsets[k])) * float(d.weights[k]) < 1e-9:
            return "a morph's prototype must have a non-zero (weighted) offset"
    elif d.prototype is not None:
        return "a morph with a prototype needs a target"
    return None


# --------------------------------------------------------------------------- maths
#
# Control-point maths works on 3-vectors as plain tuples of floats: for a handful of numbers
# Python arithmetic is several times faster than numpy's per-call overhead, and it runs once per
# deformator per frame.  The per-vertex work is numpy (see apply).


def _sub(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: Vec3, b: Vec3) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _scale(a: Vec3, s: float) -> Vec3:
    return (a[0] * s, a[1] * s, a[2] * s)


def _unit(a: Vec3) -> Vec3:
    n = math.sqrt(_dot(a, a))
    return (a[0] / n, a[1] / n, a[2] / n)


def missing_point(d: Deformator, what: str) -> ValueError:
    """The error of a deformator evaluated without a control point its kind needs (:func:`check`
    refuses such a definition; one edited in place after it was checked can get here)."""
    name = f" {d.name!r}" if d.name else ""
    return ValueError(f"the {d.kind} deformator{name} has no {what} point")


def rotation_angle(pivot, proto, target, axis=None) -> tuple[tuple, float]:
    """Axis (unit 3-tuple) and angle (radians) that rotate ``proto`` about ``pivot`` as close
    as possible to ``target``.  With ``axis`` given, both points are projected on the plane
    normal to it; without, the axis is normal to the plane of pivot, prototype and target."""
    a = _sub(proto, pivot)
    b = _sub(target, pivot)
    if axis is not None:
        k = _unit(axis)
        a = _sub(a, _scale(k, _dot(k, a)))
        b = _sub(b, _scale(k, _dot(k, b)))
        if _dot(a, a) < _EPS or _dot(b, b) < _EPS:
            return k, 0.0
        return k, math.atan2(_dot(k, _cross(a, b)), _dot(a, b))
    c = _cross(a, b)
    s = math.sqrt(_dot(c, c))
    if s < _EPS:
        return (1.0, 0.0, 0.0), 0.0
    return _scale(c, 1.0 / s), math.atan2(s, _dot(a, b))


def rotation_rows(axis, angle: float) -> tuple[tuple, tuple, tuple]:
    """Rows of the ``3 x 3`` rotation by ``angle`` radians about unit ``axis`` (Rodrigues)."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    return (
        (c + x * x * t, x * y * t - z * s, x * z * t + y * s),
        (y * x * t + z * s, c + y * y * t, y * z * t - x * s),
        (z * x * t - y * s, z * y * t + x * s, c + z * z * t),
    )


def rotation_matrix(axis, angle: float) -> np.ndarray:
    """``(3, 3)`` rotation by ``angle`` radians about unit ``axis``."""
    return np.array(rotation_rows(axis, angle))


def affine(linear, pivot, shift=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The ``(4, 4) float32`` row-vector matrix M of y = L (x - pivot) + pivot + shift, so that
    homogeneous rows transform as ``y4 = x4 @ M``.  ``linear``: rows of L (3 x 3)."""
    (a, b, c), (d, e, f), (g, h, i) = linear
    px, py, pz = pivot
    return np.array(
        [
            (a, d, g, 0.0),
            (b, e, h, 0.0),
            (c, f, i, 0.0),
            (
                px - (a * px + b * py + c * pz) + shift[0],
                py - (d * px + e * py + f * pz) + shift[1],
                pz - (g * px + h * py + i * pz) + shift[2],
                1.0,
            ),
        ],
        dtype=np.float32,
    )


_IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
_ORIGIN = (0.0, 0.0, 0.0)


def orthonormal_frame(axis) -> np.ndarray:
    """``(3, 3)`` matrix whose columns u, v, k are orthonormal, k along ``axis``."""
    k = _unit(axis)
    helper = (1.0, 0.0, 0.0) if abs(k[0]) < 0.9 else (0.0, 1.0, 0.0)
    u = _unit(_cross(helper, k))
    return np.array([u, _cross(k, u), k]).T


def scale_factors(pivot, proto, target, axes) -> tuple:
    """Per-axis factors that scale ``proto`` about ``pivot`` onto ``target``, on the axes
    allowed by ``axes``; axes where the prototype sits on the pivot keep factor 1."""
    a = _sub(proto, pivot)
    b = _sub(target, pivot)
    return tuple(b[i] / a[i] if axes[i] and abs(a[i]) > 1e-6 else 1.0 for i in range(3))


def amount(d: Deformator, pos: np.ndarray):
    """Xp: the full amount of transformation at activation 1, from the current positions
    ``pos (n, 3 or 4)``.  Rotation: (unit axis, radians); scaling: per-axis factors;
    translation: mm; pull: the target point."""
    if d.kind == "morph":
        return morph_scale(d, pos)
    if d.target is None:  # direct mode
        return d._direct_xp
    target = d.target.resolve(pos)
    if d.kind == "pull":
        return target
    if d.prototype is None:
        raise missing_point(d, "prototype")
    proto = d.prototype.resolve(pos)
    if d.kind in ("rotation", "scaling"):
        if d.pivot is None:
            raise missing_point(d, "pivot")
        if d.kind == "rotation":
            return rotation_angle(d.pivot.resolve(pos), proto, target, d.axis)
        return scale_factors(d.pivot.resolve(pos), proto, target, d.axes)
    delta = _sub(target, proto)  # translation
    if d.axis is not None:
        k = _unit(d.axis)
        delta = _scale(k, _dot(k, delta))
    return delta


def morph_scale(d: Deformator, pos: np.ndarray) -> float:
    """Xp of a morph: 1 in direct mode; in target mode the multiple s of its offsets that brings
    the prototype closest to the target (its weighted offset o: s = (t - p) . o / |o|^2), from
    the current positions, limited to [0, MORPH_MAX] (a shape that earlier parameters enlarged
    a little is still matched; a far target does not blow the shape up)."""
    if d.target is None:
        return 1.0
    if d.prototype is None:
        raise missing_point(d, "prototype")
    if d._off4 is None:
        raise ValueError(_check_morph(d) or "a morph without offsets")
    o = d._off4[d._proto_row]
    t = d.target.resolve(pos)
    p = d.prototype.resolve(pos)
    oo = float(o[0]) ** 2 + float(o[1]) ** 2 + float(o[2]) ** 2
    s = ((t[0] - p[0]) * float(o[0]) + (t[1] - p[1]) * float(o[1])
         + (t[2] - p[2]) * float(o[2])) / oo
    return min(max(s, 0.0), MORPH_MAX)


def _apply_morph(pos4: np.ndarray, d: Deformator, activation: float) -> None:
    """A morph: every influenced row moves by its weighted offset times A * Xp (one gather, one
    multiply-add, one scatter; the separate, small path of this kind)."""
    k = activation * morph_scale(d, pos4)
    if k == 0.0:
        return
    if d._off4 is None:
        raise ValueError(_check_morph(d) or "a morph without offsets")
    pos4[d._index] += d._off4 * np.float32(k)  # a slice, or unique sorted indices


def full_transform(d: Deformator, xp, activation: float, pos: np.ndarray) -> np.ndarray | None:
    """The ``(4, 4)`` affine matrix of the deformator at activation A for a vertex of weight 1,
    or None when it does not move anything.  For scaling, translation and pull the weighted
    transform of the paper, Xi = Xp * A * wi, is exactly x + wi * (M(x) - x)."""
    if d.kind == "rotation":
        axis, angle = xp
        if angle == 0.0:
            return None
        if d.pivot is None:
            raise missing_point(d, "pivot")
        return affine(rotation_rows(axis, angle * activation), d.pivot.resolve(pos))
    if d.kind == "translation":
        return affine(_IDENTITY, _ORIGIN, _scale(xp, activation))
    if d.kind == "scaling":
        if d.pivot is None:
            raise missing_point(d, "pivot")
        sx, sy, sz = (1.0 + (f - 1.0) * activation for f in xp)
        return affine(((sx, 0.0, 0.0), (0.0, sy, 0.0), (0.0, 0.0, sz)), d.pivot.resolve(pos))
    # pull: x + A (t - x), or only along the axis: x + A k k^T (t - x); affine in x
    if d.axis is None:
        proj = _IDENTITY
    else:
        kx, ky, kz = _unit(d.axis)
        proj = ((kx * kx, kx * ky, kx * kz), (ky * kx, ky * ky, ky * kz),
                (kz * kx, kz * ky, kz * kz))
    linear = tuple(tuple((r == c) - activation * proj[r][c] for c in range(3)) for r in range(3))
    shift = tuple(activation * _dot(proj[r], xp) for r in range(3))
    return affine(linear, _ORIGIN, shift)


def homogeneous(vertices: np.ndarray) -> np.ndarray:
    """``(n, 4) float32`` C-contiguous copy of ``vertices (n, 3)`` with w = 1: the working
    layout of evaluation (one matrix product applies an affine transform to a gathered block)."""
    out = np.ones((len(vertices), 4), dtype=np.float32)
    out[:, :3] = vertices
    return out


def apply(pos4: np.ndarray, d: Deformator, activation: float) -> None:
    """Apply deformator ``d`` with activation A to ``pos4 (n, 4) float32`` (homogeneous,
    C-contiguous; see :func:`homogeneous`) in place.

    Only the rows of the influence are read and written; every other vertex is left
    bit-for-bit unchanged.
    """
    if activation == 0.0 or d.indices.size == 0:
        return
    if d.kind == "morph":
        _apply_morph(pos4, d, activation)
        return
    xp = amount(d, pos4)
    weighted_rotation = d.kind == "rotation" and not d._rigid
    if weighted_rotation:
        if xp[1] == 0.0:
            return
        m = None
    else:
        m = full_transform(d, xp, activation, pos4)
        if m is None:
            return
    idx = d._index
    contiguous = isinstance(idx, slice)
    if contiguous:
        x4 = pos4[idx]
    else:  # rows gathered as 16-byte records: one memcpy per row, no per-component loop
        rows = pos4.view(_ROW).reshape(-1)
        x4 = rows[idx].view(np.float32).reshape(-1, 4)
    if weighted_rotation:
        y4 = _rotate_weighted(x4, d, xp, activation, pos4)
    else:
        y4 = x4 @ m
        if not d._rigid:
            y4 -= x4
            y4 *= d._w4
            y4 += x4
    if contiguous:
        pos4[idx] = y4
    else:
        rows[idx] = y4.view(_ROW).reshape(-1)


_ROW = np.dtype((np.void, 16))


def _rotate_weighted(x4: np.ndarray, d: Deformator, xp, activation: float, pos4) -> np.ndarray:
    """Rotation where each vertex turns by its own angle, theta * A * wi, about the axis
    through the pivot: into a frame (u, v, k) around the pivot, turn (u, v), back."""
    axis, angle = xp
    if d.pivot is None:
        raise missing_point(d, "pivot")
    frame = orthonormal_frame(axis)
    pivot = np.asarray(d.pivot.resolve(pos4))
    to_frame = np.eye(4)
    to_frame[:3, :3] = frame
    to_frame[3, :3] = -pivot @ frame
    back = np.eye(4)
    back[:3, :3] = frame.T
    back[3, :3] = pivot
    c4 = x4 @ to_frame.astype(np.float32)
    theta = d._w1 * np.float32(angle * activation)
    cos, sin = np.cos(theta), np.sin(theta)
    a = c4[:, 0].copy()
    b = c4[:, 1]
    c4[:, 0] = a * cos - b * sin
    c4[:, 1] = a * sin + b * cos
    return c4 @ back.astype(np.float32)
