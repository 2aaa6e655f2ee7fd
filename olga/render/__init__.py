"""Rendering: GL-free scene arrays and camera, the one Renderer, the Tk and offscreen views.

Three walls (see docs/rendering.md):

- :mod:`olga.render.camera`, :mod:`olga.render.scene`: numpy only, no GL;
- :mod:`olga.render.renderer`: ``Renderer`` and ``Framebuffer``, drawing into whatever context
  is current;
- :mod:`olga.render.offscreen` (EGL surfaceless) and :mod:`olga.render.tkview` (pyopengltk):
  the only places contexts are made.

Importing this package loads neither OpenGL nor Tk; the names below are resolved on first use.
"""

from __future__ import annotations

import importlib

_LAZY = {
    "Camera": "olga.render.camera",
    "Renderer": "olga.render.renderer",
    "Framebuffer": "olga.render.renderer",
    "OffscreenView": "olga.render.offscreen",
    "render_character": "olga.render.offscreen",
    "TkView": "olga.render.tkview",
}

__all__ = sorted(_LAZY)


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
