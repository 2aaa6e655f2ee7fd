"""One entry for every speech source: ``utterance(text=..., audio=..., textgrid=...)``.

- text only: a TTS backend speaks it (``voice`` picks it: ``en``, ``piper:en_US-joe-medium``;
  ``olga.speech.tts.parse_voice``);
- ``audio`` + ``text``: the recording aligned with its transcript (PocketSphinx);
- ``audio`` + ``textgrid``: the recording with a Praat TextGrid's phones;
- ``audio`` alone: the recording's phones decoded (PocketSphinx).

``olga say``, ``olga align`` and ``olga::say`` use it, so every source reaches the same lips.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from olga.errors import OlgaError

if TYPE_CHECKING:
    from concurrent.futures import Future


def utterance(text: str | None = None, audio=None, textgrid=None, voice: str = "en",
              rate: int = 175, pitch: int = 50, ssml: bool = False, fit_check: bool = True):
    """The :class:`olga.speech.tts.Utterance` of the request (see the module docstring).
    ``fit_check`` False: a transcript the recording does not seem to say is aligned anyway
    (``olga align --no-fit-check``; :func:`olga.speech.backends.recorded.align`'s ``check``)."""
    if audio is None:
        if textgrid is not None:
            raise OlgaError("a TextGrid times a recording: give the audio too (--audio FILE)")
        if text is None or not str(text).strip():
            raise OlgaError("nothing to say: give a text, or a recording with --audio FILE")
        from olga.speech import tts

        return tts.synthesize(text, voice=voice, rate=rate, pitch=pitch, ssml=ssml)
    from olga.speech.backends import recorded

    if textgrid is not None:
        if text:
            raise OlgaError("give a transcript or a TextGrid for the recording, not both")
        return recorded.from_textgrid(audio, textgrid)
    if text is not None and str(text).strip():
        if ssml:  # the transcript's words, not its markup ("speak" is no word of the take)
            from olga.speech.ssml import spoken_text

            text = spoken_text(text)
        return recorded.align(audio, text, check=fit_check)
    if not fit_check:
        raise OlgaError("the fit check is of a transcript: give the recording's text too "
                        "(--text / -text), or leave the check on")
    return recorded.recognize(audio)


def describe(u) -> str:
    """One line: what the utterance came from."""
    kind = {"sphinx-align": "aligned with its transcript", "sphinx-phones": "phones decoded",
            "textgrid": "timed by the TextGrid"}.get(u.info.get("backend", ""), "")
    return kind


def _work(text, audio, textgrid, fit_check: bool = True):
    """The Utterance, or ``("error", message)`` (never a traceback): what the worker process
    (:mod:`olga.speech.recording_worker`) answers."""
    try:
        return utterance(text, audio=audio, textgrid=textgrid, fit_check=fit_check)
    except OlgaError as exc:
        return ("error", str(exc))
    except Exception as exc:  # noqa: BLE001 - a worker must hand every failure over
        return ("error", f"{type(exc).__name__}: {exc}")


class RecordingSource:
    """A recording to say (``olga::say -audio FILE``), a speech source of
    :mod:`olga.speech.speaker`: aligned with ``text``, timed by ``textgrid`` or its phones
    decoded (:func:`utterance`).

    Live, the work (PocketSphinx: about a tenth of the recording's length, plus the model's
    load the first time) runs in a worker process (:mod:`olga.speech.recording_worker`: a
    thread would hold the GIL while PocketSphinx decodes), so the window keeps
    drawing and answering meanwhile; :meth:`parts` yields ``None`` ("not ready, ask again")
    until it is done, then the Utterance.  Offline (``live`` False: an exporter, a manual
    clock) it is done in this process.  A failure is handed to ``on_error(message)`` (the Tcl
    layer reports it on the console as a background error) and the request ends without
    sound; :attr:`failed` is then set."""

    def __init__(self, audio, text: str | None = None, textgrid=None, on_error=None,
                 fit_check: bool = True):
        from pathlib import Path

        if textgrid is not None and text:
            raise OlgaError("give a transcript or a TextGrid for the recording, not both")
        if isinstance(audio, (str, Path)) and not Path(audio).is_file():
            raise OlgaError(f"{audio}: no such audio file")
        if textgrid is not None and not Path(textgrid).is_file():
            raise OlgaError(f"{textgrid}: no such TextGrid file")
        self.audio = str(audio) if isinstance(audio, Path) else audio
        self.transcript = text
        self.textgrid = str(textgrid) if textgrid is not None else None
        self.fit_check = fit_check
        self.on_error = on_error
        self.failed: str | None = None
        self._future: Future | None = None

    @property
    def text(self) -> str:
        return self.transcript or ""

    def check(self) -> None:
        """Nothing to check beyond the constructor's; the live work starts in :meth:`parts`."""

    def start(self) -> None:
        """Start the work in the worker process (once)."""
        if self._future is None:
            from olga.speech.recording_worker import worker

            self._future = worker().submit(self.transcript, self.audio, self.textgrid,
                                           self.fit_check)

    @property
    def ready(self) -> bool:
        return self._future is not None and self._future.done()

    def _outcome(self):
        assert self._future is not None
        try:
            out = self._future.result()
        except Exception as exc:  # noqa: BLE001 - the worker's thread failed
            out = ("error", f"the recording's worker failed ({exc})")
        return out

    def parts(self, live: bool):
        if not live:
            out = _work(self.transcript, self.audio, self.textgrid, self.fit_check)
        else:
            self.start()
            while not self.ready:
                yield None
            out = self._outcome()
        if isinstance(out, tuple):
            self.failed = out[1]
            if not live:
                raise OlgaError(self.failed)
            if self.on_error is not None:
                self.on_error(self.failed)
            return
        yield out
