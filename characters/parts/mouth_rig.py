"""The mouth's rig: the weights of the lips, skin, jaw and tongue, and the speech and face
parameters that move them (``mouth_width``, ``lip_rounding``, ``lip_protrusion``, ``smile``,
``jaw_rotation``, ``tongue_tip_elevation``, ``bilabial_occlusion``,
``labiodental_occlusion``), each with target and prototype points, in evaluation order.

The weights are smooth functions of the distance from the lip line; lips and skin are one
contiguous influence where both move alike (fastest to evaluate).  Millimetres, degrees.
"""

from __future__ import annotations

import numpy as np

from olga.build import CharacterBuilder
from olga.maths import falloff, smoothstep

from .mouth import Mouth


def deformator_of(b: CharacterBuilder):
    """``b.deformator`` with weights below 1 % dropped (smaller influences evaluate faster)."""

    def D(parameter, kind, indices, weights=None, **kw):
        if weights is not None:
            weights = np.where(np.asarray(weights) < 0.01, 0.0, weights)
        return b.deformator(parameter, kind, indices, weights, **kw)

    return D


def mouth_parameters(b: CharacterBuilder, m: Mouth) -> None:
    """Add the mouth's parameters (and the landmark ``upper_lip_round``) to ``b``."""
    face, sp, W, ym, zl = m.face, m.spec, m.W, m.ym, m.zl
    upper, lower, skin, cavity, ring = m.upper, m.lower, m.skin, m.cavity, m.ring
    lt, tongue = m.lower_teeth, m.tongue
    tg_c, tongue_len, tip_z = m.tongue_centre, m.tongue_len, m.tip_z
    v = b.vertices()
    lm = b.landmark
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
    D = deformator_of(b)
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
