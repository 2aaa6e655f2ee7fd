"""``olga bench render``: frames per second of the animation loop, offscreen.

Each frame moves every parameter of the character (a sine per parameter, spread over its
range), then times the four stages of the loop offscreen (EGL): deformation (``Character.evaluate``), normals
(``Character.normals``), upload (``Renderer.update``) and drawing (``Renderer.draw`` plus
``glFinish``, so the GPU work is counted).  800 x 600, multisampling as the Tk view animates
(none on llvmpipe, 4x on hardware; a 4x figure is reported as well), an Olga-sized mesh:
``characters/olga.glb`` if it exists, else a synthetic character of about 20,000 triangles
with many parameters, built with the core API.  Where a display exists the same loop is
timed in a Tk window as well (:func:`measure_window`, the ``window_*`` figures).  Times in
milliseconds.
"""

from __future__ import annotations

import contextlib
import math
import os
import time

import numpy as np

WIDTH, HEIGHT = 800, 600
TARGET_FPS = 60.0


def synthetic_character(n_triangles: int = 20000, n_parameters: int = 40):
    """A head-like character of about ``n_triangles`` triangles: a skin ellipsoid, two eyes,
    a nose and two-sided lips, with ``n_parameters`` direct-mode deformators (rotations,
    translations and scalings on overlapping vertex patches with smooth weights)."""
    from olga.character import Character, Parameter, Part
    from olga.deform import Deformator, PointRef
    from olga.render.scene import uv_sphere

    rows = int(math.sqrt(n_triangles * 0.8 / 2.0 / 1.4))
    cols = int(rows * 1.4)
    pieces = [
        ("skin", (0, 0, 0), (75, 95, 85), (0.80, 0.52, 0.38, 1.0), False, rows, cols),
        ("eye_left", (30, 18, 68), (13, 13, 13), (0.92, 0.92, 0.90, 1.0), False, 24, 32),
        ("eye_right", (-30, 18, 68), (13, 13, 13), (0.92, 0.92, 0.90, 1.0), False, 24, 32),
        ("nose", (0, -8, 86), (11, 15, 13), (0.80, 0.50, 0.37, 1.0), False, 24, 32),
        ("lips", (0, -45, 72), (26, 8, 10), (0.62, 0.16, 0.16, 1.0), True, 24, 48),
    ]
    vertices, triangles, parts, offset, first = [], [], [], 0, 0
    for name, centre, radii, color, two_sided, r, c in pieces:
        v, t = uv_sphere(centre, radii, r, c)
        vertices.append(v)
        triangles.append(t + offset)
        parts.append(Part(name, first, len(t), color, two_sided))
        offset += len(v)
        first += len(t)
    v = np.vstack(vertices)
    t = np.vstack(triangles)
    rng = np.random.default_rng(7)
    parameters = []
    kinds = ("rotation", "translation", "scaling")
    for i in range(n_parameters):
        centre = v[rng.integers(len(v))]
        distance = np.linalg.norm(v - centre, axis=1)
        radius = 25.0 + 20.0 * rng.random()
        idx = np.flatnonzero(distance < radius)
        weights = (0.5 + 0.5 * np.cos(np.pi * distance[idx] / radius)).astype(np.float32)
        kind = kinds[i % 3]
        pivot = PointRef.at(centre - (0.0, 10.0, 10.0))
        if kind == "rotation":
            d = Deformator(kind, idx, weights, pivot=pivot, axis=(1.0, 0.0, 0.0), amount=8.0)
        elif kind == "translation":
            d = Deformator(kind, idx, weights, amount=tuple(rng.normal(0.0, 3.0, 3)))
        else:
            d = Deformator(kind, idx, weights, pivot=pivot, amount=(1.1, 0.95, 1.05))
        parameters.append(Parameter(f"p{i:02d}_{kind}", "%", 0.0, 100.0, 0.0, "face",
                                    deformators=[d]))
    landmarks = {"eye_left": _nearest(v, (30, 18, 81)), "eye_right": _nearest(v, (-30, 18, 81)),
                 "nose_tip": _nearest(v, (0, -8, 99))}
    return Character("synthetic", v, t, parts, parameters, landmarks)


def _nearest(v: np.ndarray, point) -> int:
    return int(np.argmin(np.linalg.norm(v - np.asarray(point), axis=1)))


