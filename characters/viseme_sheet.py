"""Viseme sheets: a character's face at the target articulation of each phoneme class.

One tile per phoneme class of the rule tables (``olga/speech/tables/targets.tsv``): the mouth
from the front, with a small profile (from the character's left) in the corner, labelled with
the phonemes and the seven articulation values.  The values are the class's targets exactly as
the rules give them (:func:`olga.speech.rules.target_table` of the class that
:func:`olga.speech.phonemes.lookup` finds for the mnemonic); a target the table leaves undefined
("-": in speech it is interpolated from the neighbouring segments) is shown at the parameter's
neutral value and printed as "-".

    python characters/viseme_sheet.py characters/olga.glb docs/images/olga-visemes.png
    python characters/viseme_sheet.py characters/human.glb docs/images/human-visemes.png
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

#: (phonemes shown, eSpeak mnemonic looked up in the phoneme inventory); a pause mnemonic
#: stands for the rest position of a long pause
VISEMES = (
    ("rest (long pause)", "_::"),
    ("p b m", "p"), ("f v", "f"), ("th (T D)", "T"), ("t d n", "t"), ("s z", "s"),
    ("sh (S Z tS dZ)", "S"), ("r", "r"), ("w", "w"), ("l", "l"), ("j (yes)", "j"),
    ("i:", "i:"), ("I", "I"), ("E", "E"), ("a", "a"), ("A:", "A:"), ("O:", "O:"),
    ("U", "U"), ("u:", "u:"), ("@ (schwa)", "@"),
)
#: short names of the seven parameters on the labels
SHORT = {"jaw_rotation": "jaw", "mouth_width": "width", "lip_rounding": "round",
         "lip_protrusion": "protr", "labiodental_occlusion": "labiodent",
         "bilabial_occlusion": "bilab", "tongue_tip_elevation": "tongue"}
FRONT = (250, 200)   # front view, px
PROFILE = (150, 200)  # profile, px
COLUMNS = 4
SCALE = 2             # rendered at SCALE x the tile size, then downsampled
#: the front view's field: this many mouth widths across
FIELD = 2.1


def targets(mnemonic: str) -> tuple[str, dict[str, float]]:
    """The phoneme class of ``mnemonic`` and its targets ``{parameter: value}`` (NaN where the
    table leaves the target undefined).  A long pause gets the ``rest`` targets."""
    from olga.speech.phonemes import lookup
    from olga.speech.rules import PARAMETERS, target_table

    ph = lookup(mnemonic)
    cls = "rest" if ph.kind == "pause" else ph.classes[0]
    row = target_table()[cls]
    return cls, dict(zip(PARAMETERS, (float(x) for x in row), strict=True))


def values_for(character, target: dict[str, float]) -> dict[str, float]:
    """Parameter values for ``character``: the defined targets, neutral elsewhere."""
    return {k: (character.param(k).neutral if math.isnan(x) else x)
            for k, x in target.items() if character.has_param(k)}


def label(name: str, cls: str, target: dict[str, float]) -> list[str]:
    def fmt(k):
        x = target[k]
        return f"{SHORT[k]} {'-' if math.isnan(x) else f'{x:g}'}{'°' if k == 'jaw_rotation' else ''}"

    keys = list(target)
    title = name if cls == "rest" else f"/{name}/  {cls}"
    return [title, "  ".join(fmt(k) for k in keys[:4]),
            "  ".join(fmt(k) for k in keys[4:])]


def cameras(character):
    """The front and profile (from the character's left) cameras on the mouth."""
    from olga.render.camera import Camera

    v = character.rest_vertices.astype(np.float64)
    lm = character.landmarks
    left, right = v[lm["mouth_corner_left"]], v[lm["mouth_corner_right"]]
    mouth = (left + right) / 2
    width = FIELD * float(np.linalg.norm(left - right))      # mm across the front view
    # long lenses (nearly orthographic), so that the profile is the face's true outline
    fov = 12.0
    tan = math.tan(math.radians(fov / 2))
    front = Camera(target=mouth + (0.0, 0.04 * width, 0.0), fov=fov, pitch=4.0)
    front.distance = 0.5 * width * FRONT[1] / FRONT[0] / tan
    side = Camera(target=mouth + (0.0, 0.04 * width, 0.06 * width), fov=fov, yaw=90.0,
                  pitch=2.0)
    side.distance = 0.5 * width * 0.85 / tan
    return front, side


def tiles(character, visemes=VISEMES):
    """``[(image, label lines)]``, one per viseme: the front view and the profile."""
    from PIL import Image

    from olga.render import sheet
    from olga.render.offscreen import OffscreenView
    from olga.render.renderer import Renderer

    front, side = cameras(character)
    out = []
    with OffscreenView(FRONT[0] * SCALE, FRONT[1] * SCALE) as view:
        renderer = Renderer(character)
        for name, mnemonic in visemes:
            cls, target = targets(mnemonic)
            verts = character.evaluate(values_for(character, target))
            renderer.update(verts, character.normals(verts))
            views = []
            for cam, size in ((front, FRONT), (side, PROFILE)):
                view.resize(size[0] * SCALE, size[1] * SCALE)
                views.append(Image.fromarray(view.render(renderer, cam)).resize(size,
                                                                               Image.LANCZOS))
            out.append((sheet.side_by_side(views), label(name, cls, target)))
        renderer.release()
    return out


def viseme_sheet(character, path, visemes=VISEMES, columns: int = COLUMNS) -> None:
    from olga.render import sheet

    made = tiles(character, visemes)
    title = (f"{character.name}: the target articulation of each phoneme class "
             "(rule tables; '-' = undefined, shown at neutral)")
    image = sheet.grid([t for t, _ in made], [lab for _, lab in made], columns, title=title,
                       label_size=15, gap=8)
    image.save(str(path), optimize=True)


def main(argv=None) -> int:
    from olga import charfile

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("character")
    parser.add_argument("output", help="viseme sheet PNG")
    args = parser.parse_args(argv)
    viseme_sheet(charfile.load(args.character), Path(args.output))
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
