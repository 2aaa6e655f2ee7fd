"""Contact sheets of a character's parameters, rendered with the offscreen renderer.

One row per parameter: neutral, half and full (and, for a parameter that also goes below its
neutral value, its minimum), each from a camera that frames the parameter's region: the face
for speech and face parameters (the mouth close up for the articulation), the arm or hand for
body joints, the whole character for the neck.  Also the front and three-quarter views.

    python characters/contact_sheet.py characters/olga.glb docs/images/olga-parameters.png
    python characters/contact_sheet.py characters/olga.glb --views docs/images/olga
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from olga import charfile
from olga.render import sheet
from olga.render.camera import Camera
from olga.render.offscreen import OffscreenView
from olga.render.renderer import Renderer

TILE = 220

#: other parameters set while a parameter is shown, so that its effect can be seen (the tongue
#: and the occlusions act inside an open mouth)
BASE = {
    "tongue_tip_elevation": {"jaw_rotation": 14.0},
    "bilabial_occlusion": {"jaw_rotation": 14.0},
    "labiodental_occlusion": {"jaw_rotation": 6.0},
    "shoulder_left_yaw": {"elbow_left": 90.0},
    "shoulder_right_yaw": {"elbow_right": 90.0},
}
LABEL = 190


def columns(p) -> list[tuple[str, float]]:
    """(caption, value) for the tiles of parameter ``p``."""
    hi = p.max if p.max > p.neutral else p.min
    cols = [("neutral", p.neutral), ("half", p.neutral + 0.5 * (hi - p.neutral)), ("full", hi)]
    if p.min < p.neutral and p.max > p.neutral:
        cols.append(("min", p.min))
    return cols


def camera_for(character, p, aspect=1.0) -> Camera:
    """A camera framing the region that ``p`` moves."""
    v = character.rest_vertices.astype(np.float64)
    lm = character.landmarks
    face = Camera.preset("face", character, aspect=aspect)
    if p.group in ("speech",) or p.name in ("smile",):
        cam = face.copy()
        mouth = (v[lm["mouth_corner_left"]] + v[lm["mouth_corner_right"]]) / 2
        cam.target = mouth + (0, -4.0, 0)
        cam.distance = face.distance * 0.42
        cam.yaw = {"lip_protrusion": 70.0, "tongue_tip_elevation": 30.0,
                   "labiodental_occlusion": 30.0}.get(p.name, 0.0)
        cam.pitch = 4.0
        return cam
    if p.group == "face" or not p.name.startswith(("shoulder", "elbow", "wrist", "thumb",
                                                    "index", "fingers")):
        if p.name.startswith("neck"):
            cam = face.copy()
            cam.distance *= 1.6
            cam.target = cam.target + (0, -40.0, 0)
            cam.yaw = 20.0
            return cam
        cam = face.copy()
        if p.name.startswith(("eyelid", "eyebrow", "gaze")):
            eyes = (v[lm["eye_left"]] + v[lm["eye_right"]]) / 2
            cam.target = eyes + (0, 12.0 if p.name.startswith("eyebrow") else 2.0, 0)
            cam.distance *= 0.5
        return cam
    side = "left" if "_left" in p.name else "right"
    body = Camera.preset("body", character, aspect=aspect)
    sx = 1.0 if side == "left" else -1.0
    if p.name.startswith(("thumb", "index", "fingers", "wrist")):
        tip = v[lm[f"hand_tip_{side}"]]
        wrist = v[lm[f"wrist_{side}"]]
        cam = body.copy()
        cam.target = (tip + wrist) / 2 + (0, 5.0, 10.0)
        cam.distance = body.distance * 0.17
        cam.yaw = sx * 25.0
        cam.pitch = 8.0
        return cam
    cam = body.copy()
    cam.yaw = sx * 35.0
    return cam


def contact_sheet(character, path, names=None) -> None:
    from PIL import Image

    params = [p for p in character.parameters if names is None or p.name in names]
    rows = []
    with OffscreenView(TILE * 2, TILE * 2) as view:
        renderer = Renderer(character)
        for p in params:
            cam = camera_for(character, p)
            base = {k: x for k, x in BASE.get(p.name, {}).items() if character.has_param(k)}
            cells = []
            for caption, value in columns(p):
                verts = character.evaluate({**base, p.name: value})
                renderer.update(verts, character.normals(verts))
                img = Image.fromarray(view.render(renderer, cam)).resize((TILE, TILE),
                                                                        Image.LANCZOS)
                cells.append((img, f"{caption} {value:g}"))
            rows.append(([p.name, f"{p.group}, {p.unit}", f"range {p.min:g} .. {p.max:g}"],
                         cells))
        renderer.release()
    title = f"{character.name}: parameters at neutral, half and full (and minimum)"
    sheet.table(rows, header_width=LABEL, title=title).save(str(path))


#: a friendly, relaxed pose for the overall views (only the parameters the character has)
POSE = {"smile": 35.0, "eyebrow_raise": 10.0, "elbow_left": 18.0, "elbow_right": 18.0,
        "fingers_left_curl": 25.0, "fingers_right_curl": 25.0, "index_left_curl": 15.0,
        "index_right_curl": 15.0, "thumb_left_curl": 20.0, "thumb_right_curl": 20.0,
        "shoulder_left_roll": 6.0, "shoulder_right_roll": 6.0, "neck_roll": 4.0}


def views(character, stem, size=(900, 1000)) -> None:
    """``<stem>-front.png`` and ``<stem>-three-quarter.png``: the whole character in a relaxed
    pose (:data:`POSE`)."""
    from PIL import Image

    with OffscreenView(size[0] * 2, size[1] * 2) as view:
        renderer = Renderer(character)
        pose = {k: v for k, v in POSE.items() if character.has_param(k)}
        verts = character.evaluate(pose)
        renderer.update(verts, character.normals(verts))
        for name, yaw in (("front", 0.0), ("three-quarter", 35.0)):
            cam = Camera.preset("body", character, aspect=size[0] / size[1])
            cam.yaw = yaw
            cam.distance *= 0.92
            img = Image.fromarray(view.render(renderer, cam)).resize(size, Image.LANCZOS)
            img.save(f"{stem}-{name}.png")
        renderer.release()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("character")
    parser.add_argument("output", nargs="?", help="contact sheet PNG")
    parser.add_argument("--views", help="also write <VIEWS>-front.png, <VIEWS>-three-quarter.png")
    parser.add_argument("--only", nargs="*", help="only these parameters")
    args = parser.parse_args(argv)
    c = charfile.load(args.character)
    if args.output:
        contact_sheet(c, Path(args.output), args.only)
        print(f"wrote {args.output}")
    if args.views:
        views(c, args.views)
        print(f"wrote {args.views}-front.png, {args.views}-three-quarter.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
