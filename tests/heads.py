"""Head meshes nobody rigged, for the rigger's tests: trimesh primitives deformed into heads.

- :func:`ico_head`: an adult head (150 mm wide) from an icosphere, lips joined (a groove, no
  mouth opening), a nose, eye sockets with separate eyeballs, and a neck; millimetres.
- :func:`uv_head`: a child's or cartoon head (110 mm wide) from a UV sphere (another
  topology), an open mouth (a hole in the surface, lips apart), no eyeballs, no neck; in
  **centimetres** (``olga rig --scale 10``).
- :func:`testhead_mesh`: the outside of ``characters/testhead.glb`` (skin, nose, lip tubes
  apart at rest, eyeballs, irises, lids; its mouth inside dropped), with its landmarks.

All look along +Z, +Y up, +X is the head's left.
"""

from __future__ import annotations

import numpy as np
import trimesh
from charchecks import CHARACTERS

from olga import charfile


def _bump(p, centre, radii, height, axis=2):
    d = ((p - np.asarray(centre)) / np.asarray(radii)) ** 2
    return height * np.exp(-d.sum(axis=1))


def ico_head() -> tuple[trimesh.Trimesh, dict]:
    """(mesh with skin and two eyeball parts as one scene, landmarks in mm)."""
    m = trimesh.creation.icosphere(subdivisions=5)
    u = m.vertices.copy()
    v = u * (75.0, 100.0, 85.0)
    # neck: below y = -60 the sides draw in to a neck 52 mm in radius and 80 mm further down
    t = np.clip((-u[:, 1] - 0.55) / 0.45, 0, 1)
    s = 1.0 - t * (1.0 - 0.62)
    v[:, 0] *= s
    v[:, 2] = v[:, 2] * s - 10.0 * t
    v[:, 1] -= 80.0 * t ** 1.5
    front = np.clip(u[:, 2], 0, 1) ** 2
    # features on the front
    v[:, 2] += front * (_bump(v, (0, -2, 0), (12, 18, 1e9), 24.0)          # nose
                        + _bump(v, (0, -42, 0), (26, 6, 1e9), 6.0)         # upper lip
                        + _bump(v, (0, -57, 0), (24, 7, 1e9), 6.0)         # lower lip
                        - _bump(v, (0, -49.5, 0), (22, 1.6, 1e9), 3.5)     # lip line groove
                        + _bump(v, (0, -80, 0), (22, 10, 1e9), 5.0)        # chin
                        - _bump(v, (31, 26, 0), (14, 11, 1e9), 14.0)       # eye sockets
                        - _bump(v, (-31, 26, 0), (14, 11, 1e9), 14.0))
    v[:, 1] += front * _bump(v, (0, 42, 0), (60, 12, 1e9), 0.0)
    skin = trimesh.Trimesh(v, m.faces, process=False)
    scene = trimesh.Scene()
    scene.add_geometry(skin, node_name="skin", geom_name="skin")
    zs = {}
    for side, x in (("left", 31.0), ("right", -31.0)):
        # the socket's surface depth at the eye centre
        z = float(np.max(v[(np.abs(v[:, 0] - x) < 3) & (np.abs(v[:, 1] - 26) < 3), 2]))
        ball = trimesh.creation.icosphere(subdivisions=3, radius=12.0)
        ball.vertices += (x, 26.0, z - 6.0)
        ball.visual.face_colors = (240, 240, 235, 255)
        scene.add_geometry(ball, node_name=f"eye_{side}", geom_name=f"eye_{side}")
        iris = trimesh.creation.icosphere(subdivisions=2, radius=5.0)
        iris.vertices = iris.vertices * (1, 1, 0.35) + (x, 26.0, z - 6.0 + 11.2)
        iris.visual.face_colors = (40, 70, 140, 255)
        scene.add_geometry(iris, node_name=f"iris_{side}", geom_name=f"iris_{side}")
        zs[side] = z - 6.0 + 12.0
    def front_at(x, y):
        near = np.argsort((v[:, 0] - x) ** 2 + (v[:, 1] - y) ** 2)[:3]
        return [x, y, float(v[near, 2].max())]

    marks = {
        "mouth_corner_left": front_at(21.0, -49.5), "mouth_corner_right": front_at(-21.0, -49.5),
        "upper_lip_center": front_at(0.0, -49.5), "lower_lip_center": front_at(0.0, -49.5),
        "chin": front_at(0.0, -80.0), "nose_tip": front_at(0.0, -6.0),
        "eye_left": [31.0, 26.0, zs["left"]], "eye_right": [-31.0, 26.0, zs["right"]],
        "brow_left": front_at(31.0, 46.0), "brow_right": front_at(-31.0, 46.0),
    }
    return scene, marks


