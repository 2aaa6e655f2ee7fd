"""The mouth of a built face: its parts (teeth, tongue, cavity, lips, skin with the mouth
opening, hard palate, nose) in the order the articulation needs them.

:func:`mouth_parts` adds them to the builder and returns a :class:`Mouth` that the later
stages (landmarks, :mod:`.mouth_rig`) read.  Millimetres; +Y up, the face looks towards +Z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from olga.build import CharacterBuilder

from .face import Face, FaceSpec
from .geometry import drop_unused, ellipsoid, frame_from_normal
from .lips import lip_line, lip_tube, teeth_arch


@dataclass
class Mouth:
    """The mouth's parts (builder blocks) and the measures the rig is built from."""

    face: Face
    spec: FaceSpec
    W: float                 # half width of the mouth
    ym: float                # height of the lip line
    zl: float                # depth of the lip line's centre
    n_line: int              # points on the lip line
    upper: object            # blocks of ``CharacterBuilder.add_part``
    lower: object
    ucontact: np.ndarray     # contact rows of the lips (indices into their blocks)
    lcontact: np.ndarray
    skin: object
    ring: np.ndarray         # ring of each skin vertex around the mouth (0: the rim)
    upper_teeth: object
    lower_teeth: object
    tongue: object
    cavity: object
    nose: object | None
    tongue_centre: np.ndarray
    tongue_len: float
    tip_z: float


def mouth_parts(b: CharacterBuilder, face: Face, col: dict) -> Mouth:
    """Add the mouth's parts to ``b``; ``col``: the colours by role (``DEFAULT_COLORS``)."""
    sp = face.s
    W = sp.mouth_half_width
    s_line, line, line_n = lip_line(face)
    centre = line[len(line) // 2]
    ym = sp.mouth_y
    zl = centre[2]
    side_m, up_m, n_m = frame_from_normal(face.normal_at(0.0, ym)[0])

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
    cv, cf = drop_unused(cv, cf[keep])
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
    nose = None
    if sp.nose is not None:  # a separate nose ball (else the nose is a warp of the skin)
        nose_base = face.front_point(0.0, sp.nose_y)[0]
        nv, nf = ellipsoid(sp.nose, nose_base + (0, 0, sp.nose[2] * 0.25), rows=12, cols=20)
        nose = b.add_part("nose", nv, nf, color=col["nose"], roughness=0.45)
    return Mouth(face, sp, W, ym, zl, len(s_line), upper, lower, ucontact, lcontact, skin, ring,
                 ut, lt, tongue, cavity, nose, tg_c, tongue_len, tip_z)
