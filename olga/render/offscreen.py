"""Offscreen rendering: an EGL surfaceless context (Mesa) and a multisampled framebuffer.

Works with no X server at all.  EGL is called through a small ``ctypes`` binding of
``libEGL.so.1`` rather than PyOpenGL's ``OpenGL.EGL``: PyOpenGL picks one platform per process
(GLX when ``DISPLAY`` is set), and its EGL wrappers only work under its EGL platform, while the
plain GL entry points work for any current context through libglvnd.  So an offscreen context
can be made in the same process as a Tk window (GLX).  When OpenGL has not been imported yet and
there is no display, this module selects PyOpenGL's EGL platform (``PYOPENGL_PLATFORM=egl``) and
Mesa's surfaceless platform (``EGL_PLATFORM=surfaceless``) before importing it.

Images are ``(h, w, 3) uint8`` sRGB, top row first.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os
import sys
from collections.abc import Callable

import numpy as np

from olga.errors import MissingDependency, OlgaError

INSTALL = "install Mesa's EGL and software rasteriser (Debian/Ubuntu: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri)"

_EGL_NONE = 0x3038
_EGL_SURFACE_TYPE = 0x3033
_EGL_PBUFFER_BIT = 0x0001
_EGL_RENDERABLE_TYPE = 0x3040
_EGL_OPENGL_BIT = 0x0008
_EGL_RED_SIZE, _EGL_GREEN_SIZE, _EGL_BLUE_SIZE = 0x3024, 0x3023, 0x3022
_EGL_OPENGL_API = 0x30A2
_EGL_CONTEXT_MAJOR_VERSION = 0x3098
_EGL_CONTEXT_MINOR_VERSION = 0x30FB
_EGL_CONTEXT_OPENGL_PROFILE_MASK = 0x30FD
_EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT = 0x1
_EGL_PLATFORM_SURFACELESS_MESA = 0x31DD
_EGL_EXTENSIONS = 0x3055


def prepare_platform() -> None:
    """Choose PyOpenGL's EGL platform if OpenGL is not imported yet and there is no display."""
    if "OpenGL" in sys.modules:
        return
    os.environ.setdefault("EGL_PLATFORM", "surfaceless")
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")


prepare_platform()


class _EGL:
    """The dozen libEGL functions we need, with their C signatures.

    Handles (displays, configs, contexts) are ``EGLDisplay``-style pointers: ctypes gives a
    ``c_void_p`` result as an ``int``, or ``None`` for NULL."""

    eglGetDisplay: Callable[[int | None], int | None]
    eglInitialize: Callable[[int, object, object], int]
    eglTerminate: Callable[[int], int]
    eglQueryString: Callable[[int | None, int], bytes | None]
    eglChooseConfig: Callable[[int, object, object, int, object], int]
    eglBindAPI: Callable[[int], int]
    eglCreateContext: Callable[[int, object, object, object], int | None]
    eglDestroyContext: Callable[[int, int], int]
    eglMakeCurrent: Callable[[int | None, int | None, int | None, int | None], int]
    eglGetCurrentContext: Callable[[], int | None]
    eglGetError: Callable[[], int]
    eglGetProcAddress: Callable[[bytes], int | None]

    def __init__(self):
        name = ctypes.util.find_library("EGL") or "libEGL.so.1"
        try:
            lib = ctypes.CDLL(name)
        except OSError as exc:
            raise MissingDependency("EGL (libEGL.so.1)", INSTALL) from exc
        vp, i = ctypes.c_void_p, ctypes.c_int
        sig = {
            "eglGetDisplay": (vp, [vp]),
            "eglInitialize": (i, [vp, vp, vp]),
            "eglTerminate": (i, [vp]),
            "eglQueryString": (ctypes.c_char_p, [vp, i]),
            "eglChooseConfig": (i, [vp, vp, vp, i, vp]),
            "eglBindAPI": (i, [ctypes.c_uint]),
            "eglCreateContext": (vp, [vp, vp, vp, vp]),
            "eglDestroyContext": (i, [vp, vp]),
            "eglMakeCurrent": (i, [vp, vp, vp, vp]),
            "eglGetCurrentContext": (vp, []),
            "eglGetError": (i, []),
            "eglGetProcAddress": (vp, [ctypes.c_char_p]),
        }
        for fname, (restype, argtypes) in sig.items():
            f = getattr(lib, fname)
            f.restype, f.argtypes = restype, argtypes
            setattr(self, fname, f)
        self.get_platform_display = None
        try:
            f = lib.eglGetPlatformDisplay  # EGL 1.5
            f.restype, f.argtypes = vp, [ctypes.c_uint, vp, vp]
            self.get_platform_display = f
        except AttributeError:
            address = self.eglGetProcAddress(b"eglGetPlatformDisplayEXT")
            if address:
                proto = ctypes.CFUNCTYPE(vp, ctypes.c_uint, vp, vp)
                self.get_platform_display = proto(address)

    def error(self, what: str) -> OlgaError:
        return OlgaError(f"EGL: {what} failed (error 0x{self.eglGetError():04x}); {INSTALL}")


