"""Shared construction code for the characters built from code (Olga and the human face).

Geometry helpers return ``(vertices (k, 3) float64, faces (f, 3) int64)`` in millimetres; the
rigging helpers add parts, landmarks and the standard parameters (docs/parameters.md) to an
:class:`olga.build.CharacterBuilder`.

Conventions: millimetres, +Y up, the character looks towards +Z, +X is its left; degrees.
Everything is deterministic (no random numbers), so a build script reproduces its file exactly.

The face is described by a :class:`FaceSpec`; :func:`build_face` makes the head skin (an
ellipsoid with optional warps, meshed in rings around the mouth so that the mouth opening and
the skin around it are dense), the lips, teeth, tongue, hard palate, mouth cavity, eyes, lids and
brows, and defines every articulation and face parameter with target and prototype points.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from olga.build import CharacterBuilder
from olga.maths import smoothstep

# --------------------------------------------------------------------------- geometry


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


# --------------------------------------------------------------------------- the face


@dataclass
class FaceSpec:
    """Proportions of a face, in millimetres (head centre, radii, where the mouth and eyes sit)."""

    head_center: tuple = (0.0, 0.0, 0.0)
    head_radii: tuple = (92.0, 108.0, 98.0)
    #: z warp of the front of the head: callable (x, y) -> dz (mm), or None
    warp: object = None
    #: x narrowing of the lower head: callable (y) -> factor, or None
    narrow: object = None
    mouth_y: float = -52.0
    mouth_half_width: float = 21.0
    upper_lip_height: float = 4.2   # half of the upper lip's height at the centre
    lower_lip_height: float = 4.8
    lip_depth: float = 4.2          # half of the lips' depth at the centre
    lip_smile: float = 1.5          # the corners of the lip line are this much higher
    lip_out: float = 1.0            # the lip line sits this much in front of the skin
    spread: float = 1.32            # mouth_width 100 %: the lips this many times wider
    spread_thin: float = 1.0        # ... and this many times as tall (thinner when < 1)
    protrusion: float = 8.0         # lip_protrusion 100 %: the lip centre this far forward
    incisor_show: float = 1.3       # the upper incisors' edge this far below the lip line
    hinge: tuple = (0.0, -22.0, -5.0)
    eye_x: float = 34.0
    eye_y: float = 12.0
    eye_radius: float = 21.0
    eye_depth: float = 10.0         # eye centre this far behind the skin
    iris_deg: float = 30.0
    pupil_deg: float = 15.0
    lid_open_deg: float = 22.0      # upper lid edge elevation when open
    lower_lid_deg: float = -34.0    # lower lid edge elevation
    brow_y: float = 46.0
    brow_length: float = 30.0
    brow_thickness: float = 3.2
    nose: tuple | None = (9.0, 8.0, 9.0)   # radii of the nose ball (None: the warp makes it)
    nose_y: float = -18.0
    colors: dict = field(default_factory=dict)
    lashes: bool = True
    iris_color: tuple = (0.05, 0.45, 0.55, 1.0)
    rings: int = 22
    segments: int = 60


DEFAULT_COLORS = {
    "skin": (0.86, 0.84, 0.90, 1.0),
    "lip": (0.80, 0.10, 0.22, 1.0),
    "teeth": (0.95, 0.95, 0.92, 1.0),
    "mouth": (0.09, 0.015, 0.03, 1.0),
    "tongue": (0.75, 0.22, 0.28, 1.0),
    "palate": (0.42, 0.07, 0.10, 1.0),
    "eye": (0.97, 0.97, 0.97, 1.0),
    "pupil": (0.01, 0.01, 0.015, 1.0),
    "highlight": (1.0, 1.0, 1.0, 1.0),
    "lid": (0.62, 0.52, 0.85, 1.0),
    "lower_lid": (0.86, 0.84, 0.90, 1.0),
    "lash": (0.05, 0.03, 0.08, 1.0),
    "brow": (0.20, 0.10, 0.30, 1.0),
    "nose": (0.86, 0.84, 0.90, 1.0),
}


class Face:
    """The head surface of a :class:`FaceSpec` and points on it."""

    def __init__(self, spec: FaceSpec):
        self.s = spec
        self.c = np.asarray(spec.head_center, float)
        self.r = np.asarray(spec.head_radii, float)

    def warp(self, p: np.ndarray) -> np.ndarray:
        """Ellipsoid points ``(k, 3)`` -> head surface points."""
        p = np.array(p, float)
        rel = p - self.c
        if self.s.narrow is not None:
            rel[:, 0] *= self.s.narrow(rel[:, 1])
        if self.s.warp is not None:
            front = smoothstep(0.0, 0.5 * self.r[2], rel[:, 2])
            rel[:, 2] += self.s.warp(rel[:, 0], rel[:, 1]) * front
        return rel + self.c

    def front_point(self, x, y) -> np.ndarray:
        """The head surface point ``(k, 3)`` in front at final coordinates ``(x, y)``."""
        x = np.atleast_1d(np.asarray(x, float))
        y = np.broadcast_to(np.asarray(y, float), x.shape)
        ry = y - self.c[1]
        rx = x - self.c[0]
        if self.s.narrow is not None:
            rx = rx / self.s.narrow(ry)
        q = 1.0 - (rx / self.r[0]) ** 2 - (ry / self.r[1]) ** 2
        z = self.r[2] * np.sqrt(np.clip(q, 1e-6, None))
        p = np.stack([rx + self.c[0], y, z + self.c[2]], -1)
        return self.warp(p)

    def normal_at(self, x, y, h=0.5) -> np.ndarray:
        px = self.front_point(np.asarray(x) + h, y) - self.front_point(np.asarray(x) - h, y)
        py = self.front_point(x, np.asarray(y) + h) - self.front_point(x, np.asarray(y) - h)
        n = np.cross(px, py)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def inside(self, p) -> np.ndarray:
        """Whether points ``(k, 3)`` are inside the (unwarped-z approximated) head."""
        p = np.asarray(p, float)
        rel = p - self.c
        rx = rel[:, 0]
        if self.s.narrow is not None:
            rx = rx / self.s.narrow(rel[:, 1])
        surf = self.front_point(p[:, 0], p[:, 1])[:, 2]
        q = (rx / self.r[0]) ** 2 + (rel[:, 1] / self.r[1]) ** 2
        return (q < 1.0) & (p[:, 2] < surf)

    # ---------------------------------------------------------------- skin mesh

    def skin(self):
        """The head skin with a mouth opening, in rings around the mouth: ring 0 is the rim of
        the opening.  Returns ``(vertices, faces, ring_of_vertex)``."""
        s = self.s
        nseg = s.segments
        phi = np.linspace(0, 2 * np.pi, nseg + 1)[:-1]
        # flat rings around the mouth, in mm on the face (x, y), then projected on the skin
        w0 = s.mouth_half_width - 2.0
        e0 = min(s.upper_lip_height, s.lower_lip_height) * 0.9
        flat = []
        a, b = w0, e0
        steps = 0
        # stay on the front of the face: the flat rings end well inside the silhouette
        rel_y = s.mouth_y - self.c[1]
        half_width = self.r[0] * np.sqrt(max(1.0 - (rel_y / self.r[1]) ** 2, 0.1))
        if s.narrow is not None:
            half_width *= float(s.narrow(np.array([rel_y]))[0])
        a_max = min(58.0, 0.66 * half_width)
        b_down = 0.55 * (rel_y + self.r[1])
        while a < a_max:
            flat.append((a, b))
            step = 1.0 + 0.09 * (a - w0) + 0.5 * steps ** 0.5
            a += step
            b += step * (1.0 + 0.03 * (a - w0))
            b = min(b, 0.82 * a)
            steps += 1
        pts = []
        for a, b in flat:
            cx = a * np.cos(phi)
            # rim: follow the lip line (its smile) and get rounder outwards
            lip_y = s.mouth_y + s.lip_smile * (np.clip(cx / s.mouth_half_width, -1, 1)) ** 2
            sn = np.sin(phi)
            b_up = min(1.4 * b, 1.15 * (s.eye_y - s.mouth_y))
            cy = lip_y + np.where(sn > 0, b_up, min(b, b_down)) * sn
            pts.append(self.front_point(cx, cy))
        last = pts[-1]
        # from the last flat ring, slerp the directions to the back pole
        d_last = (last - self.c) / self.r
        d_last /= np.linalg.norm(d_last, axis=1, keepdims=True)
        back = -np.mean(d_last, axis=0)
        back /= np.linalg.norm(back)
        n_back = s.rings
        for j in range(1, n_back):
            t = j / n_back
            om = np.arccos(np.clip(d_last @ back, -1, 1))[:, None]
            d = (np.sin((1 - t) * om) * d_last + np.sin(t * om) * back) / np.sin(om)
            pts.append(self.warp(self.c + d * self.r))
        v = np.concatenate(pts)
        nrings = len(pts)
        faces = grid_faces(nrings, nseg)
        pole = self.warp(self.c + back[None] * self.r)
        v = np.concatenate([v, pole])
        faces = np.concatenate([faces, fan(len(v) - 1, np.arange((nrings - 1) * nseg, nrings * nseg))])
        faces = _outward(v, faces, self.c)
        ring = np.repeat(np.arange(nrings), nseg)
        ring = np.concatenate([ring, [nrings]])
        self.n_flat = len(flat)
        return v, faces, ring


# --------------------------------------------------------------------------- lips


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


# --------------------------------------------------------------------------- building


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


def _drop_unused(v, f):
    used = np.unique(f)
    remap = np.full(len(v), -1, np.int64)
    remap[used] = np.arange(len(used))
    return v[used], remap[f]


def _frame_from_normal(n):
    """Orthonormal (side, up, n) with side close to +X."""
    n = np.asarray(n, float) / np.linalg.norm(n)
    side = np.cross([0.0, 1.0, 0.0], n)
    side /= np.linalg.norm(side)
    up = np.cross(n, side)
    return side, up, n


def falloff(d, radius):
    """1 at distance 0, 0 from ``radius`` on, smooth."""
    return smoothstep(radius, 0.0, d)


def build_face(b: CharacterBuilder, spec: FaceSpec) -> dict:
    """Add the face parts, landmarks and the speech and face parameters to ``b``.

    Returns a dict of useful points and blocks for the caller (``head_start`` etc.).
    """
    face = Face(spec)
    col = {**DEFAULT_COLORS, **spec.colors}
    sp = spec
    W = sp.mouth_half_width
    s_line, line, line_n = lip_line(face)
    centre = line[len(line) // 2]
    ym = sp.mouth_y
    zl = centre[2]
    side_m, up_m, n_m = _frame_from_normal(face.normal_at(0.0, ym)[0])

    # ---------------------------------------------------------------- inside of the mouth
    z_inc = zl - sp.lip_depth - 1.4           # front of the upper incisors
    y_inc = ym - sp.incisor_show              # biting edge of the upper incisors
    ut_v, ut_f, ut_edge = teeth_arch(y_inc, z_inc, W * 0.78, 7.0, 4.2, upper=True)
    lt_v, lt_f, lt_edge = teeth_arch(y_inc - 0.6, z_inc - 1.2, W * 0.72, 6.0, 4.0, upper=False)
    # the cavity: an ellipsoid cup behind the mouth, open towards the front
    cav_c = np.array([0.0, ym - 4.0, zl - 24.0])
    cav_r = np.array([W + 9.0, 24.0, 26.0])
    cv, cf = ellipsoid(cav_r, cav_c, rows=16, cols=28)
    rel = (cv - cav_c) @ np.stack([side_m, up_m, n_m], 1)
    keep = ~np.all(rel[cf][:, :, 2] > 13.0, axis=1)
    cv, cf = _drop_unused(cv, cf[keep])
    # keep the cup behind the skin: push its front back under the surface
    surf = face.front_point(cv[:, 0], cv[:, 1])[:, 2]
    cv[:, 2] = np.minimum(cv[:, 2], surf - 3.0 - 5.0 * np.clip(np.abs(cv[:, 0]) / W, 0, 1.3) ** 2)
    # tongue: a flattened ellipsoid lying on the floor of the mouth, tip behind the lower teeth
    tongue_len = 26.0
    tip_z = z_inc - 1.2 - 4.0 - 1.2
    tg_c = np.array([0.0, ym - 9.0, tip_z - tongue_len])
    tg_v, tg_f = ellipsoid((W * 0.6, 5.5, tongue_len), tg_c, rows=12, cols=18)
    # make the top flatter and the tip a bit rounder
    top = tg_v[:, 1] > tg_c[1]
    tg_v[top, 1] = tg_c[1] + (tg_v[top, 1] - tg_c[1]) * 0.8
    # the hard palate: a vault behind the upper teeth
    pal_c = np.array([0.0, y_inc + 9.0, z_inc - 18.0])
    pv, pf = ellipsoid((W * 0.62, 5.0, 15.0), pal_c, rows=8, cols=18)

    # keep the teeth well behind the skin (a receding chin would show the lower row)
    for tv in (ut_v, lt_v):
        surf = face.front_point(tv[:, 0], tv[:, 1])[:, 2]
        tv[:, 2] = np.minimum(tv[:, 2], surf - 4.0)
    lt = b.add_part("lower_teeth", lt_v, lt_f, color=col["teeth"], roughness=0.3)
    tongue = b.add_part("tongue", tg_v, tg_f, color=col["tongue"], roughness=0.5)
    cavity = b.add_part("mouth", cv, cf, color=col["mouth"], two_sided=True, roughness=1.0)
    # ---------------------------------------------------------------- lips
    uv, uf, ucontact = lip_tube(face, upper=True)
    lv, lf, lcontact = lip_tube(face, upper=False)
    upper = b.add_part("upper_lip", uv, uf, color=col["lip"], roughness=0.35)
    lower = b.add_part("lower_lip", lv, lf, color=col["lip"], roughness=0.35)
    # ---------------------------------------------------------------- skin
    sv, sf, ring = face.skin()
    skin = b.add_part("skin", sv, sf, color=col["skin"], roughness=0.5)
    b.add_part("palate", pv, pf, color=col["palate"], roughness=0.9)
    ut = b.add_part("upper_teeth", ut_v, ut_f, color=col["teeth"], roughness=0.3)
    ny = sp.nose_y
    nose = None
    if sp.nose is not None:  # a separate nose ball (else the nose is a warp of the skin)
        nose_base = face.front_point(0.0, ny)[0]
        nv, nf = ellipsoid(sp.nose, nose_base + (0, 0, sp.nose[2] * 0.25), rows=12, cols=20)
        nose = b.add_part("nose", nv, nf, color=col["nose"], roughness=0.45)

    # ---------------------------------------------------------------- eyes
    eyes = {}
    for side, sx in (("left", 1.0), ("right", -1.0)):
        ex = sx * sp.eye_x
        surf = face.front_point(ex, sp.eye_y)[0]
        ec = np.array([ex, sp.eye_y, surf[2] - sp.eye_depth])
        r = sp.eye_radius
        ev, ef = ellipsoid((r, r, r), ec, rows=12, cols=24)
        eb = b.add_part(f"eye_{side}", ev, ef, color=col["eye"], roughness=0.25)
        iv, if_ = sphere_cap(r + 0.12, ec, (0, 0, 1), sp.iris_deg, rows=3, cols=28,
                             inner=sp.pupil_deg - 2)
        b.add_part(f"iris_{side}", iv, if_, color=sp.iris_color, roughness=0.3)
        pv_, pf_ = sphere_cap(r + 0.2, ec, (0, 0, 1), sp.pupil_deg, rows=3, cols=20)
        pupil = b.add_part(f"pupil_{side}", pv_, pf_, color=col["pupil"], roughness=0.2)
        hl_axis = rot((1, 0, 0), -13) @ rot((0, 1, 0), 11 * sx * 0 - 11) @ np.array([0, 0, 1.0])
        hv, hf = sphere_cap(r + 0.3, ec, hl_axis, 7.0, rows=2, cols=14)
        hl = b.add_part(f"highlight_{side}", hv, hf, color=col["highlight"], roughness=0.1)
        eyes[side] = dict(center=ec, radius=r, start=eb.start, stop=hl.stop,
                          pupil=pupil.stop - 1)
    # lids: the upper lid is a shell around an axis tilted back, its front edge at
    # ``lid_open_deg``; a dark liner along its edge and lashes at the outer corner
    for side, sx in (("left", 1.0), ("right", -1.0)):
        e = eyes[side]
        ec, r = e["center"], e["radius"]
        tilt = 25.0
        axis = rot((1, 0, 0), -tilt) @ np.array([0, 1.0, 0])  # tilted back (towards -Z)
        edge_front = np.array([0, np.sin(np.radians(sp.lid_open_deg)),
                               np.cos(np.radians(sp.lid_open_deg))])
        half = np.degrees(np.arccos(np.clip(axis @ edge_front, -1, 1)))
        rl = r + 1.4
        lid_v, lid_f = sphere_cap(rl, ec, axis, half, rows=8, cols=36, up=(0, 0, 1))
        lid = b.add_part(f"eyelid_{side}", lid_v, lid_f, color=col["lid"], two_sided=True,
                         roughness=0.45)
        # the lid edge: points at the cap's rim
        rim = lid_v[(8 - 1) * 36:8 * 36]
        front_half = rim[rim[:, 2] > ec[2] + 0.2 * r]
        order = np.argsort(front_half[:, 0])
        edge = front_half[order]
        edge = (edge - ec) / np.linalg.norm(edge - ec, axis=1, keepdims=True) * (rl + 0.2) + ec
        liner_v, liner_f = tube(edge, np.full(len(edge), 0.9), cols=6)
        parts_ = [(liner_v, liner_f)]
        if sp.lashes:
            outer = edge[-1] if sx > 0 else edge[0]
            for k, ang in enumerate((18.0, 38.0, 58.0)):
                i0 = len(edge) - 1 - 2 * k if sx > 0 else 2 * k
                base = edge[i0]
                out = (base - ec) / np.linalg.norm(base - ec)
                dirv = out * 0.6 + np.array([sx * np.cos(np.radians(ang)),
                                             np.sin(np.radians(ang)), 0.0])
                dirv /= np.linalg.norm(dirv)
                pts = base + np.outer(np.linspace(0, 1, 5), dirv * 7.5)
                pts += np.outer(np.linspace(0, 1, 5) ** 2, np.array([0, 1.5, 0]))
                parts_.append(tube(pts, np.linspace(0.9, 0.25, 5), cols=5))
            del outer
        lash_v, lash_f = merge(*parts_)
        lash = b.add_part(f"lashes_{side}", lash_v, lash_f, color=col["lash"], roughness=0.5)
        e["lid"] = (lid.start, lash.stop)
        e["lid_front"] = b.nearest(ec + rl * edge_front, f"eyelid_{side}")
    # lower lids: static shells around -Y tilted forward (after both upper lids, so that one
    # rotation can close both upper lids: their axes are the same line)
    for side in ("left", "right"):
        e = eyes[side]
        ec, r = e["center"], e["radius"]
        laxis = rot((1, 0, 0), 20.0) @ np.array([0, -1.0, 0])
        lfront = np.array([0, np.sin(np.radians(sp.lower_lid_deg)),
                           np.cos(np.radians(sp.lower_lid_deg))])
        lhalf = np.degrees(np.arccos(np.clip(laxis @ lfront, -1, 1)))
        ll_v, ll_f = sphere_cap(r + 1.0, ec, laxis, lhalf, rows=6, cols=32, up=(0, 0, 1))
        ll = b.add_part(f"lower_lid_{side}", ll_v, ll_f, color=col["lower_lid"], two_sided=True,
                        roughness=0.5)
        e["lower_lid"] = b.nearest(ec + (r + 1.0) * lfront, f"lower_lid_{side}")
        e["lower_lid_block"] = ll
    # brows
    brows = {}
    for side, sx in (("left", 1.0), ("right", -1.0)):
        t = np.linspace(-1, 1, 17)
        bx = sx * (sp.eye_x + t * sp.brow_length / 2)
        by = sp.brow_y + 4.0 * (1 - t ** 2) - 1.0 * t * 0
        pts = face.front_point(bx, by) + face.normal_at(bx, by) * 2.5
        thick = sp.brow_thickness * (0.55 + 0.45 * np.sin((t + 1) / 2 * np.pi) ** 0.7)
        thick = thick * (1.0 - 0.25 * (sx * bx > sx * sp.eye_x))
        bv, bf = tube(pts, thick, cols=10, radii2=thick * 0.6, up=(0, 0, 1))
        blk = b.add_part(f"brow_{side}", bv, bf, color=col["brow"], roughness=0.6)
        inner = pts[0] if sx > 0 else pts[-1]
        outer = pts[-1] if sx > 0 else pts[0]
        brows[side] = dict(block=blk, inner=b.nearest(inner, f"brow_{side}"),
                           outer=outer, centre=b.nearest(pts[8], f"brow_{side}"),
                           normal=face.normal_at(sx * sp.eye_x, sp.brow_y)[0])

    v = b.vertices()
    lm = b.landmark
    # ---------------------------------------------------------------- landmarks
    nsl = len(s_line)
    mid = nsl // 2
    lm("upper_lip_center", upper.start + ucontact[mid])
    lm("lower_lip_center", lower.start + lcontact[mid])
    lm("mouth_corner_left", upper.start + ucontact[-1])
    lm("mouth_corner_right", upper.start + ucontact[0])
    lm("lower_corner_left", lower.start + lcontact[-1])
    lm("lower_corner_right", lower.start + lcontact[0])
    line_idx = np.linspace(2, nsl - 3, 9).round().astype(int)
    for k, i in enumerate(line_idx):
        lm(f"lip_line_upper_{k}", upper.start + ucontact[i])
        lm(f"lip_line_lower_{k}", lower.start + lcontact[i])
    uv_rows = v[upper.start:upper.stop]
    lm("upper_lip_top", upper.start + int(np.argmax(np.where(np.abs(uv_rows[:, 0]) < 2,
                                                                uv_rows[:, 1], -1e9))))
    lvr = v[lower.start:lower.stop]
    lm("lower_lip_bottom", lower.start + int(np.argmin(np.where(np.abs(lvr[:, 0]) < 2,
                                                                   lvr[:, 1], 1e9))))
    ut_rel = v[ut.start:ut.stop]
    score = -np.abs(ut_rel[:, 0]) * 3 - ut_rel[:, 1] * 2 + ut_rel[:, 2]
    lm("upper_incisor_edge", ut.start + int(np.argmax(score)))
    lt_rel = v[lt.start:lt.stop]
    lm("lower_incisor_edge", lt.start + int(np.argmax(-np.abs(lt_rel[:, 0]) * 3
                                                        + lt_rel[:, 1] * 2 + lt_rel[:, 2])))
    tg = v[tongue.start:tongue.stop]
    lm("tongue_tip", tongue.start + int(np.argmax(tg[:, 2] - np.abs(tg[:, 0]))))
    inc = v[b.landmarks["upper_incisor_edge"]]
    lm("palate_target", b.nearest(inc + (0, 6.5, -8.0), "palate"))
    if nose is not None:
        lm("nose_tip", nose.start + int(np.argmax(v[nose.start:nose.stop, 2])))
    else:
        sk = v[skin.start:skin.stop]
        near = (np.abs(sk[:, 0]) < 4.0) & (np.abs(sk[:, 1] - ny) < 12.0)
        lm("nose_tip", skin.start + int(np.argmax(np.where(near, sk[:, 2], -1e9))))
    chin_p = face.front_point(0.0, ym - 38.0)[0]
    lm("chin", b.nearest(chin_p, "skin"))
    for side in ("left", "right"):
        lm(f"eye_{side}", eyes[side]["pupil"])
        lm(f"eyelid_{side}", eyes[side]["lid_front"])
        lm(f"lower_lid_{side}", eyes[side]["lower_lid"])
        lm(f"brow_{side}", brows[side]["centre"])
        lm(f"brow_inner_{side}", brows[side]["inner"])

    # ---------------------------------------------------------------- weights
    skin_v = v[skin.start:skin.stop]
    lips_idx = np.arange(upper.start, lower.stop)
    lips_v = v[upper.start:lower.stop]

    def lip_dist(p):
        """Distance (mm, in x/y on the face) from the segment of the lip line."""
        dx = np.maximum(np.abs(p[:, 0]) - W, 0.0)
        ly = ym + sp.lip_smile * np.minimum((p[:, 0] / W) ** 2, 1.0)
        dy = p[:, 1] - ly
        dz = np.minimum(p[:, 2] - (zl - 25.0), 0.0)
        return np.sqrt(dx ** 2 + dy ** 2 + dz ** 2)

    front = smoothstep(zl - 45.0, zl - 20.0, skin_v[:, 2])

    def skin_around(radius):
        w = falloff(lip_dist(skin_v), radius) * front
        return w

    skin_ring = ring[:len(skin_v)]

    def contiguous(lip_w, skin_w):
        """Lips and skin weights as one contiguous influence: the lips block is followed by the
        skin, whose rings run outwards from the mouth, so keeping every vertex of the inner rings
        (with at least 1.1 %) and none of the outer ones makes the influence one slice of the
        vertex array, which evaluates fastest.  Only for deformators that move both lips alike."""
        lip_w = np.maximum(lip_w, 0.011)
        live = skin_ring[skin_w >= 0.01]
        k = int(live.max()) + 1 if live.size else 0
        skin_w = np.where(skin_ring < k, np.maximum(skin_w, 0.011), 0.0)
        return (np.concatenate([lips_idx, np.arange(skin.start, skin.stop)]),
                np.concatenate([lip_w, skin_w]))

    def lips_and_skin(radius, lip_w=None):
        lw = np.ones(len(lips_idx)) if lip_w is None else lip_w
        return contiguous(lw, skin_around(radius))

    # jaw weights of the skin: 0 above the lip line, 1 below, continuous at the corners
    def jaw_core(p):
        ly = ym + sp.lip_smile * np.minimum((p[:, 0] / W) ** 2, 1.0)
        dy = p[:, 1] - ly
        band = np.minimum(0.4 + 0.5 * np.maximum(np.abs(p[:, 0]) - 0.55 * W, 0.0), 22.0)
        return smoothstep(band, -band, dy)

    hinge = np.asarray(sp.hinge, float)
    w_skin_jaw = (jaw_core(skin_v) * smoothstep(hinge[2] - 5, hinge[2] + 35, skin_v[:, 2])
                  * smoothstep(W + 55, W + 15, np.abs(skin_v[:, 0]))
                  * smoothstep(hinge[1] + 15, hinge[1] - 10, skin_v[:, 1]))
    rim = np.flatnonzero(ring == 0)
    rim_v = skin_v[rim]
    rim_w = w_skin_jaw[rim]
    up_rim = rim_v[:, 1] >= ym + sp.lip_smile * np.minimum((rim_v[:, 0] / W) ** 2, 1) - 1e-6
    lo_rim = ~up_rim | (np.abs(rim_v[:, 0]) >= np.abs(rim_v[:, 0]).max() - 1e-6)
    up_rim |= np.abs(rim_v[:, 0]) >= np.abs(rim_v[:, 0]).max() - 1e-6

    def interp_rim(sel, x):
        xs, ws = rim_v[sel, 0], rim_w[sel]
        o = np.argsort(xs)
        return np.interp(x, xs[o], ws[o])

    def jaw_upper(x):
        return np.where(np.abs(x) < 0.3 * W, 0.0, interp_rim(up_rim, x))

    def jaw_lower(x):
        return np.where(np.abs(x) < 0.3 * W, 1.0, interp_rim(lo_rim, x))

    def gap_profile(x):
        """How much the jaw opens the lip line at ``x`` (1 in the middle, 0 at the corners):
        the profile of every correction that moves one lip against the other."""
        return np.clip(jaw_lower(x) - jaw_upper(x), 0.0, 1.0)

    w_upper_jaw = jaw_upper(v[upper.start:upper.stop, 0])
    w_lower_jaw = jaw_lower(v[lower.start:lower.stop, 0])
    cav_v = v[cavity.start:cavity.stop]
    w_cav = smoothstep(ym + 2.0, ym - 6.0, cav_v[:, 1])
    pivot = tuple(hinge)

    # ---------------------------------------------------------------- articulation
    P = b.parameter

    def D(parameter, kind, indices, weights=None, **kw):
        """A deformator; weights below 1 % are dropped (smaller influences evaluate faster)."""
        if weights is not None:
            weights = np.where(np.asarray(weights) < 0.01, 0.0, weights)
        return b.deformator(parameter, kind, indices, weights, **kw)
    ulc = v[b.landmarks["upper_lip_center"]]
    mouth_pivot = (0.0, ym, zl)

    # a point of the upper lip's top edge half-way to the corner: the prototype of the lip
    # shapes that scale both width and height
    uvv = v[upper.start:upper.stop]
    half = upper.start + int(np.argmax(uvv[:, 1] - 3.0 * np.abs(uvv[:, 0] - 0.6 * W)))
    lm("upper_lip_round", half)
    hp = v[half]

    spread_pct = round(100 * (sp.spread - 1))
    thin_pct = round(100 * (1 - sp.spread_thin))
    p = P("mouth_width", group="speech",
          description="lip corners spread sideways; 100 % = the corners at the widest target "
                      f"({spread_pct} % wider than at rest, the lips {thin_pct} % thinner)")
    idx, w = lips_and_skin(24.0)
    D(p, "scaling", idx, w, pivot=mouth_pivot, prototype="upper_lip_round",
      target=(hp[0] * sp.spread, ym + (hp[1] - ym) * sp.spread_thin, hp[2]),
      axes=(True, sp.spread_thin != 1.0, False), name="spread")
    # the spread corners follow the face's curve back (else the skin bulges out beside them):
    # weights growing with x squared (the depth of a curved surface does), 1 at the corners
    corner_l = v[b.landmarks["mouth_corner_left"]]
    back = float(face.front_point(W, ym)[0, 2] - face.front_point(W * sp.spread, ym)[0, 2])

    def curve(x):
        return np.clip((x / W) ** 2, 0.0, 1.0)

    corners_idx, corners_w = contiguous(curve(lips_v[:, 0]), skin_around(24.0) * curve(skin_v[:, 0]))
    D(p, "translation", corners_idx, corners_w, prototype="mouth_corner_left",
      target=tuple(corner_l - (0.0, 0.0, back)), axis=(0.0, 0.0, 1.0), name="corners back")

    p = P("lip_rounding", group="speech",
          description="lips small, round and pushed forward; 100 % = corners at 60 % of the "
                      "rest width, lips 35 % taller and 5 mm forward")
    # one scaling about a point 60 mm behind the lip line: X narrows the corners, Y makes the
    # lips taller (about the lip line), Z pushes them forward; the prototype is a point of the
    # upper lip's top edge half-way to the corner
    idx, w = lips_and_skin(24.0)
    D(p, "scaling", idx, w, pivot=(0.0, ym, zl - 60.0), prototype="upper_lip_round",
      target=(hp[0] * 0.6, ym + (hp[1] - ym) * 1.35, hp[2] + 5.0), axes=(True, True, True),
      name="narrow, taller, forward")
    # the corners' depth as rounding alone leaves it, whatever mouth_width pulled back (so the
    # narrowed corners of a wide mouth do not stay behind the teeth)
    pz = zl - 60.0
    corner_z = pz + (corner_l[2] - pz) * (hp[2] + 5.0 - pz) / (hp[2] - pz)
    D(p, "translation", corners_idx, corners_w, prototype="mouth_corner_left",
      target=(corner_l[0] * 0.6, corner_l[1], corner_z), axis=(0.0, 0.0, 1.0),
      name="corners' depth")

    p = P("lip_protrusion", group="speech",
          description=f"lips pushed forward; 100 % = the lip centre {sp.protrusion:g} mm in "
                      "front of rest")
    idx, w = lips_and_skin(22.0)
    D(p, "translation", idx, w, prototype="upper_lip_center",
      target=ulc + (0, 0.0, sp.protrusion), name="forward")

    p = P("smile", group="face",
          description="mouth corners up and out; 100 % = corners at the smile target "
                      "(5 mm out, 7 mm up)")
    # one scaling for both corners (symmetric weights): X about the middle spreads them, Y about
    # a point 90 mm below the mouth lifts them (and the cheeks a little)
    # weights: growing with x squared along the mouth (a U-shaped smile, not a V), the same on
    # both lips and on the skin next to them, fading with the distance from the lips
    def q(x):
        return 0.15 + 0.85 * np.clip(np.abs(x) / W, 0.0, 1.0) ** 2

    w_skin = q(skin_v[:, 0]) * smoothstep(30.0, 6.0, lip_dist(skin_v)) * front
    idx, wl = contiguous(q(lips_v[:, 0]), w_skin)
    c = v[b.landmarks["mouth_corner_left"]]
    D(p, "scaling", idx, wl, pivot=(0.0, ym - 90.0, zl), prototype="mouth_corner_left",
      target=tuple(c + (5.0, 7.0, 0.0)), axes=(True, True, False), name="corners up and out")

    p = P("jaw_rotation", unit="deg", min=0.0, max=25.0, group="speech",
          description="opening angle of the jaw about its hinge; 0 = teeth closed")
    jaw_idx = np.concatenate([lt.indices, tongue.indices, cavity.indices, upper.indices,
                              lower.indices, skin.indices])
    jaw_w = np.concatenate([np.ones(lt.stop - lt.start), np.ones(tongue.stop - tongue.start),
                            w_cav, w_upper_jaw, w_lower_jaw, w_skin_jaw])
    D(p, "rotation", jaw_idx, jaw_w, pivot=pivot, axis=(1.0, 0.0, 0.0), amount=1.0,
      drive=(0.0, 1.0), name="hinge")

    p = P("tongue_tip_elevation", group="speech",
          description="tongue tip raised; 100 % = the tip on its target on the hard palate, "
                      "whatever the jaw does")
    tgv = v[tongue.start:tongue.stop]
    wt = smoothstep(tg_c[2] - tongue_len * 0.2, tip_z, tgv[:, 2])
    tip = v[b.landmarks["tongue_tip"]]
    D(p, "translation", tongue.indices, wt ** 0.7, prototype="tongue_tip",
      target="palate_target", name="tip to palate")
    del tip

    # lower lip (and the skin below it) as it follows labiodental and bilabial corrections
    low_v = v[lower.start:lower.stop]
    # as much as the jaw opens the lip line there (so the lower lip never passes the upper one)
    w_low = gap_profile(low_v[:, 0])
    w_low_skin = skin_around(16.0) * w_skin_jaw
    low_idx = np.concatenate([lower.indices, skin.indices])
    low_w = np.concatenate([w_low, w_low_skin])

    # the part of the jaw's opening a lip correction turns back (about the same hinge, with the
    # same weights, so the lips keep the jaw's own profile)
    bil_idx = np.concatenate([cavity.indices, upper.indices, lower.indices, skin.indices])
    near = np.maximum(falloff(lip_dist(skin_v), 26.0), 0.0)
    bil_w = np.concatenate([w_cav, w_upper_jaw, w_lower_jaw, w_skin_jaw * near])

    p = P("bilabial_occlusion", group="speech",
          description="lips closed together (p, b, m); 100 % = the lower lip meets the upper "
                      "lip all along the lip line, whatever the jaw, rounding, width and smile do")
    D(p, "rotation", bil_idx, bil_w, pivot=pivot, prototype="lower_lip_center",
      target="upper_lip_center", axis=(1.0, 0.0, 0.0), name="undo the jaw")
    # (exact on its own: the lip shapes are the same on both lips and come before the jaw, so
    # turning back about the hinge with the jaw's weights leaves only the shapes)

    p = P("labiodental_occlusion", group="speech",
          description="lower lip tucked up against the upper incisors (f, v); 100 % = the lower "
                      "lip touches the upper incisor edge, whatever the jaw does")
    up_v = v[upper.start:upper.stop]
    w_up = gap_profile(up_v[:, 0])
    w_up_skin = skin_around(14.0) * (1 - jaw_core(skin_v)) * smoothstep(ym, ym + 6, skin_v[:, 1])
    D(p, "translation", np.concatenate([upper.indices, skin.indices]),
      np.concatenate([w_up, w_up_skin]), prototype="upper_lip_center",
      target=ulc + (0, 3.5, 1.0), name="upper lip up")
    D(p, "rotation", bil_idx, bil_w, pivot=pivot, prototype="lower_lip_center",
      target="upper_incisor_edge", axis=(1.0, 0.0, 0.0), name="turn the lower lip up")
    D(p, "translation", low_idx, low_w, prototype="lower_lip_center",
      target="upper_incisor_edge", name="lower lip to incisors")

    # ---------------------------------------------------------------- eyelids, brows, gaze
    # the eyes' centres share y and z, so one rotation about X closes both upper lids
    assert np.allclose(eyes["left"]["center"][1:], eyes["right"]["center"][1:])
    low_dir = np.array([0, np.sin(np.radians(sp.lower_lid_deg + 4.0)),
                        np.cos(np.radians(sp.lower_lid_deg + 4.0))])
    p = P("eyelid_closure", group="face",
          description="both upper eyelids closed (a blink); 100 % = both edges on the lower lids")
    e = eyes["left"]
    D(p, "rotation", np.arange(e["lid"][0], eyes["right"]["lid"][1]), None,
      pivot=tuple(e["center"]), prototype="eyelid_left",
      target=tuple(e["center"] + (e["radius"] + 1.4) * low_dir), axis=(1.0, 0.0, 0.0),
      name="lids down")
    for side in ("left", "right"):
        e = eyes[side]
        ec, r = e["center"], e["radius"]
        p = P(f"eyelid_closure_{side}", group="face",
              description=f"{side} upper eyelid closed; 100 % = its edge on the lower lid "
                          "(evaluated after eyelid_closure: it closes what is still open)")
        D(p, "rotation", np.arange(*e["lid"]), None, pivot=tuple(ec),
          prototype=f"eyelid_{side}", target=tuple(ec + (r + 1.4) * low_dir),
          axis=(1.0, 0.0, 0.0), name=f"{side} lid down")

    p = P("eyebrow_raise", min=-50.0, max=100.0, group="face",
          description="both brows up; 100 % = 11 mm up, -50 % = 5 mm down")
    both = np.arange(brows["left"]["block"].start, brows["right"]["block"].stop)
    c = v[brows["left"]["centre"]]
    D(p, "translation", both, None, prototype="brow_left", target=tuple(c + (0, 11.0, 0.5)),
      name="brows up")
    D(p, "translation", both, None, prototype="brow_left", target=tuple(c + (0, -5.0, 0.5)),
      drive=(0.0, -50.0), name="brows down")
    p = P("eyebrow_shape", min=-100.0, max=100.0, group="face",
          description="brow shape: 100 % = inner ends raised (worry), -100 % = inner ends "
                      "down and together (frown)")
    # both brows in one deformator each way, weighted from the inner end (1) to the outer (0):
    # a translation lifts the inner ends, a scaling about a point above the brows brings them
    # down and together
    both = np.arange(brows["left"]["block"].start, brows["right"]["block"].stop)
    bx = np.abs(v[both, 0])
    inner_w = smoothstep(sp.eye_x + 0.5 * sp.brow_length, sp.eye_x - 0.5 * sp.brow_length, bx)
    inner = v[brows["left"]["inner"]]
    D(p, "translation", both, inner_w, prototype="brow_inner_left",
      target=tuple(inner + (0, 14.0, 0)), name="inner ends up")
    D(p, "scaling", both, inner_w, pivot=(0.0, sp.brow_y + 20.0, inner[2]),
      prototype="brow_inner_left", target=tuple(inner + (-7.0, -10.0, 0.0)),
      axes=(True, True, False), drive=(0.0, -100.0), name="inner ends down and together")

    for name, axis, lo, hi, what in (
        ("gaze_yaw", (0.0, 1.0, 0.0), -35.0, 35.0, "positive = looking to the character's left"),
        ("gaze_pitch", (-1.0, 0.0, 0.0), -30.0, 30.0, "positive = looking up"),
    ):
        p = P(name, unit="deg", min=lo, max=hi, group="face",
              description=f"eyes turned; {what}")
        if name == "gaze_pitch":  # both eyes turn about the same line
            e = eyes["left"]
            D(p, "rotation", np.arange(e["start"], eyes["right"]["stop"]), None,
              pivot=tuple(e["center"]), axis=axis, amount=1.0, drive=(0.0, 1.0), name="eyes")
            continue
        for side in ("left", "right"):
            e = eyes[side]
            D(p, "rotation", np.arange(e["start"], e["stop"]), None, pivot=tuple(e["center"]),
              axis=axis, amount=1.0, drive=(0.0, 1.0), name=f"{side} eye")
    return dict(face=face, eyes=eyes, brows=brows, nose=nose, skin=skin, lips=(upper, lower),
                teeth=(ut, lt), tongue=tongue, cavity=cavity, z_lips=zl)


# --------------------------------------------------------------------------- neck and arms


def neck_parameters(b: CharacterBuilder, head_stop: int, pivot) -> None:
    """``neck_roll``, ``neck_pitch``, ``neck_yaw``: the head block (vertices ``0..head_stop``,
    everything above the neck joint) turned rigidly about ``pivot``.  Added last so the head
    turns with its deformed face; yaw is the outermost rotation."""
    b.joint("neck", pivot)
    idx = np.arange(0, head_stop)
    for name, axis, lo, hi, what in (
        ("neck_roll", (0.0, 0.0, -1.0), -30.0, 30.0,
         "head tilted sideways; positive = towards the character's left shoulder"),
        ("neck_pitch", (-1.0, 0.0, 0.0), -35.0, 35.0, "head nodded; positive = chin up"),
        ("neck_yaw", (0.0, 1.0, 0.0), -70.0, 70.0,
         "head turned; positive = towards the character's left"),
    ):
        p = b.parameter(name, unit="deg", min=lo, max=hi, group="body", description=what,
                        joint="neck")
        b.deformator(p, "rotation", idx, None, pivot=tuple(pivot), axis=axis, amount=1.0,
                     drive=(0.0, 1.0), name="head")


@dataclass
class ArmSpec:
    shoulder: tuple            # pivot of the left shoulder (the right one is mirrored)
    abduction: float = 10.0    # rest angle of the arm away from the body, degrees
    upper_length: float = 105.0
    fore_length: float = 95.0
    upper_radius: float = 11.0
    fore_radius: float = 9.0
    joint_radius: float = 13.0
    palm: tuple = (9.0, 20.0, 19.0)   # half thickness, half length, half width
    finger_radius: float = 4.6
    finger_lengths: tuple = (16.0, 13.0)
    thumb_lengths: tuple = (13.0, 11.0)
    color: tuple = (0.86, 0.84, 0.90, 1.0)
    joint_color: tuple = (0.55, 0.50, 0.72, 1.0)
    hand_color: tuple = (0.94, 0.93, 0.96, 1.0)


def build_arm(b: CharacterBuilder, side: str, spec: ArmSpec) -> dict:
    """Add one arm (upper arm, forearm, hand with a thumb, an index finger and a group of two
    further fingers) as rigid parts in the order the joints need: every joint moves one
    contiguous block.  Returns the joint frames for :func:`arm_parameters`."""
    sx = 1.0 if side == "left" else -1.0
    S = np.array([sx * spec.shoulder[0], spec.shoulder[1], spec.shoulder[2]])
    u = rot((0, 0, 1), sx * spec.abduction) @ np.array([0.0, -1.0, 0.0])
    E = S + u * spec.upper_length
    Wr = E + u * spec.fore_length
    palm_half = spec.palm[1]
    palm_c = Wr + u * (palm_half + 4.0)
    R = rot((0, 0, 1), sx * spec.abduction)
    bend = R @ np.array([-sx, 0.0, 0.0])            # towards the palm (the body)
    fwd = np.array([0.0, 0.0, 1.0])
    out = {"side": side, "S": S, "E": E, "W": Wr, "u": u, "bend": bend}
    first = b.n_vertices
    add = b.add_part
    add(f"shoulder_{side}", *ellipsoid([spec.joint_radius * 1.15] * 3, S, rows=10, cols=14),
        color=spec.joint_color, roughness=0.35)
    add(f"upper_arm_{side}", *capsule(S + u * 6, E - u * 4, spec.upper_radius, radius1=spec.fore_radius + 1,
                                      rows=8, cols=16), color=spec.color, roughness=0.45)
    out["upper_stop"] = b.n_vertices
    out["fore_start"] = b.n_vertices
    add(f"elbow_{side}", *ellipsoid([spec.joint_radius] * 3, E, rows=8, cols=14),
        color=spec.joint_color, roughness=0.35)
    add(f"forearm_{side}", *capsule(E + u * 5, Wr - u * 2, spec.fore_radius + 0.5,
                                    radius1=spec.fore_radius - 1.5, rows=8, cols=16),
        color=spec.color, roughness=0.45)
    # a cuff at the wrist
    add(f"cuff_{side}", *cylinder(Wr - u * 9, Wr - u * 1, spec.fore_radius + 1.8, cols=18,
                                  bevel=1.2), color=spec.joint_color, roughness=0.35)
    out["hand_start"] = b.n_vertices
    pv, pf = ellipsoid(spec.palm, (0, 0, 0), rows=10, cols=16)
    pv = pv @ R.T + palm_c
    add(f"palm_{side}", pv, pf, color=spec.hand_color, roughness=0.5)
    knuckle = Wr + u * (2 * palm_half + 2.0)
    fr = spec.finger_radius
    l1, l2 = spec.finger_lengths

    def finger(name, base, d, lens, radius):
        j1 = base
        j2 = base + d * lens[0]
        tip = j2 + d * lens[1]
        add(f"{name}_1", *capsule(j1, j2, radius, rows=4, cols=10), color=spec.hand_color,
            roughness=0.5)
        s1 = b.n_vertices
        add(f"{name}_2", *capsule(j2, tip - d * radius * 0.9, radius * 0.92, rows=4, cols=10),
            color=spec.hand_color, roughness=0.5)
        return j1, j2, tip, s1

    # thumb: at the front of the palm, pointing forwards and down
    td = R @ np.array([0.0, -0.55, 0.83])
    td /= np.linalg.norm(td)
    tb = Wr + u * 10.0 + R @ np.array([-sx * 3.0, 0, spec.palm[2] * 0.75])
    t_start = b.n_vertices
    tj1, tj2, ttip, ts2 = finger(f"thumb_{side}", tb, td, spec.thumb_lengths, fr * 1.08)
    tbend = bend * 1.0 - fwd * 0.7
    k = np.cross(td, tbend)
    out["thumb"] = dict(range=(t_start, b.n_vertices), distal=(ts2, b.n_vertices),
                        j1=tj1, j2=tj2, axis=k / np.linalg.norm(k), tip=ttip)
    i_start = b.n_vertices
    ib = knuckle + R @ np.array([0, 0, spec.palm[2] * 0.62])
    ij1, ij2, itip, is2 = finger(f"index_{side}", ib, u, (l1, l2), fr)
    kf = np.cross(u, bend)
    kf /= np.linalg.norm(kf)
    out["index"] = dict(range=(i_start, b.n_vertices), distal=(is2, b.n_vertices),
                        j1=ij1, j2=ij2, axis=kf, tip=itip)
    # the finger group: proximal segments of both fingers, then both distal segments, so the
    # two joints of the group each move one contiguous block (the knuckles lie on the axis)
    g_start = b.n_vertices
    bases = [knuckle + R @ np.array([0, 0, 0.0]), knuckle + R @ np.array([0, 0, -spec.palm[2] * 0.62])]
    lens = [(l1 + 1.0, l2 + 0.5), (l1 - 1.0, l2 - 0.5)]
    tips = []
    for n, base in enumerate(bases):
        add(f"finger{n + 1}_{side}_1", *capsule(base, base + u * l1, fr, rows=4, cols=10),
            color=spec.hand_color, roughness=0.5)
    g2 = b.n_vertices
    for n, (base, ln) in enumerate(zip(bases, lens, strict=True)):
        j2 = base + u * l1
        tip = j2 + u * ln[1]
        tips.append(tip)
        add(f"finger{n + 1}_{side}_2", *capsule(j2, tip - u * fr * 0.9, fr * 0.92, rows=4, cols=10),
            color=spec.hand_color, roughness=0.5)
    out["fingers"] = dict(range=(g_start, b.n_vertices), distal=(g2, b.n_vertices),
                          j1=bases[0], j2=bases[0] + u * l1, axis=kf, tip=tips[0])
    out["stop"] = b.n_vertices
    out["start"] = first
    out["tip"] = itip
    b.landmark(f"hand_tip_{side}", b.nearest(itip, f"index_{side}_2"))
    b.landmark(f"wrist_{side}", b.nearest(Wr, f"cuff_{side}"))
    b.landmark(f"elbow_{side}", b.nearest(E + fwd * spec.joint_radius, f"elbow_{side}"))
    return out


def arm_parameters(b: CharacterBuilder, arms: dict, stage: str) -> None:
    """The body parameters of both arms, one stage at a time (leaves first): ``"fingers"``,
    ``"wrists"``, ``"elbows"``, ``"shoulders"``.  Joint axes are rest-pose axes through
    rest-pose pivots, so with this order the rotations compose as forward kinematics."""
    P, D = b.parameter, b.deformator
    for side, a in arms.items():
        sx = 1.0 if side == "left" else -1.0
        u, bend = a["u"], a["bend"]
        fwd = np.array([0.0, 0.0, 1.0])
        if stage == "fingers":
            for group, label, prox, dist in (("thumb", "thumb", 55.0, 70.0),
                                             ("index", "index finger", 85.0, 95.0),
                                             ("fingers", "middle and ring fingers", 85.0, 95.0)):
                f = a[group]
                j1 = f"{group}_{side}_1"
                b.joint(j1, f["j1"], parent=f"wrist_{side}")
                b.joint(f"{group}_{side}_2", f["j2"], parent=j1)
                p = P(f"{group}_{side}_curl", min=0.0, max=100.0, group="body", joint=j1,
                      description=f"{side} {label} curled towards the palm; 0 = straight, "
                                  f"100 % = fully curled ({prox:g} deg at the knuckle, "
                                  f"{dist:g} deg at the middle joint)")
                D(p, "rotation", np.arange(*f["distal"]), None, pivot=tuple(f["j2"]),
                  axis=tuple(f["axis"]), amount=dist, drive=(0.0, 100.0), name="middle joint")
                D(p, "rotation", np.arange(*f["range"]), None, pivot=tuple(f["j1"]),
                  axis=tuple(f["axis"]), amount=prox, drive=(0.0, 100.0), name="knuckle")
        elif stage == "wrists":
            b.joint(f"wrist_{side}", a["W"], parent=f"elbow_{side}")
            hand = np.arange(a["hand_start"], a["stop"])
            k = np.cross(u, bend)
            p = P(f"wrist_{side}_pitch", unit="deg", min=-70.0, max=80.0, group="body",
                  joint=f"wrist_{side}",
                  description=f"{side} hand bent; positive = towards the palm (flexion)")
            D(p, "rotation", hand, None, pivot=tuple(a["W"]), axis=tuple(k / np.linalg.norm(k)),
              amount=1.0, drive=(0.0, 1.0), name="wrist")
            k = np.cross(u, fwd)
            p = P(f"wrist_{side}_yaw", unit="deg", min=-30.0, max=30.0, group="body",
                  joint=f"wrist_{side}",
                  description=f"{side} hand bent sideways; positive = towards the thumb")
            D(p, "rotation", hand, None, pivot=tuple(a["W"]), axis=tuple(k / np.linalg.norm(k)),
              amount=1.0, drive=(0.0, 1.0), name="wrist")
        elif stage == "elbows":
            b.joint(f"elbow_{side}", a["E"], parent=f"shoulder_{side}")
            k = np.cross(u, fwd)
            p = P(f"elbow_{side}", unit="deg", min=0.0, max=145.0, group="body",
                  joint=f"elbow_{side}",
                  description=f"{side} elbow bent; 0 = straight, positive = forearm forwards/up")
            D(p, "rotation", np.arange(a["fore_start"], a["stop"]), None, pivot=tuple(a["E"]),
              axis=tuple(k / np.linalg.norm(k)), amount=1.0, drive=(0.0, 1.0), name="elbow")
        elif stage == "shoulders":
            b.joint(f"shoulder_{side}", a["S"], parent=None)
            arm = np.arange(a["start"], a["stop"])
            kp = np.cross(u, fwd)
            kr = np.cross(u, np.array([sx, 0.0, 0.0]))
            for name, axis, lo, hi, what in (
                ("yaw", sx * u, -60.0, 70.0,
                 "upper arm twisted about its length; positive = inwards (a bent forearm "
                 "swings across the body)"),
                ("roll", kr / np.linalg.norm(kr), -10.0, 170.0,
                 "arm raised sideways; positive = away from the body"),
                ("pitch", kp / np.linalg.norm(kp), -50.0, 170.0,
                 "arm raised; positive = forwards (90 = pointing straight ahead)"),
            ):
                p = P(f"shoulder_{side}_{name}", unit="deg", min=lo, max=hi, group="body",
                      joint=f"shoulder_{side}", description=f"{side} {what}")
                D(p, "rotation", arm, None, pivot=tuple(a["S"]), axis=tuple(axis), amount=1.0,
                  drive=(0.0, 1.0), name="shoulder")


# --------------------------------------------------------------------------- build scripts


def new_builder(name: str, description: str) -> CharacterBuilder:
    """A builder for character ``name`` with the metadata every built character carries."""
    b = CharacterBuilder(name)
    b.metadata = {"description": description, "units": "millimetres",
                  "parameters": "docs/parameters.md"}
    return b


def build_main(build, output: Path, doc: str, argv=None) -> int:
    """The command line of a build script: ``build()`` the character and save it to ``-o``
    (default ``output``); ``doc`` is the script's docstring (its first line is the help)."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("-o", "--output", default=str(output))
    args = parser.parse_args(argv)
    c = build()
    c.save(args.output)
    print(f"wrote {args.output}: {c.n_vertices} vertices, {len(c.triangles)} triangles, "
          f"{len(c.parameters)} parameters")
    return 0
