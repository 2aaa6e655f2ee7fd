"""The OpenGL view in a Tk window: a pyopengltk ``OpenGLFrame`` that owns one Renderer.

The frame's GLX context is made by pyopengltk when the widget is first mapped.  Single-sampled
animation frames (software rasterisers) are drawn straight into the window's back buffer when it
has a depth buffer; multisampled frames (hardware, and the refined still frame) are drawn into a
framebuffer of the window's own context and blitted to the window, so the window needs no
multisampled visual.  :meth:`TkView.render_image` renders any size offscreen in the *same*
context (``olga::render -o file.png`` from the main window).  If the widget has no context
(never mapped), :meth:`TkView.render_image` falls back to an EGL
:class:`~olga.render.offscreen.OffscreenView` in the same process.

Platform: PyOpenGL must use its GLX platform (the default when ``DISPLAY`` is set).  EGL
offscreen views work alongside it, see :mod:`olga.render.offscreen`.

Mouse: left-drag orbits, right- or middle-drag (or shift + left-drag) pans, the wheel zooms
(``<MouseWheel>``, and ``<Button-4>`` / ``<Button-5>`` on X11).

Conventions: vertices and normals ``(n, 3) float32`` in millimetres; images
``(h, w, 3) uint8``, top row first.
"""

from __future__ import annotations

import contextlib
import io
import sys
import time
from typing import TYPE_CHECKING

import numpy as np

from olga.errors import MissingDependency, OlgaError
from olga.render.camera import ORBIT_PER_PIXEL, ZOOM_STEP

if TYPE_CHECKING:
    from olga.render.renderer import Renderer

#: after this many milliseconds without a change, redraw once with full multisampling
REFINE_AFTER_MS = 200
#: single-sampled animation frames are drawn into a framebuffer that keeps the picture, only
#: where they changed (``Renderer.draw(changes_only=True)``), and blitted to the window while
#: the changed rectangles stay under this fraction of the view ...
KEEP_BELOW = 0.6
#: ... otherwise (everything moving, the camera turning) this many frames go straight into
#: the window's back buffer, which saves the blit, before the kept picture is tried again
DIRECT_FRAMES = 30


def _release_egl() -> None:
    """Make no EGL context current on this thread: libglvnd refuses a GLX make-current while
    an EGL context is current (X error BadAccess on X_GLXMakeContextCurrent, fatal in Xlib)."""
    offscreen = sys.modules.get("olga.render.offscreen")
    if offscreen is not None:
        offscreen.release_current()


def _frame_class():
    try:
        import OpenGL.platform

        if type(OpenGL.platform.PLATFORM).__name__ == "EGLPlatform":
            raise OlgaError(
                "the Tk OpenGL view needs PyOpenGL's GLX platform, but PYOPENGL_PLATFORM=egl is "
                "in effect (set when OpenGL was first imported without a DISPLAY); start the "
                "program with DISPLAY set and without PYOPENGL_PLATFORM=egl"
            )
        from pyopengltk import OpenGLFrame
    except ImportError as exc:
        raise MissingDependency("pyopengltk (the OpenGL Tk frame)", "pip install pyopengltk") from exc
    return OpenGLFrame