_egl: _EGL | None = None
_display = None


def _shared_display():
    """The one initialised surfaceless EGL display of the process (never terminated, since
    every offscreen context lives on it)."""
    global _egl, _display
    if _display is not None:
        return _egl, _display
    egl = _EGL()
    display = None
    client = egl.eglQueryString(None, _EGL_EXTENSIONS) or b""
    if egl.get_platform_display is not None and b"EGL_MESA_platform_surfaceless" in client:
        display = egl.get_platform_display(_EGL_PLATFORM_SURFACELESS_MESA, None, None)
    if not display:
        os.environ.setdefault("EGL_PLATFORM", "surfaceless")
        display = egl.eglGetDisplay(None)
    if not display:
        raise MissingDependency("an EGL display (Mesa surfaceless platform)", INSTALL)
    major, minor = ctypes.c_int(), ctypes.c_int()
    if not egl.eglInitialize(display, ctypes.byref(major), ctypes.byref(minor)):
        raise egl.error("eglInitialize on the surfaceless display")
    _egl, _display = egl, display
    return egl, display


def release_current() -> None:
    """Make no EGL context current on this thread (libglvnd lets a thread have a GLX or an EGL
    context current, not both: the Tk view calls this before making its GLX context current)."""
    if _egl is not None and _egl.eglGetCurrentContext():
        _egl.eglMakeCurrent(_display, None, None, None)


@functools.cache
def _glx_library() -> ctypes.CDLL | None:
    """libGLX with the three functions :func:`_release_glx_current` calls, or None without it."""
    try:
        lib = ctypes.CDLL(ctypes.util.find_library("GLX") or "libGLX.so.0")
    except OSError:
        return None
    lib.glXGetCurrentContext.restype = ctypes.c_void_p
    lib.glXGetCurrentDisplay.restype = ctypes.c_void_p
    lib.glXMakeCurrent.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_void_p]
    return lib


def _release_glx_current() -> None:
    """Make no GLX context current on this thread (see :func:`release_current`)."""
    glx = _glx_library()
    if glx is not None and glx.glXGetCurrentContext():
        glx.glXMakeCurrent(glx.glXGetCurrentDisplay(), 0, None)


def _attribs(*values) -> ctypes.Array:
    return (ctypes.c_int * (len(values) + 1))(*values, _EGL_NONE)