def load_character():
    """``characters/olga.glb`` if it exists, else :func:`synthetic_character`."""
    from olga.paths import CHARACTERS

    path = CHARACTERS / "olga.glb"
    if path.exists():
        from olga import charfile

        return charfile.load(path), str(path)
    return synthetic_character(), "synthetic (about 20,000 triangles)"


def moving_values(character, t: float) -> dict:
    """Every parameter moving: a sine of its own frequency across its whole range."""
    out = {}
    for i, p in enumerate(character.parameters):
        phase = 0.5 + 0.5 * math.sin(2.0 * math.pi * (0.7 + 0.13 * i) * t + i)
        out[p.name] = p.min + (p.max - p.min) * phase
    return out


def speaking_values(character, t: float) -> dict:
    """The talking case: the speech and face parameters moving as in :func:`moving_values`,
    the body still (what a character does while it speaks without gesturing)."""
    moving = moving_values(character, t)
    return {p.name: moving[p.name] for p in character.parameters if p.group in ("speech", "face")}


def _p10_fps(frame_s: np.ndarray) -> tuple[float, float]:
    """``(fps_p10, fps_best10)`` of frame times in seconds: the 10th percentile of the frame
    rate (nine frames in ten are at least this fast: the slow tail a viewer notices) and the
    rate of the fastest tenth (what the loop does when it gets the machine)."""
    slow = float(np.percentile(frame_s, 90)) * 1000.0
    fast = float(np.percentile(frame_s, 10)) * 1000.0
    return round(1000.0 / slow, 1), round(1000.0 / fast, 1)


def measure(character, frames: int = 120, width: int = WIDTH, height: int = HEIGHT,
            samples: int | str = "auto", warmup: int = 30, view=None, motion=moving_values,
            pipelined: bool = True, **renderer_options) -> dict:
    """Run the animation loop offscreen; median milliseconds per stage and frames per second.

    ``samples``: multisampling, or ``"auto"`` for what the Tk view uses for animation frames
    on this GL renderer (:func:`olga.render.scene.animation_samples`).  ``view``: an existing
    :class:`~olga.render.offscreen.OffscreenView` to draw in (resized to ``width x height``),
    else one is made and released.  ``motion(character, t)``: the parameter values at ``t`` s
    (default :func:`moving_values`, every parameter moving).  ``pipelined``: the pose of frame
    ``k + 1`` (deformation and normals) is made on a thread of its own while frame ``k`` is
    drawn (:class:`olga.anim.frameloop.PosePipeline`, as the window does); False poses each
    frame before drawing it (the serial baseline).

    A frame is timed from its start to the end of its ``glFinish`` (the frames run back to
    back, so that is also start to start); ``fps`` is the median frame, ``fps_p10`` the 90th
    percentile.  ``deform_ms`` and ``normals_ms`` are where they ran (pipelined: on the pose
    thread, beside the drawing), ``pose_wait_ms`` what the frame waited for its pose (serial:
    all of it), ``values_ms`` the parameter values of the next frame made before drawing."""
    from olga.anim.frameloop import PosePipeline
    from olga.render.offscreen import OffscreenView

    own_view = view is None
    if own_view:
        view = OffscreenView(width, height, 4)
    view.make_current()
    restore = (view.width, view.height, view.samples_requested)
    from OpenGL import GL

    from olga.render.camera import Camera
    from olga.render.renderer import Renderer, gl_info
    from olga.render.scene import animation_samples

    info = gl_info()
    if samples == "auto":
        samples = animation_samples(info["renderer"])
    view.resize(width, height, int(samples))

    renderer = Renderer(character, **renderer_options)
    camera = Camera.preset("face", character, aspect=width / height)
    # deform, normals, pose wait, values of the next frame, upload, draw, whole frame
    stages = np.zeros((frames, 7))
    clock = time.perf_counter
    times = [frame / 60.0 for frame in range(-warmup, frames)]
    with PosePipeline(pipelined=pipelined) as poses:
        t0 = clock()
        for i, posed in enumerate(poses.frames(character, lambda t: motion(character, t), times)):
            t1 = clock()  # the pose of this frame is here, and the next one's is under way
            assert posed.normals is not None  # (asked for: PosePipeline(normals=True))
            renderer.update(posed.vertices, posed.normals)
            t2 = clock()
            view.framebuffer.bind()
            renderer.draw(camera, width, height)
            GL.glFinish()
            t3 = clock()
            frame = i - warmup
            if frame >= 0:
                stages[frame] = (posed.deform_ms / 1000.0, posed.normals_ms / 1000.0,
                                 posed.wait_ms / 1000.0, t1 - t0 - posed.wait_ms / 1000.0,
                                 t2 - t1, t3 - t2, t3 - t0)
            t0 = t3
        used = poses.used
    samples_used = view.samples
    renderer.release()
    if own_view:
        view.release()
    else:
        view.resize(*restore)
    ms = np.median(stages, axis=0) * 1000.0  # robust to the odd scheduler hiccup
    total = float(ms[6])
    p10, best10 = _p10_fps(stages[:, 6])
    return {
        "fps": round(1000.0 / total, 1),
        "fps_p10": p10,
        "fps_best10": best10,
        "pipelined": bool(pipelined),
        "deform_ms": round(float(ms[0]), 3),
        "normals_ms": round(float(ms[1]), 3),
        "pose_wait_ms": round(float(ms[2]), 3),
        "values_ms": round(float(ms[3]), 3),
        "upload_ms": round(float(ms[4]), 3),
        "draw_ms": round(float(ms[5]), 3),
        "frame_ms": round(total, 3),
        "poses_ahead": int(used),
        "frames": frames,
        "width": width,
        "height": height,
        "samples": samples_used,
        "vertices": int(len(character.rest_vertices)),
        "triangles": int(len(character.triangles)),
        "parameters": len(character.parameters),
        "renderer": info["renderer"],
        "load_average": round(os.getloadavg()[0], 2),  # other work on the machine meanwhile
    }


