"""The rigger: a static head mesh plus landmarks in, a character with the standard parameter
set out.  A documented sequence of stages over plain data (docs/rigging.md):

1. **landmarks** — the given ones win; the lip line and the mouth corners are found on the
   surface, the rest from proportions (:mod:`olga.rig.landmarks`).
2. **lip line** — what lies between the lips: a surface (closed or joined lips, a slit, or a
   skin behind separate lip parts) is refined where it is coarse and **cut** along the lip line;
   an opening (lips apart) gives its upper and lower edges.  Either way: an upper and a lower
   contour, paired along the mouth.
3. **mouth** — cavity (dark, pushed behind the skin), upper and lower teeth, tongue and hard
   palate from templates (:mod:`olga.rig.mouth`), scaled from the mouth's width.
4. **eyes** — separate parts around the eye landmarks: the eyeball (with iris, pupil) turns
   for gaze; a lid part (or a template lid) closes.
5. **weights** — geodesic distances along the surface from the upper and the lower contour
   (split at the cut), from the brows, and the height of the neck.
6. **parameters** — the standard set (docs/parameters.md) in its evaluation order; the
   occlusions in target mode.

Millimetres, degrees; +Y up, the face looks towards +Z, +X is the character's left.
"""


from __future__ import annotations

import time

import numpy as np

from olga.build import CharacterBuilder
from olga.character import Character
from olga.maths import falloff, smoothstep
from olga.rig import lips
from olga.rig import mouth as templates
from olga.rig.landmarks import Landmark, complete, snap
from olga.rig.model import Model, Part, RigError, RigReport, lip_curve, subdivide
from olga.rig.surface import HeightField, SurfaceGraph, components, cut, height_field

__all__ = ["rig", "RigError", "RigReport", "X_AXIS"]

X_AXIS = (1.0, 0.0, 0.0)


