"""``-o take.rhubarb.tsv``: Rhubarb Lip Sync mouth cues, TSV (``olga.speech.rhubarb``)."""

from __future__ import annotations

from olga.export.base import Exporter


class RhubarbTsvExporter(Exporter):
    suffix = ".rhubarb.tsv"
    description = "Rhubarb Lip Sync mouth cues (shapes A-H, X), tab-separated"

    def speech(self, request, path) -> str:
        from olga.speech import rhubarb

        rhubarb.write(request.utterance, path)
        return f"{len(rhubarb.cues(request.utterance))} mouth cues"


EXPORTER = RhubarbTsvExporter()
