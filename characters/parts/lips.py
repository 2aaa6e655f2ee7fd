"""The lips and teeth: the lip line (where the lips meet at rest), one lip as a tube along it,
and a cartoon tooth row.  Millimetres; +Y up, the face looks towards +Z, +X is its left.
"""

from __future__ import annotations

import numpy as np

from .face import Face
from .geometry import fan, grid_faces, orient_closed, superellipse, sweep


def lip_line(face: Face, ns: int = 33):
    """The contact line of the lips: ``s (ns,)`` in [-1, 1] and points ``(ns, 3)``, right
    corner (x < 0) first."""
    s = np.linspace(-1.0, 1.0, ns)
    sp = face.s
    x = sp.mouth_half_width * np.sin(s * np.pi / 2)  # denser at the corners
    y = sp.mouth_y + sp.lip_smile * (x / sp.mouth_half_width) ** 2
    p = face.front_point(x, y)
    n = face.normal_at(x, y)
    p = p + n * sp.lip_out * (1 - 0.6 * (x / sp.mouth_half_width) ** 2)[:, None]
    return x / sp.mouth_half_width, p, n


def lip_tube(face: Face, upper: bool, cols: int = 12):
    """One lip: a tube along the lip line whose row ``alpha = 0`` *is* the lip line (the
    contact line), so both lips share it at rest.  Returns ``(v, f, contact_index (ns,))``."""
    sp = face.s
    s, line, nrm = lip_line(face)
    ns = len(s)
    tan = np.gradient(line, axis=0)
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    fwd = nrm - np.sum(nrm * tan, 1, keepdims=True) * tan
    fwd /= np.linalg.norm(fwd, axis=1, keepdims=True)
    up = np.cross(fwd, tan)
    up *= np.sign(up[:, 1:2])
    prof = np.clip(1 - s ** 2, 0, 1)
    h0 = sp.upper_lip_height if upper else sp.lower_lip_height
    if upper:  # a little cupid's bow: the upper lip is highest beside the centre
        bow = 1.0 + 0.12 * np.exp(-((np.abs(s) - 0.28) / 0.16) ** 2) - 0.06 * np.exp(-(s / 0.1) ** 2)
    else:
        bow = 1.0 + 0.05 * np.exp(-(s / 0.4) ** 2)
    h = 0.35 + (h0 - 0.35) * prof ** 0.55 * bow
    t = 0.45 + (sp.lip_depth - 0.45) * prof ** 0.5
    a = np.linspace(0, 2 * np.pi, cols + 1)[:-1]
    sign = 1.0 if upper else -1.0
    ring = (sign * up[:, None] * (h[:, None] * (1 - np.cos(a))[None])[..., None]
            + fwd[:, None] * (t[:, None] * np.sin(a)[None])[..., None])
    v = (line[:, None] + ring).reshape(-1, 3)
    f = grid_faces(ns, cols)
    n = len(v)
    ends = np.array([line[0] - tan[0] * 0.5 + sign * up[0] * h[0],
                     line[-1] + tan[-1] * 0.5 + sign * up[-1] * h[-1]])
    v = np.concatenate([v, ends])
    f = np.concatenate([f, fan(n, np.arange(cols)), fan(n + 1, np.arange(n - cols, n), reverse=True)])
    f = orient_closed(v, f)
    return v, f, np.arange(ns) * cols



def teeth_arch(y_edge, z_front, half_width, height, depth, upper: bool, cols=25):
    """A cartoon tooth row: a horseshoe strip (rounded box section) with its biting edge at
    ``y_edge``, its front at ``z_front``.  Returns ``(v, f, arch_line (cols, 3))`` where the arch
    line runs along the front of the biting edge."""
    s = np.linspace(-1, 1, cols)
    x = half_width * np.sin(s * np.pi / 2)
    z = z_front - 0.5 * half_width * s ** 2 - 3.0 * s ** 6
    edge = np.stack([x, np.full_like(x, y_edge), z], -1)
    tan = np.gradient(edge, axis=0)
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    out = np.cross(tan, [0.0, 1.0, 0.0])
    out *= np.sign(out[:, 2:3] + 1e-12)
    up = np.tile([0.0, 1.0 if upper else -1.0, 0.0], (cols, 1))
    prof = superellipse(12) * [depth / 2, height / 2] + [-depth / 2, height / 2]
    # taper the height towards the back
    v, f = sweep(edge, out, up, prof)
    return v, f, edge
