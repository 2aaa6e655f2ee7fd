"""``olga bench export [--json]``: text to MP4, the pipelined exporter against the serial one.

The sentence of ``olga bench speech`` (20 words, about 5.8 s) is synthesised once and exported
three times with the default character, 640 x 480 at 25 fps, in one run: by the serial path
(``render_session(pipeline=False)``: the whole picture drawn, read back, converted and encoded
one frame after the other, as before issue 16) and by the pipelined one (the drawing on a GL
threads while the next frame is ticked: two offscreen contexts taking the frames in turn, only
what changed drawn again, pixel-pack buffers, an encoder thread), then by the pipelined one with
one GL context (``one_context``, the pipeline before 24 Dec).  For each: ``wall_s``, the process's
``cpu_s``, ``realtime_factor`` (``audio_s / wall_s``), ``fps`` (frames per wall-clock second),
``stages_ms`` per frame (``thread_*`` ran on the encoder thread, beside the others) and
``cpu_ms``, the CPU per frame by thread (``main``, llvmpipe's ``rasteriser`` threads, the
``gl_threads`` and the ``encoder_thread`` of the pipelined paths, ``other``: x264's threads,
the audio).  Then
the MP4s are decoded and their frames compared with the serial one's (``pixel_difference``,
``pixel_difference_one_context``), and the load
average is given: the figures are wall-clock.  Targets: at least 2x real time, same pixels.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from olga.speech.bench import SENTENCE_20

FPS = 25.0
SIZE = (640, 480)
TARGET_REALTIME = 2.0


def _rasteriser_cpu() -> float | None:
    """CPU seconds of llvmpipe's rasteriser threads (``llvmpipe-N``, alive as long as the
    process's GL screen) so far, from /proc/self/task; None where there is no /proc."""
    tasks = Path("/proc/self/task")
    if not tasks.is_dir():
        return None
    tick = os.sysconf("SC_CLK_TCK")
    total = 0.0
    for task in tasks.iterdir():
        try:
            if not (task / "comm").read_text().startswith("llvmpipe"):
                continue
            stat = (task / "stat").read_text()
        except OSError:  # the thread ended meanwhile
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        total += (int(fields[11]) + int(fields[12])) / tick  # utime + stime
    return total


def _frames(path) -> np.ndarray:
    import av

    with av.open(str(path)) as c:
        return np.stack([f.to_ndarray(format="rgb24") for f in c.decode(video=0)])