def measure_window(character, frames: int = 120, width: int = WIDTH, height: int = HEIGHT,
                   warmup: int = 30, motion=moving_values, pipelined: bool = True,
                   changes_only: bool = False) -> dict:
    """The same loop in a Tk window (:class:`~olga.render.tkview.TkView`, GLX): each frame
    takes its pose, hands it to the view, and draws and swaps at once, then lets Tk handle its
    events.  Pipelined (as the main window's loop, ``olga.app.animator``) the next frame's
    pose is started on the pose thread once the view has uploaded this one
    (``TkView.after_upload``) and made while this one is drawn.  Needs a display; returns
    ``{"window_error": why}`` without one.

    ``window_fps`` comes from the median frame, start to start; ``window_draw_ms`` is issuing
    the drawing, ``window_swap_ms`` the rest of the rasterising plus the copy to the X window
    (there is no ``glFinish`` in the window loop), ``window_path`` says whether frames go
    straight into the window's back buffer or through a framebuffer and a blit;
    ``window_deform_ms`` and ``window_normals_ms`` are where they ran, ``window_pose_wait_ms``
    what a frame waited for its pose.  ``changes_only``: the view's drawing of only what
    changed (``TkView.changes_only``; False: every frame whole, straight into the window);
    ``window_kept`` is the fraction of frames drawn into the kept picture,
    ``window_drawn_fraction`` the median fraction of the view drawn."""
    if not os.environ.get("DISPLAY"):
        return {"window_error": "no DISPLAY"}
    try:
        import tkinter

        from olga.render.tkview import TkView

        root = tkinter.Tk()
    except Exception as exc:  # noqa: BLE001  (reported in the figures, not fatal)
        return {"window_error": f"{type(exc).__name__}: {exc}"}
    import _tkinter

    from olga.anim.frameloop import PosePipeline

    def pump():
        while root.tk.dooneevent(_tkinter.ALL_EVENTS | _tkinter.DONT_WAIT):
            pass

    poses = PosePipeline(pipelined=pipelined)
    try:
        root.geometry(f"{width}x{height}+0+0")
        view = TkView(root, character, width=width, height=height)
        view.changes_only = changes_only
        view.pack(fill="both", expand=True)
        deadline = time.monotonic() + 10
        while (view.frames_drawn == 0 or view.winfo_width() != width) and time.monotonic() < deadline:
            pump()
            time.sleep(0.005)
        if view.frames_drawn == 0:
            return {"window_error": "the window never drew"}
        clock = time.perf_counter
        times = np.zeros((frames, 6))
        drawn = np.ones(frames)
        kept = np.zeros(frames, dtype=bool)
        starts = []
        for frame in range(-warmup, frames):
            t0 = clock()
            t = frame / 60.0
            posed = poses.take(t) or poses.now(character, motion(character, t), t)
            t1 = clock()
            view.update_vertices(posed.vertices, posed.normals)
            if pipelined and frame + 1 < frames:
                tn = (frame + 1) / 60.0
                values = motion(character, tn)

                def start(values=values, tn=tn) -> None:
                    poses.ahead(character, values, tn, tn)

                if not view.after_upload(start):
                    start()
            view.redraw_now()
            t2 = clock()
            pump()
            if frame >= 0:
                st = view.stats
                times[frame] = (posed.deform_ms / 1000.0, posed.normals_ms / 1000.0,
                                st.get("draw_ms", 0.0) / 1000.0, st.get("swap_ms", 0.0) / 1000.0,
                                clock() - t2, t1 - t0)
                starts.append(t0)
                drawn[frame] = st.get("drawn_fraction", 1.0)
                kept[frame] = st.get("path") == "framebuffer + blit"
        starts.append(clock())
        periods = np.diff(starts) * 1000.0
        ms = np.median(times, axis=0) * 1000.0
        period = float(np.median(periods))
        return {
            "window_fps": round(1000.0 / period, 1),
            "window_fps_p10": _p10_fps(periods / 1000.0)[0],
            "window_fps_best10": _p10_fps(periods / 1000.0)[1],
            "window_frame_ms": round(period, 3),
            "window_pipelined": bool(pipelined),
            "window_deform_ms": round(float(ms[0]), 3),
            "window_normals_ms": round(float(ms[1]), 3),
            "window_pose_wait_ms": round(float(ms[5]), 3),
            "window_draw_ms": round(float(ms[2]), 3),
            "window_swap_ms": round(float(ms[3]), 3),
            "window_events_ms": round(float(ms[4]), 3),
            "window_path": view.stats.get("path", ""),
            "window_kept": round(float(kept.mean()), 3),
            "window_drawn_fraction": round(float(np.median(drawn)), 3),
            "window_size": [view.winfo_width(), view.winfo_height()],
            "window_load_average": round(os.getloadavg()[0], 2),
        }
    finally:
        poses.close()
        with contextlib.suppress(Exception):
            root.destroy()