class EGLContext:
    """A surfaceless OpenGL 3.3 core (else any desktop GL) context on the shared display."""

    def __init__(self):
        prepare_platform()
        egl, display = _shared_display()
        self._egl, self._display = egl, display
        config = ctypes.c_void_p()
        count = ctypes.c_int()
        wanted = _attribs(_EGL_SURFACE_TYPE, _EGL_PBUFFER_BIT, _EGL_RENDERABLE_TYPE, _EGL_OPENGL_BIT,
                          _EGL_RED_SIZE, 8, _EGL_GREEN_SIZE, 8, _EGL_BLUE_SIZE, 8)
        if not egl.eglChooseConfig(display, wanted, ctypes.byref(config), 1, ctypes.byref(count)):
            raise egl.error("eglChooseConfig")
        if count.value < 1:
            config = ctypes.c_void_p()  # EGL_KHR_no_config_context / EGL_MESA_configless_context
        if not egl.eglBindAPI(_EGL_OPENGL_API):
            raise egl.error("eglBindAPI(EGL_OPENGL_API)")
        context = None
        for attribs in (
            _attribs(_EGL_CONTEXT_MAJOR_VERSION, 3, _EGL_CONTEXT_MINOR_VERSION, 3,
                     _EGL_CONTEXT_OPENGL_PROFILE_MASK, _EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT),
            _attribs(),
        ):
            context = egl.eglCreateContext(display, config, None, attribs)
            if context:
                break
        if not context:
            raise egl.error("eglCreateContext (OpenGL 3.3)")
        self.handle = context
        self.make_current()

    def make_current(self) -> None:
        if self.handle is None:
            raise OlgaError("this offscreen context was released")
        if self._egl.eglGetCurrentContext() == self.handle:
            return
        _release_glx_current()
        if not self._egl.eglMakeCurrent(self._display, None, None, self.handle):
            raise self._egl.error("eglMakeCurrent (surfaceless)")

    def is_current(self) -> bool:
        return self.handle is not None and self._egl.eglGetCurrentContext() == self.handle

    def release(self) -> None:
        if self.handle is None:
            return
        if self.is_current():
            self._egl.eglMakeCurrent(self._display, None, None, None)
        self._egl.eglDestroyContext(self._display, self.handle)
        self.handle = None


class OffscreenView:
    """An offscreen ``width x height`` view: its own EGL context and framebuffer.

    The context is current after construction, so ``Renderer(character)`` can be made right
    away::

        view = OffscreenView(800, 600)
        renderer = Renderer(character)
        image = view.render(renderer, Camera.preset("face", character))
        view.save_png("face.png")
    """

    def __init__(self, width: int = 800, height: int = 600, samples: int = 4):
        self.context = EGLContext()
        from olga.render.renderer import Framebuffer

        self.samples_requested = int(samples)
        self.framebuffer = Framebuffer(int(width), int(height), int(samples))
        self.image: np.ndarray | None = None

    @property
    def width(self) -> int:
        return self.framebuffer.width

    @property
    def height(self) -> int:
        return self.framebuffer.height

    @property
    def samples(self) -> int:
        return self.framebuffer.samples

    def make_current(self) -> None:
        self.context.make_current()

    def resize(self, width: int, height: int, samples: int | None = None) -> None:
        """New size (and, if given, multisampling) of the framebuffer."""
        samples = self.samples_requested if samples is None else int(samples)
        if (width, height, samples) == (self.width, self.height, self.samples_requested):
            return
        from olga.render.renderer import Framebuffer

        self.make_current()
        self.framebuffer.release()
        self.samples_requested = samples
        self.framebuffer = Framebuffer(int(width), int(height), samples)

    def render(self, renderer, camera) -> np.ndarray:
        """Draw ``renderer`` from ``camera`` and return the image ``(h, w, 3) uint8``."""
        from olga.render.renderer import render_image

        self.make_current()
        self.image = render_image(renderer, camera, self.framebuffer)
        return self.image

    def save_png(self, path) -> None:
        """Write the last rendered image as PNG."""
        if self.image is None:
            raise OlgaError(f"nothing rendered yet to save as {path}")
        from olga.render.scene import save_png

        save_png(self.image, path)

    def release(self) -> None:
        if self.context.handle is None:
            return
        self.make_current()
        self.framebuffer.release()
        self.context.release()

    def __enter__(self) -> OffscreenView:
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def render_character(character, vertices=None, camera=None, width: int = 800, height: int = 600,
                     samples: int = 4, **renderer_options) -> np.ndarray:
    """One image ``(h, w, 3) uint8`` of ``character`` (its rest pose unless ``vertices (n, 3)``
    are given; the "face" preset unless a ``camera``), in a throw-away offscreen view."""
    with OffscreenView(width, height, samples) as view:
        from olga.render.camera import Camera
        from olga.render.renderer import Renderer

        renderer = Renderer(character, **renderer_options)
        if vertices is not None:
            renderer.update(vertices, character.normals(np.asarray(vertices, dtype=np.float32)))
        cam = camera or Camera.preset("face", character, aspect=width / height)
        image = view.render(renderer, cam)
        renderer.release()
    return image
