"""A small humanoid for the gesture, IK and idle tests: the standard parameter names on simple
geometry, so those tests do not wait for (or depend on the details of) ``characters/olga.glb``.

Millimetres, +Y up, looking towards +Z, +X is the character's left.  Arms hang down at rest;
joints are direct-mode rotations evaluated from the leaves to the root, as in Olga:
shoulder pitch + raises the arm forward, roll + raises it sideways (outwards), yaw turns it
about its length; elbow + bends forward; gaze/neck yaw + turns to the character's left, pitch +
looks up.  Face parameters are small translations of patches of the head.
"""

from __future__ import annotations

import numpy as np

from olga.build import CharacterBuilder
from olga.render.scene import uv_sphere

SHOULDER_Y, ELBOW_Y, WRIST_Y, TIP_Y = 1400.0, 1120.0, 870.0, 690.0
SHOULDER_X = 170.0
NECK = (0.0, 1480.0, 0.0)


def _capsule(a, b, r, rows=6, cols=8):
    a, b = np.asarray(a, float), np.asarray(b, float)
    c = (a + b) / 2
    v, t = uv_sphere((0, 0, 0), (r, np.linalg.norm(b - a) / 2 + r, r), rows, cols)
    axis = (b - a) / np.linalg.norm(b - a)
    # rotate +Y onto axis (the arm segments are vertical here; keep it general-ish)
    if not np.allclose(axis, (0, 1, 0)) and not np.allclose(axis, (0, -1, 0)):
        raise ValueError("vertical segments only")
    return v + c, t


def humanoid(face: bool = True, arms: bool = True, gaze: bool = True, neck: bool = True):
    """The test humanoid; switch groups of parameters off to test graceful degradation."""
    b = CharacterBuilder("testbody")
    head_c = (0.0, 1650.0, 0.0)
    v, t = uv_sphere(head_c, (110, 130, 110), 12, 16)
    head = b.add_part("head", v, t, (0.8, 0.7, 0.6, 1))
    eyes = {}
    for side, sx in (("left", 1), ("right", -1)):
        c = (sx * 40.0, 1680.0, 90.0)
        v, t = uv_sphere(c, (18, 18, 18), 8, 10)
        eyes[side] = (b.add_part(f"eye_{side}", v, t, (1, 1, 1, 1)), c)
        b.landmark(f"eye_center_{side}", b.nearest(np.add(c, (0, 0, 18)), f"eye_{side}"))
    v, t = uv_sphere((0, 1200, 0), (150, 260, 90), 10, 16)
    torso = b.add_part("torso", v, t, (0.3, 0.4, 0.7, 1))
    segs = {}
    for side, sx in (("left", 1), ("right", -1)):
        x = sx * SHOULDER_X
        for name, y0, y1, r in (("upper", SHOULDER_Y, ELBOW_Y, 35), ("fore", ELBOW_Y, WRIST_Y, 30),
                                ("hand", WRIST_Y, 760.0, 30), ("index", 760.0, TIP_Y, 10)):
            v, t = _capsule((x, y1, 0), (x, y0, 0), r)
            segs[side, name] = b.add_part(f"{name}_{side}", v, t, (0.8, 0.7, 0.6, 1))
        tipv = b.nearest((x, TIP_Y - 10, 0), f"index_{side}")
        b.landmark(f"hand_tip_{side}", tipv)
    b.landmark("nose_tip", b.nearest((0, 1650, 120), "head"))
    hv = head.indices
    if face:
        rest = b.vertices()
        for name, lo, hi, region, amount in (
            ("jaw_rotation", -5, 25, (0, 1560, 100), (0, -1, 0)),
            ("mouth_width", -100, 100, (0, 1580, 105), (1, 0, 0)),
            ("lip_rounding", 0, 100, (0, 1585, 105), (0, 0, 1)),
            ("bilabial_occlusion", 0, 100, (0, 1590, 105), (0, -1, 0)),
            ("eyelid_closure", -50, 100, (0, 1700, 100), (0, -1, 0)),
            ("smile", -100, 100, (0, 1590, 100), (0, 1, 0)),
            ("eyebrow_raise", -100, 100, (0, 1730, 95), (0, 1, 0)),
            ("eyebrow_shape", -100, 100, (0, 1735, 95), (0, 0, 1)),
        ):
            unit = "deg" if name == "jaw_rotation" else "%"
            p = b.parameter(name, unit, lo, hi, 0.0, "face")
            d = np.linalg.norm(rest[hv] - region, axis=1)
            sel = hv[d < 40]
            b.deformator(p, "translation", sel, amount=tuple(5 * np.asarray(amount, float)),
                         drive=(0.0, 100.0))
    if gaze:
        for name, axis, lo, hi in (("gaze_yaw", (0, 1, 0), -35, 35),
                                   ("gaze_pitch", (-1, 0, 0), -25, 25)):
            p = b.parameter(name, "deg", lo, hi, 0.0, "face")
            for side in ("left", "right"):
                blk, c = eyes[side]
                b.deformator(p, "rotation", blk.indices, pivot=c, axis=axis, amount=1.0,
                             drive=(0.0, 1.0))
    if arms:
        for side, sx in (("left", 1), ("right", -1)):
            x = sx * SHOULDER_X
            sh = b.joint(f"shoulder_{side}", (x, SHOULDER_Y, 0))
            el = b.joint(f"elbow_{side}", (x, ELBOW_Y, 0), sh.name)
            wr = b.joint(f"wrist_{side}", (x, WRIST_Y, 0), el.name)
            fi = b.joint(f"index_{side}", (x, 760.0, 0), wr.name)
            index = segs[side, "index"].indices
            hand = np.concatenate([segs[side, "hand"].indices, index])
            fore = np.concatenate([segs[side, "fore"].indices, hand])
            arm = np.concatenate([segs[side, "upper"].indices, fore])
            rows = [
                (f"index_{side}_curl", 0, 100, (-1, 0, 0), index, fi, 0.9),
                (f"wrist_{side}_pitch", -60, 60, (-1, 0, 0), hand, wr, 1.0),
                (f"wrist_{side}_yaw", -30, 30, (0, 0, sx), hand, wr, 1.0),
                (f"elbow_{side}", 0, 140, (-1, 0, 0), fore, el, 1.0),
                (f"shoulder_{side}_yaw", -60, 90, (0, sx, 0), arm, sh, 1.0),
                (f"shoulder_{side}_roll", -10, 150, (0, 0, sx), arm, sh, 1.0),
                (f"shoulder_{side}_pitch", -40, 170, (-1, 0, 0), arm, sh, 1.0),
            ]
            for name, lo, hi, axis, idx, joint, amt in rows:
                p = b.parameter(name, "deg" if "curl" not in name else "%", lo, hi, 0.0,
                                "body", joint=joint.name)
                b.deformator(p, "rotation", idx, pivot=joint.pivot, axis=axis,
                             amount=amt, drive=(0.0, 1.0))
    if neck:
        nj = b.joint("neck", NECK)
        head_all = np.concatenate([hv, eyes["left"][0].indices, eyes["right"][0].indices])
        for name, axis, lo, hi in (("neck_yaw", (0, 1, 0), -60, 60),
                                   ("neck_pitch", (-1, 0, 0), -30, 30),
                                   ("neck_roll", (0, 0, 1), -30, 30)):
            p = b.parameter(name, "deg", lo, hi, 0.0, "body", joint=nj.name)
            b.deformator(p, "rotation", head_all, pivot=NECK, axis=axis, amount=1.0,
                         drive=(0.0, 1.0))
    del torso
    return b.build()
