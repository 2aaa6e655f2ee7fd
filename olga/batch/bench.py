"""``olga bench batch [--json]``: the same jobs on one worker and on two, in one run, and what
the ratio of the two is made of.

The job set, :data:`JOBS` jobs: a short reply each (one sentence of 1.0-1.9 s, the lines of a
talking agent), every one writing a WAV, the timing JSON and a 320 x 240 MP4 at 25 fps of the
default character.  Such jobs are where a worker's start-up weighs most.  They run through
:func:`olga.batch.run.run_batch`, into fresh folders, on a :class:`~olga.batch.pool.LocalPool`
of 1 worker and of 2, ``rounds`` times in the order 1, 2, 2, 1, ... (so a load that drifts
during the run is shared by both); the best wall time of each counts.

For each run: the wall time (worker start-up included, as a user sees it), the CPU time of the
workers (all their threads), the seconds of speech made per wall second, and per worker what
the jobs' results say (``seconds``, ``cpu_s``, ``started_at``: olga.batch.worker):

- ``cores``: CPU / wall, how many of the machine's cores the batch kept busy;
- ``startup_s``: from the batch's start to each worker's first job (process start, the
  hand-over), and ``first_job_extra_cpu_s``: what a worker's first job costs beyond the others
  for its length (imports, the character, the EGL context, shaders: paid once per worker);
- ``tail_s``: from the moment the first worker ran out of jobs to the last job's end (one
  worker alone), and ``close_s`` from there to the end of the batch (the workers stopped).

The ratio of the two wall times is the goal (at least 1.7 with 2 workers on 2 cores).  It
cannot exceed ``cores / cores of one worker``: one worker alone already keeps more than one
core busy (Mesa llvmpipe's rasteriser threads, the encoder thread), and two can at most fill
the machine; ``bound`` is that figure.  The load average is printed before, between and after
(the machine is shared).
"""

from __future__ import annotations

import json
import os
import statistics
import tempfile
import time
import wave
from pathlib import Path

#: how many jobs, and of what
JOBS = 8
SIZE = (320, 240)
FPS = 25
TEXTS = ["Hello! I am Olga.", "A papa, a mama and a baba.", "The oven is on the left.",
         "Put the cup in the microwave.", "Five minutes at full power.", "Good morning to you.",
         "Is the door closed?", "Thank you, good bye."]
TARGET_RATIO = 1.7
ROUNDS = 2


def _jobs(folder: Path) -> Path:
    lines = []
    for i in range(JOBS):
        text = TEXTS[i % len(TEXTS)]
        lines.append(json.dumps({"id": f"b{i}", "text": text, "width": SIZE[0],
                                 "height": SIZE[1], "fps": FPS,
                                 "outputs": [f"out/b{i}.wav", f"out/b{i}.json",
                                             f"out/b{i}.mp4"]}))
    (folder / "out").mkdir()
    path = folder / "jobs.jsonl"
    path.write_text("\n".join(lines) + "\n")
    return path


def _speech_seconds(folder: Path) -> dict[str, float]:
    """Seconds of speech of each job's WAV, by job id."""
    out = {}
    for p in sorted((folder / "out").glob("*.wav")):
        with wave.open(str(p)) as w:
            out[p.stem] = w.getnframes() / w.getframerate()
    return out


def _workers(results: list[dict], speech: dict[str, float], t0: float, end: float) -> dict:
    """What the results say of the workers: start-up, the first job's extra cost, the tail."""
    by_worker: dict[str, list[dict]] = {}
    for r in sorted(results, key=lambda r: r.get("started_at", 0.0)):
        by_worker.setdefault(r.get("worker", "?"), []).append(r)
    # CPU per second of speech of the jobs that were not a worker's first
    rest = [r["cpu_s"] / speech[r["id"]] for rs in by_worker.values() for r in rs[1:]
            if speech.get(r["id"])]
    per_speech = statistics.median(rest) if rest else float("nan")
    startup, extra, ends = [], [], []
    for rs in by_worker.values():
        first = rs[0]
        startup.append(first["started_at"] - t0)
        if speech.get(first["id"]):
            extra.append(first["cpu_s"] - per_speech * speech[first["id"]])
        ends.append(max(r["started_at"] + r["seconds"] for r in rs) - t0)
    return {"startup_s": round(statistics.mean(startup), 3) if startup else None,
            "first_job_extra_cpu_s": round(statistics.mean(extra), 3) if extra else None,
            "cpu_per_speech_s": round(per_speech, 3),
            "tail_s": round(max(ends) - min(ends), 3) if ends else 0.0,
            "close_s": round(end - t0 - max(ends), 3) if ends else 0.0,
            "jobs_per_worker": sorted(len(rs) for rs in by_worker.values())}


