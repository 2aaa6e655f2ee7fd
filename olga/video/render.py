"""Rendering to MP4: a session frame by frame (:func:`render_session`) or a still picture
(:func:`render_still`), both through the one atomic writer (``olga.video.encode.Mp4Output``).

:func:`frame_images` is the frame loop: the one renderer (``olga.render.renderer.Renderer``)
draws each frame of :class:`~olga.video.frames.SessionFrames` into an offscreen (EGL) view, and
draws again only when the vertices or the camera changed.  Sizes in pixels, times in seconds.
"""

from __future__ import annotations

import contextlib
import functools
import math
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
                   before_frame=None, pipeline: bool = True) -> VideoInfo:
    """Render ``session`` (on a :class:`ManualClock` at 0, as made by ``manual_session``)
    into an MP4 at ``path``, with ``soundtrack`` (an ``olga.video.Soundtrack``) as its audio.

    ``duration``: seconds to render; by default until the soundtrack has ended and the session
    is idle (see ``olga.video``).  ``camera``: an ``olga.render.camera.Camera``, the
    session's camera, or the "face" preset.  ``before_frame(session, k)`` runs before each
    frame is ticked (e.g. to pump a Tcl event loop).  The frames are :class:`SessionFrames`.
    ``pipeline``: read back through pixel-pack buffers and encode on a thread while the next
    frame is drawn (:class:`olga.render.readback.FramePipeline`); False runs the stages one
    after the other (:func:`frame_images`; the baseline of ``olga bench export``; the same
    pixels).  Returns a :class:`VideoInfo`; ``extra["stages_ms"]`` has the time per stage.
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

            if pipeline:
                _pipelined(frames, renderer, view, camera_of, mp4.writer, stages, shown)
            else:
                _serial(frames, renderer, view, camera_of, mp4, stages, shown)
            if bar is not None:
                bar.close()
            video_duration = frames.count / fps
            sound_end = audio_duration = 0.0
            audio, rate = None, None
            if soundtrack is not None and soundtrack.clips:
                rate = soundtrack.sample_rate
                audio = soundtrack.mix(video_duration)
                sound_end, audio_duration = soundtrack.end, len(audio) / rate
            mp4.finish(audio, rate)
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
    info.extra["stages_ms"] = {name: round(1000.0 * sec, 1) for name, sec in stages.items()}
    if drawn_area is not None:  # the mean share of the view drawn again, per frame
        info.extra["drawn_share"] = round(drawn_area / max(frames.count, 1), 3)
    info.extra["pipeline"] = bool(pipeline)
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


def _pipelined(frames, renderer, view, camera_of, writer, stages, shown) -> None:
    """The frame loop of :func:`frame_images` with the stages of consecutive frames overlapped:
    this thread ticks the session, deforms and computes the normals of frame k+1 while a GL
    thread (:class:`olga.render.glthread.GLThread`, the view's context current there) uploads,
    draws and rasterises frame k and reads it back, and frame k-1 is encoded on the encoder
    thread (:class:`olga.render.readback.FramePipeline`).  ``stages``: seconds per stage on
    this thread (``tick``, ``normals``, ``handoff``: waiting for the GL thread to take the
    frame), on the GL thread (``upload``, ``draw`` (with the rasterising: ``readback`` and
    ``copy`` are parts of it), ``queue_wait``) and on the encoder thread (``thread_*``);
    ``drawn_area``: the shares of the view drawn, summed (only what changed is drawn again:
    ``Renderer.draw(changes_only=True)``)."""
    from olga.render.glthread import GLThread
    from olga.render.readback import FramePipeline

    clock = time.perf_counter
    character = frames.session.require_character()
    stages.update(tick=0.0, normals=0.0, handoff=0.0)
    gl_ms = {"upload": 0.0, "draw": 0.0, "drawn_area": 0.0}

    kept = [False]  # the framebuffer holds the renderer's last picture

    def draw(vertices, normals, cam) -> None:
        t0 = clock()
        if vertices is not None:
            renderer.update(vertices, normals)
        t1 = clock()
        fb = view.framebuffer
        fb.bind()
        # only what moved is drawn again (the mouth, while she speaks): the same pixels
        rect = renderer.draw(cam, fb.width, fb.height, keep_picture=True,
                             changes_only=kept[0])
        kept[0] = True
        if rect is not None:
            fb.resolve(rect)
        pipe.submit()
        area = rect[2] * rect[3] if rect is not None else 0
        gl_ms["upload"] += t1 - t0
        gl_ms["draw"] += clock() - t1
        gl_ms["drawn_area"] += area / (fb.width * fb.height)

    with GLThread(view.context) as gl:
        pipe = gl.call(lambda: FramePipeline(writer, view.framebuffer))
        try:
            last_vertices, last_view, drawn = None, None, False
            t_tick = clock()
            for k, _t, vertices in frames:
                t0 = clock()
                stages["tick"] += t0 - t_tick
                cam = camera_of()
                view_key = (id(cam), repr(cam.as_dict()))
                if vertices is not last_vertices or view_key != last_view or not drawn:
                    fresh = vertices is not last_vertices
                    normals = character.normals(vertices) if fresh else None
                    t1 = clock()
                    # the camera as it is now: the session may move it while this frame is drawn
                    gl.submit(functools.partial(draw, vertices if fresh else None, normals,
                                                cam.copy()))
                    stages["normals"] += t1 - t0
                    stages["handoff"] += clock() - t1
                    last_vertices, last_view, drawn = vertices, view_key, True
                else:
                    gl.submit(pipe.repeat)  # a held pose: the last image again
                shown(k)
                t_tick = clock()
            t0 = clock()
            gl.call(pipe.close)
            stages["drain"] = clock() - t0
        except BaseException:
            with contextlib.suppress(BaseException):
                gl.close(drop=True)
                pipe.abort()  # the context is current here again
            raise
    stages.update(gl_ms)  # drawn_area: the shares of the view drawn, summed over the frames
    for name, ms in pipe.ms.items():  # readback and copy on the GL thread; convert, encode
        stages[name if name not in ("convert", "encode") else f"thread_{name}"] = ms / 1000.0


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
