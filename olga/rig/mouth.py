"""Templates of the inside of the mouth, scaled and placed from the landmarks: teeth rows,
tongue, hard palate, the dark cavity; and an eyelid for an eyeball that has none.

Every size is a multiple of ``wh``, half the mouth's width (corner to corner / 2), so a
child's, an adult's or a cartoon mouth gets teeth of its own size.  Millimetres; +Y up, looking
towards +Z.  Each function returns ``(vertices (k, 3), faces (f, 3))``.
"""

from __future__ import annotations

import numpy as np

WHITE = (0.92, 0.91, 0.86, 1.0)
CAVITY = (0.16, 0.03, 0.04, 1.0)
TONGUE = (0.72, 0.30, 0.32, 1.0)
PALATE = (0.45, 0.12, 0.14, 1.0)


def ellipsoid(radii, center, rows=12, cols=20):
    """A closed UV ellipsoid (outward faces)."""
    t = np.linspace(0, np.pi, rows + 1)[1:-1]
    p = np.linspace(0, 2 * np.pi, cols + 1)[:-1]
    tt, pp = np.meshgrid(t, p, indexing="ij")
    v = np.stack([np.sin(tt) * np.cos(pp), np.cos(tt), np.sin(tt) * np.sin(pp)], -1).reshape(-1, 3)
    v = np.vstack([[0, 1, 0], v, [0, -1, 0]]) * np.asarray(radii) + np.asarray(center)
    f = []
    for j in range(cols):
        f.append([0, 1 + (j + 1) % cols, 1 + j])
    for i in range(rows - 2):
        for j in range(cols):
            a = 1 + i * cols + j
            b = 1 + i * cols + (j + 1) % cols
            f += [[a, b, a + cols], [b, b + cols, a + cols]]
    last = len(v) - 1
    base = 1 + (rows - 2) * cols
    for j in range(cols):
        f.append([last, base + j, base + (j + 1) % cols])
    return v, np.array(f, np.int64)


def teeth_row(y_edge, z_front, half_width, height, depth, upper: bool, cols=21):
    """A horseshoe of teeth as one rounded strip: its biting edge at ``y_edge``, the front of
    the incisors at ``z_front``; the arch curves back towards the molars."""
    s = np.linspace(-1, 1, cols)
    x = half_width * np.sin(s * np.pi / 2)
    z = z_front - 0.55 * half_width * s ** 2
    up = 1.0 if upper else -1.0
    # a closed section (rounded rectangle) swept along the arch
    a = np.linspace(0, 2 * np.pi, 13)[:-1]
    c, si = np.cos(a), np.sin(a)
    sec = np.stack([np.sign(c) * np.abs(c) ** 0.5 * depth / 2 - depth / 2,
                    np.sign(si) * np.abs(si) ** 0.5 * height / 2 + height / 2], -1)
    tan = np.stack([np.gradient(x), np.zeros_like(x), np.gradient(z)], -1)
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    out = np.cross(tan, [0.0, 1.0, 0.0])
    out *= np.sign(out[:, 2:3] + 1e-12)
    out[:, 2] = np.where(np.abs(s) > 0.999, out[:, 2], out[:, 2])
    edge = np.stack([x, np.full_like(x, y_edge), z], -1)
    v = (edge[:, None, :] + out[:, None, :] * sec[None, :, 0:1]
         + np.array([0.0, up, 0.0]) * sec[None, :, 1:2]).reshape(-1, 3)
    m = len(a)
    f = []
    for i in range(cols - 1):
        for j in range(m):
            p, q = i * m + j, i * m + (j + 1) % m
            f += [[p, p + m, q], [q, p + m, q + m]]
    caps = len(v)
    v = np.vstack([v, edge[0] + out[0] * -depth / 2 + [0, up * height / 2, 0],
                   edge[-1] + out[-1] * -depth / 2 + [0, up * height / 2, 0]])
    last = (cols - 1) * m
    for j in range(m):
        f.append([caps, j, (j + 1) % m])
        f.append([caps + 1, last + (j + 1) % m, last + j])
    return _outward(v, np.array(f, np.int64))


def _outward(v, f):
    """Flip the faces of a closed mesh so that they face away from its centre."""
    c = v.mean(axis=0)
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    if np.sum(np.einsum("ij,ij->i", n, v[f].mean(axis=1) - c)) < 0:
        f = f[:, ::-1].copy()
    return v, f


def cup(radii, center, open_z: float, rows=14, cols=26):
    """An ellipsoid with its front (z above ``center.z + open_z``) cut away: the mouth cavity."""
    v, f = ellipsoid(radii, center, rows, cols)
    keep = ~np.all(v[f][:, :, 2] > center[2] + open_z, axis=1)
    f = f[keep]
    used = np.unique(f)
    remap = np.full(len(v), -1, np.int64)
    remap[used] = np.arange(len(used))
    return v[used], remap[f]


def cap(center, radius, open_deg=20.0, rows=10, cols=24):
    """An upper eyelid: a spherical cap over the top of an eye, its front rim ``open_deg``
    above the centre."""
    theta = np.radians(np.linspace(0.0, 90.0 - open_deg, rows))
    phi = np.linspace(0.0, 2 * np.pi, cols + 1)[:-1]
    t, p = np.meshgrid(theta, phi, indexing="ij")
    v = np.stack([np.sin(t) * np.sin(p), np.cos(t), np.sin(t) * np.cos(p)], -1).reshape(-1, 3)
    v = v * radius + np.asarray(center)
    f = []
    for i in range(rows - 1):
        for j in range(cols):
            a, b = i * cols + j, i * cols + (j + 1) % cols
            f += [[a, a + cols, b], [b, a + cols, b + cols]]
    return v, np.array(f, np.int64)
