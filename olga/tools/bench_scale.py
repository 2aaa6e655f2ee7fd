"""``olga bench scale [--json]``: Olga and a 100,000-vertex Olga side by side.

The dense Olga is made in the run (:func:`olga.subdivide.at_least` on the default character,
the same as ``characters/build_olga_dense.py``, about 1.5 s) so the two are measured one after
the other on the same machine state.  For each character:

- ``offscreen``: the render benchmark's loop (:func:`olga.render.bench.measure`, 800 x 600,
  the window's multisampling), with two motions: ``all`` (every parameter moving: the worst
  case, the whole body's normals recomputed each frame) and ``speaking`` (the speech and face
  parameters moving, the body still: a character talking);
- ``window``: the same loops in a Tk window under the display (GLX), if there is one;
- ``export``: the export benchmark's sentence (about 5.8 s of speech) to an MP4, 640 x 480 at
  25 fps, pipelined: ``realtime_factor`` is seconds of speech per second of wall clock.

The dense Olga is measured twice, one run after the other: ``dense`` as the renderer draws it
by default (its level of detail wherever the level's error projects to under half a pixel,
:mod:`olga.render.detail`: the face view at 800 x 600 and the export's 640 x 480 both get it)
and ``dense_full`` with every triangle (``OLGA_DETAIL=full``, what ``--detail full`` gives).
``detail`` says what the level is: its triangles, its measured error in millimetres and in
pixels of the two views, and how long it took to make (or to read from the cache).

Goals (issue 16) for the dense one: window at least 30 fps, export at least real time.  The
load average is given with every figure: they are wall-clock.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

TARGET_WINDOW_FPS = 30.0
TARGET_REALTIME = 1.0
VERTICES = 100_000


def _export(character, utterance, tracks) -> dict:
    from olga import video
    from olga.tools.bench_export import FPS, SIZE

    with tempfile.TemporaryDirectory(prefix="olga-bench-") as folder:
        c0, t0 = time.process_time(), time.perf_counter()
        info = video.export_mp4(utterance=utterance, tracks=tracks,
                                path=Path(folder) / "scale.mp4", fps=FPS, width=SIZE[0],
                                height=SIZE[1], character=character, progress=False)
        wall = time.perf_counter() - t0
        cpu = time.process_time() - c0
    return {"wall_s": round(wall, 3), "cpu_s": round(cpu, 3), "frames": info.frames,
            "realtime_factor": round(utterance.duration / wall, 3),
            "fps": round(info.frames / wall, 2), "load_average": round(os.getloadavg()[0], 2)}


@contextlib.contextmanager
def _detail(value: str) -> Iterator[None]:
    """``OLGA_DETAIL=value`` for the renderers made inside (the export's among them)."""
    before = os.environ.get("OLGA_DETAIL")
    os.environ["OLGA_DETAIL"] = value
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("OLGA_DETAIL", None)
        else:
            os.environ["OLGA_DETAIL"] = before


def _level(character) -> dict:
    """The level of detail of ``character`` and what the two views make of it."""
    from olga.render import detail
    from olga.render.camera import Camera
    from olga.render.offscreen import OffscreenView
    from olga.render.renderer import Renderer

    out: dict = {}
    with OffscreenView(80, 60, 0):
        t0 = time.perf_counter()
        renderer = Renderer(character, detail="auto")
        out["made_or_read_s"] = round(time.perf_counter() - t0, 2)
        level = renderer.detail_level
        renderer.release()
    if level is None:
        return {"level": None}
    out.update(triangles=int(len(level.triangles)), error_mm=round(level.error, 3),
               tolerance_mm=level.tolerance, max_error_px=detail.MAX_ERROR_PX)
    box = np.stack([character.rest_vertices.min(axis=0), character.rest_vertices.max(axis=0)])
    for w, h in ((800, 600), (640, 480)):
        cam = Camera.preset("face", character, aspect=w / h)
        nearest = detail.nearest_depth(box, cam.view_matrix())
        out[f"face_{w}x{h}_px"] = round(level.projected_error(cam, h, nearest), 3)
    return out


def run(as_json: bool = False, frames: int = 90, character=None) -> dict:
    from olga import speech
    from olga.render import bench
    from olga.render.offscreen import OffscreenView
    from olga.speech.bench import SENTENCE_20
    from olga.subdivide import at_least

    if character is None:
        small, source = bench.load_character()
    else:
        small, source = character, f"{character.name} (given)"
    t0 = time.perf_counter()
    dense, how = at_least(small, VERTICES)
    made_s = time.perf_counter() - t0
    utterance = speech.synthesize(SENTENCE_20)
    tracks = speech.tracks(utterance)
    motions = {"all": bench.moving_values, "speaking": bench.speaking_values}
    result: dict = {"source": source, "dense_made_from": how, "dense_made_s": round(made_s, 2),
                    "audio_s": round(utterance.duration, 3), "cores": os.cpu_count(),
                    "targets": {"window_fps": TARGET_WINDOW_FPS,
                                "export_realtime_factor": TARGET_REALTIME}}
    with _detail("auto"):
        result["detail"] = _level(dense)
    for name, character, level in (("olga", small, "auto"), ("dense", dense, "auto"),
                                   ("dense_full", dense, "full")):
        r: dict = {"vertices": character.n_vertices, "triangles": int(len(character.triangles)),
                   "detail": level}
        with _detail(level):
            with OffscreenView(bench.WIDTH, bench.HEIGHT, 4) as view:
                r["offscreen"] = {m: bench.measure(character, frames=frames, view=view,
                                                   motion=f) for m, f in motions.items()}
            window = {m: bench.measure_window(character, frames=frames, motion=f)
                      for m, f in motions.items()}
            if all("window_error" not in w for w in window.values()):
                r["window"] = window
            else:
                r["window_error"] = next(w["window_error"] for w in window.values()
                                         if "window_error" in w)
            r["export"] = _export(character, utterance, tracks)
        result[name] = r
    if not as_json:
        _print(result)
    return result


def _print(r: dict) -> None:
    print(f"scale: {r['source']} and a dense copy ({r['dense_made_from']}, made in "
          f"{r['dense_made_s']:.1f} s); {os.cpu_count()} cores, figures wall-clock")
    keys = ("deform_ms", "normals_ms", "pose_wait_ms", "upload_ms", "draw_ms")
    lv = r["detail"]
    if lv.get("level") is None and "triangles" not in lv:
        print("  dense: no level of detail")
    else:
        print(f"  dense's level of detail: {lv['triangles']:,} triangles, error "
              f"{lv['error_mm']:.3f} mm = {lv['face_800x600_px']:.2f} px in the window's face "
              f"view, {lv['face_640x480_px']:.2f} px in the export's (drawn up to "
              f"{lv['max_error_px']:g} px); made or read in {lv['made_or_read_s']:.1f} s")
    for name in ("olga", "dense", "dense_full"):
        c = r[name]
        print(f"  {name}: {c['vertices']:,} vertices, {c['triangles']:,} triangles, detail "
              f"{c['detail']}")
        for motion, o in c["offscreen"].items():
            stages = " / ".join(f"{o[k]:.1f}" for k in keys)
            print(f"    offscreen {motion:<9} {o['fps']:6.1f} fps (p10 {o['fps_p10']:.1f})  "
                  f"deform / normals (pose thread) / pose wait / upload / draw {stages} ms  load "
                  f"{o['load_average']:.2f}")
        for motion, w in c.get("window", {}).items():
            print(f"    window    {motion:<9} {w['window_fps']:6.1f} fps (p10 "
                  f"{w['window_fps_p10']:.1f})  deform {w['window_deform_ms']:.1f}, normals "
                  f"{w['window_normals_ms']:.1f} (pose thread), pose wait "
                  f"{w['window_pose_wait_ms']:.1f}, draw {w['window_draw_ms']:.1f}, swap "
                  f"{w['window_swap_ms']:.1f} ms  load {w['window_load_average']:.2f}")
        if "window_error" in c:
            print(f"    window: not measured ({c['window_error']})")
        e = c["export"]
        print(f"    export    {e['realtime_factor']:.2f}x real time ({e['wall_s']:.2f} s wall, "
              f"{e['cpu_s']:.2f} s CPU, {e['fps']:.1f} frames/s)  load {e['load_average']:.2f}")
    d = r["dense"]
    print("  dense, as drawn by default (its level of detail):")
    if "window" in d:
        w = min(d["window"].values(), key=lambda w: w["window_fps"])
        verdict = "meets" if w["window_fps"] >= TARGET_WINDOW_FPS else "misses"
        print(f"  dense window, slower motion: {w['window_fps']:.1f} fps ({verdict} the "
              f"{TARGET_WINDOW_FPS:g} fps goal)")
    e = d["export"]["realtime_factor"]
    print(f"  dense export: {e:.2f}x real time "
          f"({'meets' if e >= TARGET_REALTIME else 'misses'} the {TARGET_REALTIME:g}x goal)")