def rig(character: Character, given: dict[str, Landmark] | None = None,
        name: str | None = None) -> tuple[Character, RigReport]:
    """Rig ``character``'s mesh (its parts; any parameters it had are dropped).  Returns the
    rigged character and a report."""
    t0 = time.perf_counter()
    model = Model(character)
    if not model.parts:
        raise RigError("the mesh has no parts")
    report = RigReport()
    pieces = model.split_pieces()
    if pieces:
        report.notes.append(f"{len(pieces)} detached piece(s) made parts of their own (eyes?): "
                            + ", ".join(pieces))
    # the skin: the part with the most faces (named "skin" unless another part is)
    skin = max(model.parts, key=lambda p: len(p.f))
    if skin.name != "skin" and all(p.name != "skin" for p in model.parts):
        skin.name = "skin"
    v_all, f_all = model.arrays()
    marks = complete(v_all, f_all, given)
    report.landmarks = marks
    P = {k: m.point for k, m in marks.items()}
    cr, cl = P["mouth_corner_right"], P["mouth_corner_left"]
    if cl[0] <= cr[0]:
        raise RigError("mouth_corner_left must lie at larger x than mouth_corner_right "
                       "(+X is the character's left; is the face looking along +Z?)")
    wh = 0.5 * float(np.linalg.norm(cl - cr))
    if wh < 1.0:
        raise RigError(f"the mouth is {2 * wh:.2f} mm wide: are the units mm? (use --scale)")
    up_c, low_c = P["upper_lip_center"], P["lower_lip_center"]
    rest_gap = float(np.linalg.norm(up_c - low_c))
    centre = 0.5 * (up_c + low_c)
    ycurve, zcurve = lip_curve(np.array([cr, centre, cl]))
    head_w = float(np.ptp(skin.v[:, 0]))

    # ---------------------------------------------------------------- stage 2: the lip line
    comp_of = {}
    for part in model.parts:
        comp_of[part.name] = components(len(part.v), part.f)
    v_all, f_all = model.arrays()
    off = model.offsets()
    owner = np.concatenate([[i] * len(p.v) for i, p in enumerate(model.parts)]).astype(int)

    def part_of(point) -> tuple[Part, int]:
        vi = snap(v_all, point)
        pt = model.parts[owner[vi]]
        return pt, vi - off[pt.name]

    z_gap, f_gap = height_field(v_all, f_all, [centre[:2]])
    surface_between = bool(np.isfinite(z_gap[0]) and z_gap[0] > centre[2] - 0.6 * wh)
    upper_chain = lower_chain = None  # global vertex ids of the contours, right to left
    lip_parts: list[str] = []
    cut_part = None
    if surface_between:
        fi = int(f_gap[0])
        cut_part = model.parts[owner[f_all[fi, 0]]]
        # refine a coarse surface so that the cut follows the lip line closely
        for _ in range(3):
            loc = np.flatnonzero(np.linalg.norm(cut_part.v - centre, axis=1) < 2.5 * wh)
            e = cut_part.f[np.isin(cut_part.f, loc).any(axis=1)]
            if not len(e):
                break
            el = np.linalg.norm(cut_part.v[e[:, 0]] - cut_part.v[e[:, 1]], axis=1)
            if np.median(el) <= 0.2 * wh:
                break
            cut_part.v, cut_part.f, cut_part.vc = subdivide(cut_part.v, cut_part.f, cut_part.vc)
            report.notes.append(f"{cut_part.name}: subdivided (edges near the mouth were "
                                f"{np.median(el):.1f} mm)")
        pv, pf = cut_part.v, cut_part.f
        g = SurfaceGraph(pv, pf)
        # cost: length, more the further an edge strays from the lip line
        m = g.matrix.tocoo()
        mid = 0.5 * (pv[m.row] + pv[m.col])
        dy = np.abs(mid[:, 1] - ycurve(mid[:, 0]))
        g.matrix = type(g.matrix)((m.data * (1.0 + (dy / (0.04 * wh)) ** 2), (m.row, m.col)),
                                  shape=m.shape)
        ends = [snap(pv, cr), snap(pv, (centre[0], ycurve(centre[0]),
                                        float(height_field(pv, pf, [centre[:2]])[0][0]))),
                snap(pv, cl)]
        path = g.path(ends[0], ends[1])[:-1] + g.path(ends[1], ends[2])
        if len(set(path)) != len(path):
            raise RigError("the lip line crosses itself on the surface; give the mouth corners "
                           "and lip centres as landmarks")
        # straighten the line: its vertices onto the smooth lip line (an edge path zig-zags by
        # up to half a triangle), at the surface's depth there
        inner = np.array(path[1:-1])
        pv = pv.copy()
        ny = ycurve(pv[inner, 0])
        nz, _ = height_field(pv, pf, np.stack([pv[inner, 0], ny], -1))
        pv[inner, 1] = ny
        pv[inner, 2] = np.where(np.isfinite(nz), nz, pv[inner, 2])
        try:
            cut_part.v, cut_part.f, copies = cut(pv, pf, path)
            if cut_part.vc is not None:
                cut_part.vc = np.vstack([cut_part.vc, cut_part.vc[path[1:-1]]])
        except ValueError as exc:
            raise RigError(f"cannot cut the mouth open along the lip line: {exc}") from None
        report.mouth = (f"{'lips apart at rest' if rest_gap > 0.5 else 'lips joined'}: "
                        f"{cut_part.name} cut along the lip line ({len(path)} vertices)")
        cut_chain = (path, [path[0], *copies.tolist(), path[-1]])
        up_part, _ = part_of(up_c)
        low_part, _ = part_of(low_c)
        if rest_gap > 0.5 and up_part is not cut_part and low_part is not cut_part:
            lip_parts = [up_part.name, low_part.name]
            up_part.role = low_part.role = "lip"
    else:
        report.mouth = "an open mouth (lips apart at rest): its edges are the lip contours"
    skin_like = [p for p in model.parts if p.role in ("skin", "lip")]

    # ---------------------------------------------------------------- stage 4 (part): eyes
    # (before the mouth templates: they are found among the mesh's own parts)
    v_all, f_all = model.arrays()
    off = model.offsets()
    eyes = {}
    eye_dist = float(np.linalg.norm(P["eye_left"] - P["eye_right"]))
    for side in ("left", "right"):
        e = P[f"eye_{side}"]
        near = []
        for part in model.parts:
            if part is skin or part.role == "lip":
                continue
            labels = comp_of.get(part.name, components(len(part.v), part.f))
            for c in np.unique(labels):
                cv = part.v[labels == c]
                if len(cv) >= 4 and np.linalg.norm(cv.mean(axis=0) - e) < 0.35 * eye_dist \
                        and np.ptp(cv, axis=0).max() < 0.9 * eye_dist:
                    near.append((part, cv))
        if not near:
            continue
        # the eyeball: the roundest, largest; parts close around it move with it
        ball_p, ball_v = max(near, key=lambda t: np.ptp(t[1], axis=0).min())
        c = 0.5 * (ball_v.min(axis=0) + ball_v.max(axis=0))
        r = 0.5 * float(np.ptp(ball_v, axis=0).min())
        group, lid = [], None
        for part, cv in near:
            d = np.linalg.norm(cv - c, axis=1)
            if part is not ball_p and d.min() > 0.98 * r and np.mean(cv[:, 1] > c[1]) > 0.6:
                lid = part
            elif d.max() < 1.35 * r:
                group.append(part)
        if ball_p not in group:
            group.append(ball_p)
        for part in group:
            part.role = "eye"
        if lid is None:
            lv, lf = templates.cap(c, 1.12 * r)
            lid = model.add(Part(f"eyelid_{side}", lv, lf, skin.color, True, 0.5, "lid"))
            report.notes.append(f"eyelid_{side}: added from the template (radius {1.12 * r:.1f} mm)")
        lid.role = "lid"
        eyes[side] = dict(center=c, radius=r, group=[p.name for p in group], lid=lid.name)
    if not eyes:
        report.notes.append("no eyeball parts near the eye landmarks: no gaze or eyelid "
                            "parameters (the brows are rigged on the skin)")

    # ---------------------------------------------------------------- stage 3: the mouth
    v_all, f_all = model.arrays()
    off = model.offsets()
    skin_ids = np.concatenate([model.block(p.name) for p in model.parts if p.role == "skin"])
    sf = np.concatenate([p.f + off[p.name] for p in model.parts if p.role in ("skin", "lip")])

    front_field = HeightField(v_all, sf, front_only=True)

    def surf_z(x, y):
        z, _ = front_field(np.stack([np.ravel(x), np.ravel(y)], -1))
        fallback = zcurve(np.ravel(x))
        return np.where(np.isnan(z), fallback, z)

    ym, zl = float(centre[1]), float(max(up_c[2], low_c[2]))
    y_inc = ym - 0.2 * wh
    z_inc = zl - 0.32 * wh
    ut_v, ut_f = templates.teeth_row(y_inc, z_inc, 0.78 * wh, 0.3 * wh, 0.18 * wh, upper=True)
    lt_v, lt_f = templates.teeth_row(y_inc - 0.03 * wh, z_inc - 0.05 * wh, 0.72 * wh,
                                     0.26 * wh, 0.17 * wh, upper=False)
    for tv in (ut_v, lt_v):
        tv[:, 2] = np.minimum(tv[:, 2], surf_z(tv[:, 0], tv[:, 1]) - 0.15 * wh)
    cav_c = np.array([0.0, ym - 0.17 * wh, zl - 1.05 * wh])
    cav_v, cav_f = templates.cup((1.4 * wh, 1.05 * wh, 1.13 * wh), cav_c, 0.57 * wh)
    behind = surf_z(cav_v[:, 0], cav_v[:, 1]) - 0.13 * wh - 0.22 * wh * np.clip(
        np.abs(cav_v[:, 0]) / wh, 0, 1.3) ** 2
    cav_v[:, 2] = np.minimum(cav_v[:, 2], behind)
    tongue_len = 1.13 * wh
    tip_z = z_inc - 0.3 * wh
    tg_c = np.array([0.0, ym - 0.39 * wh, tip_z - tongue_len])
    tg_v, tg_f = templates.ellipsoid((0.6 * wh, 0.24 * wh, tongue_len), tg_c, 10, 16)
    top = tg_v[:, 1] > tg_c[1]
    tg_v[top, 1] = tg_c[1] + (tg_v[top, 1] - tg_c[1]) * 0.8
    pal_c = np.array([0.0, y_inc + 0.39 * wh, z_inc - 0.78 * wh])
    pal_v, pal_f = templates.ellipsoid((0.62 * wh, 0.22 * wh, 0.65 * wh), pal_c, 8, 16)
    for nm, vv, ff, col, two in (("mouth", cav_v, cav_f, templates.CAVITY, True),
                                 ("upper_teeth", ut_v, ut_f, templates.WHITE, False),
                                 ("lower_teeth", lt_v, lt_f, templates.WHITE, False),
                                 ("tongue", tg_v, tg_f, templates.TONGUE, False),
                                 ("palate", pal_v, pal_f, templates.PALATE, False)):
        model.add(Part(nm, vv, ff, col, two, 0.9 if nm == "mouth" else 0.4, "mouth"))
    mouth_names = {p.name: p.name for p in model.parts if p.role == "mouth"}

    # ---------------------------------------------------------------- the contours
    v_all, f_all = model.arrays()
    off = model.offsets()
    n = len(v_all)
    if cut_part is not None:
        o = off[cut_part.name]
        upper_chain = np.array(cut_chain[0]) + o
        lower_chain = np.array(cut_chain[1]) + o
    seeds_u = seeds_l = None
    if lip_parts or cut_part is None:
        if cut_part is not None:  # the skin cut behind separate lips: its two edges seed too
            assert upper_chain is not None and lower_chain is not None  # set by the cut
            seeds_u, seeds_l = upper_chain[1:-1], lower_chain[1:-1]
        upper_chain, lower_chain = lips.contours(model, v_all, f_all, lip_parts, P, wh, ycurve)
    assert upper_chain is not None and lower_chain is not None  # cut or contoured: both set
    pairs = lips.pairs(v_all, upper_chain, lower_chain, 17)

    # ---------------------------------------------------------------- stage 5: weights
    face_parts = [p for p in model.parts if p.role in ("skin", "lip")]
    face_ids = np.concatenate([model.block(p.name) for p in face_parts])
    ff = np.concatenate([p.f + off[p.name] for p in face_parts])
    link = 0.0
    if lip_parts:
        el = np.linalg.norm(v_all[ff[:, 0]] - v_all[ff[:, 1]], axis=1)
        link = float(np.median(el)) * 1.5
    graph = SurfaceGraph(v_all, ff, link=link, allowed=face_ids)
    if lip_parts:
        graph = lips.link_lips(v_all, ff, face_ids, lip_parts, model, ycurve, wh)
    inner_u = upper_chain[1:-1]
    inner_l = lower_chain[1:-1]
    if seeds_u is not None:
        inner_u = np.concatenate([inner_u, seeds_u])
        inner_l = np.concatenate([inner_l, seeds_l])
    d_up = graph.distance(inner_u)
    d_low = graph.distance(inner_l)
    d_line = np.minimum(d_up, d_low)
    finite = np.isfinite(d_line)
    chin_v = snap(v_all, P["chin"], face_ids)
    d_chin = float(d_line[chin_v]) if np.isfinite(d_line[chin_v]) else 1.5 * wh
    # which side of the lip line: the height above or below it, and on the line itself (the
    # two copies of a cut, at one position) the side of the cut the geodesics say; the split is
    # sharp in the middle and widens towards the corners, where the lips meet (about 0.5)
    both = np.isfinite(d_up) & np.isfinite(d_low)
    s_geo = np.zeros(n)
    s_geo[both] = 0.5 * (d_up[both] - d_low[both])
    s_side = ycurve(v_all[:, 0]) - v_all[:, 1] + np.clip(s_geo, -0.05 * wh, 0.05 * wh)
    ax = np.abs(v_all[:, 0] - centre[0])
    bandw = np.minimum(0.02 * wh + 0.5 * np.maximum(ax - 0.55 * wh, 0.0), 0.95 * wh)
    core = smoothstep(-bandw, bandw, s_side)
    r1 = min(1.25 * d_chin, 3.5 * wh)
    r2 = r1 + 1.2 * wh
    fade = np.where(finite, 1.0 - smoothstep(r1, r2, np.where(finite, d_line, 0.0)), 0.0)
    w_jaw = np.zeros(n)
    w_jaw[face_ids] = (core * fade)[face_ids]
    # exact split on the contours: upper 0 in the middle, lower 1, meeting at the corners
    cav_ids = model.block("mouth")
    w_jaw[cav_ids] = smoothstep(ym + 0.09 * wh, ym - 0.26 * wh, v_all[cav_ids, 1])
    lt_ids, tg_ids = model.block("lower_teeth"), model.block("tongue")
    w_jaw[lt_ids] = 1.0
    w_jaw[tg_ids] = 1.0
    shape_w = np.zeros(n)
    shape_w[face_ids] = falloff(d_line[face_ids], 1.05 * wh)

    # gap profile along x: how much the jaw opens the lip line there
    pu, pl = pairs[:, 0], pairs[:, 1]
    px = 0.5 * (v_all[pu, 0] + v_all[pl, 0])
    prof = np.clip(w_jaw[pl] - w_jaw[pu], 0.0, 1.0)
    order = np.argsort(px)
    xs = np.concatenate([[cr[0]], px[order], [cl[0]]])

    def gap_profile(x):
        return np.interp(x, xs, np.concatenate([[0.0], prof[order], [0.0]]))

    # landmarks on vertices
    b = CharacterBuilder(name or character.name)
    b.metadata = {"description": f"rigged by olga rig from {character.name}",
                  "rig": {"mouth": report.mouth, "landmarks": {k: m.source for k, m in marks.items()}}}
    lm = {}
    mid_k = len(pairs) // 2
    cu = int(upper_chain[np.argmin(np.abs(v_all[upper_chain, 0] - centre[0]))])
    cl_ = int(lower_chain[np.argmin(np.abs(v_all[lower_chain, 0] - centre[0]))])
    lm["upper_lip_center"], lm["lower_lip_center"] = cu, cl_
    del mid_k
    lm["mouth_corner_right"], lm["mouth_corner_left"] = int(upper_chain[0]), int(upper_chain[-1])
    lm["lower_corner_right"], lm["lower_corner_left"] = int(lower_chain[0]), int(lower_chain[-1])
    for k, i in enumerate(np.linspace(1, len(pairs) - 2, 9).round().astype(int)):
        lm[f"lip_line_upper_{k}"], lm[f"lip_line_lower_{k}"] = int(pairs[i, 0]), int(pairs[i, 1])
    for nm in ("chin", "nose_tip"):
        lm[nm] = snap(v_all, P[nm], face_ids)
    ut_ids, pal_ids = model.block("upper_teeth"), model.block("palate")
    vt = v_all[ut_ids]
    lm["upper_incisor_edge"] = int(ut_ids[np.argmax(-np.abs(vt[:, 0]) * 3 - vt[:, 1] * 2 + vt[:, 2])])
    vt = v_all[lt_ids]
    lm["lower_incisor_edge"] = int(lt_ids[np.argmax(-np.abs(vt[:, 0]) * 3 + vt[:, 1] * 2 + vt[:, 2])])
    vt = v_all[tg_ids]
    lm["tongue_tip"] = int(tg_ids[np.argmax(vt[:, 2] - np.abs(vt[:, 0]))])
    inc = v_all[lm["upper_incisor_edge"]]
    lm["palate_target"] = snap(v_all, inc + (0, 0.28 * wh, -0.35 * wh), pal_ids)
    for side in ("left", "right"):
        lm[f"brow_{side}"] = snap(v_all, P[f"brow_{side}"], skin_ids)
        if side in eyes:
            grp = np.concatenate([model.block(g) for g in eyes[side]["group"]])
            lm[f"eye_{side}"] = int(grp[np.argmax(v_all[grp, 2])])
        else:
            lm[f"eye_{side}"] = snap(v_all, P[f"eye_{side}"], skin_ids)

    # ---------------------------------------------------------------- stage 6: parameters
    for part in model.parts:
        b.add_part(part.name, part.v, part.f, color=part.color, two_sided=part.two_sided,
                   roughness=part.roughness, vertex_colors=part.vc)
    assert b.n_vertices == n
    for landmark, vertex in lm.items():
        b.landmark(landmark, vertex)

    def D(param, kind, weights, **kw):
        w = np.where(weights < 0.005, 0.0, weights)
        idx = np.flatnonzero(w)
        return b.deformator(param, kind, idx, w[idx], **kw)

    hinge = 0.5 * (P["jaw_hinge_left"] + P["jaw_hinge_right"])
    hinge = (0.0 if abs(hinge[0]) < 1e-9 else float(hinge[0]), float(hinge[1]), float(hinge[2]))
    mouth_pivot = (float(centre[0]), ym, zl)
    corner_l = v_all[lm["mouth_corner_left"]]
    x_rel = (v_all[:, 0] - centre[0]) / wh

    # mouth_width: spread 45 %, thinner 12 %; corners follow the face's curve back
    p = b.parameter("mouth_width", group="speech",
                    description="lip corners spread sideways; 100 % = corners 45 % further "
                                "apart, the lips 12 % thinner")
    D(p, "scaling", shape_w, pivot=mouth_pivot, prototype="mouth_corner_left",
      target=(centre[0] + (corner_l[0] - centre[0]) * 1.45, corner_l[1], corner_l[2]),
      axes=(True, False, False), name="spread")
    back = float(surf_z(np.array([corner_l[0]]), np.array([corner_l[1]]))[0]
                 - surf_z(np.array([centre[0] + 1.45 * (corner_l[0] - centre[0])]),
                          np.array([corner_l[1]]))[0])
    curve_w = np.clip(x_rel ** 2, 0, 1) * shape_w
    if back > 0.05:
        D(p, "translation", curve_w, prototype="mouth_corner_left",
          target=tuple(corner_l - (0.0, 0.0, back)), axis=(0.0, 0.0, 1.0), name="corners back")
    p = b.parameter("lip_rounding", group="speech",
                    description="lips small, round and forward; 100 % = corners at 60 % of the "
                                "rest width, lips 30 % taller, forward by a fifth of the width")
    D(p, "scaling", shape_w, pivot=mouth_pivot, prototype="mouth_corner_left",
      target=(centre[0] + (corner_l[0] - centre[0]) * 0.6, corner_l[1], corner_l[2]),
      axes=(True, False, False), name="narrow")
    D(p, "scaling", shape_w, pivot=mouth_pivot, amount=(1.0, 1.3, 1.0), drive=(0.0, 100.0),
      name="taller")
    D(p, "translation", shape_w, amount=(0.0, 0.0, 0.22 * wh), drive=(0.0, 100.0),
      name="forward")
    ulc = v_all[lm["upper_lip_center"]]

    p = b.parameter("lip_protrusion", group="speech",
                    description="lips pushed forward; 100 % = the lip centre forward by 45 % "
                                "of the mouth's half width")
    D(p, "translation", shape_w, prototype="upper_lip_center",
      target=tuple(ulc + (0, 0, 0.45 * wh)), name="forward")

    p = b.parameter("smile", group="face",
                    description="mouth corners up and out; 100 % = corners out by a fifth and up "
                                "by 30 % of the mouth's half width")
    q = 0.15 + 0.85 * np.clip(np.abs(x_rel), 0, 1) ** 2
    D(p, "scaling", q * falloff(np.where(np.isfinite(d_line), d_line, np.inf), 1.3 * wh),
      pivot=(float(centre[0]), ym - 3.9 * wh, zl), prototype="mouth_corner_left",
      target=tuple(corner_l + (0.22 * wh, 0.3 * wh, 0.0)), axes=(True, True, False),
      name="corners up and out")

    p = b.parameter("jaw_rotation", unit="deg", min=0.0, max=25.0, group="speech",
                    description="opening angle of the jaw about its hinge; 0 = teeth closed")
    D(p, "rotation", w_jaw, pivot=hinge, axis=X_AXIS, amount=1.0, drive=(0.0, 1.0), name="hinge")

    p = b.parameter("tongue_tip_elevation", group="speech",
                    description="tongue tip raised; 100 % = the tip on the hard palate, whatever "
                                "the jaw does")
    wt = np.zeros(n)
    wt[tg_ids] = smoothstep(tg_c[2] - 0.2 * tongue_len, tip_z, v_all[tg_ids, 2]) ** 0.7
    D(p, "translation", wt, prototype="tongue_tip", target="palate_target", name="tip to palate")

    p = b.parameter("bilabial_occlusion", group="speech",
                    description="lips closed (p, b, m); 100 % = the lower lip meets the upper lip, "
                                "whatever the jaw and the lip shapes do")
    # the jaw turned back on the lips and the skin near them (not on the chin, which stays
    # over the lowered teeth), with the jaw's own weights: exact on the lip line
    w_undo = w_jaw.copy()
    dl = np.where(np.isfinite(d_line), d_line, np.inf)
    w_undo[face_ids] *= (1.0 - smoothstep(0.8 * wh, 2.0 * wh, np.minimum(dl, 1e9)))[face_ids]
    w_undo[lt_ids] = 0.0
    w_undo[tg_ids] = 0.0
    # closing the lips closes the teeth too (over a wide-open jaw they would otherwise come out
    # through the skin the lips pull up); the tongue goes with them
    w_close = w_undo.copy()
    w_close[lt_ids] = 1.0
    w_close[tg_ids] = 1.0
    lie = v_all[lm["lower_incisor_edge"]]
    D(p, "rotation", w_close, pivot=hinge, prototype="lower_incisor_edge", target=tuple(lie),
      axis=X_AXIS, name="undo the jaw")
    lower_side = np.zeros(n)
    lower_side[face_ids] = (core * falloff(np.where(np.isfinite(d_low), d_low, np.inf),
                                           0.8 * wh))[face_ids]
    # lips apart at rest: a morph carries the lower lip onto the upper one, each vertex by the
    # rest gap at its place along the mouth (exact on the lip line; the skin below follows);
    # target mode, so it closes only what the jaw's undoing left open
    gvec = v_all[pu] - v_all[pl]
    gap_rest = float(np.max(np.linalg.norm(gvec, axis=1))) if len(gvec) else 0.0
    if gap_rest > 0.05:
        gx = np.stack([np.interp(v_all[:, 0], xs, np.concatenate([[0.0], gvec[order, k], [0.0]]))
                       for k in range(3)], -1)
        dlow = np.where(np.isfinite(d_low), d_low, np.inf)
        w_m = np.zeros(n)
        below = s_side >= 0
        if lip_parts:  # separate lips: the upper lip's part is never the lower side
            below[model.block(lip_parts[0])] = False
        w_m[face_ids] = ((1.0 - smoothstep(0.5 * wh, 1.3 * wh, np.minimum(dlow, 1e9)))
                         * below)[face_ids]
        w_m[pl] = 1.0
        gx[pl] = v_all[pu] - v_all[pl]
        w_m[np.linalg.norm(gx, axis=1) < 1e-6] = 0.0
        keep = np.flatnonzero(w_m >= 0.005)
        D_off = gx[keep]
        b.deformator(p, "morph", keep, w_m[keep], offsets=D_off, prototype="lower_lip_center",
                     target="upper_lip_center", name="close the rest gap")

    p = b.parameter("labiodental_occlusion", group="speech",
                    description="lower lip against the upper incisors (f, v); 100 % = the lower "
                                "lip on the upper incisor edge, whatever the jaw does")
    upper_side = np.zeros(n)
    upper_side[face_ids] = ((1 - core) * falloff(np.where(np.isfinite(d_up), d_up, np.inf),
                                                 0.6 * wh))[face_ids]
    D(p, "translation", gap_profile(v_all[:, 0]) * upper_side, prototype="upper_lip_center",
      target=tuple(ulc + (0, 0.15 * wh, 0.04 * wh)), name="upper lip up")
    D(p, "rotation", w_undo, pivot=hinge, prototype="lower_lip_center",
      target="upper_incisor_edge", axis=X_AXIS, name="turn the lower lip up")
    w_ld = gap_profile(v_all[:, 0]) * lower_side
    w_ld[lm["lower_lip_center"]] = 1.0
    D(p, "translation", w_ld, prototype="lower_lip_center", target="upper_incisor_edge",
      name="lower lip to incisors")

    # ---------------------------------------------------------------- eyelids, brows, gaze
    if eyes:
        def lid_rig(param, side):
            e = eyes[side]
            c = e["center"]
            ids = model.block(e["lid"])
            lv = v_all[ids]
            rl = float(np.median(np.linalg.norm(lv - c, axis=1)))
            front = int(ids[np.argmax(lv[:, 2] - 2.0 * np.maximum(lv[:, 1] - c[1], 0)
                                      - 3.0 * np.abs(lv[:, 0] - c[0]))])
            target = c + rl * np.array([0, -np.sin(np.radians(60)), np.cos(np.radians(60))])
            D(param, "rotation", np.isin(np.arange(n), ids).astype(float), pivot=tuple(c),
              prototype=front, target=tuple(target), axis=X_AXIS, name=f"{side} lid down")
            return front

        p = b.parameter("eyelid_closure", group="face",
                        description="both upper eyelids closed (a blink)")
        fronts = {side: lid_rig(p, side) for side in eyes}
        for side in eyes:
            b.landmark(f"eyelid_{side}", fronts[side])
            p = b.parameter(f"eyelid_closure_{side}", group="face",
                            description=f"{side} upper eyelid closed (after eyelid_closure: it "
                                        "closes what is still open)")
            lid_rig(p, side)
        for nm, axis, lo, hi, what in (
                ("gaze_yaw", (0.0, 1.0, 0.0), -35.0, 35.0, "positive = to the character's left"),
                ("gaze_pitch", (-1.0, 0.0, 0.0), -30.0, 30.0, "positive = up")):
            p = b.parameter(nm, unit="deg", min=lo, max=hi, group="face",
                            description=f"eyes turned; {what}")
            for side, e in eyes.items():
                grp = np.concatenate([model.block(g) for g in e["group"]])
                D(p, "rotation", np.isin(np.arange(n), grp).astype(float),
                  pivot=tuple(e["center"]), axis=axis, amount=1.0, drive=(0.0, 1.0),
                  name=f"{side} eye")
    # brows: the skin around each brow point (geodesic), the inner ends more for the shape
    skin_graph = SurfaceGraph(v_all, np.concatenate([p.f + off[p.name] for p in model.parts
                                                     if p.role == "skin"]), allowed=skin_ids)
    rb = 0.16 * head_w
    brow_w = {}
    for side in ("left", "right"):
        d = skin_graph.distance([lm[f"brow_{side}"]], limit=rb * 1.01)
        w = falloff(d, rb)
        w[v_all[:, 1] < (P["eye_left"][1] + P[f"brow_{side}"][1]) / 2 - 0.02 * head_w] *= 0.0
        brow_w[side] = w
    raise_mm = 0.07 * head_w
    p = b.parameter("eyebrow_raise", min=-50.0, max=100.0, group="face",
                    description=f"both brows up; 100 % = {raise_mm:.0f} mm up, -50 % = half of "
                                "it down")
    for side in ("left", "right"):
        c = v_all[lm[f"brow_{side}"]]
        D(p, "translation", brow_w[side], prototype=f"brow_{side}",
          target=tuple(c + (0, raise_mm, 0.04 * raise_mm)), name=f"{side} brow up")
        D(p, "translation", brow_w[side], prototype=f"brow_{side}",
          target=tuple(c + (0, -0.5 * raise_mm, 0.04 * raise_mm)), drive=(0.0, -50.0),
          name=f"{side} brow down")
    p = b.parameter("eyebrow_shape", min=-100.0, max=100.0, group="face",
                    description="+100 % = inner ends up (worry); -100 % = inner ends down and "
                                "together (frown)")
    for side, sgn in (("left", 1.0), ("right", -1.0)):
        c = v_all[lm[f"brow_{side}"]]
        inner = smoothstep(c[0] + sgn * 0.06 * head_w, c[0] - sgn * 0.06 * head_w, v_all[:, 0])
        w = brow_w[side] * inner
        D(p, "translation", w, prototype=f"brow_{side}",
          target=tuple(c + (0, 0.6 * raise_mm, 0)), name=f"{side} inner end up")
        D(p, "translation", w, prototype=f"brow_{side}",
          target=tuple(c + (-sgn * 0.35 * raise_mm, -0.5 * raise_mm, 0)), drive=(0.0, -100.0),
          name=f"{side} inner end down and in")

    # ---------------------------------------------------------------- neck
    eye_y = 0.5 * (P["eye_left"][1] + P["eye_right"][1])
    chin_y = float(P["chin"][1])
    face_h = eye_y - chin_y
    low = float(skin.v[:, 1].min())
    if low < chin_y - 0.45 * face_h:
        py = chin_y - 0.3 * face_h
        band = np.abs(skin.v[:, 1] - py) < 0.1 * face_h
        pzc = float(np.mean(skin.v[band, 2])) if band.any() else float(np.mean(skin.v[:, 2]))
        pivot = (float(centre[0]), py, pzc)
        b.joint("neck", pivot)
        wn = smoothstep(py - 0.25 * face_h, py + 0.25 * face_h, v_all[:, 1])
        for nm, axis, lo, hi, what in (
                ("neck_roll", (0.0, 0.0, -1.0), -30.0, 30.0, "towards the left shoulder"),
                ("neck_pitch", (-1.0, 0.0, 0.0), -35.0, 35.0, "chin up"),
                ("neck_yaw", (0.0, 1.0, 0.0), -70.0, 70.0, "towards the character's left")):
            p = b.parameter(nm, unit="deg", min=lo, max=hi, group="body", joint="neck",
                            description=f"head turned; positive = {what}")
            D(p, "rotation", wn, pivot=pivot, axis=axis, amount=1.0, drive=(0.0, 1.0),
              name="head")
    else:
        report.notes.append("no neck below the chin: no neck parameters")

    out = b.build()
    out.metadata["rig"]["pairs"] = pairs.tolist()
    out.metadata["rig"]["regions"] = _regions(model, v_all, P, eyes, head_w)
    report.seconds = time.perf_counter() - t0
    del mouth_names, skin_like
    return out, report



def _regions(model, v, P, eyes, head_w) -> dict:
    """The region each group of parameters may move, as lists of part names and a height limit:
    what ``olga check --rig`` holds the parameters to (independent of the weights)."""
    mouth_parts = [p.name for p in model.parts if p.role in ("skin", "lip", "mouth")]
    eye_y = 0.5 * (P["eye_left"][1] + P["eye_right"][1])
    nose_y = float(P["nose_tip"][1])
    return {
        "mouth": {"parts": mouth_parts, "below_y": float(nose_y + 0.25 * (eye_y - nose_y))},
        "tongue": {"parts": ["tongue"]},
        "brows": {"parts": [p.name for p in model.parts if p.role == "skin"],
                  "above_y": float(nose_y + 0.3 * (eye_y - nose_y))},
        "eyelid_left": {"parts": [eyes["left"]["lid"]] if "left" in eyes else []},
        "eyelid_right": {"parts": [eyes["right"]["lid"]] if "right" in eyes else []},
        "gaze": {"parts": [g for e in eyes.values() for g in e["group"]]},
    }

