"""Video export: a session rendered offscreen, frame by frame, into an H.264 + AAC MP4.

Timing contract (also in docs/video.md)
---------------------------------------

- Frame ``k`` shows the state at exactly ``t = k / fps``: the session runs on a
  :class:`~olga.anim.clock.ManualClock` and every frame is ``session.tick(k / fps)``, the same
  ``Session`` path as the live window (only the clock differs).  The video stream's time base is
  ``1 / fps``, so frame ``k`` has ``pts = k`` and is presented at ``k / fps`` in any player.
- Audio sample ``i`` of a clip started at session time ``s`` sounds at ``s + i / sample_rate``.
  Speech said at ``t = 0`` therefore starts with the first frame.
- Length: ``D = max(end of the audio, end of the motion)`` (the motion ends when the session is
  idle, e.g. after the speech tracks have faded out); the video has
  ``frames = ceil(D * fps)`` frames (at least 1) and lasts ``frames / fps``; the audio is padded
  with silence to that same length, so both streams end together (within one AAC frame of
  1024 samples in the container, ~46 ms at 22 050 Hz; decoders trim to the exact length).
- Video: H.264 (libx264), yuv420p (so width and height must be even), CRF 18, ``+faststart``.
  Audio: AAC, mono, at the speech sample rate (eSpeak: 22 050 Hz), 96 kbit/s.

The file is written to a temporary file in the target folder and renamed at the end, so a
failed or interrupted export never leaves a half-written MP4 under the requested name.

Entry points: :func:`export_mp4` (text -> MP4, used by ``olga say -o out.mp4`` and the demo),
:func:`render_session` (any prepared session plus a :class:`Soundtrack` -> MP4, used by
``olga render SCRIPT.tcl -o out.mp4`` and the intelligibility test), :class:`Soundtrack`
(audio clips placed on the session's time line).

PyAV and the GL stack are imported only when a video is made.
"""

from __future__ import annotations

import math
import os
import sys
import time
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import numpy as np

from olga.errors import MissingDependency, OlgaError
from olga.fileio import AtomicOutput

DEFAULT_FPS = 30.0
DEFAULT_SIZE = (640, 480)
#: x264 constant rate factor (lower is better; 18 is visually lossless for this material)
CRF = 18
AUDIO_BITRATE = 96_000
#: seconds of animation after which a session that never goes idle is cut
DEFAULT_LIMIT = 600.0
#: exports with at least this many frames show a progress bar on a TTY
PROGRESS_MIN_FRAMES = 90


def _av():
    try:
        import av
    except ImportError as exc:  # pragma: no cover - the venv has it
        raise MissingDependency("PyAV (python package 'av')", "pip install av") from exc
    return av


# ---------------------------------------------------------------------------- audio


@dataclass
class Soundtrack:
    """Mono audio clips placed on the session's time line; mixed into one track on export.

    ``add(samples, sample_rate, start)`` puts a clip (``(k,) int16`` or float in [-1, 1]) at
    ``start`` seconds; clips at other sample rates than the first are an error (resampling is
    not this module's job).
    """

    sample_rate: int | None = None
    clips: list[tuple[float, np.ndarray]] = field(default_factory=list)

    def add(self, samples, sample_rate: int, start: float = 0.0) -> None:
        sample_rate = int(sample_rate)
        if self.sample_rate is None:
            self.sample_rate = sample_rate
        elif sample_rate != self.sample_rate:
            raise OlgaError(f"soundtrack at {self.sample_rate} Hz cannot take a clip at "
                            f"{sample_rate} Hz")
        if not (math.isfinite(start) and start >= 0):
            raise OlgaError(f"a clip must start at a time >= 0 s, got {start!r}")
        x = np.asarray(samples)
        x = x.astype(np.float32) / 32768.0 if x.dtype == np.int16 else x.astype(np.float32)
        if x.ndim != 1:
            raise OlgaError(f"a soundtrack clip must be mono (k,) samples, got shape {x.shape}")
        self.clips.append((float(start), x))

    def add_utterance(self, utterance, start: float = 0.0) -> None:
        self.add(utterance.samples, utterance.sample_rate, start)

    @property
    def end(self) -> float:
        """When the last clip ends (0 for no clips), seconds."""
        if not self.clips or not self.sample_rate:
            return 0.0
        return max(s + len(x) / self.sample_rate for s, x in self.clips)

    def mix(self, duration: float) -> np.ndarray:
        """``(round(duration * sample_rate),) float32``: every clip at its place (summed,
        clipped to [-1, 1]), silence elsewhere."""
        sr = self.sample_rate or 22050
        n = int(round(duration * sr))
        out = np.zeros(n, np.float32)
        for start, x in self.clips:
            i0 = int(round(start * sr))
            if i0 >= n:
                continue
            k = min(len(x), n - i0)
            out[i0:i0 + k] += x[:k]
        return np.clip(out, -1.0, 1.0)


