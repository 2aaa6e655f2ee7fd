"""Mesh primitives of the built characters: grids, fans, ellipsoids, caps, tubes, capsules,
cylinders, surfaces of revolution, shells, sweeps, and small helpers (rotation matrices,
merging meshes; the smooth falloff is :func:`olga.maths.falloff`).

Each returns ``(vertices (k, 3) float64, faces (f, 3) int64)`` in millimetres with outward
(counter-clockwise) faces.  Conventions: +Y up, the character looks towards +Z, +X is its left;
degrees.  Deterministic: no random numbers.
"""

from __future__ import annotations

import numpy as np


def grid_faces(rows: int, cols: int, wrap: bool = True, offset: int = 0) -> np.ndarray:
    """Quads of a ``rows x cols`` vertex grid as triangles, counter-clockwise when the row
    index runs along +u and the column index along +v with u x v pointing outwards."""
    r = np.arange(rows - 1)[:, None]
    c = np.arange(cols if wrap else cols - 1)[None, :]
    c1 = (c + 1) % cols
    a = r * cols + c
    b = r * cols + c1
    d = (r + 1) * cols + c
    e = (r + 1) * cols + c1
    f = np.concatenate([np.stack([a, d, b], -1).reshape(-1, 3),
                        np.stack([b, d, e], -1).reshape(-1, 3)])
    return f + offset


def fan(center: int, ring: np.ndarray, reverse: bool = False) -> np.ndarray:
    """Triangles joining vertex ``center`` to a closed ``ring`` of vertex indices."""
    nxt = np.roll(ring, -1)
    f = np.stack([np.full_like(ring, center), ring, nxt], -1)
    return f[:, [0, 2, 1]] if reverse else f


def ellipsoid(radii, center=(0, 0, 0), rows: int = 16, cols: int = 24, rotation=None):
    """A closed ellipsoid (poles on its local Y axis), outward faces."""
    t = np.linspace(0.0, np.pi, rows + 1)[1:-1]
    p = np.linspace(0.0, 2 * np.pi, cols + 1)[:-1]
    tt, pp = np.meshgrid(t, p, indexing="ij")
    unit = np.stack([np.sin(tt) * np.sin(pp), np.cos(tt), np.sin(tt) * np.cos(pp)], -1)
    v = unit.reshape(-1, 3)
    v = np.concatenate([v, [[0, 1, 0], [0, -1, 0]]]) * np.asarray(radii, float)
    if rotation is not None:
        v = v @ np.asarray(rotation, float).T
    v = v + np.asarray(center, float)
    n = len(t) * cols
    f = [grid_faces(len(t), cols, offset=0)]
    f.append(fan(n, np.arange(cols)))
    f.append(fan(n + 1, np.arange(n - cols, n), reverse=True))
    faces = np.concatenate(f)
    return v, orient_closed(v, faces)


def _outward(v, faces, center):
    """Flip the winding of ``faces`` if most of them point towards ``center``."""
    tri = v[faces]
    nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    out = np.einsum("ij,ij->i", nrm, tri.mean(1) - center)
    return faces if np.sum(out) >= 0 else faces[:, [0, 2, 1]]


def sphere_cap(radius, center, axis, half_angle_deg, rows=6, cols=24, inner=None, up=None):
    """A spherical cap around ``axis`` (a disc-like shell of the sphere), outward faces.
    ``inner`` (degrees) leaves a hole in the middle (an annulus)."""
    k = np.asarray(axis, float)
    k = k / np.linalg.norm(k)
    u = np.cross(k, up if up is not None else ([0, 1, 0] if abs(k[1]) < 0.9 else [1, 0, 0]))
    u /= np.linalg.norm(u)
    w = np.cross(k, u)
    t0 = 0.0 if inner is None else np.radians(inner)
    t = np.linspace(t0, np.radians(half_angle_deg), rows + 1)
    if inner is None:
        t = t[1:]
    p = np.linspace(0.0, 2 * np.pi, cols + 1)[:-1]
    tt, pp = np.meshgrid(t, p, indexing="ij")
    d = (np.cos(tt)[..., None] * k + np.sin(tt)[..., None]
         * (np.cos(pp)[..., None] * u + np.sin(pp)[..., None] * w))
    v = d.reshape(-1, 3) * radius + np.asarray(center, float)
    faces = grid_faces(len(t), cols)
    if inner is None:
        v = np.concatenate([v, [np.asarray(center, float) + radius * k]])
        faces = np.concatenate([faces, fan(len(v) - 1, np.arange(cols))])
    return v, _outward(v, faces, np.asarray(center, float))


