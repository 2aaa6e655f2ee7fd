"""A thread that owns an offscreen GL context and runs the drawing handed to it, in order.

Why: llvmpipe rasterises a frame when it is flushed or read back, on its own threads, and the
calling thread waits in that GL call with the GIL released.  A video export that ticks the
session, deforms and computes normals on the same thread as it draws leaves a core idle
while it sets up the triangles (one thread) and again while it does its numpy work.
With the drawing on this thread, the exporting thread prepares frame ``k + 1`` while frame
``k`` is set up and rasterised.

The context is released on the calling thread, made current here for the thread's life, and
given back (made current on the calling thread again) by :meth:`GLThread.close`.  Jobs are
callables run one after the other; an error in one is raised in the caller by the next
:meth:`submit` (or :meth:`call` or :meth:`close`), and the jobs queued after it are dropped.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable
from typing import Any

_STOP = object()


class GLThread:
    """Runs jobs with ``context`` (an :class:`olga.render.offscreen.EGLContext`) current.

    ``depth``: jobs that may wait (a small number keeps the caller at most that many frames
    ahead).  Use as a context manager or call :meth:`close`."""

    def __init__(self, context, depth: int = 1, name: str = "olga-draw"):
        from olga.render import offscreen

        self.context = context
        self._jobs: queue.Queue = queue.Queue(maxsize=max(int(depth), 1))
        self._error: BaseException | None = None  # raised once in the caller
        self._failed = False  # a job failed: the thread drops the rest until it is closed
        self._ready = threading.Event()
        offscreen.release_current()  # a context is current on one thread at a time
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()
        self._ready.wait()
        self._check()

    def submit(self, job: Callable[[], Any]) -> None:
        """Queue ``job`` (it runs with the context current); waits while the queue is full."""
        self._check()
        while self._thread.is_alive():
            try:
                self._jobs.put(job, timeout=0.2)
                return
            except queue.Full:
                self._check()
        self._check()
        raise RuntimeError("the GL thread has stopped")

    def call(self, job: Callable[[], Any]) -> Any:
        """Run ``job`` on the thread after the queued jobs and return its result."""
        box: list = []
        done = threading.Event()

        def run():
            try:
                box.append(job())
            finally:
                done.set()

        self.submit(run)
        while not done.wait(0.2):
            self._check()
            if self._failed or not self._thread.is_alive():
                break  # the job was dropped
        self._check()
        if not box:
            raise RuntimeError("the job did not run: an earlier job on the GL thread failed")
        return box[0]

    def close(self, drop: bool = False) -> None:
        """Run what is queued (or drop it, with ``drop``), stop the thread and make the context
        current on the calling thread again.  Raises a job's error that was not raised yet
        (unless ``drop``)."""
        if drop:
            while True:
                try:
                    self._jobs.get_nowait()
                except queue.Empty:
                    break
        if self._thread.is_alive():
            self._jobs.put(_STOP)
            self._thread.join()
        self.context.make_current()
        if drop:
            self._error = None
        self._check()

    def __enter__(self) -> GLThread:
        return self

    def __exit__(self, kind, exc, tb) -> None:
        self.close(drop=exc is not None)

    def _check(self) -> None:
        if self._error is not None:
            error, self._error = self._error, None
            raise error

    def _run(self) -> None:
        from olga.render import offscreen

        try:
            self.context.make_current()
        except BaseException as exc:  # noqa: BLE001 - raised in the caller
            self._error = exc
            self._ready.set()
            return
        self._ready.set()
        try:
            while True:
                job = self._jobs.get()
                if job is _STOP:
                    return
                if self._failed:
                    continue  # a job failed: the rest are dropped until the caller stops
                try:
                    job()
                except BaseException as exc:  # noqa: BLE001 - raised in the caller
                    self._failed = True
                    self._error = exc
        finally:
            offscreen.release_current()
