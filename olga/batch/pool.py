"""The engines that run a batch's tasks: worker processes here, or a Dask cluster.

Both have ``run(tasks)``: an iterator of the results of :func:`olga.batch.worker.run_job` in
the order the jobs finish (and ``None`` now and then while nothing finished: a heartbeat for
the progress bar), and ``describe()``: where they run.

:class:`LocalPool` starts ``workers`` processes with the ``spawn`` method (a fresh interpreter
each: no GL context, eSpeak state or thread inherited from the parent by ``fork``), gives
each one's Mesa llvmpipe its share of the cores (``LP_NUM_THREADS``: cores / workers, unless
set), hands each one task at a time over its own pipe, and so always knows which job a worker has in hand.  A
worker that dies (a crash in a driver, the out-of-memory killer) fails its job with the reason
and is replaced; the others go on.  Closing the pool (at the end, on Ctrl-C, on SIGTERM) sends
SIGTERM to the workers still busy: each abandons its job the way an interrupted ``olga say``
does, removing its temporary files, so no file is left half-written; a worker that has not
ended after :data:`STOP_GRACE` seconds is killed.

:class:`DaskEngine` submits the same tasks to a Dask distributed cluster (``pip install
'olga[dask]'``): a scheduler's address, or a ``LocalCluster`` of ``workers`` processes started
for the batch on 127.0.0.1.  The workers must have Olga installed and see the job's files at the
same paths (a shared filesystem: docs/batch.md).

Both start their processes under :func:`main_left_alone`: a spawned process re-runs the
parent's ``__main__`` (a user's script that calls the batch without an ``if __name__ ==
"__main__":`` guard started the batch again in every worker, and every job failed with "the
worker process ended"); the workers need nothing from it.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
import types
from collections import deque
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from olga.errors import MissingDependency, OlgaError

#: seconds a worker has to end after SIGTERM before it is killed
STOP_GRACE = 15.0

DASK_INSTALL = "pip install 'olga[dask]'"


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def raster_threads(workers: int) -> int:
    """Mesa llvmpipe's rasteriser threads for each of ``workers`` processes: the cores shared
    out (at least 1), so that N workers do not run N times as many threads as there are cores."""
    return max(1, default_workers() // max(1, workers))


_MAIN_LOCK = threading.Lock()


@contextmanager
def main_left_alone():
    """Processes started (``spawn``) inside this block do not run the parent's ``__main__``
    module again: while it lasts, ``sys.modules["__main__"]`` is a bare module without a file
    or a spec, as in an interactive session, which is what ``multiprocessing`` looks at when
    it starts a process.  So a script may call the batch API at its top level, without an
    ``if __name__ == "__main__":`` guard (docs/batch.md)."""
    with _MAIN_LOCK:
        main = sys.modules.get("__main__")
        sys.modules["__main__"] = types.ModuleType("__main__")
        try:
            yield
        finally:
            if main is not None:
                sys.modules["__main__"] = main


class _Worker:
    def __init__(self, ctx, number: int, env: dict[str, str]):
        from olga.batch.worker import process_main

        self.number = number
        self.conn, child = ctx.Pipe(duplex=True)
        self.process = ctx.Process(target=process_main, args=(child, env), daemon=True,
                                   name=f"olga-batch-{number}")
        with main_left_alone():
            self.process.start()
        child.close()
        self.task: dict | None = None
        self.started = 0.0
        self.started_wall = 0.0
        self.stopped_at = 0.0

    def stop(self) -> None:
        if self.process.is_alive():
            try:
                os.kill(self.process.pid, signal.SIGTERM)
            except (OSError, TypeError):
                pass


def remove_temporaries(outputs: list[str], since: float | None = None,
                       idle: float | None = None) -> int:
    """Remove the temporary files of an atomic write of ``outputs`` (``olga.fileio``: a
    ``.NAME.XXXXXXXX`` file beside each) made at or after ``since`` (seconds since the epoch):
    what a worker killed by a signal it cannot catch left of the job it had in hand; or, with
    ``idle``, those not written to for ``idle`` seconds (what a batch killed with its workers
    left: a live writer's file keeps changing).  The outputs are that job's alone
    (``olga.batch.jobs`` refuses a file written by two jobs).  Returns how many were removed."""
    now = time.time()
    removed = 0
    for out in outputs:
        folder, name = os.path.split(out)
        try:
            entries = os.scandir(folder or ".")
        except OSError:
            continue
        with entries:
            for entry in entries:
                rest = entry.name[len(name) + 2:]
                if not (entry.name.startswith(f".{name}.") and len(rest) >= 8):
                    continue
                try:
                    mtime = entry.stat().st_mtime
                    if not entry.is_file(follow_symlinks=False):
                        continue
                    if (since is not None and mtime >= since - 1) or (
                            idle is not None and now - mtime > idle):
                        os.unlink(entry.path)
                        removed += 1
                except OSError:
                    pass
    return removed


def _death(process) -> str:
    code = process.exitcode
    if code is not None and code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"the worker process was killed by {name}"
    return f"the worker process ended (exit status {code})"


class LocalPool:
    """``workers`` processes on this machine (see the module docstring)."""

    name = "local"

    def __init__(self, workers: int, timeout: float | None = None):
        if workers < 1:
            raise OlgaError(f"--jobs {workers}: give at least 1 worker")
        self.workers = int(workers)
        #: seconds a job may take; a worker over it is stopped (SIGTERM) and its job fails
        self.timeout = timeout

    def describe(self) -> str:
        return f"{self.workers} worker process{'es' if self.workers != 1 else ''}"

    def run(self, tasks: list[dict]) -> Iterator[dict | None]:
        import multiprocessing
        from multiprocessing.connection import wait

        ctx = multiprocessing.get_context("spawn")
        queue = deque(tasks)
        n = min(self.workers, len(tasks))
        env = {} if "LP_NUM_THREADS" in os.environ else {"LP_NUM_THREADS": str(raster_threads(n))}
        pool = [_Worker(ctx, i, env) for i in range(n)]
        made = n
        try:
            while queue or any(w.task is not None for w in pool):
                for w in pool:  # hand out work to the idle ones
                    if w.task is None and queue and w.process.is_alive():
                        w.task, w.started = queue.popleft(), time.perf_counter()
                        w.started_wall = time.time()
                        try:
                            w.conn.send(w.task)
                        except (BrokenPipeError, OSError):
                            pass  # it died: seen below by its sentinel
                if self.timeout is not None:
                    self._enforce_timeout(pool)
                busy = {w.conn: w for w in pool}
                dead = {w.process.sentinel: w for w in pool}
                ready_list: list = wait([*busy, *dead], timeout=1.0)
                if not ready_list:
                    yield None  # a heartbeat: the progress bar's clock moves on
                for ready in ready_list:
                    found = busy.get(ready) or dead.get(ready)
                    if found is None or found not in pool:
                        continue
                    w = found
                    message: Any = None
                    if ready is w.conn:
                        try:
                            message = w.conn.recv()
                        except (EOFError, OSError):
                            message = None
                    if isinstance(message, dict) and "ready" in message:
                        continue
                    if message is not None:
                        w.task = None
                        yield message
                        continue
                    if w.process.is_alive() and ready is w.conn:
                        w.process.join(5.0)
                    # the worker is gone: its job fails, a new worker takes its place
                    task, w.task = w.task, None
                    w.process.join(1.0)
                    reason = (f"timed out after {self.timeout:g} s (stopped)" if w.stopped_at
                              else _death(w.process))
                    pool.remove(w)
                    w.conn.close()
                    if task is not None:
                        removed = remove_temporaries(task["outputs"], w.started_wall)
                        if removed:
                            reason += f" (its {removed} temporary file{'s' if removed > 1 else ''} removed)"
                        yield {"line": task["line"], "id": task["id"], "status": "failed",
                               "error": reason, "traceback": None, "log": "",
                               "seconds": round(time.perf_counter() - w.started, 3),
                               "worker": f"pid {w.process.pid}"}
                    if queue:
                        pool.append(_Worker(ctx, made, env))
                        made += 1
        finally:
            self._close(pool)

    def _enforce_timeout(self, pool: list[_Worker]) -> None:
        now = time.perf_counter()
        for w in pool:
            if w.task is None or self.timeout is None:
                continue
            if not w.stopped_at and now - w.started > self.timeout:
                w.stopped_at = now
                w.stop()  # the job is abandoned cleanly, the worker ends: seen by its sentinel
            elif w.stopped_at and now - w.stopped_at > STOP_GRACE and w.process.is_alive():
                w.process.kill()

    @staticmethod
    def _close(pool: list[_Worker]) -> None:
        for w in pool:  # idle ones end at None, busy ones at SIGTERM
            if w.task is None:
                try:
                    w.conn.send(None)
                except (BrokenPipeError, OSError):
                    pass
            else:
                w.stop()
        deadline = time.monotonic() + STOP_GRACE
        for w in pool:
            w.process.join(max(0.1, deadline - time.monotonic()))
            if w.process.is_alive():
                w.stop()
                w.process.join(1.0)
            if w.process.is_alive():
                w.process.kill()
                w.process.join(1.0)
            w.conn.close()


def import_dask():
    """``dask.distributed``, or the install hint."""
    try:
        import dask.distributed as distributed
    except ImportError as exc:
        raise MissingDependency("Dask distributed (for --engine dask)", DASK_INSTALL) from exc
    return distributed


class DaskEngine:
    """The tasks on a Dask distributed cluster (see the module docstring)."""

    name = "dask"

    def __init__(self, scheduler: str | None, workers: int):
        self.scheduler = scheduler
        self.workers = int(workers)
        self.distributed = import_dask()
        self.where = ""

    def describe(self) -> str:
        return self.where or (f"Dask scheduler {self.scheduler}" if self.scheduler else
                              f"a Dask LocalCluster of {self.workers} processes")

    def run(self, tasks: list[dict]) -> Iterator[dict]:
        from olga.batch.worker import run_job

        d = self.distributed
        cluster = None
        started = time.time()
        finished: set[int] = set()  # lines of the jobs whose result came
        try:
            if self.scheduler:
                try:
                    client = d.Client(self.scheduler, timeout="20s")
                except OSError as exc:
                    raise OlgaError(f"--scheduler {self.scheduler}: cannot reach the Dask "
                                    f"scheduler ({exc})") from None
            else:
                env = ({} if "LP_NUM_THREADS" in os.environ
                       else {"LP_NUM_THREADS": str(raster_threads(self.workers))})
                with main_left_alone():
                    cluster = d.LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                             processes=True, host="127.0.0.1",
                                             dashboard_address=None, silence_logs=40, env=env)
                client = d.Client(cluster)
        except ValueError as exc:
            raise OlgaError(f"--scheduler {self.scheduler}: {exc}") from None
        try:
            n = len(client.scheduler_info().get("workers", {}))
            self.where = (f"Dask scheduler {self.scheduler} ({n} workers)" if self.scheduler
                          else f"a Dask LocalCluster of {n} processes")
            futures = {client.submit(run_job, task, pure=False, retries=0,
                                     key=f"olga-batch-{task['line']}-{task['fingerprint']}"): task
                       for task in tasks}
            try:
                for future in d.as_completed(futures):
                    task = futures[future]
                    finished.add(task["line"])
                    try:
                        yield future.result()
                    except Exception as exc:  # the worker died, or could not run it at all
                        yield {"line": task["line"], "id": task["id"], "status": "failed",
                               "error": f"Dask: {type(exc).__name__}: {str(exc)[:300]}",
                               "traceback": None, "log": "", "seconds": 0.0, "worker": "?"}
            finally:
                client.cancel(list(futures), force=True)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
                # its worker processes are gone: what a job stopped half-way left is removed
                # (a remote cluster's jobs in hand go on and write whole files)
                for task in tasks:
                    if task["line"] not in finished:
                        remove_temporaries(task["outputs"], started)
