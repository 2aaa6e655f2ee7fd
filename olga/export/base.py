"""The exporter contract: what ``olga say`` and ``olga render`` hand to an exporter.

An exporter is an object with

- ``suffix``: the end of the file names it writes (``".glb"``, ``".arkit.json"``);
- ``description``: one line for ``--help`` and docs/export.md;
- ``speech(request: Speech, path) -> str | None``: write what ``olga say`` said;
- ``script(request: Script, path) -> str | int``: write what a Tcl script did (``olga render``);
- ``stream(request: Speech, path) -> Sink | None``: a writer of a long text said sentence by
  sentence (``olga.export.stream``): ``sink.add(part)`` for each
  :class:`olga.speech.streaming.Part` as it is made, then ``sink.close() -> str | None`` (the
  file is complete and in place), or ``sink.abort()`` (nothing is left).  None (the default):
  the exporter needs the whole take, and is given it once the text is said.

Both return a line to print (``None``: nothing to add), and ``script`` returns the script's exit
status (an int) when it failed or called ``exit`` (nothing is written then).  An exporter that
cannot take one of the two sources leaves the method of :class:`Exporter`, which says so.

Exporters of animation derive from :class:`TakeExporter` and write a :class:`~olga.export.take.Take`
(the session sampled at ``t = k / fps``, the same frames a video shows): they implement
``write(take, path) -> str`` only.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from olga.errors import OlgaError

#: frames per second of the animation exports when ``--fps`` is not given
DEFAULT_FPS = 25.0


@dataclass
class Speech:
    """What ``olga say`` produced: the text, its ``utterance`` (``olga.speech.tts.Utterance``)
    and ``tracks`` (``{param: Track}``), and the options of the command line.  ``fps`` None:
    the exporter's default; ``character`` None: the default character."""

    text: str
    utterance: object
    tracks: dict
    character: str | None = None
    fps: float | None = None
    width: int = 640
    height: int = 480
    voice: str = "en"
    rate: int = 175
    pitch: int = 50
    model: str = "rules"
    ssml: bool = False
    smoothing: float | None = None
    track_rate: float = 200.0


@dataclass
class Script:
    """A Tcl script to run headless (``path`` None: no script, the character at rest), with
    the options of ``olga render``.  ``duration`` None: until the session is idle and its sound
    has ended."""

    path: Path | None
    character: str | None = None
    fps: float | None = None
    width: int = 800
    height: int = 600
    duration: float | None = None
    argv: tuple = field(default_factory=tuple)


class Exporter:
    """Base of every exporter (see the module docstring)."""

    suffix: str = ""
    description: str = ""
    default_fps: float = DEFAULT_FPS

    def fps(self, requested: float | None) -> float:
        from olga.video import check_fps

        return check_fps(self.default_fps if requested is None else requested)

    def companions(self, path: Path) -> list[Path]:
        """Files written beside ``path`` (a glb's ``.wav``): ``olga say`` refuses another
        output of the same name."""
        return []

    def speech(self, request: Speech, path: Path) -> str | None:
        raise OlgaError(f"{path}: olga say cannot write {self.suffix} files")

    def stream(self, request: Speech, path: Path):
        """A sink for the parts of a streamed text (see the module docstring), or None."""
        return None

    def script(self, request: Script, path: Path) -> str | int:
        raise OlgaError(f"{path}: olga render cannot write {self.suffix} files from a script")


class TakeExporter(Exporter):
    """An exporter of a :class:`~olga.export.take.Take`: ``write(take, path) -> str``."""

    def write(self, take, path: Path) -> str:  # pragma: no cover - the contract
        raise NotImplementedError

    def speech(self, request: Speech, path: Path) -> str:
        from olga.export import take

        return self.write(take.of_speech(request.utterance, request.tracks,
                                         character=request.character,
                                         fps=self.fps(request.fps), text=request.text,
                                         smoothing=request.smoothing), path)

    def script(self, request: Script, path: Path) -> str | int:
        from olga.export import take

        result = take.of_script(request.path, character=request.character,
                                fps=self.fps(request.fps), duration=request.duration,
                                argv=request.argv)
        return result if isinstance(result, int) else self.write(result, path)
