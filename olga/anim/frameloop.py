"""The pose stage of a frame loop: deformation and normals, optionally one frame ahead.

A frame of the window (``olga.app.animator``) and of ``olga bench render``
(``olga.render.bench``) is: parameter values for the time the frame will be shown -> the
deformed vertices (``Character.evaluate``) -> their normals (``Character.normals``) -> upload,
draw, show.  :class:`PosePipeline` is the middle two steps.  Pipelined, the values of frame
``k + 1`` are handed to it (:meth:`PosePipeline.ahead`) before frame ``k`` is drawn, and a thread
of its own deforms and computes the normals while the calling thread issues frame ``k``'s draw
calls and waits for the rasteriser (numpy and the GL calls release the GIL, so the two run on
both cores).  Serial (``pipelined=False``) the same work runs in :meth:`PosePipeline.now` on the
calling thread; that is the baseline, and it gives the same vertices and normals: one
character copy and one normal solver do all the work in the order of the frames, one call at a
time, whichever thread runs it.

Data flows one way: the values are made by the caller (on its own thread: the mixer, Tcl
callbacks and the window's widgets stay there); the thread only reads them and the character's
stored arrays.  The thread works on :meth:`Character.detached` (its own normal solver, which
keeps state between calls).

A pose made ahead is used only if it is still the one wanted: :meth:`PosePipeline.take` is given
the caller's token (e.g. the character and the session's change count) and drops a pose made
for another token (a slider moved, a live lip frame came): that frame is then posed at once,
as in the serial loop.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Hashable, Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np


@dataclass
class Posed:
    """One frame's pose: ``t`` (seconds, the time it is for), the parameter ``values``, the
    deformed ``vertices (n, 3) float32`` and their ``normals`` (None when not asked for);
    ``deform_ms`` and ``normals_ms`` (where they ran), ``ahead`` (made on the pipeline's thread
    while the previous frame was drawn) and ``wait_ms``: how long the frame loop waited for it
    (the whole work when it was posed at once)."""

    t: float
    values: dict[str, float]
    vertices: np.ndarray
    normals: np.ndarray | None
    deform_ms: float = 0.0
    normals_ms: float = 0.0
    ahead: bool = False
    wait_ms: float = 0.0


class _Job:
    def __init__(self, character, values: dict[str, float], t: float, token: Hashable):
        self.character = character
        self.values = values
        self.t = t
        self.token = token
        self.done = threading.Event()
        self.posed: Posed | None = None
        self.error: BaseException | None = None


class PosePipeline:
    """Deformation and normals of the frames of a loop, one frame ahead on a thread of its own
    (``pipelined``) or on the calling thread.  See the module docstring.

    ``normals``: also compute the normals (a view that draws needs them).  Call :meth:`close`
    when done (the thread is a daemon, so a forgotten pipeline does not keep a process alive)."""

    def __init__(self, pipelined: bool = True, normals: bool = True, name: str = "olga-pose"):
        self.pipelined = bool(pipelined)
        self.normals = bool(normals)
        self.name = name
        self._source = None  # the character given last
        self._own = None  # its detached copy, which does all the work
        self._pending: _Job | None = None
        self._last: Posed | None = None  # the pose made last (reused for the same values)
        self._jobs: queue.SimpleQueue[_Job | None] = queue.SimpleQueue()
        self._thread: threading.Thread | None = None
        #: poses made ahead and used, and made ahead and dropped (figures for the loops)
        self.used = 0
        self.dropped = 0

    # ------------------------------------------------------------------ the calling thread

    def now(self, character, values: Mapping[str, float], t: float) -> Posed:
        """Pose ``values`` on this thread (after any pose in progress, which is dropped)."""
        self._drop()
        t0 = time.perf_counter()
        posed = self._pose(self._work_character(character), dict(values), t)
        posed.wait_ms = 1000.0 * (time.perf_counter() - t0)
        return posed

    def ahead(self, character, values: Mapping[str, float], t: float, token: Hashable) -> None:
        """Start posing ``values`` (the frame after the one about to be drawn) on the thread;
        :meth:`take` with the same ``token`` gets it.  Serial, nothing is started (the frame is
        posed by :meth:`now` when it is wanted)."""
        if not self.pipelined:
            return
        self._drop()
        job = _Job(self._work_character(character), dict(values), float(t), token)
        self._start_thread()
        self._pending = job
        self._jobs.put(job)

    def take(self, token: Hashable) -> Posed | None:
        """The pose started by :meth:`ahead` with ``token`` (waiting for it if need be), or
        None: none was started, or it was for another token (it is dropped)."""
        job = self._pending
        if job is None:
            return None
        if job.token != token:
            self._drop()
            return None
        self._pending = None
        t0 = time.perf_counter()
        job.done.wait()
        waited = 1000.0 * (time.perf_counter() - t0)
        if job.error is not None:
            raise job.error
        posed = job.posed
        assert posed is not None  # set before done, unless error
        posed.wait_ms = waited
        self.used += 1
        return posed

    def frames(self, character, motion: Callable[[float], Mapping[str, float]],
               times: Sequence[float]) -> Iterator[Posed]:
        """The pose of each of ``times`` (``motion(t)`` gives the values), in order: the next
        frame's pose is started (:meth:`ahead`) before a frame is yielded, so it is made while
        the caller draws that one (the loop of ``olga bench render``)."""
        times = [float(t) for t in times]
        for i, t in enumerate(times):
            posed = self.take(t) or self.now(character, motion(t), t)
            if i + 1 < len(times):
                self.ahead(character, motion(times[i + 1]), times[i + 1], times[i + 1])
            yield posed

    @property
    def in_flight(self) -> bool:
        """Whether a pose made ahead waits to be taken."""
        return self._pending is not None

    def close(self) -> None:
        """Drop what is in progress and stop the thread."""
        self._drop()
        if self._thread is not None and self._thread.is_alive():
            self._jobs.put(None)
            self._thread.join()
        self._thread = None

    def __enter__(self) -> PosePipeline:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ internals

    def _work_character(self, character):
        if character is not self._source:
            self._drop()  # the old copy may still be at work
            self._source = character
            self._own = character.detached()
            self._last = None
        return self._own

    def _drop(self) -> None:
        """Forget the pose in progress, once it is finished (the work character and its normal
        solver are used by one call at a time)."""
        job, self._pending = self._pending, None
        if job is not None:
            job.done.wait()
            self.dropped += 1

    def _start_thread(self) -> None:
        if self._thread is None or not self._thread.is_alive():
            self._thread = threading.Thread(target=self._run, name=self.name, daemon=True)
            self._thread.start()

    def _run(self) -> None:
        while True:
            job = self._jobs.get()
            if job is None:
                return
            try:
                job.posed = self._pose(job.character, job.values, job.t)
                job.posed.ahead = True
            except BaseException as exc:  # noqa: BLE001 - raised in the caller by take()
                job.error = exc
            finally:
                job.done.set()

    def _pose(self, character, values: dict[str, float], t: float) -> Posed:
        last = self._last
        if last is not None and last.values == values and character is self._own:
            # nothing moved: the same arrays (a view that sees them again draws nothing new)
            return Posed(t, values, last.vertices, last.normals)
        posed = self._deform(character, values, t)
        self._last = posed
        return posed

    def _deform(self, character, values: dict[str, float], t: float) -> Posed:
        clock = time.perf_counter
        t0 = clock()
        vertices = character.evaluate(values)
        t1 = clock()
        normals = character.normals(vertices) if self.normals else None
        t2 = clock()
        return Posed(t, values, vertices, normals, 1000.0 * (t1 - t0), 1000.0 * (t2 - t1))