# ---------------------------------------------------------------------------- the encoder


class Mp4Writer:
    """H.264 yuv420p video + optional AAC mono audio into one MP4 with PyAV.

    ``write(image)`` takes ``(height, width, 3) uint8`` RGB frames in order (frame ``k`` gets
    ``pts = k`` in a ``1 / fps`` time base); ``write_audio(samples)`` the whole ``(k,) float32``
    track once; ``close()`` flushes both encoders.
    """

    def __init__(self, path, width: int, height: int, fps: float, sample_rate: int | None = None):
        av = _av()
        self.path = Path(path)
        self.rate = Fraction(fps).limit_denominator(1001000)
        self.container = av.open(str(self.path), mode="w", format="mp4",
                                 options={"movflags": "+faststart"})
        self.video = self.container.add_stream("libx264", rate=self.rate)
        self.video.width, self.video.height = int(width), int(height)
        self.video.pix_fmt = "yuv420p"
        self.video.options = {"crf": str(CRF), "preset": "veryfast"}
        # say how the pixels were made: swscale's default RGB -> YUV is the BT.601 matrix,
        # limited range; the renderer's RGB is sRGB (BT.709 primaries, sRGB transfer).  Without
        # the tags players guess BT.709 for HD sizes and shift the colours.
        cc = self.video.codec_context
        cc.colorspace, cc.color_range = 6, 1  # AVCOL_SPC_SMPTE170M, AVCOL_RANGE_MPEG
        cc.color_primaries, cc.color_trc = 1, 13  # AVCOL_PRI_BT709, AVCOL_TRC_IEC61966_2_1
        self.audio = None
        if sample_rate:
            self.audio = self.container.add_stream("aac", rate=int(sample_rate))
            self.audio.layout = "mono"
            self.audio.bit_rate = AUDIO_BITRATE
            self.audio.time_base = Fraction(1, int(sample_rate))
        self.frames = 0

    def write(self, image: np.ndarray) -> None:
        av = _av()
        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(image), format="rgb24")
        self.encode_frame(frame.reformat(format="yuv420p"))

    def encode_frame(self, frame) -> None:
        """Encode a yuv420p ``av.VideoFrame`` as the next frame (``pts`` is set here)."""
        frame.pts = self.frames
        self.frames += 1
        for packet in self.video.encode(frame):
            self.container.mux(packet)

    def write_audio(self, samples: np.ndarray) -> None:
        if self.audio is None:
            raise OlgaError("this MP4 was opened without an audio stream")
        encode_audio(self.container, self.audio, samples)

    def close(self) -> None:
        for stream in (self.video, self.audio):
            if stream is not None:
                for packet in stream.encode(None):
                    self.container.mux(packet)
        self.container.close()

    def abort(self) -> None:
        try:
            self.container.close()
        except Exception:  # noqa: BLE001 - already failing; the temp file is removed anyway
            pass