#: the drawing before this issue's changes, kept callable as the baseline of the comparison
BASELINE_OPTIONS = {"background_last": False, "frustum_cull": False}


def compare_drawing(character, view, frames: int = 60, width: int = WIDTH, height: int = HEIGHT,
                    samples: int = 0) -> dict:
    """The current drawing against :data:`BASELINE_OPTIONS`, side by side in one context:
    every frame is deformed once and drawn by both renderers in turn (each up to
    ``glFinish``; wall-clock and the process's CPU time, which includes llvmpipe's rasteriser
    threads).  Also the pixel difference of the two images of one pose (max and mean over
    the RGB channels), with and without 4x MSAA."""
    from OpenGL import GL

    from olga.render.camera import Camera
    from olga.render.renderer import Renderer

    view.make_current()
    restore = (view.width, view.height, view.samples_requested)
    view.resize(width, height, samples)
    new = Renderer(character)
    old = Renderer(character, background_last=BASELINE_OPTIONS["background_last"],
                   frustum_cull=BASELINE_OPTIONS["frustum_cull"])
    camera = Camera.preset("face", character, aspect=width / height)
    wall: dict[str, list[float]] = {"baseline": [], "new": []}
    cpu: dict[str, list[float]] = {"baseline": [], "new": []}
    for frame in range(-5, frames):
        vertices = character.evaluate(moving_values(character, frame / 60.0))
        normals = character.normals(vertices)
        for name, renderer in (("baseline", old), ("new", new)):
            renderer.update(vertices, normals)
            view.framebuffer.bind()
            c0, t0 = time.process_time(), time.perf_counter()
            renderer.draw(camera, width, height)
            GL.glFinish()
            if frame >= 0:
                wall[name].append(time.perf_counter() - t0)
                cpu[name].append(time.process_time() - c0)
    # the work saved, counted rather than timed: triangles of the parts skipped, and pixels
    # the gradient shades (all of them before; only those nothing covers now)
    culled = new.culled_triangles
    covered = None
    if not view.samples:
        view.framebuffer.bind()
        new.draw(camera, width, height)
        GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
        depth = np.frombuffer(GL.glReadPixels(0, 0, width, height, GL.GL_DEPTH_COMPONENT,
                                              GL.GL_FLOAT), np.float32)
        covered = int(np.count_nonzero(depth < 1.0))
    diffs = {}
    for msaa in (samples, 4):
        view.resize(width, height, msaa)
        images = [view.render(r, camera).astype(np.int16) for r in (old, new)]
        d = np.abs(images[0] - images[1])
        diffs[f"{msaa}x" if msaa else "no_msaa"] = {
            "max": int(d.max()), "mean": round(float(d.mean()), 6),
            "pixels_differing": int(np.count_nonzero(d.max(axis=2)))}
    old.release()
    new.release()
    view.resize(*restore)

    def fig(name):
        w = np.asarray(wall[name]) * 1000.0
        return {"draw_ms": round(float(np.median(w)), 3),
                "draw_p10_ms": round(float(np.percentile(w, 10)), 3),
                "draw_cpu_ms": round(float(np.median(cpu[name])) * 1000.0, 3)}

    base, now = fig("baseline"), fig("new")
    return {"baseline": {**BASELINE_OPTIONS, **base}, "new": now,
            "speedup_wall": round(base["draw_ms"] / now["draw_ms"], 3),
            "speedup_cpu": round(base["draw_cpu_ms"] / now["draw_cpu_ms"], 3),
            "pixel_difference": diffs, "frames": frames,
            "triangles": int(len(character.triangles)), "triangles_culled": int(culled),
            "background_pixels": {"baseline": width * height,
                                  "new": None if covered is None else width * height - covered},
            "load_average": round(os.getloadavg()[0], 2)}


