"""Contact sheet of the gesture and expression templates, rendered offscreen.

Each tile runs one template (the Tcl procedure, exactly as a script would) on a fresh session
with a manual clock, stops the clock at the moment the gesture is fully shown, and renders it
with the offscreen renderer: gestures with the upper body in view, expressions close up.

    .venv/bin/python tcl/examples/gesture_sheet.py [characters/olga.glb] [-o docs/images/gestures.png]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent

TILE = (300, 300)
#: (label, script, seconds after the start to show, camera: body or face)
TILES = [
    ("point right", "point right -hold 2", 1.0, "body"),
    ("point {25 35} (az el)", "point {25 35} -hold 2", 1.0, "body"),
    ("point oven (a scene point)", "olga::target oven {-300 -380 350}; point oven -hold 2", 1.0,
     "body"),
    ("wave", "wave -times 3", 1.05, "body"),
    ("nod", "nod -times 1 -amplitude 14", 0.2, "body"),
    ("shake", "shake -times 1 -amplitude 20", 0.2, "body"),
    ("shrug", "shrug", 0.6, "body"),
    ("beat -arm both", "beat -arm both -effort 1", 0.12, "body"),
    ("think", "think -duration 3", 1.3, "body"),
    ("listen", "listen -duration 3", 1.2, "body"),
    ("lookat {-40 15}", "lookat {-40 15}", 0.9, "face"),
    ("blink", "blink", 0.09, "face"),
    ("smile", "smile", 0.6, "face"),
    ("surprise", "surprise", 0.6, "face"),
    ("frown", "frown", 0.6, "face"),
    ("sad", "sad", 0.6, "face"),
    ("smile -intensity 0.4", "smile -intensity 0.4", 0.6, "face"),
    ("neutral", "neutral", 0.6, "face"),
]
COLUMNS = 6
FPS = 50


def tile(character, script: str, at: float, camera: str) -> np.ndarray:
    """``(h, w, 3) uint8``: the character ``at`` seconds into ``script``."""
    from olga import toolkit
    from olga.anim.clock import ManualClock
    from olga.session import Session

    session = Session(character, clock=ManualClock(fps=FPS))
    tcl = toolkit.make_interp(session)
    tcl.eval("olga::idle off")
    tcl.eval(f"olga::camera preset {camera}")
    if camera == "body":
        tcl.eval("olga::camera zoom 1.5; olga::camera pan 0 0.16")
    else:
        tcl.eval("olga::camera zoom 1.1")
    tcl.eval(script)
    for k in range(1, int(round(at * FPS)) + 1):
        session.tick(session.clock.frame(k))
    return commands.render_image(session, *TILE)


def sheet(character, tiles=TILES, columns: int = COLUMNS) -> np.ndarray:
    from olga.render import sheet as layout

    images = [tile(character, script, at, camera) for _, script, at, camera in tiles]
    return np.asarray(layout.grid(images, [t[0] for t in tiles], columns))


def main(argv=None) -> int:
    sys.path.insert(0, str(ROOT))
    from olga.render import offscreen

    offscreen.prepare_platform()
    from PIL import Image

    from olga import charfile, paths

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("character", nargs="?", default=str(paths.default_character()))
    parser.add_argument("-o", "--output", default=str(paths.DOCS / "images" / "gestures.png"))
    args = parser.parse_args(argv)
    character = charfile.load(args.character)
    image = sheet(character)
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(args.output, optimize=True)
    print(f"wrote {args.output}: {image.shape[1]}x{image.shape[0]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
