"""The manifest of ``olga batch``: which jobs are finished, so that a batch run again resumes.

A JSON Lines file beside the jobs file (``jobs.jsonl`` -> ``jobs.manifest.jsonl``, or
``--manifest FILE``).  When a job has written all its files, one line is appended and made
durable (flushed and fsync'ed) before the next result is taken::

    {"fingerprint": "…", "id": "greeting", "line": 3, "finished": "2026-12-16T20:31:07Z",
     "seconds": 4.2, "outputs": {"/abs/out/a.wav": [88244, 1797452567123456789], …}}

``outputs`` maps each file to its ``[size in bytes, time of modification in ns]`` as the
batch saw it.  A job is finished, and skipped, when the manifest has a line with its
fingerprint (what it does and the state of the files it reads: ``olga.batch.jobs``) and each of
its outputs is still there with that size and time.  So a job whose text, options or input
files changed runs again, as does one whose output was deleted or replaced; a file that exists
without a line here (made by hand, or by a job killed between writing it and its line) is made
again.  Outputs are written atomically (``olga.fileio``), so one that exists is complete; a
line cut short by a kill is ignored when the manifest is read.

The manifest is locked (``flock``) while a batch runs, so two batches never share one.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from olga.errors import OlgaError


def default_path(jobs_file) -> Path:
    """``jobs.jsonl`` -> ``jobs.manifest.jsonl`` beside it (``-``: in the working folder)."""
    if str(jobs_file) == "-":
        return Path("batch.manifest.jsonl")
    p = Path(jobs_file).expanduser()
    stem = p.name[: -len(p.suffix)] if p.suffix else p.name
    return p.with_name(f"{stem}.manifest.jsonl")


def output_state(paths) -> dict[str, list[int]] | None:
    """``{path: [size, mtime_ns]}`` of each file, or None when one is missing."""
    state = {}
    for p in paths:
        try:
            st = os.stat(p)
        except OSError:
            return None
        state[str(p)] = [st.st_size, st.st_mtime_ns]
    return state


class Manifest:
    """The finished jobs of earlier runs (:meth:`finished`), and this run's (:meth:`record`).
    A context manager: the file is opened, locked and read on entry, closed on exit."""

    def __init__(self, path):
        self.path = Path(path)
        self.records: dict[str, dict] = {}
        self._file = None

    def __enter__(self) -> Manifest:
        folder = self.path.parent if str(self.path.parent) else Path(".")
        if not folder.is_dir():
            raise OlgaError(f"cannot write the manifest {self.path}: folder {folder} does not exist")
        try:
            self._file = open(self.path, "a+", encoding="utf-8")
        except OSError as exc:
            raise OlgaError(f"cannot write the manifest {self.path}: {exc.strerror or exc} "
                            "(--manifest FILE puts it elsewhere)") from None
        if os.name == "posix":
            import fcntl

            try:
                fcntl.flock(self._file.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                self._file.close()
                self._file = None
                raise OlgaError(f"{self.path}: another olga batch is running with this "
                                "manifest") from None
        self._file.seek(0)
        content = self._file.read()
        if content and not content.endswith("\n"):
            self._file.write("\n")  # after a line cut short, the next one starts on its own
            self._file.flush()
        for raw in content.splitlines():
            try:
                rec = json.loads(raw)
            except ValueError:
                continue  # a line cut short by a kill
            if isinstance(rec, dict) and isinstance(rec.get("fingerprint"), str):
                self.records[rec["fingerprint"]] = rec
        return self

    def __exit__(self, *exc) -> None:
        if self._file is not None:
            self._file.close()  # the lock goes with it
            self._file = None

    def finished(self, job) -> bool:
        """Whether ``job`` (an ``olga.batch.jobs.Job``) was finished by an earlier run and its
        outputs are as that run left them."""
        rec = self.records.get(job.fingerprint)
        if rec is None:
            return False
        recorded = rec.get("outputs")
        if not isinstance(recorded, dict) or sorted(recorded) != sorted(job.outputs):
            return False
        return output_state(job.outputs) == recorded

    def record(self, job, state: dict[str, list[int]], seconds: float) -> None:
        """Append ``job`` as finished with its outputs' ``state`` (:func:`output_state`)."""
        if self._file is None:
            raise OlgaError("the manifest is not open")
        rec = {"fingerprint": job.fingerprint, "id": job.id, "line": job.line,
               "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
               "seconds": round(float(seconds), 3), "outputs": state}
        self._file.write(json.dumps(rec) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        self.records[job.fingerprint] = rec

    def forget(self, job) -> None:
        """Drop ``job``'s record (``--force``: in memory; a new line replaces it on disk)."""
        self.records.pop(job.fingerprint, None)
