"""The worker process of live recordings (``olga::say -audio FILE`` in a window).

PocketSphinx holds Python's GIL while it decodes, so aligning in a thread would freeze the
window for as long as the alignment takes (2 s for a 5 s recording under load).  The work runs
in this process instead: ``python -m olga.speech.recording_worker`` reads requests from stdin
and writes the answers to stdout, each a pickle behind an 8-byte little-endian length, one at a
time: a request is ``(text, audio, textgrid)``, the answer the Utterance of
:func:`olga.speech.sources.utterance`, or ``("error", message)``.  The model is loaded once and
reused.  :class:`Worker` is the client (one per process, started on first use); its
:meth:`Worker.submit` returns a :class:`concurrent.futures.Future` whose waiting thread only
blocks on the pipe (no GIL held).
"""

from __future__ import annotations

import pickle
import subprocess
import sys
import threading
from concurrent.futures import Future, ThreadPoolExecutor


def _read(stream, n: int) -> bytes:
    data = b""
    while len(data) < n:
        chunk = stream.read(n - len(data))
        if not chunk:
            raise EOFError("the stream ended")
        data += chunk
    return data


def _send(stream, obj) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(len(data).to_bytes(8, "little") + data)
    stream.flush()


def _receive(stream):
    n = int.from_bytes(_read(stream, 8), "little")
    return pickle.loads(_read(stream, n))  # noqa: S301 - our own child process


class Worker:
    """The client side: a child process, started on first use, restarted if it died."""

    def __init__(self) -> None:
        self._proc: subprocess.Popen | None = None
        self._lock = threading.Lock()
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="olga-recording")

    def _process(self) -> subprocess.Popen:
        if self._proc is None or self._proc.poll() is not None:
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "olga.speech.recording_worker"],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        return self._proc

    def _call(self, request: tuple):
        with self._lock:
            proc = self._process()
            try:
                assert proc.stdin is not None and proc.stdout is not None
                _send(proc.stdin, request)
                return _receive(proc.stdout)
            except (EOFError, OSError, pickle.UnpicklingError) as exc:
                proc.kill()
                self._proc = None
                return ("error", f"the recording's worker process stopped ({exc})")

    def submit(self, text, audio, textgrid, fit_check: bool = True) -> Future:
        return self._pool.submit(self._call, (text, audio, textgrid, fit_check))

    def close(self) -> None:
        proc = self._proc
        if proc is not None and proc.poll() is None and proc.stdin is not None:
            proc.stdin.close()
            try:
                proc.wait(timeout=2)
            except subprocess.TimeoutExpired:
                proc.kill()


_WORKER: Worker | None = None
_WORKER_LOCK = threading.Lock()


def worker() -> Worker:
    """The process's one :class:`Worker`."""
    global _WORKER
    with _WORKER_LOCK:
        if _WORKER is None:
            import atexit

            _WORKER = Worker()
            atexit.register(_WORKER.close)
        return _WORKER


def main() -> int:
    from olga.speech import sources

    inp, out = sys.stdin.buffer, sys.stdout.buffer
    sys.stdout = sys.stderr  # nothing else may write on the answers' pipe
    while True:
        try:
            request = _receive(inp)
        except EOFError:
            return 0
        _send(out, sources._work(*request))


if __name__ == "__main__":
    sys.exit(main())
