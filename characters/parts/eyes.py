"""The eyes of a built face: eyeballs with iris, pupil and highlight, upper lids with a liner
and lashes, lower lids, brows; and their parameters (eyelid closure, brows, gaze).

:func:`eye_parts` adds the parts (both eyes, then both upper lids, then both lower lids, then
both brows: one rotation closes both upper lids, one block per brow pair) and returns what
:func:`eye_parameters` and the landmarks need.  Millimetres, degrees; +Y up, the face looks
towards +Z, +X is its left.
"""

from __future__ import annotations

import numpy as np

from olga.build import CharacterBuilder
from olga.maths import smoothstep

from .face import Face, FaceSpec
from .geometry import ellipsoid, merge, rot, sphere_cap, tube
from .mouth_rig import deformator_of


def eye_parts(b: CharacterBuilder, face: Face, col: dict) -> tuple[dict, dict]:
    """Add the eyes, lids and brows to ``b``; returns ``(eyes, brows)`` by side: centres,
    radii, vertex ranges and the vertices the landmarks name."""
    sp = face.s
    eyes = {}
    for side, sx in (("left", 1.0), ("right", -1.0)):
        ex = sx * sp.eye_x
        surf = face.front_point(ex, sp.eye_y)[0]
        ec = np.array([ex, sp.eye_y, surf[2] - sp.eye_depth])
        r = sp.eye_radius
        ev, ef = ellipsoid((r, r, r), ec, rows=12, cols=24)
        eb = b.add_part(f"eye_{side}", ev, ef, color=col["eye"], roughness=0.25)
        iv, if_ = sphere_cap(r + 0.12, ec, (0, 0, 1), sp.iris_deg, rows=3, cols=28,
                             inner=sp.pupil_deg - 2)
        b.add_part(f"iris_{side}", iv, if_, color=sp.iris_color, roughness=0.3)
        pv_, pf_ = sphere_cap(r + 0.2, ec, (0, 0, 1), sp.pupil_deg, rows=3, cols=20)
        pupil = b.add_part(f"pupil_{side}", pv_, pf_, color=col["pupil"], roughness=0.2)
        hl_axis = rot((1, 0, 0), -13) @ rot((0, 1, 0), 11 * sx * 0 - 11) @ np.array([0, 0, 1.0])
        hv, hf = sphere_cap(r + 0.3, ec, hl_axis, 7.0, rows=2, cols=14)
        hl = b.add_part(f"highlight_{side}", hv, hf, color=col["highlight"], roughness=0.1)
        eyes[side] = dict(center=ec, radius=r, start=eb.start, stop=hl.stop,
                          pupil=pupil.stop - 1)
    # lids: the upper lid is a shell around an axis tilted back, its front edge at
    # ``lid_open_deg``; a dark liner along its edge and lashes at the outer corner
    for side, sx in (("left", 1.0), ("right", -1.0)):
        e = eyes[side]
        ec, r = e["center"], e["radius"]
        tilt = 25.0
        axis = rot((1, 0, 0), -tilt) @ np.array([0, 1.0, 0])  # tilted back (towards -Z)
        edge_front = np.array([0, np.sin(np.radians(sp.lid_open_deg)),
                               np.cos(np.radians(sp.lid_open_deg))])
        half = np.degrees(np.arccos(np.clip(axis @ edge_front, -1, 1)))
        rl = r + 1.4
        lid_v, lid_f = sphere_cap(rl, ec, axis, half, rows=8, cols=36, up=(0, 0, 1))
        lid = b.add_part(f"eyelid_{side}", lid_v, lid_f, color=col["lid"], two_sided=True,
                         roughness=0.45)
        # the lid edge: points at the cap's rim
        rim = lid_v[(8 - 1) * 36:8 * 36]
        front_half = rim[rim[:, 2] > ec[2] + 0.2 * r]
        order = np.argsort(front_half[:, 0])
        edge = front_half[order]
        edge = (edge - ec) / np.linalg.norm(edge - ec, axis=1, keepdims=True) * (rl + 0.2) + ec
        liner_v, liner_f = tube(edge, np.full(len(edge), 0.9), cols=6)
        parts_ = [(liner_v, liner_f)]
        if sp.lashes:
            outer = edge[-1] if sx > 0 else edge[0]
            for k, ang in enumerate((18.0, 38.0, 58.0)):
                i0 = len(edge) - 1 - 2 * k if sx > 0 else 2 * k
                base = edge[i0]
                out = (base - ec) / np.linalg.norm(base - ec)
                dirv = out * 0.6 + np.array([sx * np.cos(np.radians(ang)),
                                             np.sin(np.radians(ang)), 0.0])
                dirv /= np.linalg.norm(dirv)
                pts = base + np.outer(np.linspace(0, 1, 5), dirv * 7.5)
                pts += np.outer(np.linspace(0, 1, 5) ** 2, np.array([0, 1.5, 0]))
                parts_.append(tube(pts, np.linspace(0.9, 0.25, 5), cols=5))
            del outer
        lash_v, lash_f = merge(*parts_)
        lash = b.add_part(f"lashes_{side}", lash_v, lash_f, color=col["lash"], roughness=0.5)
        e["lid"] = (lid.start, lash.stop)
        e["lid_front"] = b.nearest(ec + rl * edge_front, f"eyelid_{side}")
    # lower lids: static shells around -Y tilted forward (after both upper lids, so that one
    # rotation can close both upper lids: their axes are the same line)
    for side in ("left", "right"):
        e = eyes[side]
        ec, r = e["center"], e["radius"]
        laxis = rot((1, 0, 0), 20.0) @ np.array([0, -1.0, 0])
        lfront = np.array([0, np.sin(np.radians(sp.lower_lid_deg)),
                           np.cos(np.radians(sp.lower_lid_deg))])
        lhalf = np.degrees(np.arccos(np.clip(laxis @ lfront, -1, 1)))
        ll_v, ll_f = sphere_cap(r + 1.0, ec, laxis, lhalf, rows=6, cols=32, up=(0, 0, 1))
        ll = b.add_part(f"lower_lid_{side}", ll_v, ll_f, color=col["lower_lid"], two_sided=True,
                        roughness=0.5)
        e["lower_lid"] = b.nearest(ec + (r + 1.0) * lfront, f"lower_lid_{side}")
        e["lower_lid_block"] = ll
    # brows
    brows = {}
    for side, sx in (("left", 1.0), ("right", -1.0)):
        t = np.linspace(-1, 1, 17)
        bx = sx * (sp.eye_x + t * sp.brow_length / 2)
        by = sp.brow_y + 4.0 * (1 - t ** 2) - 1.0 * t * 0
        pts = face.front_point(bx, by) + face.normal_at(bx, by) * 2.5
        thick = sp.brow_thickness * (0.55 + 0.45 * np.sin((t + 1) / 2 * np.pi) ** 0.7)
        thick = thick * (1.0 - 0.25 * (sx * bx > sx * sp.eye_x))
        bv, bf = tube(pts, thick, cols=10, radii2=thick * 0.6, up=(0, 0, 1))
        blk = b.add_part(f"brow_{side}", bv, bf, color=col["brow"], roughness=0.6)
        inner = pts[0] if sx > 0 else pts[-1]
        outer = pts[-1] if sx > 0 else pts[0]
        brows[side] = dict(block=blk, inner=b.nearest(inner, f"brow_{side}"),
                           outer=outer, centre=b.nearest(pts[8], f"brow_{side}"),
                           normal=face.normal_at(sx * sp.eye_x, sp.brow_y)[0])
    return eyes, brows


