"""Small pure maths helpers shared by the core, the character builders and the editor: one of
each.

- :func:`smoothstep`: GLSL's cubic step (fades, blinks, weight maps; the editor's brush
  profiles, ``editor.meshops.falloff``, are built on the same curve);
- :func:`falloff`: a weight by distance, 1 at the centre, smoothly 0 at a radius (the
  character builders' and the rigger's influence maps);
- :func:`unit`: vectors scaled to length 1 (normals, directions);
- :func:`runs`: the runs of True in a boolean array (closures, silences, lips shut);
- :data:`Vec3`, :func:`vec3`: a point or direction as three Python floats (the per-frame
  control-point maths of :mod:`olga.deform` works on these).

Scalars in, scalars out where the callers are per-frame (Python arithmetic beats numpy for one
number); arrays in, arrays out otherwise.  No loops over elements.
"""

from __future__ import annotations

import numpy as np

#: a point (mm) or a direction as plain floats
Vec3 = tuple[float, float, float]


def vec3(xyz) -> Vec3:
    """``xyz`` (three numbers: a sequence, a ``(3,)`` array) as a :data:`Vec3`; ValueError
    unless there are exactly three."""
    x, y, z = (float(c) for c in xyz)
    return (x, y, z)


def smoothstep(edge0: float, edge1: float, x):
    """0 at or before ``edge0``, 1 at or after ``edge1``, ``3t² - 2t³`` between, with ``t = (x -
    edge0) / (edge1 - edge0)`` (``edge0 > edge1`` runs the other way).  A Python number gives a
    float; an array gives a float64 array of its shape."""
    if isinstance(x, float | int):
        s = (x - edge0) / (edge1 - edge0)
        s = 0.0 if s < 0.0 else 1.0 if s > 1.0 else float(s)
        return s * s * (3.0 - 2.0 * s)
    t = np.clip((np.asarray(x, dtype=np.float64) - edge0) / (edge1 - edge0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def falloff(d, radius: float):
    """1 at distance ``d`` = 0, falling smoothly (``1 - smoothstep``) to 0 at ``radius``, 0
    beyond (and at ``inf``); a float, or a float64 array of ``d``'s shape."""
    return smoothstep(radius, 0.0, d)


def runs(mask) -> tuple[np.ndarray, np.ndarray]:
    """``(firsts, ends)`` ``(r,) int``: where each run of True in the 1-D ``mask`` starts and
    ends (exclusive), in order."""
    d = np.diff(np.concatenate([[0], np.asarray(mask, dtype=np.int8), [0]]))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def unit(v, out: np.ndarray | None = None) -> np.ndarray:
    """``v (..., 3)`` with each vector scaled to length 1; zero vectors stay zero.  By default
    a new float64 array; with ``out`` (e.g. ``out=v`` for a float32 array of normals) the
    result is written there, in its dtype."""
    a = np.asarray(v, dtype=np.float64) if out is None else np.asarray(v)
    length = np.sqrt(np.einsum("...i,...i->...", a, a))
    if out is None:
        length = length[..., None]
        return np.divide(a, length, out=np.zeros_like(a), where=length > 1e-12)
    length[length == 0] = 1.0
    np.divide(a, length[..., None], out=out)
    return out
