"""``-o out.mp4``: offscreen video with the speech audio (``olga.video``).

``olga say``: :func:`olga.video.export_mp4` (30 fps unless ``--fps``); ``olga render``:
:func:`olga.video.render_script` (60 fps unless ``--fps``: the script's clock rate).
"""

from __future__ import annotations

import importlib
import importlib.util

from olga.errors import OlgaError
from olga.export.base import Exporter

SCRIPT_FPS = 60.0


def _video():
    if importlib.util.find_spec("olga.video") is None:
        raise OlgaError("mp4 export needs olga.video")
    return importlib.import_module("olga.video")


class Mp4Exporter(Exporter):
    suffix = ".mp4"
    description = "H.264 + AAC video, rendered offscreen"
    default_fps = 30.0

    def speech(self, request, path) -> None:
        _video().export_mp4(text=request.text, path=path, utterance=request.utterance,
                            tracks=request.tracks, fps=self.fps(request.fps),
                            width=request.width, height=request.height,
                            character=request.character, voice=request.voice,
                            rate=request.rate, pitch=request.pitch, model=request.model,
                            ssml=request.ssml)

    def stream(self, request, path):
        from olga.video.streamed import Mp4Stream

        return Mp4Stream(path, fps=self.fps(request.fps), width=request.width,
                         height=request.height, character=request.character)

    def script(self, request, path) -> str | int:
        fps = SCRIPT_FPS if request.fps is None else request.fps
        result = _video().render_script(request.path, path, character=request.character,
                                        fps=fps, width=request.width, height=request.height,
                                        duration=request.duration, argv=request.argv)
        return result if isinstance(result, int) else result.summary()


EXPORTER = Mp4Exporter()
