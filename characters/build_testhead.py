"""Build ``characters/testhead.glb``: a small test head with jaw, lips and eyelids.

It uses the standard parameter names (docs/parameters.md) so that everything that drives Olga
drives it too; it is small (a few thousand vertices) so tests stay fast.

    python characters/build_testhead.py [-o characters/testhead.glb]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import trimesh

from olga.build import CharacterBuilder
from olga.character import Character
from olga.maths import smoothstep

HERE = Path(__file__).resolve().parent

SKIN = (0.80, 0.52, 0.38, 1.0)
LIP = (0.62, 0.16, 0.16, 1.0)
WHITE = (0.92, 0.92, 0.90, 1.0)
DARK = (0.05, 0.04, 0.05, 1.0)
MOUTH = (0.20, 0.03, 0.04, 1.0)
IRIS = (0.10, 0.25, 0.55, 1.0)


def ellipsoid(radii, center, count=(24, 24)) -> trimesh.Trimesh:
    m = trimesh.creation.uv_sphere(radius=1.0, count=list(count))
    m.vertices = m.vertices * np.asarray(radii) + np.asarray(center)
    return m


def lip(center, length, radius, segments=32, ring=14) -> trimesh.Trimesh:
    """A tube along X, thick in the middle and pinched at the corners, as a simple lip."""
    u = np.linspace(-1.0, 1.0, segments + 1)
    a = np.linspace(0.0, 2 * np.pi, ring + 1)[:-1]
    thick = radius * np.sqrt(np.clip(1.0 - u**2, 0.0, 1.0)) * 0.85 + radius * 0.15
    uu, aa = np.meshgrid(u, a, indexing="ij")
    r = thick[:, None]
    x = uu * length / 2
    y = r * np.cos(aa)
    z = r * np.sin(aa) * 0.8
    v = np.stack([x, y, z], -1).reshape(-1, 3)
    faces = []
    for i in range(segments):
        for j in range(ring):
            p, q = i * ring + j, i * ring + (j + 1) % ring
            faces += [[p, q, p + ring], [q, q + ring, p + ring]]
    caps = len(v)
    v = np.vstack([v, [[-length / 2, 0, 0], [length / 2, 0, 0]]])
    for j in range(ring):
        faces.append([caps, (j + 1) % ring, j])
        last = segments * ring
        faces.append([caps + 1, last + j, last + (j + 1) % ring])
    m = trimesh.Trimesh(v + np.asarray(center), np.array(faces), process=False)
    m.fix_normals()
    return m


def eyelid(center, radius, open_deg=20.0) -> trimesh.Trimesh:
    """A spherical cap over the top of the eye, its front rim ``open_deg`` above the centre."""
    theta = np.radians(np.linspace(0.0, 90.0 - open_deg, 10))  # from the top
    phi = np.linspace(0.0, 2 * np.pi, 25)[:-1]
    t, p = np.meshgrid(theta, phi, indexing="ij")
    # cap around +Y, tilted so that it covers the front of the eye
    x = np.sin(t) * np.sin(p)
    y = np.cos(t)
    z = np.sin(t) * np.cos(p)
    v = np.stack([x, y, z], -1).reshape(-1, 3) * radius + np.asarray(center)
    rows, cols = t.shape
    faces = []
    for i in range(rows - 1):
        for j in range(cols):
            a, b = i * cols + j, i * cols + (j + 1) % cols
            c, d = a + cols, b + cols
            faces += [[a, c, b], [b, c, d]]
    return trimesh.Trimesh(v, np.array(faces), process=False)


def build() -> Character:
    b = CharacterBuilder("testhead")
    b.metadata = {"description": "small test head: jaw, lips, eyelids (olga test character)"}
    head = b.add_mesh("skin", ellipsoid((72, 92, 78), (0, 0, 0), (40, 40)), color=SKIN)
    b.add_mesh("nose", ellipsoid((9, 12, 9), (0, -2, 78)), color=SKIN)
    cavity = b.add_mesh("mouth", ellipsoid((17, 7, 6), (0, -37, 67), (20, 12)), color=MOUTH,
                        two_sided=True)
    b.add_mesh("upper_teeth", trimesh.creation.box((26, 6, 4), trimesh.transformations
               .translation_matrix((0, -33.5, 69))), color=WHITE)
    lower_teeth = b.add_mesh("lower_teeth", trimesh.creation.box((24, 6, 4), trimesh
                             .transformations.translation_matrix((0, -40.5, 68))), color=WHITE)
    upper = b.add_mesh("upper_lip", lip((0, -31, 73.5), 30, 4.5), color=LIP, two_sided=True)
    lower = b.add_mesh("lower_lip", lip((0, -42, 72.5), 28, 4.8), color=LIP, two_sided=True)
    eyes = {}
    for side, x in (("left", 27.0), ("right", -27.0)):
        c = np.array([x, 20.0, 58.0])
        b.add_mesh(f"eye_{side}", ellipsoid((13, 13, 13), c, (16, 16)), color=WHITE)
        iris = b.add_mesh(f"iris_{side}", ellipsoid((6, 6, 2.5), c + (0, 0, 12), (12, 12)),
                          color=IRIS)
        lid = b.add_mesh(f"eyelid_{side}", eyelid(c, 14.5), color=SKIN, two_sided=True)
        eyes[side] = (c, iris, lid)

    v = b.vertices()
    lm = b.landmark
    lm("upper_lip_center", b.nearest((0, -40, 74), "upper_lip"))
    lm("lower_lip_center", b.nearest((0, -33, 74), "lower_lip"))
    lm("mouth_corner_left", upper.start + int(np.argmax(v[upper.start:upper.stop, 0])))
    lm("mouth_corner_right", upper.start + int(np.argmin(v[upper.start:upper.stop, 0])))
    lm("lower_corner_left", lower.start + int(np.argmax(v[lower.start:lower.stop, 0])))
    lm("lower_corner_right", lower.start + int(np.argmin(v[lower.start:lower.stop, 0])))
    lm("nose_tip", b.nearest((0, -2, 90), "nose"))
    lm("chin", b.nearest((0, -92, 0), "skin"))
    for side, (c, _iris, _lid) in eyes.items():
        lm(f"eye_{side}", b.nearest(c + (0, 0, 15), f"iris_{side}"))

    # jaw: lower face (smooth weights), lower lip, lower teeth, lower half of the cavity
    hv = v[head.start : head.stop]
    w_head = smoothstep(-30.0, -48.0, hv[:, 1]) * smoothstep(-25.0, 10.0, hv[:, 2])
    cv = v[cavity.start : cavity.stop]
    w_cav = smoothstep(-35.0, -41.0, cv[:, 1])
    jaw_idx = np.concatenate([head.indices, cavity.indices, lower.indices, lower_teeth.indices])
    jaw_w = np.concatenate([w_head, w_cav, np.ones(lower.stop - lower.start),
                            np.ones(lower_teeth.stop - lower_teeth.start)])
    jaw = b.parameter("jaw_rotation", unit="deg", min=-3, max=25, group="speech",
                      description="opening angle of the jaw about its hinge")
    b.deformator(jaw, "rotation", jaw_idx, jaw_w, pivot=(0, -18, -5), axis=(1, 0, 0),
                 amount=1.0, drive=(0.0, 1.0), name="hinge")

    width = b.parameter("mouth_width", group="speech", description="lip corners spread sideways")
    for block, corner in ((upper, "mouth_corner_left"), (lower, "lower_corner_left")):
        cx = v[b.landmarks[corner]]
        b.deformator(width, "scaling", block.indices, pivot=(0, cx[1], cx[2]),
                     prototype=corner, target=(cx[0] * 1.3, cx[1], cx[2]),
                     axes=(True, False, False), name=f"{block.name} spread")
    rounding = b.parameter("lip_rounding", group="speech", description="lips small and round")
    for block, corner in ((upper, "mouth_corner_left"), (lower, "lower_corner_left")):
        cx = v[b.landmarks[corner]]
        b.deformator(rounding, "scaling", block.indices, pivot=(0, cx[1], cx[2]),
                     prototype=corner, target=(cx[0] * 0.6, cx[1], cx[2]),
                     axes=(True, False, False), name=f"{block.name} narrow")
        b.deformator(rounding, "translation", block.indices, amount=(0, 0, 5.0),
                     drive=(0.0, 100.0), name=f"{block.name} forward")
    bilabial = b.parameter("bilabial_occlusion", group="speech",
                           description="lips closed together, whatever the jaw does")
    b.deformator(bilabial, "translation", lower.indices, prototype="lower_lip_center",
                 target="upper_lip_center", name="lower lip to upper lip")

    for side, (c, _iris, lid) in eyes.items():
        name = f"eyelid_closure_{side}"
        p = b.parameter(name, group="face", description=f"{side} upper eyelid closed")
        front = b.nearest(c + 14.5 * np.array([0, np.sin(np.radians(20)), np.cos(np.radians(20))]),
                          f"eyelid_{side}")
        target = c + 14.5 * np.array([0, -np.sin(np.radians(75)), np.cos(np.radians(75))])
        b.deformator(p, "rotation", lid.indices, pivot=c, prototype=front, target=target,
                     axis=(1, 0, 0), name=f"{side} lid down")
    both = b.parameter("eyelid_closure", group="face", description="both upper eyelids closed")
    by_name = {p.name: p for p in b.parameters}
    for side in eyes:
        both.deformators.append(by_name[f"eyelid_closure_{side}"].deformators[0])
    return b.build()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default=str(HERE / "testhead.glb"))
    args = parser.parse_args(argv)
    build().save(args.output)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
