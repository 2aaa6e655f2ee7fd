"""``olga say`` of a long text: every output written sentence by sentence, from one synthesis.

:func:`say` takes the parts of :func:`olga.speech.streaming.stream` one at a time and hands
each to every output's sink (``Exporter.stream``, ``olga.export.base``): the WAV and the timing
JSON are appended to, the MP4's frames are rendered and encoded, so memory holds a few
sentences, not the text.  An exporter without a sink (a glb, a TextGrid, the Rhubarb files,
``--plot``) gets the whole take once the text is said (:class:`Collect`; memory then grows
with the text, as before).  Any error or interruption (Ctrl-C, SIGTERM) aborts every sink:
no output is left half-written, and files written before keep their old contents.

The progress bar (stderr, only on a terminal unless asked for): sentences and seconds of speech
done, the export speed in seconds of speech per second, and the time left (by characters of
text done).
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from pathlib import Path

from olga.errors import OlgaError
from olga.export.base import Speech


class Collect:
    """A sink that keeps every part and, at the end, gives the whole take to
    ``exporter.speech`` (or, with ``plot``, draws it)."""

    def __init__(self, exporter, request: Speech, path: Path, plot: bool = False):
        self.exporter, self.request, self.path, self.plot = exporter, request, path, plot
        self.parts: list = []
        self.detail: str | None = None

    def add(self, part) -> None:
        self.parts.append(part)

    def close(self) -> None:
        from olga.speech import streaming

        utterance, tracks = streaming.collect(self.parts)
        if self.plot:
            from olga.speech import export

            export.plot(utterance, tracks, self.path)
            return
        request = replace(self.request, utterance=utterance, tracks=tracks)
        self.detail = self.exporter.speech(request, self.path)

    def abort(self) -> None:
        self.parts = []


class StreamProgress:
    """``olga say [########------]  48%  12/25 sentences  30.1 s of speech  41x  ETA 3.2 s``
    on one line of ``stream`` (stderr)."""

    def __init__(self, sentences: int, characters: int, stream=None, width: int = 24,
                 label: str = "olga say"):
        self.sentences, self.characters = max(sentences, 1), max(characters, 1)
        self.stream = stream or sys.stderr
        self.width, self.label = width, label
        self.t0 = time.perf_counter()
        self._last = -1.0

    def update(self, done: int, chars: int, speech_s: float, force: bool = False) -> None:
        now = time.perf_counter()
        if not force and now - self._last < 0.1:
            return
        self._last = now
        frac = min(chars / self.characters, 1.0)
        elapsed = now - self.t0
        eta = elapsed * (1.0 - frac) / frac if frac > 0 else 0.0
        speed = speech_s / elapsed if elapsed > 0 else 0.0
        bar = "#" * int(round(frac * self.width))
        self.stream.write(f"\r{self.label} [{bar:<{self.width}}] {frac:4.0%}  "
                          f"{done}/{self.sentences} sentences  {speech_s:.1f} s of speech  "
                          f"{speed:.0f}x  ETA {eta:.1f} s ")
        self.stream.flush()

    def close(self, done: int, speech_s: float) -> None:
        self.update(done, self.characters, speech_s, force=True)
        self.stream.write("\n")
        self.stream.flush()


def want_progress(progress: bool | None) -> bool:
    """``progress`` if given, else whether stderr is a terminal."""
    if progress is not None:
        return bool(progress)
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


def say(request: Speech, plan: list, plot: str | None = None, progress: bool | None = None,
        max_chars: int | None = None, cancel=None) -> dict:
    """Say ``request.text`` into every ``(path, exporter)`` of ``plan`` (and the ``plot``),
    sentence by sentence.  ``cancel``: a ``threading.Event``; once it is set the run stops
    after the sentence being made (as if interrupted: ``KeyboardInterrupt``, every output
    aborted).  Returns ``{"sentences", "samples", "sample_rate", "duration", "phonemes",
    "details": {path: line}}``."""
    from olga.speech import sentences, streaming

    show = want_progress(progress)
    t0 = time.perf_counter()
    cut = sentences.MAX_CHARS if max_chars is None else max_chars
    # the text is cut as it is read: nothing passes over the whole text before the first
    # sentence is out (the bar's count of sentences is made after it)
    count, parts = streaming.stream(
        request.text, voice=request.voice, rate=request.rate, pitch=request.pitch,
        ssml=request.ssml, model=request.model, track_rate=request.track_rate,
        smoothing=request.smoothing, max_chars=cut, count=False)
    sinks: list = []
    for path, exporter in plan:
        sink = exporter.stream(request, path)
        sinks.append((path, sink if sink is not None else Collect(exporter, request, path)))
    if plot:
        sinks.append((Path(plot), Collect(None, request, Path(plot), plot=True)))
    bar: StreamProgress | None = None
    done = samples = phonemes = 0
    rate = 0
    chars = 0
    try:
        for part in parts:
            if cancel is not None and cancel.is_set():
                raise KeyboardInterrupt
            for _path, sink in sinks:
                sink.add(part)
            done += 1
            samples += part.samples
            rate = part.sample_rate
            phonemes += len(part.utterance.segments)
            if show and bar is None:  # the first sentence is written: now count them all
                count = streaming.sentence_count(request.text, request.ssml, cut)
                bar = StreamProgress(count, len(request.text))
                bar.t0 = t0
            chars = _chars_done(request.text, part, done, count)
            if bar is not None:
                bar.update(done, chars, samples / rate)
        if done == 0:
            raise OlgaError("nothing to say: the text gave no sound")
        details = {}
        for path, sink in sinks:
            line = sink.close()
            details[str(path)] = getattr(sink, "detail", None) or (line if isinstance(line, str)
                                                                  else None)
    except BaseException:
        for _path, sink in sinks:
            try:
                sink.abort()
            except Exception:  # noqa: BLE001 - already failing; the others still clean up
                pass
        if bar is not None:
            bar.stream.write("\n")
        raise
    if bar is not None:
        bar.close(done, samples / rate)
    return {"sentences": done, "samples": samples, "sample_rate": rate,
            "duration": samples / rate if rate else 0.0, "phonemes": phonemes,
            "details": details}


def _chars_done(text: str, part, done: int, count: int) -> int:
    """Characters of ``text`` said once ``part`` is (by the sentences' share, when the part
    does not tell)."""
    return int(len(text) * done / max(count, 1))