def run(as_json: bool = False, character=None) -> dict:
    from olga import speech, video

    utterance = speech.synthesize(SENTENCE_20)
    tracks = speech.tracks(utterance)
    audio_s = utterance.duration
    result: dict[str, Any] = {"text": SENTENCE_20, "audio_s": round(audio_s, 3), "fps_video": FPS,
              "size": list(SIZE), "load_average": [round(os.getloadavg()[0], 2)],
              "cores": os.cpu_count()}
    with tempfile.TemporaryDirectory(prefix="olga-bench-") as folder:
        paths = {}
        # the serial baseline, the pipelined export (two GL contexts taking frames in turn) and
        # the same with one GL context (the pipeline before 24 Dec), one after the other
        runs = (("serial", False, 1), ("pipelined", True, 2), ("one_context", True, 1))
        for name, pipeline, contexts in runs:
            path = Path(folder) / f"{name}.mp4"
            r0 = _rasteriser_cpu()
            c0, m0, t0 = time.process_time(), time.thread_time(), time.perf_counter()
            info = video.export_mp4(utterance=utterance, tracks=tracks, path=path, fps=FPS,
                                    width=SIZE[0], height=SIZE[1], progress=False,
                                    pipeline=pipeline, contexts=contexts,
                                    character=character)
            wall = time.perf_counter() - t0
            cpu, main = time.process_time() - c0, time.thread_time() - m0
            r1 = _rasteriser_cpu()
            stages = {k: round(v / info.frames, 3) for k, v in info.extra["stages_ms"].items()}
            # where the CPU went, ms per frame: this thread, llvmpipe's rasteriser threads, the
            # GL and encoder threads' own (the pipelined paths), the rest (x264's threads, audio)
            per = 1000.0 / info.frames
            threads = {"process": cpu * per, "main": main * per}
            if r0 is not None and r1 is not None:
                threads["rasteriser"] = (r1 - r0) * per
            for key, label in (("gl_cpu", "gl_threads"), ("thread_cpu", "encoder_thread")):
                if key in stages:
                    threads[label] = stages.pop(key)
            threads["other"] = threads["process"] - sum(
                v for k, v in threads.items() if k != "process")
            result[name] = {"wall_s": round(wall, 3), "cpu_s": round(cpu, 3),
                            "realtime_factor": round(audio_s / wall, 3),
                            "fps": round(info.frames / wall, 2), "frames": info.frames,
                            "stages_ms": stages,
                            "cpu_ms": {k: round(v, 2) for k, v in threads.items()}}
            if "drawn_share" in info.extra:  # only what changed is drawn again
                result[name]["drawn_share"] = info.extra["drawn_share"]
            if "contexts" in info.extra:
                result[name]["contexts"] = info.extra["contexts"]
            result["load_average"].append(round(os.getloadavg()[0], 2))
            paths[name] = path
        a = _frames(paths["serial"])
        for name, key in (("pipelined", "pixel_difference"),
                          ("one_context", "pixel_difference_one_context")):
            b = _frames(paths[name])
            d = np.abs(a.astype(np.int16) - b.astype(np.int16)) if a.shape == b.shape else None
            result[key] = (
                {"max": int(d.max()), "mean": round(float(d.mean()), 6), "frames": len(a)}
                if d is not None else {"error": f"frame arrays differ: {a.shape} vs {b.shape}"})
    new, old = result["pipelined"], result["serial"]
    for key in ("wall_s", "realtime_factor", "fps", "frames", "stages_ms"):  # the headline
        result[key] = new[key]
    result["speedup"] = round(old["wall_s"] / new["wall_s"], 3)
    result["cpu_ratio"] = round(new["cpu_s"] / old["cpu_s"], 3)
    result["speedup_one_context"] = round(old["wall_s"] / result["one_context"]["wall_s"], 3)
    result["target_realtime_factor"] = TARGET_REALTIME
    if not as_json:
        print(f"export: {audio_s:.2f} s of speech ({len(SENTENCE_20.split())} words) -> MP4 "
              f"{SIZE[0]}x{SIZE[1]} at {FPS:g} fps, {new['frames']} frames, "
              f"{'default character' if character is None else character.name}")
        for name in ("serial", "pipelined", "one_context"):
            r = result[name]
            per_frame = ", ".join(f"{k} {v:.1f}" for k, v in r["stages_ms"].items())
            print(f"  {name:<11} {r['wall_s']:7.2f} s wall ({r['cpu_s']:.2f} s CPU)  "
                  f"{r['realtime_factor']:5.2f}x real time  {r['fps']:6.1f} frames/s")
            print(f"             per frame, ms: {per_frame}")
            print("             CPU per frame, ms: " + ", ".join(
                f"{k} {v:.1f}" for k, v in r["cpu_ms"].items()))
        pd = result["pixel_difference"]
        verdict = "meets" if new["realtime_factor"] >= TARGET_REALTIME else "misses"
        print(f"  pipelined / serial: {result['speedup']:.2f}x wall, "
              f"{result['cpu_ratio']:.2f} of the CPU; {verdict} the "
              f"{TARGET_REALTIME:g}x real-time target ({new.get('contexts', 1)} GL contexts; "
              f"one context: {result['speedup_one_context']:.2f}x)")
        if "drawn_share" in new:
            print(f"  pipelined: {100 * new['drawn_share']:.0f} % of the view drawn per frame "
                  "(only what changed); the serial path draws it all")
        print(f"  decoded frames, serial vs pipelined: max difference {pd.get('max')}, mean "
              f"{pd.get('mean')} over {pd.get('frames')} frames; serial vs one context: max "
              f"{result['pixel_difference_one_context'].get('max')}")
        print(f"  load average {' -> '.join(f'{x:.2f}' for x in result['load_average'])} on "
              f"{result['cores']} cores")
    return result