def uv_head() -> trimesh.Trimesh:
    """In centimetres; an open mouth (the lips 4 mm apart in the middle)."""
    m = trimesh.creation.uv_sphere(radius=1.0, count=[120, 120])
    u = m.vertices.copy()
    v = u * (5.5, 7.0, 6.0)
    front = np.clip(u[:, 2], 0, 1) ** 3
    v[:, 2] += front * (_bump(v, (0, -0.3, 0), (0.9, 1.3, 1e9), 1.3)
                        + _bump(v, (0, -3.2, 0), (1.9, 0.8, 1e9), 0.35)
                        + _bump(v, (0, -5.2, 0), (1.6, 0.8, 1e9), 0.25))
    f = m.faces
    c = v[f].mean(axis=1)
    a, b = 1.55, 0.25  # the opening: 31 mm wide, 5 mm tall in the middle

    def lens(p):
        return (p[:, 0] / a) ** 2 + ((p[:, 1] + 3.2) / b) ** 2

    hole = (c[:, 2] > 3) & (lens(c) < 1.0)
    mesh = trimesh.Trimesh(v, f[~hole], process=False)
    mesh.merge_vertices()
    mesh.remove_unreferenced_vertices()
    # the lips' edges smooth: the opening's boundary vertices onto the lens
    vv = mesh.vertices.copy()
    e = np.sort(mesh.edges, axis=1)
    uniq, cnt = np.unique(e, axis=0, return_counts=True)
    bnd = np.unique(uniq[cnt == 1])
    bnd = bnd[vv[bnd, 2] > 3]
    p = vv[bnd]
    t = np.arctan2((p[:, 1] + 3.2) / b, p[:, 0] / a)
    vv[bnd, 0] = a * np.cos(t)
    vv[bnd, 1] = -3.2 + b * np.sin(t)
    mesh.vertices = vv
    return mesh


def testhead_mesh() -> tuple[trimesh.Scene, dict]:
    """The outside of the test head as a scene (mm) and its landmarks as points."""
    c = charfile.load(CHARACTERS / "testhead.glb")
    keep = ("skin", "nose", "upper_lip", "lower_lip", "eye_left", "eye_right", "iris_left",
            "iris_right", "eyelid_left", "eyelid_right")
    scene = trimesh.Scene()
    v = c.rest_vertices.astype(np.float64)
    for p in c.parts:
        if p.name not in keep:
            continue
        tri = c.triangles[p.first:p.first + p.count].astype(np.int64)
        mesh = trimesh.Trimesh(v, tri, process=False)
        mesh.remove_unreferenced_vertices()
        rgba = (np.asarray(p.color) * 255).astype(np.uint8)
        mesh.visual.face_colors = rgba
        scene.add_geometry(mesh, node_name=p.name, geom_name=p.name)
    names = ("upper_lip_center", "lower_lip_center", "mouth_corner_left", "mouth_corner_right",
             "chin", "nose_tip", "eye_left", "eye_right")
    marks = {n: [float(x) for x in v[c.landmarks[n]]] for n in names}
    marks["brow_left"] = [27.0, 42.0, 62.0]
    marks["brow_right"] = [-27.0, 42.0, 62.0]
    marks["jaw_hinge_left"] = [60.0, -18.0, -5.0]
    marks["jaw_hinge_right"] = [-60.0, -18.0, -5.0]
    return scene, marks
