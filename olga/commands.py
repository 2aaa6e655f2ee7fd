"""The stage's Tcl commands: the character, parameters, trajectories, time, camera, images.

Rows for the one command table, added by :func:`register` when the composition root
(``olga.toolkit.build_table``) calls it; importing this module adds nothing anywhere.
Each function takes the :class:`~olga.context.Context` first (the session on stage, the
interpreter, the window's view if there is one) and its Tcl arguments as keywords, converted
by their annotations (see ``olga.tclbridge``).  The GUI adds nothing of its own: sliders, menus and the
console call these same commands.

Units: seconds, degrees, and each parameter's own unit; camera pans in view heights.
"""

from __future__ import annotations

from pathlib import Path

from olga.errors import OlgaError
from olga.tclbridge import Rows

ROWS = Rows()
command = ROWS.command


def register(table) -> None:
    """Add the stage's rows (character, parameters, trajectories, time, camera, images) to
    ``table``, in the order of this module."""
    ROWS.register(table)


# ---------------------------------------------------------------------------- the character


@command("olga::character load", "path")
def character_load(ctx, path: str) -> str:
    """Load a character file (`.glb`) and put it on stage; returns the character's name.

    All parameters start at their neutral values; trajectories and scheduled scripts of the
    previous character are dropped, the camera goes back to the "face" preset."""
    ctx.session.load(Path(path).expanduser())
    return ctx.session.character.name


@command("olga::character save", "path")
def character_save(ctx, path: str) -> str:
    """Save the character on stage to a file (atomically); returns the path."""
    from olga import charfile

    charfile.save(ctx.character, Path(path).expanduser())
    return str(path)


@command("olga::character info")
def character_info(ctx) -> dict:
    """A dict describing the character: `name file vertices triangles parts parameters
    landmarks`."""
    c = ctx.character
    return {
        "name": c.name,
        "file": str(ctx.session.path or ""),
        "vertices": len(c.rest_vertices),
        "triangles": len(c.triangles),
        "parts": [p.name for p in c.parts],
        "parameters": [p.name for p in c.parameters],
        "landmarks": sorted(c.landmarks),
    }


# ---------------------------------------------------------------------------- parameters


@command("olga::params", "?-group speech|face|body|other?")
def params(ctx, group: str | None = None) -> list:
    """The parameters as a list of dicts: `name unit min max neutral value group description`.

    `value` is the value shown now.  With `-group`, only that group's parameters."""
    c = ctx.character
    t = ctx.session.now()
    out = []
    for p in c.parameters:
        if group is not None and p.group != group:
            continue
        out.append({
            "name": p.name, "unit": p.unit, "min": float(p.min), "max": float(p.max),
            "neutral": float(p.neutral), "value": ctx.session.mixer.value(p.name, t),
            "group": p.group, "description": p.description,
        })
    return out


@command("olga::param", "name ?value?")
def param(ctx, name: str, value: float | None = None) -> float:
    """Get a parameter's current value, or set it at once (its trajectories stop).

    The value is in the parameter's unit (see `olga::params`) and must be in its range."""
    ctx.require()
    if value is None:
        return ctx.session.value(name)
    ctx.session.set_value(name, value)
    return ctx.session.value(name)


@command("olga::pose", "?values?")
def pose(ctx, values: list | None = None) -> dict:
    """Get the current pose as a dict `name value ...`, or set several parameters at once.

    All values are checked before any is set.  Returns the pose shown."""
    ctx.require()
    if values is not None:
        if len(values) % 2:
            raise OlgaError(f"a pose is a list of name-value pairs, got {len(values)} words")
        from olga.tclbridge import tcl_float

        pairs = {values[i]: tcl_float(values[i + 1]) for i in range(0, len(values), 2)}
        ctx.session.pose(pairs)
    t = ctx.session.now()
    return {n: ctx.session.mixer.value(n, t) for n in ctx.session.mixer.order}


@command("olga::reset")
def reset(ctx) -> None:
    """Every parameter back to neutral at once; all trajectories and tracks stop."""
    ctx.require()
    ctx.session.mixer.reset()
    ctx.session.changed()


# ---------------------------------------------------------------------------- trajectories


@command("olga::traj", "name keys ?-interp linear|smooth|step? ?-mode set|add? ?-layer L? ?-priority P?")
def traj(ctx, name: str, keys: list[float], interp: str = "linear", mode: str = "set",
         layer: str = "gesture", priority: float | None = None) -> int:
    """Start a trajectory on a parameter now: `keys` is `{t0 v0 t1 v1 ...}`, times in seconds
    after now.  Returns the trajectory's id.

    It takes over from the current value without a jump (a first key after 0 starts from the
    current value; one at 0 is blended into over 0.1 s).  `-interp`: `linear`, `smooth`
    (monotone cubic, eases in and out) or `step`.  `-mode set` drives the value; `-mode add`
    adds an offset on top of whatever sets it (speech, other layers).  `-layer` (default
    `gesture`) and `-priority` choose where it mixes: see docs/animation.md.  When a set
    trajectory ends, the parameter stays at its last value."""
    ch = ctx.session.traj(name, keys, interp=interp, mode=mode, layer=layer, priority=priority)
    return ch.id


