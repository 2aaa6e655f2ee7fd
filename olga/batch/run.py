"""A batch from start to end: skip what is finished, run the rest, record, report.

:func:`run_batch` takes checked jobs (``olga.batch.jobs.read``) and an engine
(``olga.batch.pool``); it returns a :class:`Summary` and writes the report.  A job's result is
taken in the order jobs finish; for each one that succeeded the batch checks that every output
is there (with a Dask cluster: that the workers wrote to the shared filesystem) and records it in
the manifest at once, so a batch stopped at any moment resumes after the last finished job.
"""

from __future__ import annotations

import json
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from olga.batch.manifest import Manifest, output_state
from olga.batch.pool import remove_temporaries
from olga.video.progress import Progress

#: a temporary file of a job's output not written to for this long (s) is an earlier run's
STALE_S = 600.0


@dataclass
class Summary:
    """What a batch did: ``results`` by line (each a worker result, or a ``skipped`` /
    ``not run`` entry), the wall time, whether it was interrupted."""

    jobs_file: str
    engine: str
    results: dict[int, dict] = field(default_factory=dict)
    wall_s: float = 0.0
    interrupted: bool = False
    started: str = ""

    def count(self, status: str) -> int:
        return sum(1 for r in self.results.values() if r["status"] == status)

    @property
    def failed(self) -> list[dict]:
        return [r for _, r in sorted(self.results.items()) if r["status"] == "failed"]

    def exit_status(self) -> int:
        if self.interrupted:
            return 130
        return 1 if self.failed else 0

    def line(self) -> str:
        parts = [f"{self.count('ok')} done", f"{self.count('skipped')} already done",
                 f"{self.count('failed')} failed"]
        if self.count("not run"):
            parts.append(f"{self.count('not run')} not run")
        state = "interrupted" if self.interrupted else "finished"
        return (f"batch {state}: {', '.join(parts)} of {len(self.results)} jobs in "
                f"{self.wall_s:.1f} s ({self.engine})")

    def report(self) -> dict:
        """The machine-readable report (``--report FILE``)."""
        counts = {s: self.count(s) for s in ("ok", "skipped", "failed", "not run")}
        return {"jobs_file": self.jobs_file, "engine": self.engine, "started": self.started,
                "wall_s": round(self.wall_s, 3), "interrupted": self.interrupted,
                "exit_status": self.exit_status(), "counts": counts,
                "jobs": [self.results[k] for k in sorted(self.results)]}


class _JobsBar(Progress):
    """``batch [#####-----]  48%  12/25 jobs  1 failed  ETA 31 s`` (rates of less than one
    job a second do not round to 0)."""

    failed = 0

    def update(self, done: int, force: bool = False) -> None:
        now = time.perf_counter()
        if not force and now - self._last < 0.5 and done < self.total:
            return
        self._last = now
        frac = done / self.total
        elapsed = now - self.t0
        eta = elapsed / done * (self.total - done) if done else float("nan")
        bar = "#" * int(round(frac * self.width))
        failed = f"  {self.failed} failed" if self.failed else ""
        eta_text = f"ETA {eta:5.0f} s" if eta == eta else "ETA   ? s"
        self.stream.write(f"\r{self.label} [{bar:<{self.width}}] {frac:4.0%} {done}/{self.total} "
                          f"{self.unit}{failed}  {elapsed:5.0f} s  {eta_text} ")
        self.stream.flush()


def _terminate_as_interrupt(signum, frame):
    raise KeyboardInterrupt()


