"""The view: ``olga::edit::view ...``, ``part ...``, ``wireframe``, ``overlay``,
``screenshot``, ``bench slider``, ``render``, and what the view draws over the mesh (the
weight overlay, the control point markers, the brush).

A command that changes only what is shown (not the character) goes here."""

from __future__ import annotations

from pathlib import Path

from olga.errors import OlgaError
from olga.tclbridge import CommandTable, Rows

ROWS = Rows()
command = ROWS.command


def register(table: CommandTable) -> None:
    """Add this module's rows to ``table``, in order."""
    ROWS.register(table)


@command("olga::edit::view size", "?width? ?height?")
def view_size(ctx, width: int | None = None, height: int | None = None) -> list:
    """The view size in pixels that pixel arguments refer to (the window sets it)."""
    e = ctx.e
    if width is not None:
        if height is None or width < 1 or height < 1:
            raise OlgaError("a view size is two positive integers: width height")
        e.view_size = (int(width), int(height))
        e.notify("view")
    return list(e.view_size)


@command("olga::edit::view preset", "face|body ?-yaw degrees?")
def view_preset(ctx, choice: str, yaw: float = 0.0) -> dict:
    """Frame the character ("face" or "body"), seen from `yaw` degrees (90: from its left)."""
    ctx.e.reset_camera(choice, yaw)
    return ctx.e.camera.as_dict()


@command("olga::edit::view orbit", "dyaw dpitch")
def view_orbit(ctx, dyaw: float, dpitch: float) -> dict:
    """Turn the camera about the target by degrees of yaw and pitch."""
    cam = ctx.e.require_camera()
    cam.orbit(dyaw, dpitch)
    ctx.e.notify("view")
    return cam.as_dict()


@command("olga::edit::view zoom", "factor")
def view_zoom(ctx, factor: float) -> dict:
    """Move closer by `factor` (> 1 closer)."""
    cam = ctx.e.require_camera()
    cam.zoom(factor)
    ctx.e.notify("view")
    return cam.as_dict()


@command("olga::edit::view pan", "dx dy")
def view_pan(ctx, dx: float, dy: float) -> dict:
    """Move the view by `dx` right and `dy` up, in view heights."""
    cam = ctx.e.require_camera()
    cam.pan(dx, dy)
    ctx.e.notify("view")
    return cam.as_dict()


@command("olga::edit::view get", "")
def view_get(ctx) -> dict:
    """The camera: target, distance, yaw, pitch, fov."""
    return ctx.e.require_camera().as_dict()


@command("olga::edit::view project", "vertex")
def view_project(ctx, vertex: int) -> list:
    """The pixel (x y) where a vertex of the shown pose appears."""
    e = ctx.e
    w, h = e.view_size
    px = e.require_camera().project(e.vertices()[e.check_vertex(vertex)], w, h)[0]
    return [round(float(px[0]), 2), round(float(px[1]), 2)]


@command("olga::edit::part show", "name")
def part_show(ctx, name: str) -> None:
    """Show a part."""
    ctx.e.character.part(name)
    ctx.e.hidden.discard(name)
    ctx.e.notify("view")


@command("olga::edit::part hide", "name")
def part_hide(ctx, name: str) -> None:
    """Hide a part (hidden parts are neither drawn nor picked nor painted)."""
    ctx.e.character.part(name)
    ctx.e.hidden.add(name)
    ctx.e.notify("view")


@command("olga::edit::part list", "")
def part_list(ctx) -> dict:
    """Parts: `name shown ...` (1 shown, 0 hidden)."""
    return {p.name: int(p.name not in ctx.e.hidden) for p in ctx.e.character.parts}


@command("olga::edit::wireframe", "?on?")
def edit_wireframe(ctx, on: bool | None = None) -> bool:
    """Draw the triangle edges over the surface (set or get)."""
    if on is not None:
        ctx.e.wireframe = bool(on)
        ctx.e.notify("view")
    return ctx.e.wireframe


OVERLAYS = ("weights", "selection", "none")