def run(as_json: bool = False, frames: int = 120, window: bool = True, character=None) -> dict:
    """Measure and return the figures; print them as a table unless ``as_json``.

    The main figures are the animation loop as the Tk view runs it (multisampling "auto");
    ``msaa4_fps`` and ``msaa4_draw_ms`` repeat the measurement with 4x multisampling, as used
    for still frames and exported images."""
    from olga.render.offscreen import OffscreenView

    if character is None:
        character, source = load_character()
    else:
        source = f"{character.name} (given)"
    keys = ("fps", "fps_p10", "fps_best10", "deform_ms", "normals_ms", "pose_wait_ms",
            "upload_ms", "draw_ms", "frame_ms", "load_average")
    with OffscreenView(WIDTH, HEIGHT, 4) as view:
        # the pipelined loop (the window's) and the serial one, in turn: p, s, s, p; the
        # headline is the second pipelined run (the first warms llvmpipe up)
        runs = [measure(character, frames=frames, view=view, pipelined=p)
                for p in (True, False, False, True)]
        result = runs[3]
        result["runs"] = [{"pipelined": r["pipelined"], **{k: r[k] for k in keys}} for r in runs]
        serial = runs[2]
        result["serial"] = {k: serial[k] for k in keys}
        result["pipelined_vs_serial"] = round(serial["frame_ms"] / result["frame_ms"], 3)
        if result["samples"] < 4:
            msaa4 = measure(character, frames=max(frames // 2, 10), samples=4, view=view)
            result["msaa4_fps"], result["msaa4_draw_ms"] = msaa4["fps"], msaa4["draw_ms"]
        result["compare"] = compare_drawing(character, view, frames=max(frames // 2, 10),
                                            samples=result["samples"])
    result["character"] = source
    if window:
        result.update(measure_window(character, frames=frames))
        if "window_fps" in result:
            serial_window = measure_window(character, frames=frames, pipelined=False)
            result["window_serial"] = {k[len("window_"):]: v for k, v in serial_window.items()
                                       if k in ("window_fps", "window_fps_p10",
                                                "window_frame_ms", "window_load_average")}
    if as_json:  # the caller (olga bench --json) prints the figures as JSON
        return result
    total = result["frame_ms"]
    msaa = f"{result['samples']}x MSAA" if result["samples"] else "no MSAA"
    print(f"render benchmark: {result['width']} x {result['height']}, {msaa} (as the window "
          f"animates on this renderer), {result['renderer']}")
    print(f"character: {source}: {result['vertices']} vertices, {result['triangles']} triangles, "
          f"{result['parameters']} parameters, all moving")
    print("  the pose of frame k + 1 (deformation, normals) is made on a thread of its own while "
          "frame k is drawn")
    for key, label in (("deform_ms", "deformation (pose thread)"),
                       ("normals_ms", "normals (pose thread)"),
                       ("pose_wait_ms", "waiting for the pose"),
                       ("values_ms", "values of the next"), ("upload_ms", "upload"),
                       ("draw_ms", "drawing")):
        print(f"  {label:<26} {result[key]:8.2f} ms")
    verdict = "meets" if result["fps_p10"] >= TARGET_FPS else "misses"
    print(f"  {'frame':<12} {total:8.2f} ms  -> {result['fps']:.1f} fps (median); p10 "
          f"{result['fps_p10']:.1f} fps (nine frames in ten at least this fast: {verdict} the "
          f"{TARGET_FPS:.0f} fps target), fastest tenth {result['fps_best10']:.1f} fps")
    for r in result["runs"]:
        print(f"  {'pipelined' if r['pipelined'] else 'serial   '}: {r['fps']:5.1f} fps, p10 "
              f"{r['fps_p10']:5.1f} ({r['frame_ms']:.2f} ms a frame: pose wait "
              f"{r['pose_wait_ms']:.2f}, drawing {r['draw_ms']:.2f}), load {r['load_average']:.2f}")
    print(f"  pipelined against serial (the runs before last and last): "
          f"{result['pipelined_vs_serial']:.2f}x the frame rate")
    print(f"  load average during the run: {result['load_average']:.2f} "
          f"(on {os.cpu_count()} cores; figures are wall-clock)")
    if "msaa4_fps" in result:
        print(f"  with 4x MSAA (still frames, video): drawing {result['msaa4_draw_ms']:.2f} ms "
              f"-> {result['msaa4_fps']:.1f} fps")
    cmp = result["compare"]
    b, n = cmp["baseline"], cmp["new"]
    print(f"  drawing, baseline ({', '.join(f'{k}={v}' for k, v in BASELINE_OPTIONS.items())}) "
          f"vs now, side by side: {b['draw_ms']:.2f} -> {n['draw_ms']:.2f} ms wall "
          f"(p10 {b['draw_p10_ms']:.2f} -> {n['draw_p10_ms']:.2f}), {b['draw_cpu_ms']:.2f} -> "
          f"{n['draw_cpu_ms']:.2f} ms CPU: {cmp['speedup_wall']:.2f}x wall, "
          f"{cmp['speedup_cpu']:.2f}x CPU")
    bgp = cmp["background_pixels"]
    print(f"  work: {cmp['triangles_culled']} of {cmp['triangles']} triangles outside the view "
          f"skipped; gradient shaded on {bgp['new'] if bgp['new'] is not None else '?'} of "
          f"{bgp['baseline']} pixels")
    for key, d in cmp["pixel_difference"].items():
        print(f"  pixel difference baseline/now ({key.replace('_', ' ')}): max {d['max']}, mean "
              f"{d['mean']:.6f}, {d['pixels_differing']} pixels differ")
    if "window_fps" in result:
        w, h = result["window_size"]
        print(f"window ({w} x {h}, Tk + GLX, {result['window_path']}): "
              f"{result['window_fps']:.1f} fps ({result['window_frame_ms']:.2f} ms a frame: "
              f"drawing {result['window_draw_ms']:.2f}, rasterising + swap "
              f"{result['window_swap_ms']:.2f}, Tk events {result['window_events_ms']:.2f}); "
              f"p10 {result['window_fps_p10']:.1f} fps, fastest tenth "
              f"{result['window_fps_best10']:.1f} fps; load "
              f"{result['window_load_average']:.2f}")
        ws = result.get("window_serial")
        if ws:
            print(f"  the window's serial loop: {ws['fps']:.1f} fps, p10 {ws['fps_p10']:.1f}, "
                  f"load {ws['load_average']:.2f}")
    elif "window_error" in result:
        print(f"window: not measured ({result['window_error']})")
    return result


if __name__ == "__main__":  # pragma: no cover
    run()
