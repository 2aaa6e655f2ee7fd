"""The face's proportions (:class:`FaceSpec`), its default colours, and the head surface
(:class:`Face`): the warped ellipsoid, points and normals on its front, and the skin mesh in
rings around the mouth.  Millimetres; +Y up, the face looks towards +Z, +X is its left.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from olga.maths import smoothstep

from .geometry import _outward, fan, grid_faces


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
