"""``olga batch JOBS.jsonl [--jobs N] [--engine local|dask] [--scheduler ADDR] [--timeout S]
[--force] [--manifest FILE] [--report report.json] [--check] [--progress|--no-progress]
[--voice V --character F --width W ...]``

Every job of the JSON Lines file is an ``olga say`` (docs/batch.md): the file is checked whole
first, then the jobs not yet finished run on N worker processes (or a Dask cluster), each
output written atomically; the manifest records each finished job, so running the same
command again resumes.  Exit status: 0 when every job is done, 1 when one failed, 2 for a bad
job list (nothing run), 130 when interrupted.
"""

from __future__ import annotations

import math
import os
import sys

from olga.errors import OlgaError


def configure(parser) -> None:
    parser.add_argument("jobs_file", metavar="JOBS.jsonl",
                        help="one job per line, a JSON object: text or audio, outputs, voice, "
                             "character, ... (docs/batch.md); - reads standard input")
    parser.add_argument("-j", "--jobs", type=int, default=None, metavar="N",
                        help="worker processes (default: one per core)")
    parser.add_argument("--engine", choices=("local", "dask"), default="local",
                        help="local: worker processes here (default); dask: a Dask distributed "
                             "cluster (pip install 'olga[dask]')")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="with --engine dask: the scheduler, e.g. tcp://host:8786 (default: "
                             "a LocalCluster of --jobs processes on this machine)")
    parser.add_argument("--timeout", type=float, metavar="SECONDS",
                        help="stop a job that takes longer (its worker is replaced; local "
                             "engine only)")
    parser.add_argument("--force", action="store_true",
                        help="run every job again, finished or not")
    parser.add_argument("--manifest", metavar="FILE",
                        help="the record of finished jobs (default: JOBS.manifest.jsonl beside "
                             "the jobs file)")
    parser.add_argument("--report", metavar="FILE.json",
                        help="write every job's outcome (status, error, outputs, time) as JSON")
    parser.add_argument("--check", action="store_true",
                        help="check the job list and say what would run; run nothing")
    bar = parser.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_true", default=None,
                     help="show the progress bar even when stderr is not a terminal")
    bar.add_argument("--no-progress", dest="progress", action="store_false",
                     help="no progress bar")
    defaults = parser.add_argument_group("defaults for the jobs that do not set them")
    defaults.add_argument("--voice")
    defaults.add_argument("--character", metavar="FILE")
    defaults.add_argument("--model")
    defaults.add_argument("--rate", type=int)
    defaults.add_argument("--pitch", type=int)
    defaults.add_argument("--smoothing", type=float)
    defaults.add_argument("--track-rate", type=float)
    defaults.add_argument("--fps", type=float)
    defaults.add_argument("--width", type=int)
    defaults.add_argument("--height", type=int)


def main(args) -> int:
    from olga.batch import jobs as joblist
    from olga.batch import manifest, pool
    from olga.batch.run import run_batch

    if args.scheduler and args.engine != "dask":
        raise OlgaError("--scheduler is the address of a Dask scheduler: give --engine dask too")
    workers = pool.default_workers() if args.jobs is None else args.jobs
    if not 1 <= workers <= 1024:
        raise OlgaError(f"--jobs {workers}: give 1 to 1024 workers")
    if args.timeout is not None:
        if not (math.isfinite(args.timeout) and args.timeout > 0):
            raise OlgaError(f"--timeout {args.timeout:g}: give a positive number of seconds")
        if args.engine == "dask":
            raise OlgaError("--timeout works with the local engine only (a Dask task cannot "
                            "be stopped once it runs)")
    engine = (pool.DaskEngine(args.scheduler, workers) if args.engine == "dask"
              else pool.LocalPool(workers, timeout=args.timeout))  # a missing extra: said now
    defaults = {key: getattr(args, key) for key in joblist.DEFAULTABLE}
    if defaults.get("character"):
        defaults["character"] = os.path.abspath(os.path.expanduser(defaults["character"]))
    jobs = joblist.read(args.jobs_file, defaults=defaults)
    manifest_path = args.manifest or manifest.default_path(args.jobs_file)
    if args.report:
        from olga.fileio import check_output

        check_output(args.report, (".json",))
    if args.check:
        done = []
        if not args.force and os.path.exists(manifest_path):
            with manifest.Manifest(manifest_path) as m:
                done = [j for j in jobs if m.finished(j)]
        print(f"{args.jobs_file}: {len(jobs)} jobs are fine; {len(done)} already done, "
              f"{len(jobs) - len(done)} to run")
        return 0
    summary = run_batch(jobs, engine, manifest_path, force=args.force,
                        report_path=args.report, progress=args.progress,
                        jobs_file=str(args.jobs_file), stream=sys.stdout)
    return summary.exit_status()
