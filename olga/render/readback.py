"""Reading frames back for video: pixel-pack buffers and an encoder thread.

The export loop used to do, per frame and in turn: draw, ``glReadPixels`` into a new bytes
object, a flipped copy, a copy into a PyAV frame (``from_ndarray`` copies twice), the colour
conversion and the H.264 encoding.  :class:`FramePipeline` overlaps them:

- **Pixel-pack buffers.**  Frame ``k`` is read into pixel-pack buffer ``k % 2``
  (``glReadPixels`` into a bound ``GL_PIXEL_PACK_BUFFER`` returns at once on hardware); the
  buffer of frame ``k - 1`` is mapped and copied, flipped to top-row-first, straight into the
  plane of a new ``av.VideoFrame``: one copy per frame.  So the GPU renders frame ``k`` while
  frame ``k - 1`` is read.
- **An encoder thread** takes the filled frames from a short queue and does the colour
  conversion (swscale) and the encoding (libx264) and muxing; PyAV releases the GIL for both,
  so they run while the main thread ticks the session, deforms and draws the next frame.

The pixels are those of :meth:`olga.render.renderer.Framebuffer.read` (``tests/test_video.py``
compares the frames with the serial path).  Stage times are kept in :attr:`FramePipeline.ms`.

Needs the GL context current on the calling thread for :meth:`submit` and :meth:`close`
(GL calls stay on that thread; the encoder thread never touches GL).
"""

from __future__ import annotations

import ctypes
import queue
import threading
import time
from typing import TYPE_CHECKING

import numpy as np
from OpenGL import GL
from OpenGL.raw.GL.VERSION.GL_1_0 import glReadPixels as _read_pixels

from olga.errors import OlgaError

if TYPE_CHECKING:
    import av

_STOP = object()


class PixelPackRing:
    """``count`` pixel-pack buffers of one RGB8 ``width x height`` image each."""

    def __init__(self, width: int, height: int, count: int = 2):
        self.width, self.height = int(width), int(height)
        self.size = self.width * self.height * 3
        self.buffers = [int(b) for b in np.asarray(GL.glGenBuffers(count)).reshape(-1)]
        for b in self.buffers:
            GL.glBindBuffer(GL.GL_PIXEL_PACK_BUFFER, b)
            GL.glBufferData(GL.GL_PIXEL_PACK_BUFFER, self.size, None, GL.GL_STREAM_READ)
        GL.glBindBuffer(GL.GL_PIXEL_PACK_BUFFER, 0)

    def read(self, index: int, read_fbo: int) -> None:
        """Start reading framebuffer ``read_fbo`` (colour attachment 0) into buffer ``index``."""
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, read_fbo)
        GL.glBindBuffer(GL.GL_PIXEL_PACK_BUFFER, self.buffers[index])
        GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
        _read_pixels(0, 0, self.width, self.height, GL.GL_RGB, GL.GL_UNSIGNED_BYTE,
                     ctypes.c_void_p(0))
        GL.glBindBuffer(GL.GL_PIXEL_PACK_BUFFER, 0)

    def copy_flipped(self, index: int, out: np.ndarray) -> None:
        """Copy buffer ``index`` into ``out (h, w, 3) uint8`` (any row stride), top row first."""
        GL.glBindBuffer(GL.GL_PIXEL_PACK_BUFFER, self.buffers[index])
        address = GL.glMapBufferRange(GL.GL_PIXEL_PACK_BUFFER, 0, self.size, GL.GL_MAP_READ_BIT)
        if not address:
            GL.glBindBuffer(GL.GL_PIXEL_PACK_BUFFER, 0)
            raise OlgaError("glMapBufferRange of the pixel-pack buffer failed")
        try:
            data = (ctypes.c_ubyte * self.size).from_address(int(address))
            image = np.frombuffer(memoryview(data), dtype=np.uint8).reshape(self.height, self.width, 3)
            np.copyto(out, image[::-1])
        finally:
            GL.glUnmapBuffer(GL.GL_PIXEL_PACK_BUFFER)
            GL.glBindBuffer(GL.GL_PIXEL_PACK_BUFFER, 0)

    def release(self) -> None:
        if self.buffers:
            GL.glDeleteBuffers(len(self.buffers), self.buffers)
            self.buffers = []


