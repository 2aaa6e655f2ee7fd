"""One entry for every speech source: ``utterance(text=..., audio=..., textgrid=...)``.

- text only: a TTS backend speaks it (``voice`` picks it: ``en``, ``piper:en_US-joe-medium``;
  ``olga.speech.tts.parse_voice``);
- ``audio`` + ``text``: the recording aligned with its transcript (PocketSphinx);
- ``audio`` + ``textgrid``: the recording with a Praat TextGrid's phones;
- ``audio`` alone: the recording's phones decoded (PocketSphinx).

``olga say``, ``olga align`` and ``olga::say`` use it, so every source reaches the same lips.
"""

from __future__ import annotations

from olga.errors import OlgaError


def utterance(text: str | None = None, audio=None, textgrid=None, voice: str = "en",
              rate: int = 175, pitch: int = 50, ssml: bool = False):
    """The :class:`olga.speech.tts.Utterance` of the request (see the module docstring)."""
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
        return recorded.align(audio, text)
    return recorded.recognize(audio)


def describe(u) -> str:
    """One line: what the utterance came from."""
    kind = {"sphinx-align": "aligned with its transcript", "sphinx-phones": "phones decoded",
            "textgrid": "timed by the TextGrid"}.get(u.info.get("backend", ""), "")
    return kind
