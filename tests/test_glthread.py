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
