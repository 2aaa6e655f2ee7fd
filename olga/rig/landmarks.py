"""The rigger's landmarks: names, the JSON file, automatic placement.

A landmark is a point in millimetres on (or, for the jaw hinge, inside) the head.  The JSON file
(docs/rigging.md)::

    {"unit": "mm",
     "landmarks": {"mouth_corner_left": [23.5, -37.0, 70.1],
                   "upper_lip_center": {"vertex": 5123}, ...}}

gives each as ``[x, y, z]`` (mm, in the mesh's frame after ``--scale``) or a vertex of the
mesh (``{"vertex": i}`` or a bare integer).  A file need not give them all: what it leaves out
is found from the surface (the lip line and the mouth corners of a face looking along +Z) or
from proportions (the rest); what it gives always wins.  Every landmark records how it was
placed (``file``, ``click``, ``surface``, ``proportion``) so a user can confirm it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from olga.errors import OlgaError

#: name -> where it goes (the wizard shows this text); the order is the wizard's
NAMES: dict[str, str] = {
    "upper_lip_center": "centre of the upper lip's edge, on the lip line (where the lips meet)",
    "lower_lip_center": "centre of the lower lip's edge (the same point when the lips are closed)",
    "mouth_corner_left": "the mouth corner on the character's left (+X, your right when facing it)",
    "mouth_corner_right": "the mouth corner on the character's right (-X)",
    "chin": "the front of the chin, below the lower lip",
    "nose_tip": "the tip of the nose",
    "eye_left": "the pupil of the left eye (+X), on the front of the eye",
    "eye_right": "the pupil of the right eye (-X)",
    "brow_left": "the middle of the left eyebrow",
    "brow_right": "the middle of the right eyebrow",
    "jaw_hinge_left": "the jaw hinge on the left, just in front of the ear (estimated if left out)",
    "jaw_hinge_right": "the jaw hinge on the right (estimated if left out)",
}
#: also read when given (not asked by the wizard)
OPTIONAL = ("eye_inner_left", "eye_outer_left", "eye_inner_right", "eye_outer_right", "neck")
SOURCES = ("file", "click", "surface", "proportion")


class LandmarkError(OlgaError):
    """A landmark file or value that cannot be used."""


@dataclass
class Landmark:
    name: str
    point: np.ndarray          # (3,) mm
    source: str                # one of SOURCES
    vertex: int | None = None  # the mesh vertex it came from, if any

    def as_json(self):
        return [round(float(c), 3) for c in self.point]


def _point(value, where: str, vertices: np.ndarray) -> tuple[np.ndarray, int | None]:
    n = len(vertices)
    if isinstance(value, dict) and set(value) == {"vertex"}:
        value = value["vertex"]
    if isinstance(value, bool):
        raise LandmarkError(f"{where}: expected [x, y, z] in mm or a vertex index, got {value!r}")
    if isinstance(value, int):
        if not 0 <= value < n:
            raise LandmarkError(f"{where}: vertex {value} out of range (the mesh has {n})")
        return vertices[value].astype(np.float64), int(value)
    if (isinstance(value, list) and len(value) == 3
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in value)):
        p = np.array(value, np.float64)
        if not np.all(np.isfinite(p)) or np.abs(p).max() > 1e6:
            raise LandmarkError(f"{where}: {value} is not a finite position in mm")
        return p, None
    raise LandmarkError(f"{where}: expected [x, y, z] in mm or a vertex index, got "
                        f"{json.dumps(value)[:40]}")


def read(path, vertices: np.ndarray) -> dict[str, Landmark]:
    """The landmarks of a JSON file (see the module docstring), checked."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise LandmarkError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise LandmarkError(f"{path}: not valid JSON: {exc}") from None
    return parse(doc, vertices, where=str(path))