def encode_audio(container, stream, samples: np.ndarray) -> None:
    """Encode ``samples (k,) float32`` mono into the audio ``stream`` of ``container``, sample 0
    at pts 0, in frames of the codec's size (1024 for AAC); the encoder is not flushed."""
    av = _av()
    size = stream.codec_context.frame_size or 1024
    x = np.asarray(samples, np.float32)
    sr = stream.rate
    for i in range(0, len(x), size):
        chunk = x[i:i + size]
        frame = av.AudioFrame.from_ndarray(chunk.reshape(1, -1), format="fltp", layout="mono")
        frame.sample_rate = sr
        frame.pts = i
        frame.time_base = Fraction(1, sr)
        for packet in stream.encode(frame):
            container.mux(packet)


# ---------------------------------------------------------------------------- progress


class Progress:
    """A one-line progress bar on stderr: ``[#####-----]  48%  130/270 frames  95 fps  1.5 s``."""

    def __init__(self, total: int, label: str = "rendering", stream=None, width: int = 30,
                 unit: str = "frames"):
        self.total, self.label, self.width, self.unit = max(int(total), 1), label, width, unit
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()
        self._last = -1.0

    def update(self, done: int, force: bool = False) -> None:
        now = time.perf_counter()
        if not force and now - self._last < 0.1 and done < self.total:
            return
        self._last = now
        frac = done / self.total
        elapsed = now - self.t0
        rate = done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - done) / rate if rate > 0 else 0.0
        bar = "#" * int(round(frac * self.width))
        self.stream.write(f"\r{self.label} [{bar:<{self.width}}] {frac:4.0%} "
                          f"{done}/{self.total} {self.unit}  {rate:5.0f}/s  ETA {eta:4.1f} s ")
        self.stream.flush()

    def close(self) -> None:
        self.update(self.total, force=True)
        self.stream.write("\n")
        self.stream.flush()


def _want_progress(progress, frames: int) -> bool:
    if progress is not None:
        return bool(progress)
    return frames >= PROGRESS_MIN_FRAMES and sys.stderr.isatty()


# ---------------------------------------------------------------------------- rendering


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


def frame_count(duration: float, fps: float) -> int:
    """``ceil(duration * fps)`` frames (at least 1): frame ``k`` is at ``k / fps``, so the last
    frame is at or after ``duration - 1 / fps`` and the video covers the whole duration."""
    return max(1, int(math.ceil(duration * fps - 1e-9)))


def check_size(width: int, height: int) -> tuple[int, int]:
    width, height = int(width), int(height)
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise OlgaError(f"video size {width}x{height}: each side must be within 16..8192 pixels")
    if width % 2 or height % 2:
        raise OlgaError(f"video size {width}x{height}: H.264 in yuv420p needs an even width and "
                        "height")
    return width, height


def check_fps(fps: float) -> float:
    fps = float(fps)
    if not (math.isfinite(fps) and 1.0 <= fps <= 240.0):
        raise OlgaError(f"fps {fps!r}: must be within 1..240 frames per second")
    return fps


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


def motion_end(session, start: float = 0.0, limit: float = DEFAULT_LIMIT) -> float:
    """When the session goes idle (no moving channel, no callback due), seconds; ``start``
    if it is idle already.  Callbacks may start new motion, so this is only a first estimate;
    :func:`render_session` keeps rendering while the session is busy."""
    end = start
    if session.mixer is not None:
        nxt = session.mixer.next_change(start)
        if nxt is not None:
            end = max(end, nxt)
    pending = session.pending()
    if pending:
        end = max(end, pending[-1][0])
    return min(end, start + limit)


