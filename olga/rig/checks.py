"""Checks of a rigged face: the closure guarantees proved by measurement, not by eye.

Printed by ``olga rig`` after rigging and by ``olga check --rig FILE``:

- **lip-centre gap** with ``bilabial_occlusion`` 100 % at jaw 0, 1/4, 1/2 and its maximum
  (limit 0.5 mm);
- **interpenetration** of the lips all along the lip line (how far a lower-lip point comes
  above its upper partner) over the jaw values, with and without closure, with random lip
  shapes (limit 0.5 mm); and the **closure** all along it: the largest height still open
  between paired lip points at ``bilabial_occlusion`` 100 % (limit 1.5 mm, :data:`CLOSED`);
- **labiodental** (lower lip centre to the upper incisor edge) and **tongue** (tip to palate)
  at 100 % for every jaw value (0.5 mm);
- **mouth inside behind the skin**: at rest and with the lips closed at every jaw value, no
  vertex of the cavity, teeth, tongue or palate in front of the skin that covers it;
- **regions**: each parameter, at its extremes, moves something (> 0.5 mm) and nothing outside
  its region (parts and heights recorded by the rigger in ``metadata.rig.regions``);
- a **contact sheet** PNG of every parameter at its extremes (:func:`contact_sheet`).

Millimetres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TOL = 0.5  # mm
#: the lips count as closed all along their line within this height (mm): the centre is held to
#: TOL; the corners of lips apart at rest, under full rounding, stay up to about 1.4 mm open
CLOSED = 1.5
SHAPES = ("mouth_width", "lip_rounding", "lip_protrusion", "smile")
MOUTH_PARTS = ("mouth", "upper_teeth", "lower_teeth", "tongue", "palate")
MOUTH_PARAMS = ("jaw_rotation", "mouth_width", "lip_rounding", "lip_protrusion", "smile",
                "bilabial_occlusion", "labiodental_occlusion")


@dataclass
class Check:
    name: str
    value: float
    limit: float
    ok: bool
    detail: str = ""

    def line(self) -> str:
        mark = "ok  " if self.ok else "FAIL"
        return f"  {mark} {self.name:<44} {self.value:8.3f} (limit {self.limit:g}) {self.detail}"


def _pt(c, v, name):
    return v[c.landmarks[name]].astype(np.float64)


def _pairs(c) -> np.ndarray:
    rig = c.metadata.get("rig", {})
    if "pairs" in rig:
        return np.asarray(rig["pairs"], np.int64).reshape(-1, 2)
    k = [(c.landmarks[f"lip_line_upper_{i}"], c.landmarks[f"lip_line_lower_{i}"])
         for i in range(9) if f"lip_line_upper_{i}" in c.landmarks]
    return np.asarray(k, np.int64).reshape(-1, 2)


def jaw_values(c) -> list[float]:
    p = c.param("jaw_rotation")
    hi = p.max
    return [0.0, 0.25 * hi, 0.5 * hi, hi]


def run(c, seed: int = 0, shapes: int = 4) -> list[Check]:
    """Every check on character ``c`` (it needs the speech parameters and the lip landmarks)."""
    out: list[Check] = []
    need = ("jaw_rotation", "bilabial_occlusion")
    if not all(c.has_param(n) for n in need) or "upper_lip_center" not in c.landmarks:
        return [Check("speech parameters and lip landmarks present", 0, 0, False,
                      "missing jaw_rotation, bilabial_occlusion or upper_lip_center")]
    rng = np.random.default_rng(seed)
    have = [n for n in SHAPES if c.has_param(n)]
    shape_sets: list[dict[str, float]] = [{}] + [{n: float(rng.uniform(c.param(n).min, c.param(n).max)) for n in have}
                         for _ in range(shapes)]
    pairs = _pairs(c)
    jaws = jaw_values(c)
    gaps = []
    for jaw in jaws:
        v = c.evaluate({"jaw_rotation": jaw, "bilabial_occlusion": 100.0})
        gaps.append(float(np.linalg.norm(_pt(c, v, "upper_lip_center")
                                         - _pt(c, v, "lower_lip_center"))))
    for jaw, g in zip(jaws, gaps, strict=True):
        out.append(Check(f"lip-centre gap, bilabial 100 %, jaw {jaw:g}", g, TOL, g <= TOL))
    worst, where = -np.inf, ""
    worst_close = 0.0
    for jaw in jaws:
        for shape in shape_sets:
            for bil in (0.0, 50.0, 100.0):
                v = c.evaluate({"jaw_rotation": jaw, "bilabial_occlusion": bil, **shape})
                over = v[pairs[:, 1], 1].astype(np.float64) - v[pairs[:, 0], 1]
                k = int(np.argmax(over))
                if over[k] > worst:
                    worst, where = float(over[k]), f"(jaw {jaw:g}, bilabial {bil:g}, pair {k})"
                if bil == 100.0:
                    worst_close = max(worst_close, float(np.max(-over)))
    out.append(Check(f"lip interpenetration along the lip line ({len(pairs)} pairs)",
                     max(worst, 0.0), TOL, worst <= TOL, where))
    out.append(Check("largest opening along the lip line at bilabial 100 %", worst_close,
                     CLOSED, worst_close <= CLOSED, "(height between paired lip points)"))
    for param, a, b in (("labiodental_occlusion", "lower_lip_center", "upper_incisor_edge"),
                        ("tongue_tip_elevation", "tongue_tip", "palate_target")):
        if not c.has_param(param) or a not in c.landmarks or b not in c.landmarks:
            continue
        d = 0.0
        for jaw in jaws:
            for shape in shape_sets[:2]:
                v = c.evaluate({"jaw_rotation": jaw, param: 100.0, **shape})
                d = max(d, float(np.linalg.norm(_pt(c, v, a) - _pt(c, v, b))))
        out.append(Check(f"{param} 100 %: {a} to {b}, every jaw", d, TOL, d <= TOL))
    out.append(_inside_behind_skin(c))
    out += regions(c)
    return out


def _inside_behind_skin(c) -> Check:
    from olga.rig.surface import height_field

    names = [p.name for p in c.parts]
    skin = [p for p in c.parts if p.name not in MOUTH_PARTS and not p.name.startswith(
        ("eye", "iris", "pupil", "eyelid", "upper_teeth", "lower_teeth"))]
    if not all(n in names for n in MOUTH_PARTS):
        return Check("mouth inside behind the skin", 0.0, 0.0, True, "(no mouth parts)")
    sf = np.concatenate([c.triangles[p.first:p.first + p.count] for p in skin]).astype(np.int64)
    worst, where = -np.inf, ""
    poses: list[dict[str, float]] = [{}] + [{"jaw_rotation": j, "bilabial_occlusion": 100.0} for j in jaw_values(c)[1:]]
    for pose in poses:
        v = c.evaluate(pose).astype(np.float64)
        for p in c.parts:
            if p.name not in MOUTH_PARTS:
                continue
            ids = c.part_vertices(p.name)
            z, _ = height_field(v, sf, v[ids, :2], front_only=True)
            d = v[ids, 2] - z
            d = d[np.isfinite(d)]
            if d.size and d.max() > worst:
                worst, where = float(d.max()), f"({p.name}, jaw {pose.get('jaw_rotation', 0):g})"
    return Check("mouth inside behind the skin, lips closed at any jaw (mm in front)",
                 max(worst, 0.0), 0.0, worst <= 1e-3, where)


def _region_of(name: str) -> str | None:
    if name in MOUTH_PARAMS:
        return "mouth"
    if name == "tongue_tip_elevation":
        return "tongue"
    if name.startswith("eyebrow"):
        return "brows"
    if name in ("eyelid_closure_left", "eyelid_closure_right"):
        return name.replace("_closure", "")
    if name == "eyelid_closure":
        return "eyelids"
    if name.startswith("gaze"):
        return "gaze"
    return None


def allowed_mask(c, region: str) -> np.ndarray | None:
    """``(n,) bool``: the vertices a parameter of ``region`` may move (None: anything)."""
    regs = dict(c.metadata.get("rig", {}).get("regions", {}))
    if region == "eyelids":
        parts = regs.get("eyelid_left", {}).get("parts", []) + regs.get(
            "eyelid_right", {}).get("parts", [])
        regs["eyelids"] = {"parts": parts}
    if region not in regs:
        return None
    r = regs[region]
    mask = np.zeros(c.n_vertices, bool)
    for nm in r.get("parts", []):
        if nm in {p.name for p in c.parts}:
            mask[c.part_vertices(nm)] = True
    y = c.rest_vertices[:, 1]
    if "below_y" in r:
        mask &= y <= r["below_y"]
    if "above_y" in r:
        mask &= y >= r["above_y"]
    return mask


def regions(c) -> list[Check]:
    out = []
    bad = []
    dull = []
    for p in c.parameters:
        region = _region_of(p.name)
        if region is None:
            continue
        mask = allowed_mask(c, region)
        if mask is None:
            continue
        base = {"jaw_rotation": 0.5 * c.param("jaw_rotation").max} if p.name in (
            "bilabial_occlusion", "labiodental_occlusion", "tongue_tip_elevation") else {}
        rest = c.evaluate(base)
        for value in {p.min, p.max} - {p.neutral}:
            d = np.linalg.norm(c.evaluate({**base, p.name: value}) - rest, axis=1)
            if d.max() <= 0.5:
                dull.append(f"{p.name}={value:g}")
            outside = d[~mask]
            if outside.size and outside.max() > 1e-3:
                bad.append(f"{p.name}={value:g} moves {int((outside > 1e-3).sum())} vertices "
                           f"outside '{region}' (up to {outside.max():.2f} mm)")
    out.append(Check("parameters moving outside their region", float(len(bad)), 0, not bad,
                     "; ".join(bad[:3])))
    out.append(Check("parameters moving nothing visible (< 0.5 mm)", float(len(dull)), 0,
                     not dull, ", ".join(dull[:5])))
    return out


def report(checks: list[Check]) -> str:
    ok = all(ch.ok for ch in checks)
    head = f"rig checks: {'all passed' if ok else 'FAILED'} ({sum(ch.ok for ch in checks)}/{len(checks)})"
    return "\n".join([head, *(ch.line() for ch in checks)])


def check_and_print(c, sheet=None) -> int:
    """Run the checks on character ``c`` and print :func:`report`; with ``sheet``, also write
    the :func:`contact_sheet` there.  Returns the exit status of ``olga rig`` and ``olga check
    --rig``: 0 when every check passed, else 1."""
    result = run(c)
    print(report(result))
    if sheet:
        contact_sheet(c, sheet)
        print(f"wrote {sheet}")
    return 0 if all(ch.ok for ch in result) else 1


# --------------------------------------------------------------------------- contact sheet


def contact_sheet(c, path, tile: int = 200) -> None:
    """A PNG with one row per parameter: its minimum (if below neutral), neutral and maximum,
    framed on its region (the mouth close up for speech; the eyes for lids, brows and gaze)."""
    from PIL import Image

    from olga.render import sheet
    from olga.render.camera import Camera
    from olga.render.offscreen import OffscreenView
    from olga.render.renderer import Renderer

    v = c.rest_vertices.astype(np.float64)
    lm = c.landmarks
    rows = []
    with OffscreenView(tile * 2, tile * 2) as view:
        renderer = Renderer(c)
        face = Camera.preset("face", c, aspect=1.0)
        for p in c.parameters:
            cam = face.copy()
            if p.group == "speech" or p.name == "smile":
                cam.target = (v[lm["mouth_corner_left"]] + v[lm["mouth_corner_right"]]) / 2
                cam.distance = face.distance * 0.45
                cam.yaw = 35.0 if p.name in ("lip_protrusion", "tongue_tip_elevation",
                                             "labiodental_occlusion") else 0.0
            elif p.name.startswith(("eyelid", "gaze", "eyebrow")) and "eye_left" in lm:
                cam.target = (v[lm["eye_left"]] + v[lm["eye_right"]]) / 2 + (0, 8.0, 0)
                cam.distance = face.distance * 0.6
            elif p.name.startswith("neck"):
                cam.distance *= 1.5
                cam.yaw = 25.0
            base = {"jaw_rotation": 0.5 * c.param("jaw_rotation").max} if p.name in (
                "bilabial_occlusion", "tongue_tip_elevation", "labiodental_occlusion") else {}
            cells = []
            values = ([("min", p.min)] if p.min < p.neutral else []) + [
                ("neutral", p.neutral), ("max", p.max)]
            for caption, value in values:
                verts = c.evaluate({**base, p.name: value})
                renderer.update(verts, c.normals(verts))
                img = Image.fromarray(view.render(renderer, cam)).resize((tile, tile),
                                                                        Image.Resampling.LANCZOS)
                cells.append((img, f"{caption} {value:g}"))
            rows.append(([p.name, f"{p.group}, {p.unit}", f"{p.min:g} .. {p.max:g}"], cells))
        renderer.release()
    sheet.table(rows, header_width=180,
                title=f"{c.name}: every parameter at its extremes").save(str(path))