def tube(points, radii, cols=12, caps=True, up=(0, 1, 0), radii2=None):
    """A tube along a polyline ``points (k, 3)`` with radius per point (elliptical with
    ``radii2`` across the second axis), closed by rounded caps.  Outward faces."""
    pts = np.asarray(points, float)
    r1 = np.broadcast_to(np.asarray(radii, float), (len(pts),))
    r2 = r1 if radii2 is None else np.broadcast_to(np.asarray(radii2, float), (len(pts),))
    tan = np.gradient(pts, axis=0)
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    upv = np.asarray(up, float)
    n1 = np.cross(tan, upv)
    bad = np.linalg.norm(n1, axis=1) < 1e-6
    n1[bad] = np.cross(tan[bad], [1.0, 0.0, 0.0])
    n1 /= np.linalg.norm(n1, axis=1, keepdims=True)
    n2 = np.cross(n1, tan)
    a = np.linspace(0, 2 * np.pi, cols + 1)[:-1]
    ring = (np.cos(a)[None, :, None] * n1[:, None] * r1[:, None, None]
            + np.sin(a)[None, :, None] * n2[:, None] * r2[:, None, None])
    v = (pts[:, None] + ring).reshape(-1, 3)
    faces = [grid_faces(len(pts), cols)]
    if caps:
        n = len(v)
        v = np.concatenate([v, [pts[0] - tan[0] * r1[0] * 0.6, pts[-1] + tan[-1] * r1[-1] * 0.6]])
        faces.append(fan(n, np.arange(cols), reverse=True))
        faces.append(fan(n + 1, np.arange(n - cols, n)))
    faces = np.concatenate(faces)
    if caps:
        return v, orient_closed(v, faces)
    tri = v[faces[: cols]]
    nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    if np.sum(np.einsum("ij,ij->i", nrm, tri.mean(1) - pts[0])) < 0:
        faces = faces[:, [0, 2, 1]]
    return v, faces


def capsule(p0, p1, radius, rows=8, cols=14, radius1=None):
    """A capsule (tapered with ``radius1``) from ``p0`` to ``p1``: a tube with hemispherical
    ends."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    r0 = float(radius)
    r1 = r0 if radius1 is None else float(radius1)
    axis = p1 - p0
    length = np.linalg.norm(axis)
    k = axis / length
    # profile: hemisphere at p0, straight, hemisphere at p1
    t0 = np.linspace(-np.pi / 2, 0, rows // 2 + 1)
    t1 = np.linspace(0, np.pi / 2, rows // 2 + 1)
    along = np.concatenate([r0 * np.sin(t0), length + r1 * np.sin(t1)])
    rad = np.concatenate([r0 * np.cos(t0), r1 * np.cos(t1)])
    along, rad = along[1:-1], rad[1:-1]
    pts = p0 + along[:, None] * k
    v, f = tube(pts, rad, cols=cols, caps=False, up=_perp(k))
    n = len(v)
    v = np.concatenate([v, [p0 - r0 * k, p1 + r1 * k]])
    f = np.concatenate([f, fan(n, np.arange(cols), reverse=True), fan(n + 1, np.arange(n - cols, n))])
    return v, orient_closed(v, f)


def _perp(k):
    h = np.array([0.0, 0.0, 1.0]) if abs(k[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    return np.cross(k, np.cross(h, k))


def _outward_tube(v, faces, pts):
    c = pts.mean(0)
    tri = v[faces]
    nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    # distance of the face from the axis line
    k = pts[-1] - pts[0]
    k = k / np.linalg.norm(k)
    m = tri.mean(1) - c
    radial = m - np.outer(m @ k, k)
    radial += 1e-3 * m
    return faces if np.sum(np.einsum("ij,ij->i", nrm, radial)) >= 0 else faces[:, [0, 2, 1]]


def cylinder(p0, p1, radius, cols=24, radius1=None, bevel=0.0):
    """A closed (optionally tapered) cylinder from ``p0`` to ``p1`` with flat caps."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    k = (p1 - p0) / np.linalg.norm(p1 - p0)
    r1 = radius if radius1 is None else radius1
    if bevel:
        pts = [p0, p0 + k * bevel, p1 - k * bevel, p1]
        rad = [radius - bevel, radius, r1, r1 - bevel]
    else:
        pts, rad = [p0, p1], [radius, r1]
    v, f = tube(np.array(pts), np.array(rad), cols=cols, caps=False, up=_perp(k))
    n = len(v)
    v = np.concatenate([v, [p0, p1]])
    f = np.concatenate([f, fan(n, np.arange(cols), reverse=True),
                        fan(n + 1, np.arange(n - cols, n))])
    return v, orient_closed(v, f)


def revolve(ys, rx, rz, cols=48, center=(0, 0, 0), close=True):
    """A surface of revolution with elliptical sections: at height ``ys[i]`` the section has
    radii ``rx[i]`` (X) and ``rz[i]`` (Z).  Closed at both ends by fans when ``close``."""
    ys, rx, rz = (np.asarray(a, float) for a in (ys, rx, rz))
    a = np.linspace(0, 2 * np.pi, cols + 1)[:-1]
    v = np.stack([rx[:, None] * np.sin(a), np.broadcast_to(ys[:, None], (len(ys), cols)),
                  rz[:, None] * np.cos(a)], -1).reshape(-1, 3) + np.asarray(center, float)
    f = [grid_faces(len(ys), cols)]
    if close:
        n = len(v)
        c = np.asarray(center, float)
        v = np.concatenate([v, [c + (0, ys[0], 0), c + (0, ys[-1], 0)]])
        f += [fan(n, np.arange(cols)), fan(n + 1, np.arange(n - cols, n), reverse=True)]
    f = np.concatenate(f)
    if close:
        return v, orient_closed(v, f)
    tri = v[f]
    nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    m = tri.mean(1) - np.asarray(center, float)
    m[:, 1] = 0
    if np.sum(np.einsum("ij,ij->i", nrm, m)) < 0:
        f = f[:, [0, 2, 1]]
    return v, f


