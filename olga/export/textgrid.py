"""``-o take.TextGrid``: the words and phones as a Praat TextGrid (``olga.speech.textgrid``)."""

from __future__ import annotations

from olga.export.base import Exporter


class TextGridExporter(Exporter):
    suffix = ".textgrid"  # matched without regard to case: take.TextGrid
    description = "the words and phones as a Praat TextGrid (tiers words, phones)"

    def speech(self, request, path) -> str:
        from olga.speech import textgrid

        textgrid.write(request.utterance, path)
        u = request.utterance
        return f"{len(u.words)} words, {len(u.segments)} phones"


EXPORTER = TextGridExporter()
