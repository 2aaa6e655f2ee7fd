"""``olga bench batch [--json]``: the same jobs on one worker and on two, in one run.

:data:`JOBS` jobs (a short sentence each: a WAV, the timing JSON and a 320 x 240 MP4 at 25 fps,
the default character) run through :func:`olga.batch.run.run_batch` twice, into two fresh
folders: on a :class:`~olga.batch.pool.LocalPool` of 1 worker, then of 2.  For each: the wall
time (worker start-up included, as a user sees it), the CPU time of the workers, the seconds of
speech made per wall second; then the ratio of the two wall times (the goal: at least 1.7 with
2 workers on 2 cores) and the load average before, between and after (the machine is shared:
``uptime``'s figure).  The order alternates when ``rounds`` > 1 (1, 2, 2, 1, ...), so a load that
drifts during the run is shared by both.
"""

from __future__ import annotations

import json
import os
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


def _speech_seconds(folder: Path) -> float:
    total = 0.0
    for p in sorted((folder / "out").glob("*.wav")):
        with wave.open(str(p)) as w:
            total += w.getnframes() / w.getframerate()
    return total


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
    t0 = time.perf_counter()
    summary = run_batch(jobs, LocalPool(workers), folder / "manifest.jsonl", progress=False,
                        stream=io.StringIO(), jobs_file=str(path))
    wall = time.perf_counter() - t0
    after = os.times()
    cpu = (after.children_user - children.children_user
           + after.children_system - children.children_system)
    failed = [f"{r['id']}: {r['error']}" for r in summary.failed]
    speech_s = _speech_seconds(folder)
    return {"workers": workers, "wall_s": round(wall, 2), "workers_cpu_s": round(cpu, 2),
            "speech_s": round(speech_s, 2), "speech_per_wall_s": round(speech_s / wall, 3),
            "jobs_ok": summary.count("ok"), "failed": failed,
            "job_s": sorted(round(r.get("seconds", 0.0), 2) for r in summary.results.values())}


def run(as_json: bool = False, rounds: int = 1) -> dict:
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    result: dict = {"jobs": JOBS, "size": list(SIZE), "fps": FPS, "cores": cores,
                    "load_average": [round(os.getloadavg()[0], 2)], "runs": []}
    order = []
    for r in range(rounds):
        order += [1, 2] if r % 2 == 0 else [2, 1]
    with tempfile.TemporaryDirectory(prefix="olga-bench-batch-") as tmp:
        for i, workers in enumerate(order):
            run_result = _one(Path(tmp), workers, f"run{i}-w{workers}")
            result["runs"].append(run_result)
            result["load_average"].append(round(os.getloadavg()[0], 2))
            if not as_json:
                print(f"  {workers} worker{'s' if workers > 1 else ' '}: {run_result['wall_s']:6.1f} s "
                      f"wall, workers' CPU {run_result['workers_cpu_s']:6.1f} s, "
                      f"{run_result['speech_per_wall_s']:.2f} s of speech per s"
                      f"  (load {result['load_average'][-1]:.2f})", flush=True)
    walls = {w: [r["wall_s"] for r in result["runs"] if r["workers"] == w] for w in (1, 2)}
    best = {w: min(v) for w, v in walls.items()}
    result["wall_s"] = {str(w): v for w, v in walls.items()}
    result["ratio"] = round(best[1] / best[2], 3)
    result["target_ratio"] = TARGET_RATIO
    result["target_met"] = result["ratio"] >= TARGET_RATIO
    if not as_json:
        print(f"olga bench batch: {JOBS} jobs (wav + json + {SIZE[0]}x{SIZE[1]} mp4 at {FPS} fps) "
              f"on {cores} cores")
        print(f"  1 worker {best[1]:.1f} s, 2 workers {best[2]:.1f} s: 2 workers are "
              f"{result['ratio']:.2f}x one (goal >= {TARGET_RATIO}: "
              f"{'met' if result['target_met'] else 'not met'})")
        print(f"  load average {' -> '.join(f'{x:.2f}' for x in result['load_average'])}")
        for r in result["runs"]:
            if r["failed"]:
                print(f"  {r['workers']} workers: failed jobs: {'; '.join(r['failed'])}")
    return result
