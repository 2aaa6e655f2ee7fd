"""``-o out.arkit.glb``: the character as an ARKit blendshape avatar (its deformation baked into
the 52 targets, :mod:`olga.avatar`) with the take as an animation of the 52 weights, + out.wav.

Instead of one morph target per frame (``.glb``: exact, about 1.7 MB per second of speech on
Olga), the file holds the 52 targets once and 52 floats per keyframe; between and at the
keyframes a viewer blends the targets linearly, so the poses are the linear basis's, not Olga's
own (docs/avatars.md reports the difference).
"""

from __future__ import annotations

import numpy as np

from olga.errors import OlgaError
from olga.export.glb import AnimationGlbExporter


def animation_gltf(take, audio_uri=None):
    """``(doc, blob, figures)`` of the take as an ARKit avatar with a weights animation."""
    from olga import avatar
    from olga.export import arkit

    if take.frames < 1:
        raise OlgaError("nothing to export: the take has no frames")
    names = arkit.table()["names"]
    T, figures = avatar.bake_arkit(take.character)
    doc, b = avatar.avatar_document(take.character, T, names)
    w = arkit.weights(take.column, take.frames).astype(np.float32)
    times = b.add(take.times.astype(np.float32), "SCALAR", minmax=True)
    values = b.add(w.reshape(-1), "SCALAR")
    doc["animations"] = [{"name": "speech",
                          "samplers": [{"input": times, "output": values,
                                        "interpolation": "LINEAR"}],
                          "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}]
    olga = {"format": "olga-animation", "version": 1, "blendshapes": "arkit",
            "character": take.character.name, "fps": float(take.fps), "frames": int(take.frames),
            "duration": float(take.duration), "unit": "mm"}
    if audio_uri is not None:
        olga["audio"] = {"uri": audio_uri, "mimeType": "audio/wav", "start": 0.0}
    doc["extras"]["olga"] = olga
    doc, blob = avatar.finish(doc, b)
    return doc, blob, figures


class ArkitGlbExporter(AnimationGlbExporter):
    suffix = ".arkit.glb"
    description = ("glTF 2.0 binary: the character as an ARKit avatar (52 blendshapes), the take "
                   "as a weights animation")

    def build(self, take, audio_uri: str | None) -> tuple[dict, bytes, dict]:
        return animation_gltf(take, audio_uri)

    def describe(self, take, figures: dict, size: int) -> str:
        err = figures["viseme_error_outside_mm"]
        return (f"52 ARKit targets + {take.frames} x 52 weights; {size / 1024:.0f} KiB "
                f"({size / take.duration / 1024:.0f} KiB/s, of which the weights "
                f"{take.frames * 52 * 4 / take.duration / 1024:.1f} KiB/s); basis error on the "
                f"viseme poses up to {max(err.values()):.1f} mm outside the mouth")


EXPORTER = ArkitGlbExporter()
