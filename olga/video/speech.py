"""Text (or a ready utterance) to MP4: synthesis, co-articulation, offscreen rendering
(``olga say -o out.mp4``, the demo).  The utterance goes on stage through the session's speaker
(``olga.speech.speaker``), the same path as ``olga::say``."""

from __future__ import annotations

from olga.errors import OlgaError
from olga.video.frames import DEFAULT_FPS, check_fps, manual_session, motion_end
from olga.video.render import DEFAULT_SIZE, VideoInfo, check_output, check_size, render_session
from olga.video.soundtrack import Soundtrack


def export_mp4(text: str | None = None, path=None, *, fps: float = DEFAULT_FPS,
               width: int = DEFAULT_SIZE[0], height: int = DEFAULT_SIZE[1], character=None, voice: str = "en", rate: int = 175,
               pitch: int = 50, model: str = "rules", ssml: bool = False, utterance=None,
               tracks=None, camera: str | object = "face", progress: bool | None = None,
               session=None, setup=None, tail: float = 0.0, pipeline: bool = True,
               contexts: int = 2) -> VideoInfo:
    """Say ``text`` into an MP4 at ``path``: synthesis, co-articulation, offscreen rendering.

    ``character``: a file name or Character (default: the best available); ``voice``, ``rate``,
    ``pitch``, ``ssml``: eSpeak's; ``model``: the co-articulation model ("rules" or
    "cohen-massaro").  A ready ``utterance`` (and its ``tracks``) may be given instead of text.
    ``camera``: a preset name ("face", "body") or a Camera.  ``session``: a prepared manual
    session to speak in (else one is made); ``setup(session)`` runs before the speech starts
    (to pose the face or start gestures).  ``tail``: extra seconds of picture after the end.
    ``pipeline``, ``contexts``: see :func:`olga.video.render.render_session`.  Returns a :class:`VideoInfo`.
    """
    from olga import speech
    from olga.speech.speaker import say_utterance

    if path is None:
        raise OlgaError("export_mp4 needs the path of the MP4 to write")
    path = check_output(path)
    fps = check_fps(fps)
    width, height = check_size(width, height)
    if utterance is None:
        if not text or not str(text).strip():
            raise OlgaError("nothing to say: the text is empty")
        utterance = speech.synthesize(text, voice=voice, rate=rate, pitch=pitch, ssml=ssml)
    if tracks is None:
        tracks = speech.tracks(utterance, model=model)
    if session is None:
        session = manual_session(character, fps)
    if setup is not None:
        setup(session)
    cam = camera
    if isinstance(camera, str):
        from olga.render.camera import Camera

        cam = Camera.preset(camera, session.character, session.tick(0.0), width / height)
    if session.soundtrack is None:
        session.soundtrack = Soundtrack()
    soundtrack = session.soundtrack
    say_utterance(session, utterance, tracks, model)
    duration = None
    if tail:
        duration = max(utterance.duration, motion_end(session)) + float(tail)
    info = render_session(session, path, soundtrack=soundtrack, duration=duration, fps=fps,
                          width=width, height=height, camera=cam, progress=progress,
                          pipeline=pipeline, contexts=contexts)
    info.extra.update(utterance=utterance, tracks=tracks, camera=cam)
    return info