class SessionFrames:
    """The one loop that drives a session offline: frame ``k`` is ``session.tick(k / fps)``.

    ``session`` must be on a :class:`~olga.anim.clock.ManualClock` at 0 (as made by
    :func:`manual_session`); its clock is set to ``fps``.  Iterating yields ``(k, t, vertices)``
    with ``t = clock.frame(k) = k / fps`` exactly and ``vertices (n, 3) float32`` what the tick
    returned; ``before_frame(session, k)`` runs before each tick (e.g. to pump a Tcl event loop).

    How many frames: ``frame_count(duration, fps)`` for a given ``duration``; by default until
    ``soundtrack`` has ended and the session is idle (see the module docstring).  ``planned`` is
    the current estimate (it grows when a callback starts new motion or sound), ``count`` the
    frames yielded so far.  A session still busy after ``limit`` seconds is cut there, with a
    message on stderr naming ``label``.  Used by :func:`render_session` (video) and
    ``olga.export`` (animation files), so both see the same frames.
    """

    def __init__(self, session, fps: float = DEFAULT_FPS, *, soundtrack: Soundtrack | None = None,
                 duration: float | None = None, limit: float = DEFAULT_LIMIT, before_frame=None,
                 label: str = "video"):
        from olga.anim.clock import ManualClock

        self.fps = check_fps(fps)
        self.session = session
        self.soundtrack = soundtrack
        self.limit = float(limit)
        self.before_frame = before_frame
        self.label = label
        session.require_character()
        clock = session.clock
        if not isinstance(clock, ManualClock):
            raise OlgaError("render_session needs a session on a ManualClock (frame k at k / fps)")
        clock.fps = self.fps
        t0 = clock.now()
        if t0 != 0.0:
            raise OlgaError(f"render_session starts at t = 0, but the session clock is at {t0:g} s")
        self.clock = clock
        self.fixed = duration is not None
        if self.fixed:
            duration = float(duration)
            if not (math.isfinite(duration) and duration > 0):
                raise OlgaError(f"video duration must be a positive number of seconds, got "
                                f"{duration!r}")
        else:
            audio_end = soundtrack.end if soundtrack is not None else 0.0
            duration = max(audio_end, motion_end(session, 0.0, self.limit))
        self.planned = frame_count(duration, self.fps)
        self.count = 0

    def __iter__(self):
        session, fps = self.session, self.fps
        k = 0
        while True:
            if self.before_frame is not None:
                self.before_frame(session, k)
            t = self.clock.frame(k)
            yield k, t, session.tick(t)
            k += 1
            self.count = k
            if k >= self.planned:
                if self.fixed:
                    return
                if k / fps >= self.limit:
                    sys.stderr.write(f"{self.label}: still busy after {self.limit:g} s of "
                                     "animation; the video stops there\n")
                    return
                # a callback started new motion or sound: keep going until both have ended
                sound_end = self.soundtrack.end if self.soundtrack is not None else 0.0
                if session.busy(k / fps) or k < frame_count(sound_end, fps):
                    self.planned = max(k + 1, frame_count(sound_end, fps))
                    continue
                return


