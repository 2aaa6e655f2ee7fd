"""Reading frames back for video: pixel-pack buffers, the GL side of an export's contexts
and one encoder thread.

The export loop used to do, per frame and in turn: draw, ``glReadPixels`` into a new bytes
object, a flipped copy, a copy into a PyAV frame (``from_ndarray`` copies twice), the colour
conversion and the H.264 encoding.  The pipelined export (``olga.video.render``) overlaps them:

- **A pixel-pack buffer** (:class:`PixelPackBuffer`): the picture is read into a bound
  ``GL_PIXEL_PACK_BUFFER``, mapped and copied, flipped to top-row-first, straight into the
  plane of a new ``av.VideoFrame``: one copy per frame.
- **Contexts taking turns** (:class:`ExportSlot`): each GL thread of the export has its own
  offscreen context, renderer, kept picture and pixel-pack buffer; it draws the frames dealt
  to it, only what moved since its own last picture.
- **One encoder thread** (:class:`OrderedEncoder`) takes the filled frames from any GL thread
  and does the colour conversion (swscale), the encoding (libx264) and the muxing strictly in
  frame order; PyAV releases the GIL for both, so they run while the other threads tick the
  session, deform and draw the next frames.

The pixels are those of :meth:`olga.render.renderer.Framebuffer.read` (``tests/test_video.py``
compares the frames with the serial path).  The encoder thread never touches GL.
"""

from __future__ import annotations

import ctypes
import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from OpenGL import GL
from OpenGL.raw.GL.VERSION.GL_1_0 import glReadPixels as _read_pixels

from olga.errors import OlgaError

if TYPE_CHECKING:
    import av



class PixelPackBuffer:
    """A pixel-pack buffer of one RGB8 ``width x height`` image (each of an export's contexts
    has its own: :class:`ExportSlot`)."""

    def __init__(self, width: int, height: int):
        self.width, self.height = int(width), int(height)
        self.size = self.width * self.height * 3
        self.buffer = int(np.asarray(GL.glGenBuffers(1)).reshape(-1)[0])  # 0 once released
        GL.glBindBuffer(GL.GL_PIXEL_PACK_BUFFER, self.buffer)
        GL.glBufferData(GL.GL_PIXEL_PACK_BUFFER, self.size, None, GL.GL_STREAM_READ)
        GL.glBindBuffer(GL.GL_PIXEL_PACK_BUFFER, 0)

    def read(self, read_fbo: int) -> None:
        """Start reading framebuffer ``read_fbo`` (colour attachment 0) into the buffer."""
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, read_fbo)
        GL.glBindBuffer(GL.GL_PIXEL_PACK_BUFFER, self.buffer)
        GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
        _read_pixels(0, 0, self.width, self.height, GL.GL_RGB, GL.GL_UNSIGNED_BYTE,
                     ctypes.c_void_p(0))
        GL.glBindBuffer(GL.GL_PIXEL_PACK_BUFFER, 0)

    def copy_flipped(self, out: np.ndarray) -> None:
        """Copy the buffer into ``out (h, w, 3) uint8`` (any row stride), top row first."""
        GL.glBindBuffer(GL.GL_PIXEL_PACK_BUFFER, self.buffer)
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
        if self.buffer:
            GL.glDeleteBuffers(1, [self.buffer])
            self.buffer = 0


def frame_array(frame) -> np.ndarray:
    """``(h, w, 3) uint8`` view of the pixels of an rgb24 ``av.VideoFrame`` (its line padding
    left out): writing into it fills the frame, no copy."""
    plane = frame.planes[0]
    rows = np.frombuffer(plane, dtype=np.uint8).reshape(frame.height, plane.line_size)
    return rows[:, :frame.width * 3].reshape(frame.height, frame.width, 3)


class ExportSlot:
    """One GL context of the pipelined video export (``olga.video.render.PipelinedFrames``):
    its offscreen ``view`` (an :class:`olga.render.offscreen.OffscreenView`), its ``renderer``
    of the character, the renderer's kept picture and a pixel-pack buffer to read it back.

    Made on any thread; every other method runs where the view's context is current (the
    export's :class:`olga.render.glthread.GLThread` for it).  Per frame: :meth:`upload` (when
    the vertices are new to this renderer), :meth:`draw`, :meth:`start_read`,
    :meth:`finish_read`."""

    def __init__(self, view, renderer):
        self.view, self.renderer = view, renderer
        self.kept = False  # the framebuffer holds this renderer's last picture
        self._pack: PixelPackBuffer | None = None

    def upload(self, vertices: np.ndarray, normals: np.ndarray) -> None:
        self.renderer.update(vertices, normals)

    def draw(self, camera, issued: Callable[[], None]) -> float:
        """Draw the picture from ``camera``: only what moved since this renderer's last picture
        (the same pixels as drawing it all).  ``issued()`` is called once the drawing is
        flushed, before it is rasterised (another context may then issue its own frame).
        Returns the share of the view drawn again."""
        fb = self.view.framebuffer
        fb.bind()
        rect = self.renderer.draw(camera, fb.width, fb.height, keep_picture=True,
                                  changes_only=self.kept)
        self.kept = True
        GL.glFlush()
        issued()
        if rect is None:
            return 0.0
        fb.resolve(rect)
        return rect[2] * rect[3] / (fb.width * fb.height)

    def start_read(self) -> None:
        """Start reading the drawn picture into the pixel-pack buffer."""
        fb = self.view.framebuffer
        if self._pack is None:
            self._pack = PixelPackBuffer(fb.width, fb.height)
        self._pack.read(fb.resolve_fbo)

    def finish_read(self) -> av.VideoFrame:
        """The picture read by :meth:`start_read` as a new rgb24 ``av.VideoFrame`` (waits for
        the rasterising)."""
        import av

        if self._pack is None:
            raise OlgaError("finish_read() before start_read()")
        frame = av.VideoFrame(self._pack.width, self._pack.height, "rgb24")
        self._pack.copy_flipped(frame_array(frame))
        return frame

    def release_buffers(self) -> None:
        """Free the pixel-pack buffer (the view and the renderer are the caller's)."""
        pack, self._pack = self._pack, None
        if pack is not None:
            pack.release()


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
        self.ms = {"queue_wait": 0.0, "convert": 0.0, "encode": 0.0, "cpu": 0.0}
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
                t0, cpu = clock(), time.thread_time()
                yuv = frame.reformat(format="yuv420p")
                t1 = clock()
                self.writer.encode_frame(yuv)
                t2 = clock()
                self.ms["convert"] += (t1 - t0) * 1000.0
                self.ms["encode"] += (t2 - t1) * 1000.0
                self.ms["cpu"] += (time.thread_time() - cpu) * 1000.0
                self._last = frame
                with self._cv:
                    self.next += 1
                    self._cv.notify_all()
        except BaseException as exc:  # noqa: BLE001 - raised in the producers
            with self._cv:
                self._error = exc
                self._cv.notify_all()
