"""Speech: TTS backends, phoneme inventory, co-articulation models, rule tables (data).

``synthesize(text, voice="en", rate=175, pitch=50, ssml=False) -> Utterance`` (audio + phoneme
segments, words, sentences, SSML marks); ``stream(...)`` yields one Utterance per sentence;
``get_model("rules" | "cohen-massaro").tracks(utterance) -> {param: Track}`` for the seven
standard articulation parameters.  See docs/speech.md.

Importing this package loads no TTS engine: eSpeak NG is loaded on the first synthesis.
"""

from __future__ import annotations


def __getattr__(name):
    # PARAMETERS: the seven articulation parameters, listed once, in the rule table
    # (olga/speech/tables/rules.json "parameters", read by olga.speech.rules); read on first use
    if name == "PARAMETERS":
        from olga.speech.rules import PARAMETERS

        return PARAMETERS
    raise AttributeError(f"module 'olga.speech' has no attribute {name!r}")


def synthesize(text, voice="en", rate=175, pitch=50, ssml=False, backend="espeak"):
    from olga.speech import tts

    return tts.synthesize(text, voice=voice, rate=rate, pitch=pitch, ssml=ssml, backend=backend)


def stream(text, voice="en", rate=175, pitch=50, ssml=False, backend="espeak"):
    from olga.speech import tts

    return tts.stream(text, voice=voice, rate=rate, pitch=pitch, ssml=ssml, backend=backend)


def get_model(name="rules"):
    from olga.speech import models

    return models.get_model(name)


def tracks(utterance, model="rules", rate=200.0, smoothing=None):
    """``{param: Track}`` for ``utterance`` from the named co-articulation model;
    ``smoothing`` is the co-articulation control (0.25-4, None = the tables' default 1)."""
    return get_model(model).tracks(utterance, rate=rate, smoothing=smoothing)


__all__ = ["PARAMETERS", "get_model", "stream", "synthesize", "tracks"]