def render_session(session, path, *, soundtrack: Soundtrack | None = None,
                   duration: float | None = None, fps: float = DEFAULT_FPS,
                   width: int = DEFAULT_SIZE[0], height: int = DEFAULT_SIZE[1], camera=None,
                   progress: bool | None = None, limit: float = DEFAULT_LIMIT,
                   before_frame=None, pipeline: bool = True) -> VideoInfo:
    """Render ``session`` (on a :class:`ManualClock` at 0, as made by :func:`manual_session`)
    into an MP4 at ``path``, with ``soundtrack`` as its audio.

    ``duration``: seconds to render; by default until the soundtrack has ended and the session
    is idle (see the module docstring).  ``camera``: an ``olga.render.camera.Camera``, the
    session's camera, or the "face" preset.  ``before_frame(session, k)`` runs before each
    frame is ticked (e.g. to pump a Tcl event loop).  The frames are :class:`SessionFrames`.
    ``pipeline``: read back through pixel-pack buffers and encode on a thread while the next
    frame is drawn (:class:`olga.render.readback.FramePipeline`); False runs the stages one
    after the other (the baseline of ``olga bench export``; the same pixels).  Returns a
    :class:`VideoInfo`; ``extra["stages_ms"]`` has the time spent per stage.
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

    out = AtomicOutput(path, suffix=".mp4")
    tmp = out.tmp
    sample_rate = soundtrack.sample_rate if soundtrack is not None and soundtrack.clips else None
    bar = None
    started = time.perf_counter()
    writer = None
    view = renderer = pipe = None
    clock = time.perf_counter
    stages = {"tick": 0.0, "normals_upload": 0.0, "draw": 0.0}
    try:
        writer = Mp4Writer(tmp, width, height, fps, sample_rate)
        view = offscreen.OffscreenView(width, height)
        renderer = Renderer(character)
        if pipeline:
            from olga.render.readback import FramePipeline

            pipe = FramePipeline(writer, view.framebuffer)
        vertices = session.tick(0.0)
        fallback = Camera.preset("face", character, vertices, width / height)
        if _want_progress(progress, frames.planned):
            bar = Progress(frames.planned, f"{path.name}")
        last_vertices, last_view, drawn = None, None, False
        t_tick = clock()
        for k, _t, vertices in frames:
            t0 = clock()
            stages["tick"] += t0 - t_tick
            # the session's camera may be moved or replaced by the script (olga::camera)
            cam = camera or session.camera or fallback
            view_key = (id(cam), repr(cam.as_dict()))
            if vertices is not last_vertices or view_key != last_view or not drawn:
                if vertices is not last_vertices:
                    renderer.update(vertices, character.normals(vertices))
                t1 = clock()
                if pipe is None:
                    image = view.render(renderer, cam)
                    t2 = clock()
                    writer.write(image)
                    stages["encode"] = stages.get("encode", 0.0) + clock() - t2
                    t1 += clock() - t2  # "draw" below: drawing and reading back only
                else:
                    view.make_current()
                    fb = view.framebuffer
                    fb.bind()
                    renderer.draw(cam, fb.width, fb.height)
                    fb.resolve()
                    pipe.submit()
                stages["normals_upload"] += t1 - t0
                stages["draw"] += clock() - t1
                last_vertices, last_view, drawn = vertices, view_key, True
            elif pipe is None:
                t2 = clock()
                writer.write(image)
                stages["encode"] = stages.get("encode", 0.0) + clock() - t2
            else:
                pipe.repeat()
            if bar is not None:
                bar.total = max(bar.total, frames.planned)
                bar.update(k + 1)
            t_tick = clock()
        if pipe is not None:
            t0 = clock()
            pipe.close()
            stages["drain"] = clock() - t0
            for name, ms in pipe.ms.items():  # convert and encode ran on the encoder thread
                stages[name if name not in ("convert", "encode") else f"thread_{name}"] = ms / 1000.0
            pipe = None
        if bar is not None:
            bar.close()
        video_duration = frames.count / fps
        speech = 0.0
        audio_duration = 0.0
        if sample_rate:
            mixed = soundtrack.mix(video_duration)
            writer.write_audio(mixed)
            speech = soundtrack.end
            audio_duration = len(mixed) / sample_rate
        writer.close()
        writer = None
        if not sample_rate and soundtrack is not None and soundtrack.clips:
            # the sound came during the rendering (a script's olga::say): mux it in now
            sample_rate = soundtrack.sample_rate
            mixed = soundtrack.mix(video_duration)
            speech, audio_duration = soundtrack.end, len(mixed) / sample_rate
            with_audio = tmp[:-4] + ".a.mp4"
            try:
                add_audio(tmp, with_audio, mixed, sample_rate)
                os.replace(with_audio, tmp)
            finally:
                if os.path.exists(with_audio):
                    os.unlink(with_audio)
        out.commit()
    except BaseException:
        if pipe is not None:
            view.make_current()
            pipe.abort()
        if writer is not None:
            writer.abort()
        out.discard()
        raise
    finally:
        if renderer is not None:
            view.make_current()
            renderer.release()
        if view is not None:
            view.release()
    info = VideoInfo(path, frames.count, fps, width, height, video_duration, audio_duration,
                     speech, sample_rate, time.perf_counter() - started, path.stat().st_size)
    info.extra["stages_ms"] = {name: round(1000.0 * s, 1) for name, s in stages.items()}
    info.extra["pipeline"] = bool(pipeline)
    return info


def add_audio(video_only, out, samples: np.ndarray, sample_rate: int) -> None:
    """Copy the H.264 stream of the MP4 ``video_only`` into ``out`` (no re-encoding) and add
    ``samples (k,) float32`` as its AAC audio, starting with the first frame."""
    av = _av()
    with av.open(str(video_only)) as src:
        vin = src.streams.video[0]
        dst = av.open(str(out), mode="w", format="mp4", options={"movflags": "+faststart"})
        try:
            vout = dst.add_stream_from_template(vin)
            aout = dst.add_stream("aac", rate=int(sample_rate))
            aout.layout = "mono"
            aout.bit_rate = AUDIO_BITRATE
            for packet in src.demux(vin):
                if packet.dts is None:  # the demuxer's flush packet
                    continue
                packet.stream = vout
                dst.mux(packet)
            encode_audio(dst, aout, samples)
            for packet in aout.encode(None):
                dst.mux(packet)
        finally:
            dst.close()


# ---------------------------------------------------------------------------- text to video


def manual_session(character=None, fps: float = DEFAULT_FPS):
    """A :class:`~olga.session.Session` on a :class:`ManualClock` at 0, with ``character``
    (a Character, a file name, or None for ``olga.paths.default_character()``) on stage."""
    from olga import paths
    from olga.anim.clock import ManualClock
    from olga.session import Session

    session = Session(clock=ManualClock(fps=check_fps(fps)))
    if character is None or isinstance(character, (str, os.PathLike)):
        file = Path(character).expanduser() if character is not None else paths.default_character()
        if not file.exists():
            raise OlgaError(f"{file}: no such character file")
        session.load(file)
    else:
        session.set_character(character)
    return session


def export_mp4(text: str | None = None, path=None, *, fps: float = DEFAULT_FPS, width: int = DEFAULT_SIZE[0],
               height: int = DEFAULT_SIZE[1], character=None, voice: str = "en", rate: int = 175,
               pitch: int = 50, model: str = "rules", ssml: bool = False, utterance=None,
               tracks=None, camera: str | object = "face", progress: bool | None = None,
               session=None, setup=None, tail: float = 0.0, pipeline: bool = True) -> VideoInfo:
    """Say ``text`` into an MP4 at ``path``: synthesis, co-articulation, offscreen rendering.

    ``character``: a file name or Character (default: the best available); ``voice``, ``rate``,
    ``pitch``, ``ssml``: eSpeak's; ``model``: the co-articulation model ("rules" or
    "cohen-massaro").  A ready ``utterance`` (and its ``tracks``) may be given instead of text.
    ``camera``: a preset name ("face", "body") or a Camera.  ``session``: a prepared manual
    session to speak in (else one is made); ``setup(session)`` runs before the speech starts
    (to pose the face or start gestures).  ``tail``: extra seconds of picture after the end.
    ``pipeline``: see :func:`render_session`.  Returns a :class:`VideoInfo`.
    """
    from olga import speech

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
    from olga.speech.speaker import say_utterance

    say_utterance(session, utterance, tracks, model)
    duration = None
    if tail:
        duration = max(utterance.duration, motion_end(session)) + float(tail)
    info = render_session(session, path, soundtrack=soundtrack, duration=duration, fps=fps,
                          width=width, height=height, camera=cam, progress=progress,
                          pipeline=pipeline)
    info.extra.update(utterance=utterance, tracks=tracks, camera=cam)
    return info


# ---------------------------------------------------------------------------- Tcl scripts


def render_script(script, path, *, character=None, fps: float = DEFAULT_FPS,
                  width: int = DEFAULT_SIZE[0], height: int = DEFAULT_SIZE[1],
                  duration: float | None = None, argv=(), progress: bool | None = None,
                  limit: float = DEFAULT_LIMIT) -> VideoInfo | int:
    """Run a Tcl script headless on a manual clock and film it into an MP4 at ``path``.

    The script is sourced at ``t = 0``; then frame ``k`` is ``session.tick(k / fps)`` (Tcl's
    event queue is pumped before each frame) until the session is idle and its soundtrack has
    ended (or for ``duration`` seconds).  Speech said by the script is heard in the video when
    the speech commands put their audio on ``session.soundtrack`` (a :class:`Soundtrack`; see
    docs/video.md).  Returns a :class:`VideoInfo`, or the exit status (an int) when the script
    failed or called ``exit`` (nothing is written then).
    """
    path = check_output(path)
    fps = check_fps(fps)
    check_size(width, height)
    run = script_session(script, character=character, fps=fps, argv=argv)
    if isinstance(run, int):
        return run
    try:
        return render_session(run.session, path, soundtrack=run.session.soundtrack,
                              duration=duration, fps=fps, width=width, height=height,
                              progress=progress, limit=limit, before_frame=run.before_frame)
    except ScriptExit as stop:
        return stop.code


@dataclass
class ScriptRun:
    """A Tcl script sourced headless at ``t = 0`` (:func:`script_session`): its ``session``
    (on a ManualClock, with a ``soundtrack``) and the ``before_frame(session, k)`` that pumps
    Tcl's event queue before each frame and raises :class:`ScriptExit` when the script called
    ``exit``."""

    session: object
    before_frame: object
    headless: object


def script_session(script, *, character=None, fps: float = DEFAULT_FPS, argv=(),
                   soundtrack: Soundtrack | None = None) -> ScriptRun | int:
    """Source ``script`` (a path, or None for none) headless on a manual clock at 0, with
    ``soundtrack`` (default: a new :class:`Soundtrack`) as ``session.soundtrack``.  Returns a
    :class:`ScriptRun` to drive with :class:`SessionFrames`, or the exit status (an int) when
    the script failed or called ``exit`` while being sourced."""
    from olga.render import offscreen

    offscreen.prepare_platform()
    from olga.headless import Headless, character_path

    fps = check_fps(fps)
    script = Path(script) if script is not None else None
    if script is not None and not script.is_file():
        raise OlgaError(f"{script}: no such script")
    h = Headless(character_path(str(character) if character is not None else None), fps=fps,
                 argv=argv)
    h.session.soundtrack = soundtrack if soundtrack is not None else Soundtrack()
    if script is not None:
        h.set_argv(script, argv)
        status = h.source(script)
        if status is not None:
            return status

    def pump(session, k):
        h.process_tcl_events()
        if h.interp.exit_code is not None:
            raise ScriptExit(h.interp.exit_code)

    return ScriptRun(h.session, pump, h)


class ScriptExit(Exception):
    """The script called ``exit`` while its frames were being taken: ``code`` is the status."""

    def __init__(self, code: int):
        super().__init__(code)
        self.code = int(code)


# ---------------------------------------------------------------------------- a still picture


def render_still(path, image: np.ndarray, duration: float, *, soundtrack: Soundtrack | None = None,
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
    out = AtomicOutput(path, suffix=".mp4")
    tmp = out.tmp
    started = time.perf_counter()
    writer = None
    try:
        writer = Mp4Writer(tmp, width, height, fps, sample_rate)
        for _ in range(frames):
            writer.write(image)
        audio_duration = 0.0
        if sample_rate:
            mixed = soundtrack.mix(frames / fps)
            writer.write_audio(mixed)
            audio_duration = len(mixed) / sample_rate
        writer.close()
        writer = None
        out.commit()
    except BaseException:
        if writer is not None:
            writer.abort()
        out.discard()
        raise
    return VideoInfo(path, frames, fps, width, height, frames / fps, audio_duration,
                     soundtrack.end if sample_rate else 0.0, sample_rate,
                     time.perf_counter() - started, path.stat().st_size)
