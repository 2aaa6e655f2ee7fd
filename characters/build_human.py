"""Build ``characters/human.glb``: a human-like face with Olga's parameter set.

The paper compares Olga with a more human-like face (the extended Parke model) driven by the
same articulation rules.  This head has human proportions (an oval head with a narrower jaw, a
nose, brow ridge, cheekbones and chin shaped into the skin, smaller eyes in sockets, ears, short
hair, a neck and shoulders) and the same mouth anatomy as Olga (lips, teeth, tongue, hard palate,
cavity), built by the same code (characters/parts/), with every speech and face parameter and
the neck under the same names, units and ranges (docs/parameters.md).  No arms.

    python characters/build_human.py [-o characters/human.glb]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import parts  # noqa: E402

from olga.character import Character  # noqa: E402

SKIN = (0.80, 0.55, 0.42, 1.0)
HAIR = (0.20, 0.11, 0.06, 1.0)
SHIRT = (0.20, 0.32, 0.52, 1.0)


def gauss(u):
    return np.exp(-(u ** 2))


def face_warp(x, y):
    """Forward (+Z) relief of the face, mm, as a function of (x, y) relative to the head
    centre: nose, brow ridge, eye sockets, cheekbones, muzzle and chin."""
    ax = np.abs(x)
    # the nose: a ridge from the bridge to the tip, cut off under the tip
    t = np.clip((8.0 - y) / 38.0, 0.0, 1.0)          # 0 at the bridge, 1 at the tip
    under = parts.smoothstep(-40.0, -26.0, y)          # 0 below the nose
    nose = (2.5 + 6.0 * t) * under * gauss(x / (7.0 + 5.0 * t))  # the base of the nose
    nose += 3.0 * gauss(x / 14.0) * gauss((y + 31.0) / 6.0)       # nostril wings
    brow = 4.0 * gauss((y - 19.0) / 7.0) * (0.6 + 0.4 * parts.smoothstep(45.0, 15.0, ax))
    sockets = -6.0 * gauss((ax - 31.0) / 13.0) * gauss((y - 5.0) / 10.0)
    cheeks = 3.5 * gauss((ax - 41.0) / 12.0) * gauss((y + 16.0) / 12.0)
    muzzle = 4.0 * gauss(x / 34.0) * gauss((y + 55.0) / 22.0)
    chin = 4.5 * gauss(x / 17.0) * gauss((y + 82.0) / 10.0)
    philtrum = 1.0 * gauss(x / 3.0) * gauss((y + 41.0) / 4.0)
    return nose + brow + sockets + cheeks + muzzle + chin + philtrum


SPEC = parts.FaceSpec(
    head_center=(0.0, 0.0, 0.0),
    head_radii=(74.0, 98.0, 86.0),
    warp=face_warp,
    narrow=lambda ry: 1.0 - 0.30 * parts.smoothstep(-5.0, -95.0, ry),
    mouth_y=-53.0,
    mouth_half_width=24.0,
    upper_lip_height=3.3,
    lower_lip_height=4.1,
    lip_depth=3.8,
    lip_smile=0.6,
    lip_out=0.0,
    spread=1.4,
    spread_thin=0.88,
    protrusion=10.0,
    incisor_show=2.5,
    hinge=(0.0, -20.0, -10.0),
    eye_x=31.0,
    eye_y=6.0,
    eye_radius=12.5,
    eye_depth=6.0,
    iris_deg=34.0,
    pupil_deg=14.0,
    lid_open_deg=20.0,
    lower_lid_deg=-30.0,
    brow_y=22.0,
    brow_length=34.0,
    brow_thickness=2.1,
    nose=None,
    nose_y=-31.0,
    lashes=False,
    iris_color=(0.28, 0.38, 0.22, 1.0),
    segments=72,
    colors={"skin": SKIN, "lid": SKIN, "lower_lid": SKIN, "nose": SKIN,
            "lip": (0.70, 0.33, 0.32, 1.0), "brow": HAIR, "lash": HAIR,
            "eye": (0.95, 0.94, 0.90, 1.0)},
)


def build() -> Character:
    b = parts.new_builder("human", "a human-like head with Olga's speech and face parameters "
                                   "(the paper's comparison face)")
    info = parts.build_face(b, SPEC)
    face = info["face"]
    c, r = face.c, face.r

    def hairline(phi):
        back = ((1 - np.cos(phi)) / 2) ** 1.2
        return 52.0 + 58.0 * back + 14.0 * np.abs(np.sin(phi)) ** 4 * (1 - back)

    b.add_part("hair", *parts.hair_shell(c + (0, 4.0, -4.0), r * (1.08, 1.07, 1.09), hairline,
                                         rows=12, cols=56, thickness=0.04),
               color=HAIR, roughness=0.7)
    # the nose: a tapered, tipped-up ellipsoid on the skin (a part, so it keeps a crisp shape)
    nv, nf = parts.ellipsoid((8.5, 18.0, 8.0), (0, 0, 0), rows=16, cols=20)
    t = nv[:, 1] / 18.0                                  # -1 at the tip end, 1 at the bridge
    nv[:, 0] *= 0.55 + 0.45 * (1 - t) / 2 + 0.25 * np.exp(-((t + 0.75) / 0.25) ** 2)
    nv[:, 2] *= 0.75 + 0.35 * (1 - t) / 2
    nv[:, 2] += 4.0 * (1 - t) / 2
    nv[:, 1] = np.maximum(nv[:, 1], -16.5)
    base = face.front_point(0.0, -16.0)[0]
    nose = b.add_part("nose", nv + base + (0, 0, -3.0), nf, color=SKIN, roughness=0.5)
    v = b.vertices()
    b.landmark("nose_tip", nose.start + int(np.argmax(v[nose.start:nose.stop, 2])))
    for side, sx in (("left", 1.0), ("right", -1.0)):
        ear_c = c + (sx * (r[0] - 3.0), -12.0, -8.0)
        ev, ef = parts.ellipsoid((5.0, 17.0, 10.0), (0, 0, 0), rows=10, cols=16)
        ev = ev @ parts.rot((0, 1, 0), sx * 18.0).T + ear_c
        b.add_part(f"ear_{side}", ev, ef, color=SKIN, roughness=0.55)
    neck_pivot = np.array([0.0, -118.0, -14.0])
    b.add_part("neck", *parts.cylinder(neck_pivot - (0, 12.0, 0), neck_pivot + (0, 58.0, 10.0),
                                       30.0, cols=28, radius1=27.0), color=SKIN, roughness=0.55)
    head_stop = b.n_vertices
    ys = np.array([-112, -116, -124, -138, -160, -200, -240, -250])
    rx = np.array([0, 36, 70, 118, 140, 142, 136, 0])
    rz = np.array([0, 30, 44, 60, 70, 72, 68, 0])
    b.add_part("shirt", *parts.revolve(ys, rx, rz, cols=40, center=(0, 0, -16.0), close=False),
               color=SHIRT, roughness=0.8)
    parts.neck_parameters(b, head_stop, neck_pivot)
    return b.build()


def main(argv=None) -> int:
    return parts.build_main(build, HERE / "human.glb", __doc__, argv)


if __name__ == "__main__":
    raise SystemExit(main())