def _make_class():
    import tkinter

    OpenGLFrame = _frame_class()

    class TkView(OpenGLFrame):
        """An OpenGL Tk frame showing one character.

        Parameters
        ----------
        master
            The parent widget.
        character
            The character to draw (may be set later with :meth:`set_character`).
        camera
            The :class:`~olga.render.camera.Camera` (default: the "face" preset).
        samples
            Multisampling of the animation frames: a count, or ``"auto"`` (4 on hardware, none
            on software rasterisers such as llvmpipe, where 4x costs more than the frame
            budget); a still frame is always redrawn with ``still_samples`` once nothing has
            changed for 200 ms.
        renderer_options
            Passed to :class:`~olga.render.renderer.Renderer` (``outline``, ``background``...).
        """

        def __init__(self, master=None, character=None, *, camera=None, samples="auto",
                     still_samples: int = 4, renderer_options=None, **kw):
            kw.setdefault("width", 640)
            kw.setdefault("height", 480)
            super().__init__(master, **kw)
            self.character = character
            self.camera = camera
            self.samples = samples
            self.still_samples = int(still_samples)
            self.renderer_options = dict(renderer_options or {})
            self.renderer: Renderer | None = None
            self.on_camera_change = None  #: called with the camera after a mouse move
            #: ``(vertices, normals)``, each ``(n, 3) float32``, not uploaded yet
            self._pending_vertices: tuple[np.ndarray, np.ndarray] | None = None
            self._state: dict = {"wireframe": False, "visible": {}, "overlay": None,
                                 "markers": []}
            self._fast = None  # Framebuffer of the animation frames
            self._still = None  # Framebuffer of the refined still frame
            self._last = None  # the framebuffer holding the frame on screen (None: drawn direct)
            self._scheduled = None
            self._refine_job = None
            self._drag = None
            self.frames_drawn = 0
            #: ``time.perf_counter()`` when the vertices on screen were handed to
            #: :meth:`update_vertices` (0.0 before any): what a drawn frame shows is known
            #: (``olga listen --window`` times its lip frames by it)
            self.drawn_vertices_at = 0.0
            self._pending_at = 0.0
            self._uploaded_at = 0.0
            self._after_upload = None  # called once the pending vertices are uploaded
            self._fresh = False  # the frame being drawn shows vertices uploaded for it
            #: the last frame's stages in ms: ``upload_ms``, ``draw_ms`` (issuing the draw
            #: calls; with ``exact_stages`` also waiting for the rasteriser), ``blit_ms`` (0 on
            #: the direct path), ``swap_ms`` (the rest of the rasterising, and the copy to the
            #: X window), ``tk_idle_ms``, ``display_ms`` (all of it); ``path``
            self.stats: dict = {}
            #: glFinish after drawing, so that ``draw_ms`` holds the rasterising (measurements)
            self.exact_stages = False
            self._last_samples = 0
            self._window_depth: bool | None = None
            #: draw single-sampled animation frames only where they changed (see KEEP_BELOW);
            #: off by default: measured on llvmpipe it did not make the window faster in every
            #: case (docs/rendering.md, "The window drawing only what changed")
            self.changes_only = False
            self._direct_left = 0  # frames still to draw direct before the kept picture again
            self._kept_frames = 0  # frames drawn in a row into the kept picture
            self._in_display = False
            self._bind_mouse()

        # ------------------------------------------------------------ pyopengltk hooks

        def tkCreateContext(self):
            _release_egl()  # pyopengltk makes the new GLX context current
            with contextlib.redirect_stdout(io.StringIO()):  # pyopengltk prints GLX details
                super().tkCreateContext()

        def tkMakeCurrent(self):
            _release_egl()
            super().tkMakeCurrent()

        def initgl(self):
            """Called by pyopengltk when the context is made and after every resize."""
            if self.renderer is None and self.character is not None and self._make_current():
                self._make_renderer()

        def _display(self):
            """pyopengltk's ``_display`` (Tk idle tasks, make current, draw, swap), timed."""
            # update_idletasks() may run a scheduled redraw: never draw inside a draw
            if self._in_display:
                return
            self._in_display = True
            try:
                clock = time.perf_counter
                t0 = clock()
                self.update_idletasks()  # geometry and widget redraws due before this frame
                t1 = clock()
                if not self._alive():  # an event handler ended the application meanwhile
                    return
                self.tkMakeCurrent()
                self.redraw()
                t2 = clock()
                self.tkSwapBuffers()
                t3 = clock()
                if self.animate > 0:
                    self.cb = self.after(self.animate, self._display)
                self.stats["tk_idle_ms"] = 1000.0 * (t1 - t0)
                self.stats["swap_ms"] = 1000.0 * (t3 - t2)
                self.stats["display_ms"] = 1000.0 * (t3 - t0)
                if self._fresh:  # new vertices: from their hand-over to the screen
                    self.stats["shown_after_ms"] = 1000.0 * (t3 - self.drawn_vertices_at)
                else:  # (a redraw of vertices handed over earlier says nothing of that)
                    self.stats.pop("shown_after_ms", None)
                self._fresh = False
            finally:
                self._in_display = False

        def redraw(self):
            """Called by pyopengltk with the context current; the buffer swap follows."""
            self._draw_frame(fine=False)

        # ------------------------------------------------------------ owner API

        def set_character(self, character, camera=None) -> None:
            """Show another character (the renderer is rebuilt in this view's context)."""
            if self.renderer is not None and self._make_current():
                self.renderer.release()
            self.renderer = None
            self.character = character
            self._pending_vertices = None
            self._state["visible"] = {}
            self._state["overlay"] = None
            self.camera = camera
            if self.context_created and self._make_current():
                self._make_renderer()
            self.request_redraw()

        def update_vertices(self, vertices: np.ndarray, normals: np.ndarray) -> None:
            """New deformed ``vertices (n, 3)`` and ``normals (n, 3)``: uploaded and drawn at
            the next redraw, which is scheduled (not immediate)."""
            if self.character is None:
                raise OlgaError("the view has no character to update")
            from olga.render.scene import checked_vertices

            n = len(self.character.rest_vertices)
            self._pending_vertices = (checked_vertices(vertices, n),
                                      checked_vertices(normals, n, "normals"))
            self._pending_at = time.perf_counter()
            self._after_upload = None
            self.request_redraw()

        def after_upload(self, fn) -> bool:
            """Call ``fn()`` once the vertices handed over last are uploaded, before they are
            drawn (the window starts posing the next frame there, so that the pose's thread
            and the upload do not contend).  False if no such upload is coming (not on
            screen, nothing pending): then ``fn`` is not kept."""
            if self._pending_vertices is None or not (self.context_created
                                                      and self.winfo_ismapped()):
                return False
            self._after_upload = fn
            return True

        def set_wireframe(self, on: bool) -> None:
            self._state["wireframe"] = bool(on)
            self._apply_state()

        def set_part_visible(self, name: str, visible: bool) -> None:
            if self.character is not None and name not in {p.name for p in self.character.parts}:
                names = ", ".join(p.name for p in self.character.parts)
                raise OlgaError(f"no part {name!r} to show or hide: the parts are {names}")
            self._state["visible"][name] = bool(visible)
            self._apply_state()

        def set_overlay_colors(self, rgba) -> None:
            """See :meth:`Renderer.set_overlay_colors`."""
            self._state["overlay"] = rgba
            self._apply_state(overlay=True)

        def set_markers(self, markers) -> None:
            """See :meth:`Renderer.set_markers`."""
            self._state["markers"] = list(markers or [])
            self._apply_state(markers=True)

        def set_camera(self, camera) -> None:
            self.camera = camera
            self.request_redraw()

        def camera_preset(self, name: str) -> None:
            """Switch to the camera preset ``name`` ("face" or "body")."""
            from olga.render.camera import Camera

            if self.character is None:
                raise OlgaError("the view has no character to frame")
            self.camera = Camera.preset(name, self.character, self._current_vertices(),
                                        aspect=self._aspect())
            self.request_redraw()

        def ray(self, x: float, y: float):
            """The picking ray through widget pixel ``(x, y)``: ``(origin (3,), direction (3,))``."""
            return self.camera.ray(x, y, *self._size())

        def request_redraw(self) -> None:
            """Schedule one redraw on Tk's idle queue (several requests make one frame)."""
            if self._scheduled is None:
                self._scheduled = self.after_idle(self._scheduled_redraw)

        @property
        def draw_queued(self) -> bool:
            """Whether new vertices wait for a redraw already on Tk's idle queue (vertices
            handed over now, before it runs, are the ones it draws)."""
            return self._scheduled is not None and self._pending_vertices is not None

        def redraw_now(self) -> None:
            """Draw and swap at once (tests, screenshots)."""
            if self._scheduled is not None:
                self.after_cancel(self._scheduled)
                self._scheduled = None
            if self.context_created and self.winfo_ismapped():
                self._display()

        def grab(self) -> np.ndarray:
            """The frame on screen as ``(h, w, 3) uint8`` (read back from the view's own
            framebuffer, so it works under Xvfb and with other windows on top)."""
            if not (self.context_created and self.winfo_ismapped()):
                raise OlgaError("the view is not on screen yet: nothing to grab")
            if not self.frames_drawn or self._pending_vertices is not None or self._scheduled:
                self.redraw_now()
            if self.renderer is None:
                raise OlgaError("the view has no character: nothing to grab")
            self._make_current()
            if self._last is not None:
                return self._last.read()
            # the frame went straight to the window: draw it again, the same size and samples
            fb = self._framebuffer("_fast", self._last_samples)
            fb.bind()
            self.renderer.draw(self.camera, fb.width, fb.height)
            fb.resolve()
            image = fb.read()
            from OpenGL import GL

            GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
            return image

        def render_image(self, width: int | None = None, height: int | None = None,
                         camera=None, samples: int = 4) -> np.ndarray:
            """Render ``width x height`` (default: the view's size) offscreen and return
            ``(h, w, 3) uint8``; in this view's context if it has one, else in an EGL view."""
            if self.character is None:
                raise OlgaError("the view has no character to render")
            w, h = self._size()
            width, height = int(width or w), int(height or h)
            if camera is None and self.camera is not None:
                camera = self.camera
            if camera is None:
                from olga.render.camera import Camera

                camera = Camera.preset("face", self.character, aspect=width / height)
            if self.renderer is None or not self._make_current():
                return self._render_elsewhere(width, height, camera, samples)
            from olga.render.renderer import Framebuffer, render_image

            self._flush_vertices()
            self._fresh = False  # (shown in the window later: no hand-over-to-screen figure)
            target = Framebuffer(width, height, samples)
            try:
                return render_image(self.renderer, camera, target)
            finally:
                target.release()

        def save_png(self, path, width: int | None = None, height: int | None = None,
                     camera=None, samples: int = 4) -> None:
            from olga.render.scene import save_png

            save_png(self.render_image(width, height, camera, samples), path)

        def destroy(self):
            self.release()
            super().destroy()

        def release(self) -> None:
            """Delete the renderer and framebuffers (in this view's context)."""
            for job in (self._scheduled, self._refine_job):
                if job is not None:
                    with contextlib.suppress(Exception):
                        self.after_cancel(job)
            self._scheduled = self._refine_job = None
            if self.context_created and self._make_current():
                for fb in (self._fast, self._still):
                    if fb is not None:
                        fb.release()
                if self.renderer is not None:
                    self.renderer.release()
            self._fast = self._still = self._last = None
            self.renderer = None

        # ------------------------------------------------------------ internals

        def _make_current(self) -> bool:
            if not (self.context_created and self.winfo_ismapped()):
                return False
            self.tkMakeCurrent()
            return True

        def _size(self) -> tuple[int, int]:
            return max(self.winfo_width(), 1), max(self.winfo_height(), 1)

        def _aspect(self) -> float:
            w, h = self._size()
            return w / h if h > 1 else 4.0 / 3.0

        def _current_vertices(self):
            if self._pending_vertices is not None:
                return self._pending_vertices[0]
            if self.renderer is not None:
                return self.renderer.vertices
            return self.character.rest_vertices

        def _make_renderer(self) -> Renderer:
            from olga.render.camera import Camera
            from olga.render.renderer import Renderer

            # a level of detail not yet cached is made on its own thread (the window stays live)
            options = {"detail_in_background": True, **self.renderer_options}
            renderer = self.renderer = Renderer(self.character, **options)
            if self.camera is None:
                self.camera = Camera.preset("face", self.character, aspect=self._aspect())
            self._apply_state(overlay=True, markers=True)
            return renderer

        def _apply_state(self, overlay: bool = False, markers: bool = False) -> None:
            r = self.renderer
            if r is not None:
                r.set_wireframe(self._state["wireframe"])
                for name, visible in self._state["visible"].items():
                    r.set_part_visible(name, visible)
                if overlay:
                    r.set_overlay_colors(self._state["overlay"])
                if markers:
                    r.set_markers(self._state["markers"])
            self.request_redraw()

        def _flush_vertices(self):
            if self._pending_vertices is not None and self.renderer is not None:
                vertices, normals = self._pending_vertices
                self._pending_vertices = None
                self._uploaded_at = self._pending_at
                t0 = time.perf_counter()
                self.renderer.update(vertices, normals)
                self._fresh = True
                self.stats["upload_ms"] = 1000.0 * (time.perf_counter() - t0)
                fn, self._after_upload = self._after_upload, None
                if fn is not None:
                    fn()

        def _window_has_depth(self) -> bool:
            """Whether the window's own framebuffer has a depth buffer (then single-sampled
            frames are drawn straight into it)."""
            if self._window_depth is None:
                from OpenGL import GL

                GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
                try:
                    bits = int(GL.glGetFramebufferAttachmentParameteriv(
                        GL.GL_FRAMEBUFFER, GL.GL_DEPTH,
                        GL.GL_FRAMEBUFFER_ATTACHMENT_DEPTH_SIZE))
                except GL.GLError:
                    bits = 0
                self._window_depth = bits >= 16
            return self._window_depth

        def _fast_samples(self) -> int:
            if self.samples != "auto":
                return int(self.samples)
            from olga.render.renderer import gl_info
            from olga.render.scene import animation_samples

            return animation_samples(gl_info()["renderer"])

        def _framebuffer(self, which: str, samples: int):
            from olga.render.renderer import Framebuffer

            w, h = self._size()
            fb = getattr(self, which)
            if fb is None or (fb.width, fb.height) != (w, h):
                if fb is not None:
                    fb.release()
                fb = Framebuffer(w, h, samples)
                setattr(self, which, fb)
            return fb

        def _alive(self) -> bool:
            """The widget still exists (a script may have destroyed the application, e.g.
            by Tcl's ``exit``, while Tk ran events)."""
            try:
                return bool(self.winfo_exists())
            except tkinter.TclError:
                return False

        def _scheduled_redraw(self):
            self._scheduled = None
            if self.context_created and self._alive() and self.winfo_ismapped():
                self._display()

        def _draw_frame(self, fine: bool):
            renderer = self.renderer
            if renderer is None:
                if self.character is None:
                    from OpenGL import GL

                    GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
                    GL.glClearColor(0.5, 0.5, 0.55, 1.0)
                    GL.glClear(GL.GL_COLOR_BUFFER_BIT)
                    return
                renderer = self._make_renderer()
            self._flush_vertices()
            if isinstance(self.samples, str):
                self.samples = self._fast_samples() if self.samples == "auto" else int(self.samples)
            clock = time.perf_counter
            t0 = clock()
            single = not fine and self.samples == 0
            if single and self.changes_only and self._direct_left == 0:
                # into the kept picture, only where it changed, then the whole of it to the
                # window (the back buffer holds nothing defined after a swap)
                fb = self._framebuffer("_fast", 0)
                fb.bind()
                w, h = fb.width, fb.height
                rect = renderer.draw(self.camera, w, h, keep_picture=True, changes_only=True)
                if self.exact_stages:
                    from OpenGL import GL

                    GL.glFinish()
                t1 = clock()
                fb.blit_to(0)
                t2 = clock()
                self._last = fb
                self._last_samples = 0
                # the first frame after direct ones has no kept picture yet: drawn whole
                if self._kept_frames and rect is not None and rect[2] * rect[3] > KEEP_BELOW * w * h:
                    self._direct_left = DIRECT_FRAMES
                    self._kept_frames = 0
                else:
                    self._kept_frames += 1
                self.stats["drawn_fraction"] = 0.0 if rect is None else rect[2] * rect[3] / (w * h)
            elif single and self._window_has_depth():
                # straight into the window's back buffer: no framebuffer, no copy
                self._direct_left = max(self._direct_left - 1, 0)
                self.stats["drawn_fraction"] = 1.0
                from OpenGL import GL

                GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
                renderer.draw(self.camera, *self._size())
                if self.exact_stages:
                    GL.glFinish()
                self._last = None
                self._last_samples = 0
                t1 = t2 = clock()
            else:
                if fine:
                    fb = self._framebuffer("_still", self.still_samples)
                else:
                    fb = self._framebuffer("_fast", self.samples)
                fb.bind()
                renderer.draw(self.camera, fb.width, fb.height)
                if self.exact_stages:
                    from OpenGL import GL

                    GL.glFinish()
                t1 = clock()
                fb.resolve()
                fb.blit_to(0)
                t2 = clock()
                self._last = fb
                self._last_samples = fb.samples
            self.stats["draw_ms"] = 1000.0 * (t1 - t0)
            self.stats["blit_ms"] = 1000.0 * (t2 - t1)
            self.stats["path"] = "framebuffer + blit" if self._last is not None else "direct"
            self.frames_drawn += 1
            self.drawn_vertices_at = self._uploaded_at
            if not fine and self.samples < self.still_samples:
                if self._refine_job is not None:
                    self.after_cancel(self._refine_job)
                self._refine_job = self.after(REFINE_AFTER_MS, self._refine)

        def _refine(self):
            self._refine_job = None
            if self._scheduled is None and not self._in_display and self._make_current():
                self._in_display = True
                try:
                    self._draw_frame(fine=True)
                    self.tkSwapBuffers()
                finally:
                    self._in_display = False

        # ------------------------------------------------------------ mouse

        def _bind_mouse(self):
            self.bind("<ButtonPress-1>", lambda e: self._press(e, "orbit"))
            self.bind("<Shift-ButtonPress-1>", lambda e: self._press(e, "pan"))
            self.bind("<ButtonPress-2>", lambda e: self._press(e, "pan"))
            self.bind("<ButtonPress-3>", lambda e: self._press(e, "pan"))
            for button in (1, 2, 3):
                self.bind(f"<B{button}-Motion>", self._motion)
                self.bind(f"<ButtonRelease-{button}>", self._release)
            self.bind("<MouseWheel>", lambda e: self._wheel(1 if e.delta > 0 else -1))
            self.bind("<Button-4>", lambda e: self._wheel(1))
            self.bind("<Button-5>", lambda e: self._wheel(-1))

        def _press(self, event, mode):
            self._drag = (mode, event.x, event.y)

        def _motion(self, event):
            if self._drag is None or self.camera is None:
                return
            mode, x, y = self._drag
            dx, dy = event.x - x, event.y - y
            self._drag = (mode, event.x, event.y)
            if mode == "orbit":
                self.camera.orbit(-dx * ORBIT_PER_PIXEL, dy * ORBIT_PER_PIXEL)
            else:
                self.camera.pan_pixels(dx, dy, self._size()[1])
            self._camera_moved()

        def _release(self, event):
            self._drag = None

        def _wheel(self, steps: int):
            if self.camera is None:
                return
            self.camera.zoom(ZOOM_STEP ** steps)
            self._camera_moved()

        def _camera_moved(self):
            if self.on_camera_change is not None:
                self.on_camera_change(self.camera)
            self.request_redraw()

    return TkView


_TkView = None


def __getattr__(name):
    """``TkView`` is built on first access, so importing this module loads neither Tk nor
    OpenGL until the class is wanted."""
    global _TkView
    if name == "TkView":
        if _TkView is None:
            _TkView = _make_class()
        return _TkView
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
