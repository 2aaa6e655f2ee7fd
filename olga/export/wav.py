"""``-o out.wav``: the speech audio, 16-bit mono PCM (``olga.speech.export.write_wav``)."""

from __future__ import annotations

from olga.export.base import Exporter


class WavExporter(Exporter):
    suffix = ".wav"
    description = "the speech audio (16-bit mono PCM)"

    def speech(self, request, path) -> None:
        from olga.speech import export

        export.write_wav(request.utterance, path)

    def stream(self, request, path):
        return WavSink(path)


class WavSink:
    """The parts' audio appended to a :class:`olga.wav.WavStream` (opened at the first part,
    which gives the sample rate)."""

    def __init__(self, path):
        self.path = path
        self.wav = None

    def add(self, part) -> None:
        from olga import wav

        if self.wav is None:
            self.wav = wav.WavStream(self.path, part.sample_rate)
        self.wav.add(part.utterance.samples)

    def close(self) -> None:
        from olga.errors import OlgaError

        if self.wav is None:
            raise OlgaError(f"{self.path}: nothing was said, no audio to write")
        self.wav.close()

    def abort(self) -> None:
        if self.wav is not None:
            self.wav.abort()


EXPORTER = WavExporter()
