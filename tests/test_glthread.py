"""The GL thread of the video export: jobs run in order with the context current there, errors
reach the caller, and the context comes back to the calling thread."""

from __future__ import annotations

import threading

import numpy as np
import pytest

pytestmark = pytest.mark.gl


def _clear_and_read(color):
    from OpenGL import GL

    GL.glClearColor(*color, 1.0)
    GL.glClear(GL.GL_COLOR_BUFFER_BIT)
    GL.glFinish()
    return threading.current_thread().name


def test_jobs_draw_on_the_thread_in_order_and_the_context_comes_back(gl):
    from olga.render.glthread import GLThread
    from olga.render.renderer import Framebuffer

    caller = threading.current_thread().name
    fb = Framebuffer(8, 8, 0)
    fb.bind()
    order = []
    with GLThread(gl.context) as worker:
        assert not gl.context.is_current()  # released here: current over there
        assert worker.call(gl.context.is_current) is True
        for i, color in enumerate([(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]):
            worker.submit(lambda i=i, c=color: order.append((i, _clear_and_read(c))))
        image = worker.call(fb.read)  # after the queued jobs: the last clear's colour
    assert order == [(0, "olga-draw"), (1, "olga-draw")]
    assert caller != "olga-draw"
    assert gl.context.is_current()  # current on the calling thread again
    assert np.array_equal(image[0, 0], [0, 255, 0])
    assert np.array_equal(fb.read()[0, 0], [0, 255, 0])  # drawn there, read here
    fb.release()
    assert not [t for t in threading.enumerate() if t.name == "olga-draw"]


def test_an_error_on_the_gl_thread_reaches_the_caller_and_later_jobs_are_dropped(gl):
    from olga.render.glthread import GLThread

    ran = []

    def broken():
        raise ValueError("draw fell over")

    worker = GLThread(gl.context)
    worker.submit(broken)
    worker.submit(lambda: ran.append("after"))
    with pytest.raises(ValueError, match="draw fell over"):
        worker.call(lambda: ran.append("call"))
    worker.close()
    assert ran == []
    assert gl.context.is_current()
    assert not [t for t in threading.enumerate() if t.name == "olga-draw"]


def test_close_with_drop_discards_the_waiting_jobs(gl):
    from olga.render.glthread import GLThread

    gate = threading.Event()
    ran = []
    worker = GLThread(gl.context, depth=2)
    worker.submit(lambda: gate.wait(5))  # holds the thread while the next two wait
    worker.submit(lambda: ran.append(1))
    worker.submit(lambda: ran.append(2))
    opener = threading.Timer(0.2, gate.set)
    opener.start()
    worker.close(drop=True)
    opener.join()
    assert ran == []
    assert gl.context.is_current()


class _Kept:
    """A writer that keeps the frames it is given (the first pixel of each)."""

    def __init__(self, fail_at: int | None = None):
        self.first: list[int] = []
        self.fail_at = fail_at

    def encode_frame(self, frame) -> None:
        if self.fail_at is not None and len(self.first) == self.fail_at:
            raise RuntimeError("the writer fell over")
        self.first.append(int(frame.to_ndarray(format="rgb24")[0, 0, 0]))


def _frame(value: int):
    import av

    frame = av.VideoFrame(16, 16, "rgb24")
    from olga.render.readback import frame_array

    frame_array(frame)[:] = value
    return frame


def test_frames_put_by_two_threads_out_of_order_are_encoded_in_frame_order():
    """The two GL threads of the export hand their readbacks to one encoder in any order (and
    the exporting thread its held frames, None): it encodes them strictly in frame order, a held
    frame as the one before, and a put far ahead waits instead of piling frames up."""
    import random
    import time

    from olga.render.readback import OrderedEncoder

    total = 60
    held = {k for k in range(total) if k % 7 == 3}
    writer = _Kept()
    encoder = OrderedEncoder(writer, ahead=3)
    most = [0]

    def deal(parity: int) -> None:
        rng = random.Random(parity)
        for k in range(parity, total, 2):
            time.sleep(rng.random() * 0.002)
            encoder.put(k, None if k in held else _frame(4 * k))
            most[0] = max(most[0], k - encoder.next)

    threads = [threading.Thread(target=deal, args=(p,)) for p in (1, 0)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    encoder.close(total)
    want, last = [], 0
    for k in range(total):
        last = last if k in held else 4 * k
        want.append(last)
    # the yuv420p conversion rounds: each frame's grey is within 3 of what was put
    assert len(writer.first) == total
    assert all(abs(got - w) <= 3 for got, w in zip(writer.first, want, strict=True))
    assert writer.first == sorted(writer.first)  # in frame order
    assert most[0] <= 3 + 1


def test_an_encoder_error_reaches_every_thread_that_puts():
    from olga.render.readback import OrderedEncoder

    encoder = OrderedEncoder(_Kept(fail_at=2), ahead=2)
    for k in range(2):
        encoder.put(k, _frame(10))
    with pytest.raises(RuntimeError, match="the writer fell over"):
        for k in range(2, 50):
            encoder.put(k, _frame(10))
    with pytest.raises(RuntimeError, match="the writer fell over"):
        encoder.close(50)
