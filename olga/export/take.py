"""A take: a session sampled at ``t = k / fps``, what the animation exporters write.

The frames come from :class:`olga.video.SessionFrames`, the loop the video exporter renders
from, so frame ``k`` of an animation file and frame ``k`` of a video are the same state.  A take
stores the parameter values of every frame (stored data: ``(frames, parameters)`` floats); the
vertices are derived from them by ``Character.evaluate``, the function ``Session.tick`` calls,
so they are the vertices of the tick, bit for bit, without keeping ``frames x n x 3`` floats.

Units: seconds, the parameters' own units (degrees, percent), millimetres.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from olga import wav
from olga.character import Character
from olga.errors import OlgaError
from olga.video import DEFAULT_LIMIT, SessionFrames, Soundtrack


@dataclass
class SpeechRecord(Soundtrack):
    """A :class:`~olga.video.Soundtrack` that also keeps the utterances put on it:
    ``utterances`` is a list of ``(start s, Utterance)`` in the order they were said."""

    utterances: list = field(default_factory=list)

    def add_utterance(self, utterance, start: float = 0.0) -> None:
        super().add_utterance(utterance, start)
        self.utterances.append((float(start), utterance))


@dataclass
class Take:
    """``values (frames, p) float64``: frame ``k``'s parameter values (at ``t = k / fps``) in
    ``character.parameter_names`` order; ``sound``: what was said (audio clips and
    utterances); ``text``: what was said, for the record; ``smoothing``: the co-articulation
    control the speech was made with (None: the tables' default)."""

    character: Character
    fps: float
    values: np.ndarray
    sound: SpeechRecord
    text: str = ""
    smoothing: float | None = None

    @property
    def names(self) -> list[str]:
        return self.character.parameter_names

    @property
    def frames(self) -> int:
        return int(self.values.shape[0])

    @property
    def times(self) -> np.ndarray:
        """``(frames,) float64``: ``k / fps``."""
        return np.arange(self.frames) / self.fps

    @property
    def duration(self) -> float:
        """``frames / fps`` seconds (the video's length for the same session)."""
        return self.frames / self.fps

    def frame_values(self, k: int) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.names, self.values[k], strict=True)}

    def vertices(self, k: int) -> np.ndarray:
        """``(n, 3) float32`` mm: the character in frame ``k``."""
        return self.character.evaluate(self.frame_values(k))

    def column(self, name: str) -> np.ndarray:
        """``(frames,)``: one parameter over the take (its neutral value if the character lacks
        it)."""
        if name in self.names:
            return self.values[:, self.names.index(name)]
        return np.zeros(self.frames)

    @property
    def utterances(self) -> list:
        return list(self.sound.utterances)

    def audio(self) -> tuple[np.ndarray, int] | None:
        """``(samples (round(duration * rate),) float32, rate)``: the sound of the take, padded
        with silence to its length (as in the video); None when nothing was said."""
        rate = self.sound.sample_rate
        if not self.sound.clips or rate is None:
            return None
        return self.sound.mix(self.duration), int(rate)


def sample(session, fps: float, sound: SpeechRecord, *, duration: float | None = None,
           limit: float = DEFAULT_LIMIT, before_frame=None, text: str = "",
           label: str = "take") -> Take:
    """Drive ``session`` (on a ManualClock at 0) through :class:`~olga.video.SessionFrames`
    and keep each frame's parameter values."""
    frames = SessionFrames(session, fps, soundtrack=sound, duration=duration, limit=limit,
                           before_frame=before_frame, label=label)
    character = session.require_character()
    names = character.parameter_names
    rows = []
    for _k, t, _vertices in frames:
        if session.character is not character:
            raise OlgaError(f"at t = {t:.3f} s another character came on stage: an animation "
                            "file holds one character")
        values = session.values
        rows.append([values[n] for n in names])
    return Take(character, frames.fps, np.array(rows, dtype=np.float64).reshape(-1, len(names)),
                sound, text)


def of_speech(utterance, tracks, *, character=None, fps: float, text: str = "",
              smoothing: float | None = None) -> Take:
    """The take of ``utterance`` said at ``t = 0`` by ``character`` (file, Character or None for
    the default), its ``tracks`` on the speech layer: the session ``olga.video.export_mp4``
    films."""
    from olga import video
    from olga.speech.speaker import say_utterance

    session = video.manual_session(character, fps)
    sound = SpeechRecord()
    session.soundtrack = sound
    say_utterance(session, utterance, tracks)
    take = sample(session, fps, sound, text=text)
    take.smoothing = smoothing
    return take


def of_script(script, *, character=None, fps: float, duration: float | None = None,
              argv=()) -> Take | int:
    """The take of a Tcl script run headless (``olga.video.script_session``), or its exit
    status when it failed or called ``exit``."""
    from olga import video

    sound = SpeechRecord()
    run = video.script_session(script, character=character, fps=fps, argv=argv, soundtrack=sound)
    if isinstance(run, int):
        return run
    try:
        return sample(run.session, fps, sound, duration=duration, before_frame=run.before_frame,
                      text=str(script or ""), label=str(script or "take"))
    except video.ScriptExit as stop:
        return stop.code


def write_audio(take: Take, path) -> Path | None:
    """The take's sound as a WAV at ``path`` (atomically); None (and no file) when silent."""
    audio = take.audio()
    if audio is None:
        return None
    return wav.write_wav(Path(path), *audio)
