"""The MP4 encoder (PyAV): H.264 yuv420p video and AAC mono audio, written atomically.

:class:`Mp4Output` is the one way a video file is made: frames go into a temporary file next to
the target (``olga.fileio.AtomicOutput``), and only a finished file is renamed to the target
name; a failure or an interruption removes the temporary file and leaves the target as it was.

Video: H.264 (libx264), yuv420p (so width and height must be even), CRF 18, ``+faststart``, frame
``k`` at ``pts = k`` in a ``1 / fps`` time base.  Audio: AAC, mono, 96 kbit/s, sample 0 at pts 0.
PyAV is imported when the first file is opened.
"""

from __future__ import annotations

import contextlib
import os
import threading
from fractions import Fraction
from pathlib import Path

import numpy as np

from olga.errors import MissingDependency, OlgaError
from olga.fileio import AtomicOutput

#: x264 constant rate factor (lower is better; 18 is visually lossless for this material)
CRF = 18
AUDIO_BITRATE = 96_000


def _av():
    try:
        import av
    except ImportError as exc:  # pragma: no cover - the venv has it
        raise MissingDependency("PyAV (python package 'av')", "pip install av") from exc
    return av


class Mp4Output:
    """An MP4 at ``path`` written atomically: a context manager around :class:`Mp4Writer`.

    ::

        with Mp4Output(path, width, height, fps, sample_rate) as mp4:
            for image in images:
                mp4.write(image)          # (height, width, 3) uint8 RGB, frame k at k / fps
            mp4.finish(audio)             # the whole (k,) float32 track, or None

    The file appears at ``path`` only when the block ends without an error (``finish`` is
    called then if it was not).  ``sample_rate`` None opens no audio stream; audio given to
    :meth:`finish` anyway (sound that came while the frames were rendered) is muxed in after,
    at ``audio_rate``, without re-encoding the video.
    """

    def __init__(self, path, width: int, height: int, fps: float, sample_rate: int | None = None):
        self.path = Path(path)
        self.size = (int(width), int(height))
        self.fps = fps
        self.sample_rate = sample_rate
        self._finished = False
        #: the thread encoding the audio (:meth:`start_audio`) and its error, while it runs
        self._audio: tuple[threading.Thread, list[BaseException]] | None = None

    def __enter__(self) -> Mp4Output:
        #: the temporary file and the encoder (while the block runs)
        self._out = AtomicOutput(self.path, suffix=".mp4")
        try:
            self.writer = Mp4Writer(self._out.tmp, *self.size, self.fps, self.sample_rate)
        except BaseException:
            self._out.discard()
            raise
        return self

    @property
    def frames(self) -> int:
        return self.writer.frames

    def write(self, image: np.ndarray) -> None:
        self.writer.write(image)

    def start_audio(self, audio: np.ndarray) -> None:
        """Start encoding the whole ``audio (k,) float32`` track on a thread of its own (the
        AAC encoder takes ~0.1 s for 6 s of speech), while the caller finishes the video;
        :meth:`finish` waits for it.  Only into the audio stream opened with the file: sound
        that came later goes to :meth:`finish` (it is muxed in afterwards)."""
        writer = self.writer
        if writer.audio is None:
            raise OlgaError("this MP4 was opened without an audio stream")
        if self._audio is not None:
            raise OlgaError("the audio of this MP4 was started already")
        failed: list[BaseException] = []

        def encode() -> None:
            try:
                writer.write_audio(audio)
            except BaseException as exc:  # noqa: BLE001 - raised by finish()
                failed.append(exc)

        thread = threading.Thread(target=encode, name="olga-audio", daemon=True)
        self._audio = (thread, failed)
        thread.start()

    def _join_audio(self) -> None:
        """Wait for the audio thread of :meth:`start_audio`, raise its error."""
        if self._audio is not None:
            thread, failed = self._audio
            thread.join()
            self._audio = None
            if failed:
                raise failed[0]

    def finish(self, audio: np.ndarray | None = None, audio_rate: int | None = None) -> None:
        """Write ``audio (k,) float32`` (if any; None after :meth:`start_audio`) and close the
        encoders."""
        writer = self.writer
        self._join_audio()
        if audio is not None and writer.audio is not None:
            writer.write_audio(audio)
            audio = None
        writer.close()
        self._finished = True
        if audio is not None:
            rate = audio_rate or self.sample_rate
            if not rate:
                raise OlgaError("audio for an MP4 needs its sample rate")
            tmp = self._out.tmp
            with_audio = tmp[:-4] + ".a.mp4"
            try:
                add_audio(tmp, with_audio, audio, rate)
                os.replace(with_audio, tmp)
            finally:
                if os.path.exists(with_audio):
                    os.unlink(with_audio)

    def __exit__(self, kind, value, tb) -> None:
        if kind is None:
            try:
                if not self._finished:
                    self.finish()
            except BaseException:
                self._out.discard()
                raise
            self._out.commit()
        else:
            with contextlib.suppress(BaseException):  # already failing: its error is raised
                self._join_audio()
            if not self._finished:
                self.writer.abort()
            self._out.discard()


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
        # the encoder thread (olga.render.readback) muxes video while audio may come from the
        # caller's thread (a streamed text): one muxes at a time
        self._mux = threading.Lock()
        self._audio_pts = 0
        self._audio_rest = np.zeros(0, np.float32)

    def write(self, image: np.ndarray) -> None:
        av = _av()
        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(image), format="rgb24")
        self.encode_frame(frame.reformat(format="yuv420p"))

    def encode_frame(self, frame) -> None:
        """Encode a yuv420p ``av.VideoFrame`` as the next frame (``pts`` is set here)."""
        frame.pts = self.frames
        self.frames += 1
        with self._mux:
            for packet in self.video.encode(frame):
                self.container.mux(packet)

    def write_audio(self, samples: np.ndarray) -> None:
        if self.audio is None:
            raise OlgaError("this MP4 was opened without an audio stream")
        encode_audio(self.container, self.audio, samples, lock=self._mux)

    def append_audio(self, samples: np.ndarray) -> None:
        """Add ``samples (k,) float32`` to the audio written so far (a streamed text): whole
        codec frames are encoded now, the rest with the next call or at :meth:`close`, so the
        frames are those of one :meth:`write_audio` of everything."""
        if self.audio is None:
            raise OlgaError("this MP4 was opened without an audio stream")
        size = self.audio.codec_context.frame_size or 1024
        x = np.concatenate([self._audio_rest, np.asarray(samples, np.float32)])
        whole = (x.size // size) * size
        if whole:
            encode_audio(self.container, self.audio, x[:whole], first_pts=self._audio_pts,
                         lock=self._mux)
            self._audio_pts += whole
        self._audio_rest = x[whole:]

    @property
    def audio_samples(self) -> int:
        """Samples given to :meth:`append_audio` so far."""
        return self._audio_pts + int(self._audio_rest.size)

    def close(self) -> None:
        if self._audio_rest.size and self.audio is not None:
            encode_audio(self.container, self.audio, self._audio_rest, first_pts=self._audio_pts)
            self._audio_pts += int(self._audio_rest.size)
            self._audio_rest = np.zeros(0, np.float32)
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


def encode_audio(container, stream, samples: np.ndarray, first_pts: int = 0,
                 lock: threading.Lock | None = None) -> None:
    """Encode ``samples (k,) float32`` mono into the audio ``stream`` of ``container``, sample 0
    at pts ``first_pts`` (0: the start), in frames of the codec's size (1024 for AAC); the
    encoder is not flushed.  ``lock``: held while each frame is encoded and muxed (the video
    is muxed from another thread meanwhile, between the frames)."""
    av = _av()
    size = stream.codec_context.frame_size or 1024
    x = np.asarray(samples, np.float32)
    sr = stream.rate
    held = lock if lock is not None else contextlib.nullcontext()
    for i in range(0, len(x), size):
        chunk = x[i:i + size]
        frame = av.AudioFrame.from_ndarray(chunk.reshape(1, -1), format="fltp", layout="mono")
        frame.sample_rate = sr
        frame.pts = first_pts + i
        frame.time_base = Fraction(1, sr)
        with held:
            for packet in stream.encode(frame):
                container.mux(packet)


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
