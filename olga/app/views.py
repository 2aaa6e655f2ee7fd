"""The 3D view of the main window, whichever the display allows: :class:`GLView`
(``olga.render.tkview.TkView``, OpenGL in a Tk frame), :class:`ImageView` (the same renderer's
offscreen EGL images in a Tk photo) or :class:`PlaceholderView` (a frame with a message);
:func:`make_view` picks the first that works and says why the others did not."""

from __future__ import annotations

import sys
import time
from typing import Any


class ImageView:
    """The renderer's offscreen images shown in a Tk photo: for displays without OpenGL."""

    kind = "offscreen-image"

    def __init__(self, parent, session, width: int = 640, height: int = 480):
        import tkinter as tk

        self.session = session
        self.widget = tk.Label(parent, width=width, height=height, background="#c8ced8",
                               borderwidth=0, highlightthickness=0)
        self.width, self.height = width, height
        self._photo: Any = None  # ImageTk.PhotoImage
        self.widget.bind("<Configure>", self._on_configure)

    @property
    def aspect(self) -> float:
        return self.width / max(1, self.height)

    def _on_configure(self, event) -> None:
        w, h = max(64, event.width), max(64, event.height)
        if (w, h) != (self.width, self.height):
            self.width, self.height = w, h
            self.session.changed()

    def show(self, vertices, normals=None) -> None:
        from PIL import Image, ImageTk

        from olga import commands

        if vertices is None:
            return
        image = commands.render_image(self.session, self.width, self.height, vertices)
        self._photo = ImageTk.PhotoImage(Image.fromarray(image), master=self.widget)
        self.widget.configure(image=self._photo, width=self.width, height=self.height)


class PlaceholderView:
    """No renderer at all: a frame saying why."""

    kind = "placeholder"

    def __init__(self, parent, session, reason: str, width: int = 640, height: int = 480):
        import tkinter as tk

        self.widget = tk.Label(parent, text=f"no 3D view: {reason}", width=60, height=20,
                               background="#c8ced8", wraplength=400)
        self.aspect = width / height

    def show(self, vertices, normals=None) -> None:
        pass


class GLView:
    """``olga.render.tkview.TkView``, the OpenGL canvas, behind the same small interface.

    The view and the session share one camera object: the view's mouse handling (orbit, pan,
    zoom) moves the camera that ``olga::camera`` reports, and a camera set by ``olga::camera``
    is handed to the view at the next frame."""

    kind = "opengl"

    def __init__(self, parent, session, width: int = 640, height: int = 480):
        from olga.render.tkview import TkView

        self.session = session
        self.view = TkView(parent, session.character, camera=session.camera,
                           width=width, height=height)
        self.widget = self.view
        self._shown = None

    @property
    def aspect(self) -> float:
        w, h = self.widget.winfo_width(), self.widget.winfo_height()
        return w / h if w > 1 and h > 1 else 4 / 3

    def show(self, vertices, normals=None) -> dict:
        """Hand new vertices and their normals (computed here if not given) to the view;
        returns the stages in ms: the normals of this frame (when computed here), and the
        view's figures of the frame it drew last (``shown_after_ms``: from its vertices being
        handed over to their being on screen)."""
        if self.session.camera is not None and self.view.camera is not self.session.camera:
            self.view.set_camera(self.session.camera)
        stages = {}
        if vertices is not None and vertices is not self._shown:
            if normals is None:
                t0 = time.perf_counter()
                normals = self.session.character.normals(vertices)
                stages["normals_ms"] = 1000.0 * (time.perf_counter() - t0)
            self.view.update_vertices(vertices, normals)
            self._shown = vertices
        stats = self.view.stats
        for key in ("upload_ms", "draw_ms", "blit_ms", "swap_ms", "tk_idle_ms", "display_ms",
                    "shown_after_ms"):
            if key in stats:
                stages[key] = stats[key]
        if "path" in stats:
            stages["path"] = stats["path"]
        return stages

    def set_character(self, character) -> None:
        self._shown = None
        self.view.set_character(character, self.session.camera)

    def render_image(self, width: int, height: int):
        """An image of the view's scene at another size, in the view's own GL context."""
        vertices = self.session.vertices
        if vertices is not None and vertices is not self._shown:
            self.show(vertices)
        return self.view.render_image(width, height, camera=self.session.camera)


def make_view(parent, session, prefer: str = "opengl"):
    """The best view that works here: OpenGL, else offscreen images, else a placeholder."""
    errors = []
    kinds = ["opengl", "offscreen-image"] if prefer == "opengl" else [prefer]
    for kind in kinds:
        try:
            if kind == "opengl":
                return GLView(parent, session)
            if kind == "offscreen-image":
                from olga.render.offscreen import EGLContext

                EGLContext().release()  # fails here if EGL cannot work
                return ImageView(parent, session)
        except Exception as exc:  # noqa: BLE001  (reported in the window and on stderr)
            errors.append(f"{kind}: {exc}")
    reason = "; ".join(errors) or "no renderer requested"
    print(f"olga: {reason}", file=sys.stderr)
    return PlaceholderView(parent, session, reason)
