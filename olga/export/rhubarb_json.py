"""``-o take.rhubarb.json``: Rhubarb Lip Sync mouth cues, JSON (``olga.speech.rhubarb``)."""

from __future__ import annotations

from olga.export.base import Exporter


class RhubarbJsonExporter(Exporter):
    suffix = ".rhubarb.json"
    description = "Rhubarb Lip Sync mouth cues (shapes A-H, X), JSON with metadata"

    def speech(self, request, path) -> str:
        from olga.speech import rhubarb

        u = request.utterance
        rhubarb.write(u, path, sound_file=str(u.info.get("source", "")))
        return f"{len(rhubarb.cues(u))} mouth cues"


EXPORTER = RhubarbJsonExporter()