@command("olga::traj -cancel", "name ?-layer L?")
def traj_cancel(ctx, name: str, layer: str | None = None) -> int:
    """Stop the trajectories on a parameter where they are; returns how many were stopped."""
    return ctx.session.cancel(name, layer)


@command("olga::layer", "name ?-priority P? ?-owns params?")
def layer(ctx, name: str, priority: float | None = None, owns: list | None = None) -> dict:
    """Get or change a mixing layer (made if new): a dict `name priority owns`.

    Higher priority wins among `set` channels; a layer's owned parameters ignore the other
    layers while it plays on them (speech owns the occlusions)."""
    character = ctx.require()
    for param_name in owns or ():
        character.param(param_name)  # a ParameterError naming the unknown one
    lay = ctx.session.mixer.layer(name, priority, owns)
    return {"name": lay.name, "priority": lay.priority, "owns": sorted(lay.owns)}


@command("olga::stop", "?layer?")
def stop(ctx, layer: str | None = None) -> int:
    """Fade out every channel of a layer (or of all layers) over 0.15 s; returns how many.

    Without a layer, or with `speech`, it also cuts the speech (`olga::say`): the sound stops
    and waiting utterances are dropped."""
    session = ctx.require_session()
    cut = 0
    if layer in (None, "speech") and session.speaker is not None:
        cut = session.speaker.stop()
    ctx.require()
    mixer, t = session.mixer, session.now()
    names = [layer] if layer is not None else list(mixer.layers)
    n = sum(mixer.stop(lay, t) for lay in names)
    session.changed()
    return n + cut


# ---------------------------------------------------------------------------- time


@command("olga::time")
def time_(ctx) -> float:
    """The animation clock, in seconds."""
    return ctx.session.now()


@command("olga::at", "delay script")
def at(ctx, delay: float, script: str) -> int:
    """Evaluate `script` at global level `delay` seconds from now on the animation clock (which
    offline rendering steps frame by frame).  Returns an id for `olga::at -cancel`."""
    return ctx.session.at(delay, lambda: ctx.run_script(script))


@command("olga::at -cancel", "id")
def at_cancel(ctx, id: int) -> int:
    """Cancel a script scheduled with `olga::at`; returns 1 if it was still pending."""
    return int(ctx.session.cancel_at(id))


@command("olga::busy")
def busy(ctx) -> bool:
    """1 while trajectories move or scheduled scripts are pending, else 0."""
    return ctx.session.busy()


@command("olga::stats")
def stats(ctx) -> dict:
    """The main window's animation loop: medians over its last 120 frames, as a dict.

    `fps` and `period_ms` (start to start of consecutive frames while something moves), then
    milliseconds per stage: `tick_ms` (mixer + deformation), `normals_ms`, `upload_ms`,
    `draw_ms` (issuing the drawing), `blit_ms` (0 when frames go straight into the window),
    `swap_ms` (the rest of the rasterising and the copy to the window), `tk_idle_ms`,
    `sliders_ms`; `path`, `view`, `load_average`.  Wall-clock figures: other work on the
    machine slows them.  Only in the main window (`olga bench render` measures without one)."""
    frame_stats = getattr(ctx.view, "frame_stats", None)
    if frame_stats is None:
        raise OlgaError("olga::stats: no main window here; the figures are its animation "
                        "loop's (olga bench render measures the loop without a window)")
    return frame_stats()


# ---------------------------------------------------------------------------- camera


@command("olga::camera preset", "face|body")
def camera_preset(ctx, choice: str) -> dict:
    """Frame the face or the whole body from the front."""
    from olga.render.camera import Camera

    aspect = ctx.view.aspect if ctx.view is not None and hasattr(ctx.view, "aspect") else 4 / 3
    ctx.session.camera = Camera.preset(choice, ctx.character, ctx.session.vertices, aspect)
    ctx.session.changed()
    return ctx.session.camera.as_dict()


@command("olga::camera orbit", "yaw pitch")
def camera_orbit(ctx, yaw: float, pitch: float) -> dict:
    """Turn the camera about the target by `yaw` and `pitch` degrees."""
    cam = ctx.camera()
    cam.orbit(yaw, pitch)
    ctx.session.changed()
    return cam.as_dict()