def frame_array(frame) -> np.ndarray:
    """``(h, w, 3) uint8`` view of the pixels of an rgb24 ``av.VideoFrame`` (its line padding
    left out): writing into it fills the frame, no copy."""
    plane = frame.planes[0]
    rows = np.frombuffer(plane, dtype=np.uint8).reshape(frame.height, plane.line_size)
    return rows[:, :frame.width * 3].reshape(frame.height, frame.width, 3)


class FramePipeline:
    """Frames of a framebuffer into an :class:`olga.video.Mp4Writer`, read back through
    pixel-pack buffers and encoded on a thread (see the module docstring).

    Per frame call :meth:`submit` after drawing into (and resolving) ``framebuffer``, or
    :meth:`repeat` when the picture did not change; :meth:`close` writes what is pending and
    waits for the encoder; :meth:`abort` stops without waiting for the rest.  An error on the
    encoder thread is raised by the next call."""

    def __init__(self, writer, framebuffer, queue_size: int = 3):
        import av

        self._av = av
        self.writer = writer
        self.framebuffer = framebuffer
        self.width, self.height = framebuffer.width, framebuffer.height
        self.ring = PixelPackRing(self.width, self.height, 2)
        self.queue: queue.Queue = queue.Queue(maxsize=queue_size)
        self.frames = 0  # frames handed on
        self.frames_read = 0  # frames read into the ring
        self._pending: int | None = None  # ring index of a read not yet copied
        self._last: av.VideoFrame | None = None  # the last filled frame (for repeat)
        self._repeats = 0  # repeats of the frame still being read
        self._error: BaseException | None = None
        self.ms = {"readback": 0.0, "copy": 0.0, "queue_wait": 0.0, "convert": 0.0,
                   "encode": 0.0}
        self._thread = threading.Thread(target=self._encode_loop, name="olga-encoder",
                                        daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ GL thread

    def submit(self) -> None:
        """Read the framebuffer's resolved image (the next frame) and hand the one before on."""
        self._check()
        t0 = time.perf_counter()
        index = self.frames_read % 2
        self.ring.read(index, self.framebuffer.resolve_fbo)
        t1 = time.perf_counter()
        self.ms["readback"] += (t1 - t0) * 1000.0
        self._flush_pending()
        self._pending = index
        self.frames_read += 1

    def repeat(self) -> None:
        """The same picture as the last frame again."""
        self._check()
        if self._pending is not None:
            self._repeats += 1
        elif self._last is not None:
            self._put(self._last)
        else:
            raise OlgaError("repeat() before any frame was submitted")

    def _flush_pending(self) -> None:
        if self._pending is None:
            return
        t0 = time.perf_counter()
        frame = self._av.VideoFrame(self.width, self.height, "rgb24")
        self.ring.copy_flipped(self._pending, frame_array(frame))
        self.ms["copy"] += (time.perf_counter() - t0) * 1000.0
        self._pending = None
        self._last = frame
        for _ in range(1 + self._repeats):
            self._put(frame)
        self._repeats = 0

    def _put(self, frame) -> None:
        t0 = time.perf_counter()
        while True:
            self._check()
            try:
                self.queue.put(frame, timeout=0.2)
                break
            except queue.Full:
                continue
        self.ms["queue_wait"] += (time.perf_counter() - t0) * 1000.0
        self.frames += 1

    def close(self) -> None:
        """Hand on the last frame, wait for the encoder to take every frame, free the
        buffers.  The writer is left open (audio, flush and close are the caller's)."""
        try:
            self._flush_pending()
            self._stop()
            self._check()
        finally:
            self.ring.release()

    def abort(self) -> None:
        """Stop the encoder thread (frames still queued are dropped) and free the buffers."""
        while True:
            try:
                self.queue.get_nowait()
            except queue.Empty:
                break
        self._stop()
        self.ring.release()

    def _stop(self) -> None:
        if self._thread.is_alive():
            self.queue.put(_STOP)
            self._thread.join()

    def _check(self) -> None:
        if self._error is not None:
            error, self._error = self._error, None
            raise error

    # ------------------------------------------------------------------ encoder thread

    def _encode_loop(self) -> None:
        writer = self.writer
        clock = time.perf_counter
        try:
            while True:
                frame = self.queue.get()
                if frame is _STOP:
                    return
                t0 = clock()
                yuv = frame.reformat(format="yuv420p")
                t1 = clock()
                writer.encode_frame(yuv)
                t2 = clock()
                self.ms["convert"] += (t1 - t0) * 1000.0
                self.ms["encode"] += (t2 - t1) * 1000.0
        except BaseException as exc:  # noqa: BLE001 - handed to the GL thread
            self._error = exc
            while True:  # unblock the producer
                try:
                    if self.queue.get_nowait() is _STOP:
                        return
                except queue.Empty:
                    return


class OrderedEncoder:
    """One encoder thread fed by several GL threads: :meth:`put` ``(k, frame)`` in any order,
    the frames are converted and encoded strictly in the order of ``k`` (``frame`` None: frame
    ``k`` is the picture of frame ``k - 1`` again, a held pose).

    A put waits while ``k`` is more than ``ahead`` frames past the next one to encode (the
    memory of frames in flight is bounded; the frame the encoder waits for never waits).  An
    error on the encoder thread is raised by the next :meth:`put` or :meth:`close`, in any
    thread; :meth:`abort` (or an error) makes waiting puts raise."""

    def __init__(self, writer, ahead: int = 4):
        self.writer = writer
        self.ahead = max(int(ahead), 1)
        self.next = 0  # the next frame to encode
        self._frames: dict[int, av.VideoFrame | None] = {}
        self._last: av.VideoFrame | None = None
        self._cv = threading.Condition()
        self._stopping = False  # close(): encode what is put, then stop
        self._aborted = False
        self._error: BaseException | None = None
        self.ms = {"queue_wait": 0.0, "convert": 0.0, "encode": 0.0}
        self._thread = threading.Thread(target=self._loop, name="olga-encoder", daemon=True)
        self._thread.start()

    def put(self, k: int, frame: av.VideoFrame | None) -> None:
        t0 = time.perf_counter()
        with self._cv:
            while True:
                self._check()
                if k - self.next <= self.ahead:
                    break
                self._cv.wait(0.2)
            self._frames[int(k)] = frame
            self._cv.notify_all()
        self.ms["queue_wait"] += (time.perf_counter() - t0) * 1000.0

    def close(self, total: int) -> None:
        """Encode frames up to ``total`` (all of them must have been put), stop the thread."""
        with self._cv:
            while self.next < total and self._error is None and self._thread.is_alive():
                self._cv.wait(0.2)
            self._stopping = True
            self._cv.notify_all()
        self._thread.join()
        with self._cv:
            self._check()
            if self.next != total:
                raise RuntimeError(f"the encoder stopped at frame {self.next} of {total}")

    def abort(self) -> None:
        """Stop without encoding the rest; waiting puts raise."""
        with self._cv:
            self._aborted = True
            self._frames.clear()
            self._cv.notify_all()
        self._thread.join()

    def _check(self) -> None:  # with the lock held
        if self._error is not None:
            raise self._error
        if self._aborted:
            raise RuntimeError("the export was stopped")

    def _loop(self) -> None:
        clock = time.perf_counter
        try:
            while True:
                with self._cv:
                    while self.next not in self._frames:
                        if self._aborted or self._stopping:
                            return
                        self._cv.wait(0.2)
                    frame = self._frames.pop(self.next)
                if frame is None:
                    if self._last is None:
                        raise OlgaError("a held frame before any frame was drawn")
                    frame = self._last
                t0 = clock()
                yuv = frame.reformat(format="yuv420p")
                t1 = clock()
                self.writer.encode_frame(yuv)
                t2 = clock()
                self.ms["convert"] += (t1 - t0) * 1000.0
                self.ms["encode"] += (t2 - t1) * 1000.0
                self._last = frame
                with self._cv:
                    self.next += 1
                    self._cv.notify_all()
        except BaseException as exc:  # noqa: BLE001 - raised in the producers
            with self._cv:
                self._error = exc
                self._cv.notify_all()
