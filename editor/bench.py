"""``python -m editor.bench``: how fast the editor's interactive actions are on Olga.

Prints, side by side, the time of one brush dab (a 15 mm surface brush on the tip of Olga's
nose, 12,867 vertices: the stroke target is under 25 ms) and of one edit of a deformator field
(an undoable step: snapshot, new character, re-evaluation), with the load average, as the
project's other benchmarks do (speed is measured here, not asserted in tests).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np


def olga_editor():
    from editor.model import EditorSession
    from olga import charfile

    path = Path(__file__).resolve().parents[1] / "characters" / "olga.glb"
    return EditorSession(charfile.load(path), path)


def dab_seconds(repeats: int = 20) -> float:
    """Mean seconds per dab of a stroke on Olga's nose."""
    e = olga_editor()
    v = e.character.rest_vertices
    centre = v[int(np.argmax(v[:, 2]))]  # the tip of the nose: a dense region
    e.create_parameter("paint")
    e.select_all()
    e.add_deformator("translation")
    e.configure_brush(radius=15, strength=0.2)
    e.begin_stroke()
    e.dab(centre)
    t0 = time.perf_counter()
    for _ in range(repeats):
        e.dab(centre)
    per = (time.perf_counter() - t0) / repeats
    e.end_stroke()
    return per


def edit_seconds(repeats: int = 20) -> float:
    """Mean seconds per undoable edit (a deformator's drive) on Olga."""
    e = olga_editor()
    e.set_current(e.character.parameters[0].name)
    t0 = time.perf_counter()
    for i in range(repeats):
        e.set_drive(0.0, 50.0 + i)
        e.vertices()
    return (time.perf_counter() - t0) / repeats


def main() -> int:
    load = os.getloadavg()[0]
    dab, edit = dab_seconds(), edit_seconds()
    print(f"editor on olga.glb (load {load:.2f})")
    print(f"  brush dab      {dab * 1000:7.1f} ms   target 25 ms   ratio {dab / 0.025:5.2f}")
    print(f"  edit + redraw  {edit * 1000:7.1f} ms")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
