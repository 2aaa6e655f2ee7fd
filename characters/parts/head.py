"""A whole built face: :func:`build_face` adds the head's parts, landmarks and the speech and
face parameters (docs/parameters.md) to a builder, in stages:

1. :func:`.mouth.mouth_parts`: teeth, tongue, mouth cavity, lips, skin, palate, nose;
2. :func:`.eyes.eye_parts`: eyes, upper lids with lashes, lower lids, brows;
3. :func:`face_landmarks`: the named vertices the rig and the toolkit use;
4. :func:`.mouth_rig.mouth_parameters`: the articulation (lips, jaw, tongue) and the smile;
5. :func:`.eyes.eye_parameters`: eyelids, brows, gaze.

The order of the stages is the order of the parts in the file and of the parameters in the
evaluation (the articulation before the occlusions that correct it).  Millimetres.
"""

from __future__ import annotations

import numpy as np

from olga.build import CharacterBuilder

from .eyes import eye_parameters, eye_parts
from .face import DEFAULT_COLORS, Face, FaceSpec
from .mouth import Mouth, mouth_parts
from .mouth_rig import mouth_parameters


def build_face(b: CharacterBuilder, spec: FaceSpec) -> dict:
    """Add the face parts, landmarks and the speech and face parameters to ``b``.

    Returns a dict of useful points and blocks for the caller (``face``, ``eyes``, ``brows``,
    ``nose``, ``skin``, ``lips``, ``teeth``, ``tongue``, ``cavity``, ``z_lips``).
    """
    face = Face(spec)
    col = {**DEFAULT_COLORS, **spec.colors}
    m = mouth_parts(b, face, col)
    eyes, brows = eye_parts(b, face, col)
    face_landmarks(b, m, eyes, brows)
    mouth_parameters(b, m)
    eye_parameters(b, spec, eyes, brows)
    return dict(face=face, eyes=eyes, brows=brows, nose=m.nose, skin=m.skin,
                lips=(m.upper, m.lower), teeth=(m.upper_teeth, m.lower_teeth), tongue=m.tongue,
                cavity=m.cavity, z_lips=m.zl)


def face_landmarks(b: CharacterBuilder, m: Mouth, eyes: dict, brows: dict) -> None:
    """Name the lips' centres and corners, points along the lip line, the incisor edges, the
    tongue tip and its palate target, the nose tip, the chin, the eyes, lids and brows."""
    face, ym, ny = m.face, m.ym, m.spec.nose_y
    upper, lower, ucontact, lcontact = m.upper, m.lower, m.ucontact, m.lcontact
    ut, lt, tongue, nose, skin = m.upper_teeth, m.lower_teeth, m.tongue, m.nose, m.skin
    v = b.vertices()
    lm = b.landmark
    nsl = m.n_line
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