@command("olga::camera zoom", "factor")
def camera_zoom(ctx, factor: float) -> dict:
    """Move closer by `factor` (2 is twice as close, 0.5 twice as far)."""
    cam = ctx.camera()
    cam.zoom(factor)
    ctx.session.changed()
    return cam.as_dict()


@command("olga::camera pan", "dx dy")
def camera_pan(ctx, dx: float, dy: float) -> dict:
    """Move the view right by `dx` and up by `dy`, in view heights."""
    cam = ctx.camera()
    cam.pan(dx, dy)
    ctx.session.changed()
    return cam.as_dict()


@command("olga::camera get")
def camera_get(ctx) -> dict:
    """The camera as a dict: `target {x y z} distance yaw pitch fov` (mm and degrees)."""
    return ctx.camera().as_dict()


@command("olga::camera set", "?-target xyz? ?-distance mm? ?-yaw deg? ?-pitch deg? ?-fov deg?")
def camera_set(ctx, target: list[float] | None = None, distance: float | None = None,
               yaw: float | None = None, pitch: float | None = None,
               fov: float | None = None) -> dict:
    """Set camera fields; returns the camera as `olga::camera get` does."""
    import numpy as np

    cam = ctx.camera()
    # every field is checked before any is set
    if target is not None and len(target) != 3:
        raise OlgaError(f"a camera target is {{x y z}}, got {len(target)} numbers")
    if distance is not None and not cam.min_distance <= distance <= cam.max_distance:
        raise OlgaError(f"camera distance must be within {cam.min_distance:g}.."
                        f"{cam.max_distance:g} mm for this character, got {distance:g}")
    if fov is not None and not 1.0 <= fov <= 170.0:
        raise OlgaError(f"camera fov must be within 1..170 degrees, got {fov:g}")
    if target is not None:
        cam.target = np.array(target, dtype=np.float64)
    if distance is not None:
        cam.distance = distance
    if yaw is not None:
        cam.yaw = yaw
    if pitch is not None:
        cam.pitch = max(-89.0, min(89.0, pitch))
    if fov is not None:
        cam.fov = fov
    ctx.session.changed()
    return cam.as_dict()


# ---------------------------------------------------------------------------- images


@command("olga::render", "-o file ?-width pixels? ?-height pixels?")
def render(ctx, o: str, width: int = 800, height: int = 600) -> str:
    """Render the character as it is now into a PNG file, offscreen (no display needed).
    Returns the file name."""
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise OlgaError(f"image size {width}x{height}: each side must be within 16..8192 pixels")
    from olga.fileio import check_output

    path = Path(o).expanduser()
    if path.suffix.lower() != ".png":
        raise OlgaError(f"{o}: olga::render writes PNG files (name ending in .png)")
    check_output(path)  # a missing folder is refused (as by olga say -o), before rendering
    render_png(ctx.session, path, width, height, ctx.view)
    return str(path)


def render_png(session, path: Path, width: int, height: int, view=None) -> Path:
    """Render the session's character with its camera and save a PNG (atomically, through
    ``olga.fileio``): through ``view`` (the main window, which renders in its own GL context)
    if given, else offscreen (EGL)."""
    from olga.fileio import write_png

    if view is not None and hasattr(view, "render_image"):
        session.require_character()
        image = view.render_image(width, height)
    else:
        image = render_image(session, width, height)
    return write_png(path, image)


_OFFSCREEN: dict = {}


def render_image(session, width: int, height: int, vertices=None):
    """``(height, width, 3) uint8`` image of the session now (or of ``vertices (n, 3)``), drawn
    by the one renderer into an offscreen (EGL) context.  The view and renderer are kept for
    later renders of the same character and size."""
    from olga.render import offscreen

    offscreen.prepare_platform()
    from olga.render.camera import Camera
    from olga.render.renderer import Renderer

    character = session.require_character()
    if vertices is None:
        vertices = session.tick(session.now())
    camera = session.camera or Camera.preset("face", character, vertices, width / height)
    key = (id(character), width, height)
    if _OFFSCREEN.get("key") != key:
        release_offscreen()
        view = offscreen.OffscreenView(width, height)
        _OFFSCREEN.update(key=key, view=view, renderer=Renderer(character))
    view, renderer = _OFFSCREEN["view"], _OFFSCREEN["renderer"]
    view.make_current()
    renderer.update(vertices, character.normals(vertices))
    return view.render(renderer, camera)


def release_offscreen() -> None:
    """Free the offscreen view kept by :func:`render_image` (if any)."""
    if "view" in _OFFSCREEN:
        view, renderer = _OFFSCREEN["view"], _OFFSCREEN["renderer"]
        view.make_current()
        renderer.release()
        view.release()
    _OFFSCREEN.clear()
