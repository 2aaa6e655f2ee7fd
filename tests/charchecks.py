"""Checks shared by the character tests (tests/test_olga.py, tests/test_human.py): the
predictable-combination guarantees of docs/parameters.md.

Millimetres; landmark names as in docs/parameters.md.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
CHARACTERS = ROOT / "characters"
TOL = 0.5  # mm

SPEECH_SHAPES = ("mouth_width", "lip_rounding", "lip_protrusion", "smile")
LIP_PAIRS = [(f"lip_line_upper_{k}", f"lip_line_lower_{k}") for k in range(9)] + [
    ("upper_lip_center", "lower_lip_center")]
TEETH = ("upper_teeth", "lower_teeth")


def build_module(name: str):
    """Import ``characters/build_<name>.py`` (it puts characters/ on the path itself)."""
    return script(f"build_{name}")


def script(stem: str):
    """Import ``characters/<stem>.py`` as a module."""
    path = CHARACTERS / f"{stem}.py"
    spec = importlib.util.spec_from_file_location(stem, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def point(c, v, name) -> np.ndarray:
    return v[c.landmarks[name]].astype(np.float64)


def lip_gaps(c, v) -> np.ndarray:
    """Distance (mm) between paired points of the upper and lower lip lines."""
    return np.array([np.linalg.norm(point(c, v, a) - point(c, v, b)) for a, b in LIP_PAIRS])


def lip_overlap(c, v) -> np.ndarray:
    """How far (mm) each lower lip-line point is above its upper partner (negative: below)."""
    return np.array([point(c, v, b)[1] - point(c, v, a)[1] for a, b in LIP_PAIRS])


def jaw_values(c, n=11) -> np.ndarray:
    p = c.param("jaw_rotation")
    return np.linspace(p.min, p.max, n)


def teeth_in_front_of_lips(c, v) -> float:
    """How far (mm) the teeth come in front of the lips: the largest z of a tooth vertex minus
    the z of the lip line at its x (interpolated between the lip-line points of both lips,
    clamped at the corners).  Negative = behind."""
    names = [n for pair in LIP_PAIRS[:-1] for n in pair]
    pts = np.array([point(c, v, n) for n in names])
    order = np.argsort(pts[:, 0])
    xs, zs = pts[order, 0], pts[order, 2]
    worst = -np.inf
    for part in TEETH:
        t = v[c.part_vertices(part)].astype(np.float64)
        near = np.abs(t[:, 1] - pts[:, 1].mean()) < 15.0
        lip_z = np.interp(t[near, 0], xs, zs)
        worst = max(worst, float(np.max(t[near, 2] - lip_z)))
    return worst


def moved(c, values, eps=1e-3) -> np.ndarray:
    """Indices of the vertices that ``values`` moves by more than ``eps`` mm."""
    rest = c.evaluate({})
    v = c.evaluate(values)
    return np.flatnonzero(np.linalg.norm(v - rest, axis=1) > eps)


def part_of_vertex(c) -> np.ndarray:
    """``(n,)`` index into ``c.parts`` of the (first) part each vertex belongs to."""
    out = np.full(c.n_vertices, -1, np.int64)
    for i, p in enumerate(c.parts):
        idx = np.unique(c.triangles[p.first:p.first + p.count])
        idx = idx[out[idx] < 0]
        out[idx] = i
    return out


#: the pose a parameter is seen in when it acts only on an open mouth
BASE = {"bilabial_occlusion": {"jaw_rotation": 14.0}}

MOUTH_PARTS = ("upper_lip", "lower_lip", "skin", "upper_teeth", "lower_teeth", "tongue", "mouth",
               "palate")


def allowed_parts(name: str, part_names) -> set[str]:
    """The parts a parameter may move (its own region)."""
    def side_of(n):
        return "left" if "_left" in n else "right"

    if name in ("jaw_rotation", "mouth_width", "lip_rounding", "lip_protrusion", "smile",
                "labiodental_occlusion", "bilabial_occlusion"):
        return {p for p in part_names if p in MOUTH_PARTS}
    if name == "tongue_tip_elevation":
        return {"tongue"}
    if name.startswith("eyelid_closure"):
        sides = ("left", "right") if name == "eyelid_closure" else (name.rsplit("_", 1)[1],)
        return {p for p in part_names for s in sides if p in (f"eyelid_{s}", f"lashes_{s}")}
    if name.startswith("eyebrow"):
        return {"brow_left", "brow_right"}
    if name.startswith("gaze"):
        return {p for p in part_names
                if p.split("_")[0] in ("eye", "iris", "pupil", "highlight")}
    return set(part_names)


def check_occlusions(c, rng_seed=0, shapes=8):
    """The three target guarantees, for every jaw value and random lip shapes."""
    rng = np.random.default_rng(rng_seed)
    worst = {"bilabial": 0.0, "labiodental": 0.0, "tongue": 0.0}
    for jaw in jaw_values(c):
        for k in range(shapes):
            shape = ({} if k == 0 else
                     {n: float(rng.uniform(c.param(n).min, c.param(n).max)) for n in SPEECH_SHAPES})
            v = c.evaluate({"jaw_rotation": jaw, "bilabial_occlusion": 100.0, **shape})
            worst["bilabial"] = max(worst["bilabial"], float(lip_gaps(c, v).max()))
            v = c.evaluate({"jaw_rotation": jaw, "labiodental_occlusion": 100.0, **shape})
            d = np.linalg.norm(point(c, v, "upper_incisor_edge") - point(c, v, "lower_lip_center"))
            worst["labiodental"] = max(worst["labiodental"], float(d))
            v = c.evaluate({"jaw_rotation": jaw, "tongue_tip_elevation": 100.0, **shape})
            d = np.linalg.norm(point(c, v, "tongue_tip") - point(c, v, "palate_target"))
            worst["tongue"] = max(worst["tongue"], float(d))
    return worst


def mouth(c, values) -> dict[str, float]:
    """What a speechreader sees of ``values``, mm: ``width`` (corner to corner), ``gap`` (between
    the lip centres) and ``forward`` (the upper lip centre in front of its rest position)."""
    rest = c.evaluate({})
    v = c.evaluate(values)
    return {"width": float(np.linalg.norm(point(c, v, "mouth_corner_left")
                                          - point(c, v, "mouth_corner_right"))),
            "gap": float(np.linalg.norm(point(c, v, "upper_lip_center")
                                        - point(c, v, "lower_lip_center"))),
            "forward": float(point(c, v, "upper_lip_center")[2]
                             - point(c, rest, "upper_lip_center")[2])}


def check_parameters_move_their_own_region(character) -> None:
    """Every parameter, at its extremes, moves something visibly (> 2 mm) and only parts it
    may move; speech and face parameters never move the body."""
    owner = part_of_vertex(character)
    names = [p.name for p in character.parts]
    for p in character.parameters:
        base = BASE.get(p.name, {})
        rest = character.evaluate(base)
        for value in {p.max, p.min} - {p.neutral}:
            after = character.evaluate({**base, p.name: value})
            d = np.linalg.norm(after - rest, axis=1)
            assert d.max() > 2.0, f"{p.name}={value} moves nothing visible ({d.max():.2f} mm)"
            parts = {names[i] for i in np.unique(owner[np.flatnonzero(d > 1e-3)])}
            allowed = allowed_parts(p.name, names)
            assert parts <= allowed, f"{p.name}={value} moves {sorted(parts - allowed)}"
            if p.group in ("speech", "face"):
                assert not any(n.startswith(("torso", "upper_arm", "palm", "shoulder"))
                               for n in parts), p.name