def shell(point, rows, cols, thickness=0.06):
    """A thick shell (closed, for an outline) over a patch of a surface.  ``point(t, phi,
    k)`` gives the points ``(rows, cols, 3)`` for ``t (rows, 1)`` in [0, 1] from the pole to the
    edge, ``phi (1, cols)`` around, ``k`` the radial scale (1 outside, 1 - thickness inside)."""
    t = np.linspace(0.0, 1.0, rows + 1)[1:, None]
    phi = np.linspace(0.0, 2 * np.pi, cols + 1)[:-1][None, :]
    outer = point(t, phi, 1.0).reshape(-1, 3)
    inner = point(t, phi, 1.0 - thickness).reshape(-1, 3)
    po = point(np.zeros((1, 1)), np.zeros((1, 1)), 1.0).reshape(-1, 3)
    pi = point(np.zeros((1, 1)), np.zeros((1, 1)), 1.0 - thickness).reshape(-1, 3)
    n = rows * cols
    v = np.concatenate([outer, inner, po, pi])
    f = [grid_faces(rows, cols), grid_faces(rows, cols, offset=n)[:, [0, 2, 1]],
         fan(2 * n, np.arange(cols)), fan(2 * n + 1, n + np.arange(cols), reverse=True)]
    a = np.arange((rows - 1) * cols, rows * cols)
    b_ = np.roll(a, -1)
    f.append(np.stack([a, a + n, b_], -1))
    f.append(np.stack([b_, a + n, b_ + n], -1))
    return v, orient_closed(v, np.concatenate(f))


def hair_shell(center, radii, edge_deg, rows=12, cols=52, thickness=0.05):
    """A thick hair (or helmet) shell over the top of the head: an ellipsoid patch around +Y
    whose edge lies ``edge_deg(phi)`` degrees from the top (``phi`` = 0 at the front, +Z)."""
    center = np.asarray(center, float)
    radii = np.asarray(radii, float)

    def point(t, phi, k):
        theta = np.radians(edge_deg(phi)) * t
        d = np.stack(np.broadcast_arrays(np.sin(theta) * np.sin(phi), np.cos(theta),
                                         np.sin(theta) * np.cos(phi)), -1)
        return center + d * radii * k

    return shell(point, rows, cols, thickness)


def merge(*meshes):
    """Concatenate ``(v, f)`` pairs into one."""
    vs, fs, n = [], [], 0
    for v, f in meshes:
        vs.append(np.asarray(v, float))
        fs.append(np.asarray(f, np.int64) + n)
        n += len(v)
    return np.concatenate(vs), np.concatenate(fs)


def rot(axis, deg):
    """``(3, 3)`` rotation matrix about ``axis`` by ``deg`` degrees."""
    k = np.asarray(axis, float)
    k = k / np.linalg.norm(k)
    a = np.radians(deg)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * kx + (1 - np.cos(a)) * kx @ kx



def sweep(line, side, up, profile, caps=True):
    """Sweep a closed 2D ``profile (m, 2)`` (coordinates along ``side`` and ``up``) along
    ``line (k, 3)``; ``side``/``up`` are ``(k, 3)`` frames.  Closed by fans; outward faces."""
    line = np.asarray(line, float)
    prof = np.asarray(profile, float)
    m = len(prof)
    v = (line[:, None] + prof[None, :, 0, None] * side[:, None] + prof[None, :, 1, None] * up[:, None])
    v = v.reshape(-1, 3)
    f = grid_faces(len(line), m)
    if caps:
        n = len(v)
        v = np.concatenate([v, [v[:m].mean(0), v[n - m:n].mean(0)]])
        f = np.concatenate([f, fan(n, np.arange(m)), fan(n + 1, np.arange(n - m, n), reverse=True)])
    return v, orient_closed(v, f)


def orient_closed(v, f):
    """Flip the winding of a closed mesh if its signed volume is negative."""
    tri = v[f]
    vol = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum()
    return f if vol >= 0 else f[:, [0, 2, 1]]


def superellipse(m=16, power=0.45):
    a = np.linspace(0, 2 * np.pi, m + 1)[:-1]
    c, s = np.cos(a), np.sin(a)
    return np.stack([np.sign(c) * np.abs(c) ** power, np.sign(s) * np.abs(s) ** power], -1)


def drop_unused(v, f):
    used = np.unique(f)
    remap = np.full(len(v), -1, np.int64)
    remap[used] = np.arange(len(used))
    return v[used], remap[f]


def frame_from_normal(n):
    """Orthonormal (side, up, n) with side close to +X."""
    n = np.asarray(n, float) / np.linalg.norm(n)
    side = np.cross([0.0, 1.0, 0.0], n)
    side /= np.linalg.norm(side)
    up = np.cross(n, side)
    return side, up, n


