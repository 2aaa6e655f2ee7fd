"""``-o out.json``: the timing: sample rate, phonemes, parameter tracks
(``olga.speech.export.write_json``)."""

from __future__ import annotations

from olga.export.base import Exporter


class TimingExporter(Exporter):
    suffix = ".json"
    description = "the timing: sample rate, phoneme segments, parameter tracks"

    def speech(self, request, path) -> None:
        from olga.speech import export

        export.write_json(request.utterance, request.tracks, path)

    def stream(self, request, path):
        from olga.speech import export

        return export.JsonStream(path)


EXPORTER = TimingExporter()