def _one(root: Path, workers: int, tag: str) -> dict:
    import io

    from olga.batch import jobs as joblist
    from olga.batch.pool import LocalPool
    from olga.batch.run import run_batch

    folder = root / tag
    folder.mkdir()
    path = _jobs(folder)
    jobs = joblist.read(path)
    children = os.times()
    t0_epoch = time.time()
    t0 = time.perf_counter()
    summary = run_batch(jobs, LocalPool(workers), folder / "manifest.jsonl", progress=False,
                        stream=io.StringIO(), jobs_file=str(path))
    wall = time.perf_counter() - t0
    after = os.times()
    cpu = (after.children_user - children.children_user
           + after.children_system - children.children_system)
    failed = [f"{r['id']}: {r['error']}" for r in summary.failed]
    speech = _speech_seconds(folder)
    speech_s = sum(speech.values())
    results = [r for r in summary.results.values() if r["status"] == "ok"]
    out = {"workers": workers, "wall_s": round(wall, 2), "workers_cpu_s": round(cpu, 2),
           "cores": round(cpu / wall, 2), "speech_s": round(speech_s, 2),
           "speech_per_wall_s": round(speech_s / wall, 3),
           "jobs_ok": summary.count("ok"), "failed": failed,
           "job_s": sorted(round(r.get("seconds", 0.0), 2) for r in summary.results.values())}
    if results and not failed:
        out.update(_workers(results, speech, t0_epoch, t0_epoch + wall))
    return out


def run(as_json: bool = False, rounds: int = ROUNDS) -> dict:
    from olga.batch.pool import default_workers

    cores = default_workers()  # the cores this process may run on
    result: dict = {"jobs": JOBS, "size": list(SIZE), "fps": FPS, "cores": cores,
                    "load_average": [round(os.getloadavg()[0], 2)], "runs": []}
    order: list[int] = []
    for r in range(rounds):
        order += [1, 2] if r % 2 == 0 else [2, 1]
    with tempfile.TemporaryDirectory(prefix="olga-bench-batch-") as tmp:
        for i, workers in enumerate(order):
            run_result = _one(Path(tmp), workers, f"run{i}-w{workers}")
            result["runs"].append(run_result)
            result["load_average"].append(round(os.getloadavg()[0], 2))
            if not as_json:
                _print_run(run_result, result["load_average"][-1])
    walls = {w: [r["wall_s"] for r in result["runs"] if r["workers"] == w] for w in (1, 2)}
    best = {w: min(v) for w, v in walls.items()}
    pick = {w: next(r for r in result["runs"] if r["workers"] == w and r["wall_s"] == best[w])
            for w in (1, 2)}
    result["wall_s"] = {str(w): v for w, v in walls.items()}
    result["ratio"] = round(best[1] / best[2], 3)
    result["target_ratio"] = TARGET_RATIO
    result["target_met"] = result["ratio"] >= TARGET_RATIO
    one = pick[1]
    result["one_worker_cores"] = one["cores"]
    result["bound"] = round(cores / one["cores"], 3) if one["cores"] else None
    two = pick[2]
    result["two_workers_cores"] = two["cores"]
    result["cpu_ratio"] = round(two["workers_cpu_s"] / one["workers_cpu_s"], 3)
    if not as_json:
        _print_summary(result, best, one, two, cores)
    return result


def _print_run(r: dict, load: float) -> None:
    workers = r["workers"]
    extra = ""
    if "tail_s" in r:
        extra = (f"; start-up {r['startup_s']:.2f} s, first job +{r['first_job_extra_cpu_s']:.2f}"
                 f" s CPU, tail {r['tail_s']:.2f} s, close {r['close_s']:.2f} s")
    print(f"  {workers} worker{'s' if workers > 1 else ' '}: {r['wall_s']:6.2f} s wall, workers' "
          f"CPU {r['workers_cpu_s']:6.2f} s = {r['cores']:.2f} cores busy, "
          f"{r['speech_per_wall_s']:.2f} s of speech per s{extra}  (load {load:.2f})", flush=True)


def _print_summary(result: dict, best: dict, one: dict, two: dict, cores: int) -> None:
    print(f"olga bench batch: {JOBS} jobs (wav + json + {SIZE[0]}x{SIZE[1]} mp4 at {FPS} fps, "
          f"one sentence each) on {cores} cores, best of {len(result['wall_s']['1'])}")
    print(f"  1 worker {best[1]:.2f} s, 2 workers {best[2]:.2f} s: 2 workers are "
          f"{result['ratio']:.2f}x one (goal >= {TARGET_RATIO}: "
          f"{'met' if result['target_met'] else 'not met'})")
    if result["bound"]:
        print(f"  one worker alone keeps {one['cores']:.2f} cores busy, so {cores} cores allow "
              f"at most {result['bound']:.2f}x; 2 workers kept {two['cores']:.2f} busy with "
              f"{100 * (result['cpu_ratio'] - 1):+.0f} % CPU")
    if "tail_s" in two:
        idle = cores * two["wall_s"] - two["workers_cpu_s"]
        print(f"  2 workers: {idle:.2f} core-seconds idle: start-up {two['startup_s']:.2f} s "
              f"each, the tail {two['tail_s']:.2f} s (one worker alone at the end), closing "
              f"{two['close_s']:.2f} s; each worker's first job cost "
              f"{two['first_job_extra_cpu_s']:.2f} s CPU more (imports, character, EGL, "
              "shaders)")
    print(f"  load average {' -> '.join(f'{x:.2f}' for x in result['load_average'])}")
    for r in result["runs"]:
        if r["failed"]:
            print(f"  {r['workers']} workers: failed jobs: {'; '.join(r['failed'])}")