@command("olga::edit::overlay", "?what?")
def edit_overlay(ctx, what: str | None = None) -> str:
    """What the mesh colours show: `weights` (the current deformator's weights, dark blue low
    to yellow high (viridis), weight 0 uncoloured, the selection tinted white), `selection`
    (only the selection) or `none`."""
    if what is not None:
        if what not in OVERLAYS:
            raise OlgaError(f'bad overlay "{what}": must be weights, selection, or none')
        ctx.e.overlay = what
        ctx.e.notify("view")
    return ctx.e.overlay


@command("olga::edit::screenshot", "path")
def edit_screenshot(ctx, path: str) -> str:
    """Write the window (view, panels and console) as a PNG (needs the window)."""
    from olga.fileio import check_output

    check_output(path, (".png",))
    if ctx.window is None:
        raise OlgaError("olga::edit::screenshot needs the editor window")
    return str(ctx.window.screenshot(Path(path)))


@command("olga::edit::bench slider", "name ?frames?")
def bench_slider(ctx, name: str, frames: int = 120) -> float:
    """Move parameter `name`'s slider `frames` times, each drawn at once (deform, normals,
    upload, draw, swap); returns the updates per second (needs the window)."""
    if ctx.window is None:
        raise OlgaError("olga::edit::bench slider needs the editor window")
    return round(ctx.window.measure_slider(name, frames), 1)


@command("olga::edit::render", "path ?-width px? ?-height px?")
def edit_render(ctx, path: str, width: int = 800, height: int = 600) -> str:
    """Render the shown pose offscreen (EGL) to a PNG, with the view's camera and overlays."""
    from olga.fileio import check_output
    from olga.render.offscreen import OffscreenView
    from olga.render.renderer import Renderer

    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise OlgaError(f"image size {width}x{height}: each side must be within 16..8192 pixels")
    check_output(path, (".png",))  # before rendering: a missing folder, a folder, no .png
    e = ctx.e
    with OffscreenView(width, height) as view:
        r = Renderer(e.character)
        apply_view_state(e, r)
        view.render(r, e.require_camera())
        view.save_png(path)
        r.release()
    return path


def apply_view_state(e, renderer) -> None:
    """Give a renderer the editor's current pose, overlay, markers, hidden parts, wireframe."""
    v = e.vertices()
    renderer.update(v, e.character.normals(v))
    for p in e.character.parts:
        renderer.set_part_visible(p.name, p.name not in e.hidden)
    renderer.set_wireframe(e.wireframe)
    renderer.set_overlay_colors(overlay_colors(e))
    renderer.set_markers(markers(e))


#: marker colours (linear RGB) and sizes of the control points
MARKER_STYLE = {"pivot": ((1.0, 0.15, 0.0), 14.0), "prototype": ((0.0, 0.45, 1.0), 12.0),
                "target": ((0.9, 0.0, 0.55), 14.0)}


def overlay_colors(e):
    """The overlay the view shows: the current deformator's weights by the colour map (weight
    0 uncoloured), the selection tinted light (``editor.colors``); None when nothing shows."""
    import numpy as np

    from editor.colors import weight_colors

    if e.overlay == "none":
        return None
    w = np.zeros(e.n, dtype=np.float32)
    if e.overlay == "weights" and e.current_def is not None:
        w = e.weights()
    sel = e.selection
    if not (sel.any() or (w > 0).any()):
        return None
    return weight_colors(w, sel)


def markers(e) -> list:
    """The control points of the current deformator, and the brush under the mouse (a
    translucent disc as wide as the brush at that depth): ``(position mm, RGB or RGBA, size)``
    each."""
    out: list[tuple] = []
    for role, pos in e.control_points().items():
        rgb, size = MARKER_STYLE[role]
        out.append((pos, rgb, size))
    if e.brush_cursor is not None and e.camera is not None:
        import math

        import numpy as np

        cam = e.camera
        depth = float(np.linalg.norm(np.asarray(e.brush_cursor) - cam.eye))
        per_mm = e.view_size[1] / (2.0 * depth * math.tan(math.radians(cam.fov) / 2.0))
        out.append((e.brush_cursor, (1.0, 1.0, 1.0, 0.22), min(255.0, 2.0 * e.brush.radius * per_mm)))
    return out
