"""Rendering to MP4: a session frame by frame (:func:`render_session`) or a still picture
(:func:`render_still`), both through the one atomic writer (``olga.video.encode.Mp4Output``).

:func:`frame_images` is the frame loop: the one renderer (``olga.render.renderer.Renderer``)
draws each frame of :class:`~olga.video.frames.SessionFrames` into an offscreen (EGL) view, and
draws again only when the vertices or the camera changed.  Sizes in pixels, times in seconds.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import math
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from olga.errors import OlgaError
from olga.video.encode import Mp4Output
from olga.video.frames import DEFAULT_FPS, DEFAULT_LIMIT, SessionFrames, check_fps, frame_count
from olga.video.progress import Progress, want_progress
from olga.video.studio import current as current_studio

_log = logging.getLogger(__name__)

DEFAULT_SIZE = (640, 480)


@dataclass
class VideoInfo:
    """What an export produced.  Durations in seconds; ``render_s`` is wall-clock time."""

    path: Path
    frames: int
    fps: float
    width: int
    height: int
    duration: float  # frames / fps
    audio_duration: float  # the audio as written (padded to the video's length); 0 without
    sound_end: float  # when the last sound ends (s), before the padding with silence
    sample_rate: int | None
    render_s: float
    size_bytes: int = 0
    extra: dict = field(default_factory=dict)

    @property
    def frames_per_second(self) -> float:
        """Export speed: frames rendered and encoded per wall-clock second."""
        return self.frames / self.render_s if self.render_s > 0 else float("inf")

    def summary(self) -> str:
        audio = (f", sound until {self.sound_end:.2f} s, AAC {self.sample_rate} Hz"
                 if self.sample_rate else ", no audio")
        return (f"{self.path}: {self.frames} frames at {self.fps:g} fps = {self.duration:.3f} s, "
                f"{self.width}x{self.height} H.264{audio}; {self.size_bytes / 1024:.0f} KiB; "
                f"rendered in {self.render_s:.1f} s ({self.frames_per_second:.0f} frames/s)")


@dataclass
class _Sound:
    """The audio of an export, once every frame has come (``render_session``)."""

    rate: int | None = None
    end: float = 0.0  # when the last sound ends, s
    duration: float = 0.0  # the audio as written (padded to the video's length), s
    late: np.ndarray | None = None  # sound that came with no audio stream opened: muxed in last


def check_size(width: int, height: int) -> tuple[int, int]:
    width, height = int(width), int(height)
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise OlgaError(f"video size {width}x{height}: each side must be within 16..8192 pixels")
    if width % 2 or height % 2:
        raise OlgaError(f"video size {width}x{height}: H.264 in yuv420p needs an even width and "
                        "height")
    return width, height


def check_output(path) -> Path:
    path = Path(path).expanduser()
    if path.suffix.lower() != ".mp4":
        raise OlgaError(f"{path}: a video is written as MP4 (name ending in .mp4)")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise OlgaError(f"cannot write {path}: folder {folder} does not exist")
    if path.is_dir():
        raise OlgaError(f"cannot write {path}: it is a folder")
    return path


def frame_images(frames: SessionFrames, renderer, view, camera_of: Callable[[], Any]
                 ) -> Iterator[tuple[int, np.ndarray]]:
    """``(k, image (height, width, 3) uint8)`` for each frame of ``frames``, drawn by
    ``renderer`` into the offscreen ``view`` with the camera ``camera_of()`` gives at that
    frame.  The picture is drawn again only when the vertices or the camera changed (a held
    pose repeats the last image)."""
    character = frames.session.require_character()
    last_vertices, last_view, image = None, None, None
    for k, _t, vertices in frames:
        cam = camera_of()
        view_key = (id(cam), repr(cam.as_dict()))
        if vertices is not last_vertices or view_key != last_view or image is None:
            if vertices is not last_vertices:
                renderer.update(vertices, character.normals(vertices))
            image = view.render(renderer, cam)
            last_vertices, last_view = vertices, view_key
        yield k, image


def render_session(session, path, *, soundtrack=None,
                   duration: float | None = None, fps: float = DEFAULT_FPS,
                   width: int = DEFAULT_SIZE[0], height: int = DEFAULT_SIZE[1], camera=None,
                   progress: bool | None = None, limit: float = DEFAULT_LIMIT,
                   before_frame=None, pipeline: bool = True, contexts: int = 2) -> VideoInfo:
    """Render ``session`` (on a :class:`ManualClock` at 0, as made by ``manual_session``)
    into an MP4 at ``path``, with ``soundtrack`` (an ``olga.video.Soundtrack``) as its audio.

    ``duration``: seconds to render; by default until the soundtrack has ended and the session
    is idle (see ``olga.video``).  ``camera``: an ``olga.render.camera.Camera``, the
    session's camera, or the "face" preset.  ``before_frame(session, k)`` runs before each
    frame is ticked (e.g. to pump a Tcl event loop).  The frames are :class:`SessionFrames`.
    ``pipeline``: draw on GL threads, read back through pixel-pack buffers and encode on a
    thread while the next frame is ticked (:class:`PipelinedFrames`); False runs the stages one
    after the other (:func:`frame_images`; the baseline of ``olga bench export``; the same
    pixels).  ``contexts``: GL threads of the pipelined path, each with its own offscreen
    context and renderer, taking the frames in turn (1: one GL thread; a second context that
    cannot be made leaves one, with the reason in the log).  Returns a
    :class:`VideoInfo`; ``extra["stages_ms"]`` has the time per stage.
    """
    path = check_output(path)
    fps = check_fps(fps)
    width, height = check_size(width, height)
    character = session.require_character()
    frames = SessionFrames(session, fps, soundtrack=soundtrack, duration=duration, limit=limit,
                           before_frame=before_frame, label=path.name)

    from olga.render import offscreen

    offscreen.prepare_platform()
    from olga.render.camera import Camera
    from olga.render.renderer import Renderer

    # audio known before the frames gets its stream now; sound that comes while they are
    # rendered (a script's olga::say) is muxed in afterwards
    sample_rate = soundtrack.sample_rate if soundtrack is not None and soundtrack.clips else None
    started = time.perf_counter()
    stages: dict[str, float] = {}
    view = renderer = None
    studio = current_studio()  # a batch worker keeps its view and renderers between exports
    try:
        with Mp4Output(path, width, height, fps, sample_rate) as mp4:
            if studio is not None:
                view, renderer = studio.stage(character, width, height)
            else:
                view = offscreen.OffscreenView(width, height)
                renderer = Renderer(character)
            fallback = Camera.preset("face", character, session.tick(0.0), width / height)
            bar = Progress(frames.planned, path.name) if want_progress(progress, frames.planned) else None
            # the session's camera may be moved or replaced by the script (olga::camera)
            def camera_of():
                return camera or session.camera or fallback

            def shown(k):
                if bar is not None:
                    bar.total = max(bar.total, frames.planned)
                    bar.update(k + 1)

            sound = _Sound()

            def frames_done() -> None:
                """Every frame has come (none drawn yet, maybe): the audio is what the
                soundtrack holds now, padded to the video's length, and is encoded on a thread
                while the last frames are drawn and encoded (sound that came while the frames
                were made, with no audio stream opened, is muxed in by finish())."""
                if soundtrack is None or not soundtrack.clips:
                    return
                sound.rate = rate = soundtrack.sample_rate
                audio = soundtrack.mix(frames.count / fps)
                sound.end, sound.duration = soundtrack.end, len(audio) / rate
                if mp4.writer.audio is not None:
                    mp4.start_audio(audio)
                else:
                    sound.late = audio

            if pipeline:
                _pipelined(frames, renderer, view, camera_of, mp4.writer, stages, shown,
                           contexts=contexts, frames_done=frames_done)
            else:
                _serial(frames, renderer, view, camera_of, mp4, stages, shown)
                frames_done()
            if bar is not None:
                bar.close()
            video_duration = frames.count / fps
            sound_end, audio_duration, rate = sound.end, sound.duration, sound.rate
            mp4.finish(sound.late, rate)
    except BaseException:
        if studio is not None:
            studio.spoil()  # made anew by the next export: no GL state of a failure carried on
        raise
    finally:
        if studio is None:
            if view is not None and renderer is not None:
                view.make_current()
                renderer.release()
            if view is not None:
                view.release()
    info = VideoInfo(path, frames.count, fps, width, height, video_duration, audio_duration,
                     sound_end, rate, time.perf_counter() - started, path.stat().st_size)
    drawn_area = stages.pop("drawn_area", None)
    used_contexts = stages.pop("contexts", None)
    info.extra["stages_ms"] = {name: round(1000.0 * sec, 1) for name, sec in stages.items()}
    if drawn_area is not None:  # the mean share of the view drawn again, per frame
        info.extra["drawn_share"] = round(drawn_area / max(frames.count, 1), 3)
    info.extra["pipeline"] = bool(pipeline)
    if used_contexts is not None:  # the GL contexts (threads) the frames were drawn with
        info.extra["contexts"] = int(used_contexts)
    return info


def _serial(frames, renderer, view, camera_of, mp4, stages, shown) -> None:
    """Draw, read back, convert and encode each frame one after the other (``stages``: seconds
    spent in ``frames`` (tick), ``draw`` (with normals, upload and readback) and ``encode``)."""
    clock = time.perf_counter
    stages.update(tick=0.0, draw=0.0, encode=0.0)
    images = frame_images(frames, renderer, view, camera_of)
    while True:
        t0 = clock()
        item = next(images, None)  # ticks the session, draws when something changed
        t1 = clock()
        if item is None:
            break
        k, image = item
        mp4.write(image)
        stages["draw"] += t1 - t0
        stages["encode"] += clock() - t1
        shown(k)


def _second_slot(view, character, studio):
    """``(view, renderer)`` of a second offscreen context of ``view``'s size (the ``studio``'s
    second stage if there is one), or None with the reason in the log (the export then draws
    with one GL thread).  Leaves ``view`` current."""
    from olga.render import offscreen
    from olga.render.renderer import Renderer

    other = None
    width, height = view.framebuffer.width, view.framebuffer.height
    try:
        if studio is not None:
            return studio.stage(character, width, height, slot=1)
        other = offscreen.OffscreenView(width, height)
        return other, Renderer(character)
    except Exception as exc:  # noqa: BLE001 - the export goes on with one context
        _log.warning("video export: no second GL context (%s: %s); drawing with one",
                     type(exc).__name__, exc)
        if other is not None:
            with contextlib.suppress(Exception):
                other.release()
        return None
    finally:
        view.make_current()


class _Stopped(RuntimeError):
    """Another GL thread of the export failed (its error is the one raised)."""


class _Turns:
    """The order the GL threads issue their frames' drawing in: drawn frame ``d`` is issued
    after drawn frame ``d - 1`` (each context then rasterises while the other one issues)."""

    def __init__(self) -> None:
        self.issued = -1
        self.error: BaseException | None = None  # the first error of a GL thread
        self.stopped = False
        self.cv = threading.Condition()

    def wait(self, d: int) -> None:
        with self.cv:
            while self.issued != d - 1:
                if self.stopped:
                    raise _Stopped("the export was stopped")
                self.cv.wait(0.2)

    def done(self, d: int) -> None:
        with self.cv:
            self.issued = d
            self.cv.notify_all()

    def stop(self, error: BaseException | None = None) -> None:
        with self.cv:
            if error is not None and self.error is None and not isinstance(error, _Stopped):
                self.error = error
            self.stopped = True
            self.cv.notify_all()


class PipelinedFrames:
    """The pipelined frame loop's drawing and encoding, fed frame by frame with :meth:`put`
    (by :func:`render_session` and by the sentence-by-sentence ``olga.video.streamed.Mp4Stream``,
    so both give the same pixels).

    The calling thread ticks the session and hands each frame's vertices over; it computes the
    normals of a pose new to the GL thread that gets it while GL threads
    (:class:`olga.render.glthread.GLThread`, ``contexts`` of them, 2 by default, each with its
    own offscreen context, renderer and kept picture: :class:`olga.render.readback.ExportSlot`)
    upload, draw, rasterise and read back the frames dealt to them in turn, and an encoder
    thread (:class:`olga.render.readback.OrderedEncoder`) encodes them strictly in frame order.
    llvmpipe finishes every scene queued in a context before one of its pictures is read back,
    so one context cannot issue frame k+1 while it rasterises frame k; two can
    (docs/rendering.md).  A held pose (the vertices and the camera as in the frame before) is
    not drawn: the encoder repeats the picture before.  A second context that cannot be made
    leaves one (the reason in the log).  ``studio``: an ``olga.video.studio.Studio`` whose
    second stage is used (and kept); otherwise the second view is made and released here.

    ``view`` (current on the calling thread) and ``renderer`` are the caller's; while the
    frames are drawn the view's context is current on a GL thread, and :meth:`close` or
    :meth:`abort` make it current on the calling thread again.

    ``stages``: seconds per stage on the calling thread (``normals``, ``handoff``: waiting for
    a GL thread to take the frame), summed over the GL threads (``upload``, ``turn_wait``,
    ``draw`` (with the rasterising: ``readback`` and ``copy`` are parts of it), ``gl_cpu``:
    their CPU time, with llvmpipe's vertex shading and binning, not its rasteriser threads')
    and on the encoder thread (``thread_convert``, ``thread_encode``, ``thread_cpu``: its CPU
    time, not x264's own threads'); ``queue_wait``: the puts waiting for the encoder;
    ``drawn_area``: the shares of the view drawn, summed; ``contexts``."""

    def __init__(self, character, view, renderer, writer, *, contexts: int = 2, studio=None):
        from olga.render.glthread import GLThread
        from olga.render.readback import ExportSlot, OrderedEncoder

        self.character = character
        self.view = view
        self.studio = studio
        pairs = [(view, renderer)]
        if contexts > 1:
            extra = _second_slot(view, character, studio)
            if extra is not None:
                pairs.append(extra)
        self.slots = [ExportSlot(v, r) for v, r in pairs]
        n = len(self.slots)
        self.stages: dict[str, float] = {"normals": 0.0, "handoff": 0.0, "contexts": float(n)}
        self._slot_ms = [dict.fromkeys(("upload", "turn_wait", "draw", "readback", "copy",
                                        "gl_cpu", "drawn_area"), 0.0) for _ in range(n)]
        self.frames = 0  # frames put
        self._drawn = 0  # frames drawn (dealt to the GL threads in turn)
        self._last_vertices = None
        self._last_view: tuple | None = None
        self._held: list = [None] * n  # the vertices each slot's renderer has
        self._normals_of: tuple = (None, None)  # the last vertices whose normals were computed
        self._turns = _Turns()
        self.encoder = OrderedEncoder(writer, ahead=2 * n + 2)
        self._threads: list[GLThread] = []
        try:
            for i, slot in enumerate(self.slots):
                self._threads.append(GLThread(slot.view.context, name=f"olga-draw-{i}"))
        except BaseException:
            self.abort()
            raise

    def put(self, k: int, vertices, camera) -> None:
        """Frame ``k`` (the next one) shows ``vertices (n, 3)`` from ``camera`` (copied: the
        session may move its camera while the frame is drawn)."""
        if k != self.frames:
            raise OlgaError(f"frame {k} put after frame {self.frames - 1}: frames go in order")
        clock = time.perf_counter
        view_key = (id(camera), repr(camera.as_dict()))
        with self._own_errors():
            if (vertices is not self._last_vertices or view_key != self._last_view
                    or not self._drawn):
                t0 = clock()
                i = self._drawn % len(self.slots)
                fresh = vertices is not self._held[i]
                normals = None
                if fresh:
                    if self._normals_of[0] is not vertices:
                        self._normals_of = (vertices, self.character.normals(vertices))
                    normals = self._normals_of[1]
                t1 = clock()
                self._threads[i].submit(functools.partial(
                    self._draw, i, self._drawn, k, vertices if fresh else None, normals,
                    camera.copy()))
                self.stages["normals"] += t1 - t0
                self.stages["handoff"] += clock() - t1
                self._held[i] = vertices
                self._last_vertices, self._last_view = vertices, view_key
                self._drawn += 1
            else:
                self.encoder.put(k, None)  # a held pose: the last picture again
        self.frames = k + 1

    def _draw(self, i: int, d: int, k: int, vertices, normals, camera) -> None:
        """On GL thread ``i``: drawn frame ``d`` (video frame ``k``), issued after drawn frame
        ``d - 1``."""
        clock = time.perf_counter
        slot, ms = self.slots[i], self._slot_ms[i]
        cpu = time.thread_time()
        try:
            t0 = clock()
            if vertices is not None:
                slot.upload(vertices, normals)
            t1 = clock()
            self._turns.wait(d)
            t2 = clock()
            share = slot.draw(camera, issued=functools.partial(self._turns.done, d))
            t3 = clock()
            slot.start_read()
            t4 = clock()
            frame = slot.finish_read()  # waits for the rasterising
            t5 = clock()
            self.encoder.put(k, frame)
        except BaseException as exc:
            self._turns.stop(exc)
            raise
        ms["upload"] += t1 - t0
        ms["turn_wait"] += t2 - t1
        ms["draw"] += t5 - t2
        ms["readback"] += t4 - t3
        ms["copy"] += t5 - t4
        ms["gl_cpu"] += time.thread_time() - cpu  # this thread's CPU (llvmpipe's front end too)
        ms["drawn_area"] += share

    def close(self) -> None:
        """Wait until every frame put is encoded, stop the threads, give the view's context
        back to the calling thread.  The writer is left open (audio and closing are the
        caller's).  On an error everything is stopped (as by :meth:`abort`) and it is raised."""
        try:
            with self._own_errors():
                for slot, gl in zip(self.slots, self._threads, strict=True):
                    gl.call(slot.release_buffers)
                self.encoder.close(self.frames)
                threads, self._threads = self._threads, []
                for gl in reversed(threads):
                    gl.close()
        except BaseException:
            self.abort()
            raise
        self._release()
        for ms in self._slot_ms:  # summed over the GL threads
            for name, sec in ms.items():
                self.stages[name] = self.stages.get(name, 0.0) + sec
        for name, msec in self.encoder.ms.items():
            self.stages[name if name == "queue_wait" else f"thread_{name}"] = msec / 1000.0

    def abort(self) -> None:
        """Stop the threads without encoding the rest, free what was made here."""
        self._turns.stop()
        with contextlib.suppress(BaseException):
            self.encoder.abort()
        threads, self._threads = self._threads, []
        for gl in reversed(threads):
            with contextlib.suppress(BaseException):
                gl.close(drop=True)
        self._release()

    @contextlib.contextmanager
    def _own_errors(self) -> Iterator[None]:
        """A GL thread that stops because the other one failed raises a RuntimeError: the
        first thread's own error is raised instead of that echo."""
        try:
            yield
        except RuntimeError:
            if self._turns.error is not None:
                raise self._turns.error from None
            raise

    def _release(self) -> None:
        for slot in self.slots:
            with contextlib.suppress(Exception):
                slot.view.make_current()
                slot.release_buffers()
        if self.studio is None:  # the second view was made here (else the studio keeps it)
            for slot in self.slots[1:]:
                with contextlib.suppress(Exception):
                    slot.view.make_current()
                    slot.renderer.release()
                with contextlib.suppress(Exception):
                    slot.view.release()
        self.slots = self.slots[:1]
        self.view.make_current()


def _pipelined(frames, renderer, view, camera_of, writer, stages, shown,
               contexts: int = 2, frames_done: Callable[[], None] | None = None) -> None:
    """The frame loop of :func:`frame_images` through :class:`PipelinedFrames` (``stages``:
    its stages, with ``tick`` (this thread's ticking of the session) and ``drain`` (the wait
    for the last frames at the end)).  ``frames_done()`` runs once the last frame is put,
    before the wait for the last frames to be drawn and encoded."""
    clock = time.perf_counter
    pipe = PipelinedFrames(frames.session.require_character(), view, renderer, writer,
                           contexts=contexts, studio=current_studio())
    tick = 0.0
    try:
        t_tick = clock()
        for k, _t, vertices in frames:
            tick += clock() - t_tick
            pipe.put(k, vertices, camera_of())
            shown(k)
            t_tick = clock()
        if frames_done is not None:
            frames_done()
        t0 = clock()
        pipe.close()
        stages["drain"] = clock() - t0
    except BaseException:
        pipe.abort()
        raise
    stages.update(tick=tick, **pipe.stages)


def render_still(path, image: np.ndarray, duration: float, *, soundtrack=None,
                 fps: float = DEFAULT_FPS, progress: bool | None = None) -> VideoInfo:
    """An MP4 showing ``image (h, w, 3) uint8`` for ``frame_count(duration, fps)`` frames, with
    ``soundtrack`` (padded to the video's length).  No GL is needed; same timing contract and
    atomic writing as :func:`render_session`."""
    path = check_output(path)
    fps = check_fps(fps)
    image = np.ascontiguousarray(image, dtype=np.uint8)
    if image.ndim != 3 or image.shape[2] != 3:
        raise OlgaError(f"a still must be an (h, w, 3) uint8 image, got shape {image.shape}")
    height, width = check_size(image.shape[1], image.shape[0])[::-1]
    duration = float(duration)
    if not (math.isfinite(duration) and duration > 0):
        raise OlgaError(f"video duration must be a positive number of seconds, got {duration!r}")
    frames = frame_count(duration, fps)
    sample_rate = soundtrack.sample_rate if soundtrack is not None and soundtrack.clips else None
    started = time.perf_counter()
    audio_duration = 0.0
    with Mp4Output(path, width, height, fps, sample_rate) as mp4:
        for _ in range(frames):
            mp4.write(image)
        audio = None
        if sample_rate:
            audio = soundtrack.mix(frames / fps)
            audio_duration = len(audio) / sample_rate
        mp4.finish(audio)
    return VideoInfo(path, frames, fps, width, height, frames / fps, audio_duration,
                     soundtrack.end if sample_rate else 0.0, sample_rate,
                     time.perf_counter() - started, path.stat().st_size)
