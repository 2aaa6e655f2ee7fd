"""``-o out.wav``: the speech audio, 16-bit mono PCM (``olga.speech.export.write_wav``)."""

from __future__ import annotations

from olga.export.base import Exporter


class WavExporter(Exporter):
    suffix = ".wav"
    description = "the speech audio (16-bit mono PCM)"

    def speech(self, request, path) -> None:
        from olga.speech import export

        export.write_wav(request.utterance, path)


EXPORTER = WavExporter()