def parse(doc, vertices: np.ndarray, where: str = "landmarks", source: str = "file"):
    if not isinstance(doc, dict):
        raise LandmarkError(f"{where}: expected a JSON object")
    unit = doc.get("unit", "mm")
    if unit != "mm":
        raise LandmarkError(f"{where}: unit {unit!r}: landmarks are in mm (scale the mesh with "
                            "--scale and give the landmarks in mm)")
    marks = doc.get("landmarks", doc if "landmarks" not in doc else None)
    if not isinstance(marks, dict):
        raise LandmarkError(f"{where}: 'landmarks' must be an object of name: [x, y, z]")
    out = {}
    for name, value in marks.items():
        if name == "unit":
            continue
        if name not in NAMES and name not in OPTIONAL:
            raise LandmarkError(f"{where}: unknown landmark {name!r}; known: "
                                + ", ".join([*NAMES, *OPTIONAL]))
        p, vi = _point(value, f"{where}: {name}", vertices)
        out[name] = Landmark(name, p, source, vi)
    return out


def write(path, marks: dict[str, Landmark]) -> None:
    from olga.fileio import atomic_write

    doc = {"unit": "mm", "landmarks": {n: m.as_json() for n, m in marks.items()},
           "sources": {n: m.source for n, m in marks.items()}}
    atomic_write(Path(path), (json.dumps(doc, indent=1) + "\n").encode())


# --------------------------------------------------------------------------- automatic


def _grid(x0, x1, y0, y1, step):
    xs = np.arange(x0, x1 + step / 2, step)
    ys = np.arange(y0, y1 + step / 2, step)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return xs, ys, np.stack([gx.ravel(), gy.ravel()], -1)