def run_batch(jobs: list, engine, manifest_path, *, force: bool = False,
              report_path=None, progress: bool | None = None, jobs_file: str = "",
              stream=None) -> Summary:
    """Run ``jobs`` (``olga.batch.jobs.Job``) on ``engine``; see the module docstring.
    ``progress``: a bar on stderr (None: when stderr is a terminal).  Ctrl-C (and SIGTERM,
    SIGHUP) stops the batch: the jobs in hand are abandoned without a trace, the summary and
    the report still written, and the exit status is 130."""
    out = stream or sys.stdout
    summary = Summary(jobs_file, engine.name,
                      started=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
    t0 = time.perf_counter()
    by_line = {job.line: job for job in jobs}
    previous = {}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        try:
            previous[sig] = signal.signal(sig, _terminate_as_interrupt)
        except (ValueError, OSError):  # not the main thread
            pass
    bar = None
    try:
        with Manifest(manifest_path) as manifest:
            todo = []
            for job in jobs:
                if not force and manifest.finished(job):
                    summary.results[job.line] = {"line": job.line, "id": job.id,
                                                 "status": "skipped", "error": None,
                                                 "outputs": job.outputs}
                else:
                    todo.append(job)
                    summary.results[job.line] = {"line": job.line, "id": job.id,
                                                 "status": "not run", "error": None,
                                                 "outputs": job.outputs}
            stale = sum(remove_temporaries(job.outputs, idle=STALE_S) for job in todo)
            if stale:
                print(f"removed {stale} temporary file{'s' if stale != 1 else ''} of an earlier "
                      "run that was killed", file=out)
            skipped = len(jobs) - len(todo)
            # the longest first: the last job, that one worker runs while the others have
            # nothing left, is then a short one (the results are reported by line anyway)
            todo.sort(key=lambda job: -job.cost)
            print(f"{len(jobs)} jobs: {skipped} already done, {len(todo)} to run"
                  + (f" on {engine.describe()}" if todo else ""), file=out, flush=True)
            want = sys.stderr.isatty() if progress is None else bool(progress)
            if todo and want:
                bar = _JobsBar(len(todo), "batch", unit="jobs")
                bar.update(0, force=True)
            done = 0
            try:
                for result in (engine.run([job.task() for job in todo]) if todo else ()):
                    if result is None:  # nothing finished yet
                        if bar is not None:
                            bar.update(done)
                        continue
                    job = by_line[result["line"]]
                    if result["status"] == "ok":
                        state = output_state(job.outputs)
                        if state is None:
                            missing = [p for p in job.outputs if not Path(p).exists()]
                            result.update(status="failed", error=(
                                f"the job ended well but {', '.join(missing)} is not there "
                                "(a worker on another machine without the shared folder?)"))
                        else:
                            manifest.record(job, state, result.get("seconds", 0.0))
                    result["outputs"] = job.outputs
                    summary.results[job.line] = result
                    done += 1
                    if bar is not None:
                        bar.failed += result["status"] == "failed"
                        bar.update(done)
                    elif result["status"] == "failed":
                        print(f"{jobs_file}:{job.line}: {job.id}: failed: "
                              f"{one_line(result['error'])}", file=sys.stderr, flush=True)
            except KeyboardInterrupt:
                summary.interrupted = True
            if bar is not None:
                bar.stream.write("\n")
                bar.stream.flush()
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        summary.wall_s = time.perf_counter() - t0
    _print_summary(summary, out, jobs_file)
    if report_path is not None:
        from olga.fileio import atomic_write

        atomic_write(report_path, (json.dumps(summary.report(), indent=2) + "\n").encode())
        print(f"wrote {report_path}", file=out)
    return summary


def one_line(text) -> str:
    """An error on one line of the summary (the report keeps it whole)."""
    return " ".join(str(text).split())


def _print_summary(summary: Summary, out, jobs_file: str) -> None:
    print(summary.line(), file=out)
    failed = summary.failed
    if failed:
        print(f"{len(failed)} job{'s' if len(failed) != 1 else ''} failed:", file=out)
        for r in failed:
            print(f"  {jobs_file}:{r['line']}: {r['id']}: {one_line(r['error'])}", file=out)
    if summary.interrupted and summary.count("not run"):
        print("run the same command again to go on: finished jobs are skipped", file=out)
    out.flush()