def eye_parameters(b: CharacterBuilder, sp: FaceSpec, eyes: dict, brows: dict) -> None:
    """``eyelid_closure`` (both), ``eyelid_closure_left/right``, ``eyebrow_raise``,
    ``eyebrow_shape``, ``gaze_yaw``, ``gaze_pitch``."""
    v = b.vertices()
    P = b.parameter
    D = deformator_of(b)

    # the eyes' centres share y and z, so one rotation about X closes both upper lids
    assert np.allclose(eyes["left"]["center"][1:], eyes["right"]["center"][1:])
    low_dir = np.array([0, np.sin(np.radians(sp.lower_lid_deg + 4.0)),
                        np.cos(np.radians(sp.lower_lid_deg + 4.0))])
    p = P("eyelid_closure", group="face",
          description="both upper eyelids closed (a blink); 100 % = both edges on the lower lids")
    e = eyes["left"]
    D(p, "rotation", np.arange(e["lid"][0], eyes["right"]["lid"][1]), None,
      pivot=tuple(e["center"]), prototype="eyelid_left",
      target=tuple(e["center"] + (e["radius"] + 1.4) * low_dir), axis=(1.0, 0.0, 0.0),
      name="lids down")
    for side in ("left", "right"):
        e = eyes[side]
        ec, r = e["center"], e["radius"]
        p = P(f"eyelid_closure_{side}", group="face",
              description=f"{side} upper eyelid closed; 100 % = its edge on the lower lid "
                          "(evaluated after eyelid_closure: it closes what is still open)")
        D(p, "rotation", np.arange(*e["lid"]), None, pivot=tuple(ec),
          prototype=f"eyelid_{side}", target=tuple(ec + (r + 1.4) * low_dir),
          axis=(1.0, 0.0, 0.0), name=f"{side} lid down")

    p = P("eyebrow_raise", min=-50.0, max=100.0, group="face",
          description="both brows up; 100 % = 11 mm up, -50 % = 5 mm down")
    both = np.arange(brows["left"]["block"].start, brows["right"]["block"].stop)
    c = v[brows["left"]["centre"]]
    D(p, "translation", both, None, prototype="brow_left", target=tuple(c + (0, 11.0, 0.5)),
      name="brows up")
    D(p, "translation", both, None, prototype="brow_left", target=tuple(c + (0, -5.0, 0.5)),
      drive=(0.0, -50.0), name="brows down")
    p = P("eyebrow_shape", min=-100.0, max=100.0, group="face",
          description="brow shape: 100 % = inner ends raised (worry), -100 % = inner ends "
                      "down and together (frown)")
    # both brows in one deformator each way, weighted from the inner end (1) to the outer (0):
    # a translation lifts the inner ends, a scaling about a point above the brows brings them
    # down and together
    both = np.arange(brows["left"]["block"].start, brows["right"]["block"].stop)
    bx = np.abs(v[both, 0])
    inner_w = smoothstep(sp.eye_x + 0.5 * sp.brow_length, sp.eye_x - 0.5 * sp.brow_length, bx)
    inner = v[brows["left"]["inner"]]
    D(p, "translation", both, inner_w, prototype="brow_inner_left",
      target=tuple(inner + (0, 14.0, 0)), name="inner ends up")
    D(p, "scaling", both, inner_w, pivot=(0.0, sp.brow_y + 20.0, inner[2]),
      prototype="brow_inner_left", target=tuple(inner + (-7.0, -10.0, 0.0)),
      axes=(True, True, False), drive=(0.0, -100.0), name="inner ends down and together")

    for name, axis, lo, hi, what in (
        ("gaze_yaw", (0.0, 1.0, 0.0), -35.0, 35.0, "positive = looking to the character's left"),
        ("gaze_pitch", (-1.0, 0.0, 0.0), -30.0, 30.0, "positive = looking up"),
    ):
        p = P(name, unit="deg", min=lo, max=hi, group="face",
              description=f"eyes turned; {what}")
        if name == "gaze_pitch":  # both eyes turn about the same line
            e = eyes["left"]
            D(p, "rotation", np.arange(e["start"], eyes["right"]["stop"]), None,
              pivot=tuple(e["center"]), axis=axis, amount=1.0, drive=(0.0, 1.0), name="eyes")
            continue
        for side in ("left", "right"):
            e = eyes[side]
            D(p, "rotation", np.arange(e["start"], e["stop"]), None, pivot=tuple(e["center"]),
              axis=axis, amount=1.0, drive=(0.0, 1.0), name=f"{side} eye")