def complete(vertices: np.ndarray, faces: np.ndarray, given: dict[str, Landmark] | None = None,
             skin: np.ndarray | None = None) -> dict[str, Landmark]:
    """Every landmark of :data:`NAMES`: those ``given`` as they are, the lip line and mouth
    corners found on the surface where they are missing, the rest from proportions.

    ``skin``: the faces to look at (default all).  The face must look along +Z, +Y up.
    """
    from olga.rig.surface import HeightField

    given = dict(given or {})
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces if skin is None else skin, np.int64)
    used = np.unique(f)
    lo, hi = v[used].min(axis=0), v[used].max(axis=0)
    size = hi - lo
    cx = 0.5 * (lo[0] + hi[0])
    # the head: the top part of the mesh at most 1.35 widths tall (a neck or body below)
    width = size[0]
    top = hi[1]
    head_h = min(size[1], 1.3 * width)
    out = dict(given)
    field = HeightField(v, f)

    def height_field(_v, _f, xy):
        return field(xy)

    def put(name, p, source):
        if name not in out:
            out[name] = Landmark(name, np.asarray(p, np.float64), source)

    def surf(x, y):
        z, _ = height_field(v, f, [[x, y]])
        return float(z[0])

    # nose tip: the front-most point of the middle of the face
    if "nose_tip" not in out:
        xs, ys, q = _grid(cx - 0.12 * width, cx + 0.12 * width, top - 0.75 * head_h,
                          top - 0.35 * head_h, max(width / 120, 0.2))
        z, _ = height_field(v, f, q)
        k = int(np.nanargmax(np.where(np.isnan(z), -np.inf, z)))
        put("nose_tip", (q[k, 0], q[k, 1], z[k]), "surface")
    nose = out["nose_tip"].point
    chin_y_guess = top - head_h
    # lip line: along the middle, the most concave point between the nose and the chin
    # (a groove between closed lips, or the gap of an open mouth)
    step = max(width / 300, 0.1)
    if "upper_lip_center" not in out or "lower_lip_center" not in out:
        y0 = nose[1] - 0.75 * (nose[1] - chin_y_guess)
        y1 = nose[1] - 0.25 * (nose[1] - chin_y_guess)
        ys = np.arange(y0, y1, step)
        z, _ = height_field(v, f, np.stack([np.full_like(ys, nose[0]), ys], -1))
        z = np.where(np.isnan(z), np.nanmin(z) if np.any(np.isfinite(z)) else 0.0, z)
        h = max(int(round(0.03 * width / step)), 1)
        conc = np.full_like(z, np.inf)
        conc[h:-h] = z[h:-h] - 0.5 * (z[:-2 * h] + z[2 * h:])
        k = int(np.argmin(conc))
        y_line = ys[k]
        # an open mouth: the gap is where the surface drops away; its edges are the lips
        deep = z < z[k] + 0.25 * (np.max(z) - z[k]) if conc[k] < -0.02 * width else None
        yu = yl = y_line
        if deep is not None and deep[k]:
            a = k
            while a + 1 < len(ys) and deep[a + 1]:
                a += 1
            b = k
            while b - 1 >= 0 and deep[b - 1]:
                b -= 1
            if a - b > 2:
                yu, yl = ys[min(a + 1, len(ys) - 1)], ys[max(b - 1, 0)]
        put("upper_lip_center", (nose[0], yu, surf(nose[0], yu)), "surface")
        put("lower_lip_center", (nose[0], yl, surf(nose[0], yl)), "surface")
    up, low = out["upper_lip_center"].point, out["lower_lip_center"].point
    ym = 0.5 * (up[1] + low[1])
    if "mouth_corner_left" not in out or "mouth_corner_right" not in out:
        # follow the groove sideways until it fades (to under a third of its depth in the middle)
        h = max(0.03 * width, 3 * step)
        def groove(x, y):
            ys = np.arange(y - 0.06 * width, y + 0.06 * width, step)
            q = np.stack([np.full_like(ys, x), ys], -1)
            zc, _ = height_field(v, f, q)
            zu, _ = height_field(v, f, q + (0, h))
            zd, _ = height_field(v, f, q - (0, h))
            c = zc - 0.5 * (zu + zd)
            c = np.where(np.isnan(c), 0.0, c)
            k = int(np.argmin(c))
            return ys[k], c[k]

        _, c0 = groove(nose[0], ym)
        for side, sgn in (("left", 1.0), ("right", -1.0)):
            y, x = ym, nose[0]
            xs = nose[0] + sgn * np.arange(step * 10, 0.3 * width, step * 5)
            found = None
            for x in xs:
                y2, c = groove(x, y)
                if c > c0 / 3.0 or c >= 0:
                    found = x
                    break
                y = y2
            if found is None:
                found = nose[0] + sgn * 0.18 * width
            put(f"mouth_corner_{side}", (found, y, surf(found, y)), "surface")
    # the rest from proportions (an adult face: eyes half-way up the head, the chin below the
    # mouth by 0.6 of the nose-to-mouth distance's double ...)
    nm = nose[1] - ym
    chin_y = ym - 1.25 * nm
    if "chin" not in out:
        put("chin", (nose[0], chin_y, surf(nose[0], chin_y)), "proportion")
    half_eye = 0.21 * width
    eye_y = nose[1] + 0.85 * nm
    for side, sgn in (("left", 1.0), ("right", -1.0)):
        inner, outer = out.get(f"eye_inner_{side}"), out.get(f"eye_outer_{side}")
        if inner is not None and outer is not None:
            put(f"eye_{side}", 0.5 * (inner.point + outer.point), "proportion")
        ex = nose[0] + sgn * half_eye
        put(f"eye_{side}", (ex, eye_y, surf(ex, eye_y)), "proportion")
        e = out[f"eye_{side}"].point
        by = e[1] + 0.55 * nm
        put(f"brow_{side}", (e[0], by, surf(e[0], by)), "proportion")
    # the hinge: a third of the way from the mouth up to the eyes, half the head's depth behind
    # the lips, at the sides of the head
    eye_mean = 0.5 * (out["eye_left"].point + out["eye_right"].point)
    hy = ym + 0.33 * (eye_mean[1] - ym)
    hz = up[2] - 0.5 * size[2]
    for side, sgn in (("left", 1.0), ("right", -1.0)):
        put(f"jaw_hinge_{side}", (cx + sgn * 0.45 * width, hy, hz), "proportion")
    return out


def snap(vertices, point, candidates=None) -> int:
    """The vertex nearest to ``point`` (among ``candidates``)."""
    v = np.asarray(vertices, np.float64)
    idx = np.arange(len(v)) if candidates is None else np.asarray(candidates, np.int64)
    d = np.linalg.norm(v[idx] - np.asarray(point, np.float64), axis=1)
    return int(idx[int(np.argmin(d))])


def describe(marks: dict[str, Landmark]) -> list[str]:
    """One line per landmark: name, position, how it was placed (for confirmation)."""
    out = []
    for name in [*NAMES, *OPTIONAL]:
        if name in marks:
            m = marks[name]
            x, y, z = m.point
            out.append(f"  {name:<20} {x:8.1f} {y:8.1f} {z:8.1f} mm  ({m.source})")
    return out

