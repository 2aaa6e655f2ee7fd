"""An MP4 of a long text, rendered and encoded sentence by sentence (``olga say -o x.mp4``).

:class:`Mp4Stream` is the MP4 exporter's sink (``olga.export.base``, ``stream``): each
:class:`olga.speech.streaming.Part` goes on the session's time line through the speech
runtime's one path (``olga.speech.speaker.put_on_stage``; its tracks continue the part before
without a fade), its audio into the AAC encoder, and every frame the part fully determines is
drawn, read back and encoded at once by the exporter's pipelined loop
(``olga.video.render.PipelinedFrames``: two GL threads with their own contexts taking the
frames in turn, one encoder thread).  Memory: a part and the frames in flight, not the text.

The timing contract is :mod:`olga.video`'s: frame ``k`` is ``session.tick(k / fps)``, audio
sample ``i`` sounds at ``i / sample_rate``, the video has ``frame_count(D, fps)`` frames with
``D = max(end of the audio, end of the motion)`` and the audio is padded with silence to
``frames / fps``.  So the streamed MP4 has the frames and the sound of the whole-text export of
the same parts.  Frame ``k`` is drawn once the part that holds its time has come, and the
track sample before it: the next part's channel takes over one track sample before its own
first sample (:attr:`Part.lo`).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

from olga.video.frames import check_fps, frame_count, manual_session, motion_end
from olga.video.render import DEFAULT_SIZE, check_output, check_size
from olga.video.studio import current as current_studio

if TYPE_CHECKING:
    from olga.render.offscreen import OffscreenView
    from olga.render.renderer import Renderer
    from olga.video.encode import Mp4Output
    from olga.video.render import PipelinedFrames
    from olga.video.studio import Studio


class Mp4Stream:
    """``add(part)`` ... ``close()`` (complete file in place) or ``abort()`` (nothing left).

    ``character``: a file name, a Character or None (the default); ``camera``: a preset name
    or a Camera; ``contexts``: GL threads drawing the frames in turn (as
    :func:`olga.video.render.render_session`'s)."""

    def __init__(self, path, *, fps: float = 30.0, width: int = DEFAULT_SIZE[0],
                 height: int = DEFAULT_SIZE[1], character=None, camera="face",
                 contexts: int = 2):
        self.path = check_output(path)
        self.fps = check_fps(fps)
        self.width, self.height = check_size(width, height)
        self.session = manual_session(character, self.fps)
        self.camera_spec = camera
        self.contexts = int(contexts)
        self.frames = 0  # frames handed to the pipeline
        self.samples = 0
        self.sample_rate = 0
        self._open = False
        self._mp4: Mp4Output | None = None
        self._view: OffscreenView | None = None
        self._renderer: Renderer | None = None
        self._studio: Studio | None = None
        self._pipe: PipelinedFrames | None = None
        self.started = time.perf_counter()

    # -- setting up at the first part (the sample rate of the sound) ---------------------------
    def _start(self, sample_rate: int) -> None:
        from olga.render import offscreen
        from olga.render.camera import Camera
        from olga.render.renderer import Renderer
        from olga.video.encode import Mp4Output
        from olga.video.render import PipelinedFrames

        offscreen.prepare_platform()
        session = self.session
        character = session.require_character()
        self.sample_rate = int(sample_rate)
        cam = self.camera_spec
        if isinstance(cam, str):
            cam = Camera.preset(cam, character, session.tick(0.0), self.width / self.height)
        self.camera = cam
        mp4 = self._mp4 = Mp4Output(self.path, self.width, self.height, self.fps,
                                    self.sample_rate)
        mp4.__enter__()
        self._open = True
        studio = self._studio = current_studio()  # a batch worker keeps its view and renderers
        if studio is not None:
            view, renderer = studio.stage(character, self.width, self.height)
        else:
            view, renderer = offscreen.OffscreenView(self.width, self.height), Renderer(character)
        self._view, self._renderer = view, renderer
        self._pipe = PipelinedFrames(character, view, renderer, mp4.writer,
                                     contexts=self.contexts, studio=studio)

    def _running(self) -> tuple[Mp4Output, PipelinedFrames]:
        """The open file and the pipeline (set up by the first part)."""
        if self._mp4 is None or self._pipe is None:
            raise RuntimeError("Mp4Stream: no part was added, or it was closed")
        return self._mp4, self._pipe

    def _frame(self, k: int) -> None:
        """Tick the session to frame ``k`` and hand it to the pipeline (drawn there unless
        the pose is held)."""
        session = self.session
        self._running()[1].put(k, session.tick(session.clock.frame(k)), self.camera)
        self.frames = k + 1

    # -- the sink ------------------------------------------------------------------------------
    def add(self, part) -> None:
        from olga.speech.speaker import put_on_stage

        if not self._open:
            self._start(part.sample_rate)
        put_on_stage(self.session, part.utterance, part.tracks(), part.start,
                     joins_previous=part.index > 0, joins_next=not part.last)
        self._running()[0].writer.append_audio(part.utterance.float_samples())
        self.samples += part.samples
        if part.last:
            return  # the rest in close(): until the motion has faded out
        # frames before the next part's channel takes over are this part's alone
        until = (part.k1 - 1) / part.rate
        while self.frames / self.fps < until - 1e-9:
            self._frame(self.frames)

    def close(self) -> str:
        from olga.errors import OlgaError

        if not self._open:
            raise OlgaError(f"{self.path}: nothing was said, no video to write")
        try:
            sound_end = self.samples / self.sample_rate
            end = max(sound_end, motion_end(self.session, self.frames / self.fps))
            total = max(frame_count(end, self.fps), self.frames)
            while self.frames < total:
                self._frame(self.frames)
            mp4, pipe = self._running()
            self._pipe = None
            pipe.close()
            writer = mp4.writer
            pad = int(round(total / self.fps * self.sample_rate)) - writer.audio_samples
            if pad > 0:
                import numpy as np

                writer.append_audio(np.zeros(pad, np.float32))
            self._release_gl()
            mp4.__exit__(None, None, None)
        except BaseException:
            self.abort()
            raise
        self._open = False
        size = Path(self.path).stat().st_size
        wall = time.perf_counter() - self.started
        return (f"{self.path}: {self.frames} frames at {self.fps:g} fps = "
                f"{self.frames / self.fps:.3f} s, {self.width}x{self.height} H.264, sound until "
                f"{sound_end:.2f} s, AAC {self.sample_rate} Hz; {size / 1024:.0f} KiB; rendered "
                f"in {wall:.1f} s ({self.frames / max(wall, 1e-9):.0f} frames/s)")

    def _release_gl(self, failed: bool = False) -> None:
        view, renderer = self._view, self._renderer
        self._view = self._renderer = None
        studio, self._studio = self._studio, None
        if studio is not None:  # the studio's: kept for the next export, unless this one failed
            if failed and view is not None:
                studio.spoil()
            return
        if view is not None and renderer is not None:
            view.make_current()
            renderer.release()
        if view is not None:
            view.release()

    def abort(self) -> None:
        if self._pipe is not None:
            try:
                self._pipe.abort()
            except Exception:  # noqa: BLE001 - already failing; the file goes anyway
                pass
        self._pipe = None
        try:
            self._release_gl(failed=True)
        finally:
            if self._open and self._mp4 is not None:
                self._open = False
                err = RuntimeError("aborted")
                self._mp4.__exit__(type(err), err, None)
