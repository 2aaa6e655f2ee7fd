"""One job in a worker: ``olga say`` with the job's arguments, in a warm process.

:func:`run_job` is what every engine runs (a worker process of the local pool, a Dask worker):
it parses the job's ``argv`` with ``olga say``'s own parser and calls ``olga.speech.say_cli.main``,
the very path of the command, inside the worker's :class:`olga.video.studio.Studio` (its
characters, offscreen view and renderers kept from one job to the next).  What the command
prints goes into the result's ``log`` (so no progress bar or message of a worker reaches the
terminal); an error becomes the result's ``error``, one line, as ``olga say`` would print it.

The result is plain data (it crosses processes and machines)::

    {"line": 3, "id": "greeting", "status": "ok" | "failed", "error": None | "…",
     "traceback": None | "…" (a bug's), "log": "wrote …", "seconds": 4.2, "cpu_s": 5.1,
     "started_at": 1798000000.123, "worker": "host:pid",
     "studio": {"characters": 1, "views": 1, "renderers": 1}}

``seconds``: the job's wall time in the worker; ``cpu_s``: the worker process's CPU time over
it, all its threads (Mesa's rasteriser threads, the encoder); ``started_at``: when it started
(seconds since the epoch, the worker's clock).

Speech, GL and the encoder are imported on a worker's first job, not by this module.
"""

from __future__ import annotations

import io
import os
import socket
import threading
import time
import traceback
from contextlib import redirect_stderr, redirect_stdout

from olga.errors import OlgaError

_local = threading.local()


def _studio():
    studio = getattr(_local, "studio", None)
    if studio is None:
        from olga.video.studio import Studio

        studio = _local.studio = Studio()
    return studio


def run_job(task: dict) -> dict:
    """Run one job (``olga.batch.jobs.Job.task()``); never raises for the job's own errors
    (they are in the result), only for an interruption (KeyboardInterrupt, SystemExit)."""
    from olga.batch.jobs import say_namespace

    started, cpu = time.perf_counter(), time.process_time()
    out = io.StringIO()
    result = {"line": task["line"], "id": task["id"], "status": "ok", "error": None,
              "traceback": None, "log": "", "seconds": 0.0, "cpu_s": 0.0,
              "started_at": round(time.time(), 3),
              "worker": f"{socket.gethostname()}:{os.getpid()}"}
    studio = _studio()
    try:
        from olga.speech import say_cli

        args = say_namespace(task["argv"])
        with studio, redirect_stdout(out), redirect_stderr(out):
            status = say_cli.main(args)
        if status:
            result.update(status="failed", error=f"olga say ended with status {status}")
    except OlgaError as exc:
        result.update(status="failed", error=str(exc))
    except OSError as exc:
        where = f": {exc.filename}" if exc.filename else ""
        result.update(status="failed", error=f"{exc.strerror or exc}{where}")
    except MemoryError:
        result.update(status="failed", error="out of memory")
    except Exception as exc:  # a bug: the traceback goes into the report
        result.update(status="failed", error=f"internal error: {type(exc).__name__}: "
                      f"{str(exc)[:300]}", traceback=traceback.format_exc())
    result["log"] = out.getvalue()[-4000:]
    result["seconds"] = round(time.perf_counter() - started, 3)
    result["cpu_s"] = round(time.process_time() - cpu, 3)  # every thread of the worker
    result["studio"] = dict(studio.made)
    return result


# -- the local pool's worker process ---------------------------------------------------------

class Stop(KeyboardInterrupt):
    """Raised in a worker by SIGTERM: the job in hand is abandoned the way Ctrl-C abandons an
    ``olga say`` (temporary files removed, nothing half-written), and the worker ends."""


def _on_term(signum, frame):
    raise Stop()


def process_main(conn, env: dict[str, str] | None = None) -> None:
    """The loop of a worker process of :class:`olga.batch.pool.LocalPool`: receive a task,
    send its result, until ``None`` (or the pipe closes).  ``env``: variables set before
    anything is imported (``LP_NUM_THREADS``).  Ctrl-C at the terminal is the parent's to
    handle (ignored here); SIGTERM stops the job in hand cleanly."""
    import signal

    os.environ.update(env or {})
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _on_term)
    try:
        conn.send({"ready": os.getpid()})
        while True:
            try:
                task = conn.recv()
            except EOFError:
                break
            if task is None:
                break
            conn.send(run_job(task))
    except (KeyboardInterrupt, BrokenPipeError, EOFError):
        pass  # Stop, or a job that ended as interrupted (olga say's own handlers): the end
    finally:
        studio = getattr(_local, "studio", None)
        if studio is not None:
            try:
                studio.release()
            except Exception:  # noqa: S110 - the process is ending; nothing else to do
                pass
        conn.close()
