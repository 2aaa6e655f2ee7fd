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


EXPORTER = TimingExporter()
