"""The offscreen target the renderer draws into: a multisampled colour + depth framebuffer
resolved into a single-sampled RGBA8 one (read back, or copied into the window).

Needs a current GL context (either view's).  Sizes in pixels; images ``(h, w, 3) uint8``, top
row first; rectangles ``(x, y, w, h)`` in window pixels, y up.
"""

from __future__ import annotations

import numpy as np
from OpenGL import GL

from olga.errors import OlgaError


class Framebuffer:
    """An offscreen target of ``width x height`` pixels: a multisampled colour + depth FBO
    (``samples`` > 1 and supported) resolved into a single-sampled RGBA8 one, which is what
    :meth:`read` and :meth:`blit_to` read.  Needs a current context."""

    def __init__(self, width: int, height: int, samples: int = 4):
        if width < 1 or height < 1:
            raise OlgaError(f"a framebuffer needs a positive size, got {width} x {height}")
        self.width, self.height = int(width), int(height)
        max_samples = int(GL.glGetIntegerv(GL.GL_MAX_SAMPLES))
        self.samples = min(int(samples), max_samples) if samples > 1 else 0
        self._fbos: list[int] = []
        self._buffers: list[int] = []
        # the resolve target needs its own depth only when it is also the draw target
        self.resolve_fbo = self._framebuffer(0, depth=not self.samples)
        self.draw_fbo = self._framebuffer(self.samples, depth=True) if self.samples else self.resolve_fbo
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)

    def _framebuffer(self, samples: int, depth: bool) -> int:
        fbo = GL.glGenFramebuffers(1)
        self._fbos.append(fbo)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
        self._renderbuffer(samples, GL.GL_RGBA8, GL.GL_COLOR_ATTACHMENT0)
        if depth:
            self._renderbuffer(samples, GL.GL_DEPTH_COMPONENT24, GL.GL_DEPTH_ATTACHMENT)
        self._check()
        return fbo

    def _renderbuffer(self, samples, fmt, attachment):
        rb = GL.glGenRenderbuffers(1)
        GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rb)
        if samples:
            GL.glRenderbufferStorageMultisample(GL.GL_RENDERBUFFER, samples, fmt, self.width, self.height)
        else:
            GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, fmt, self.width, self.height)
        GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, attachment, GL.GL_RENDERBUFFER, rb)
        self._buffers.append(rb)
        return rb

    def _check(self):
        status = GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER)
        if status != GL.GL_FRAMEBUFFER_COMPLETE:
            raise OlgaError(
                f"offscreen framebuffer {self.width} x {self.height} with {self.samples} samples "
                f"is incomplete (status 0x{int(status):04x})"
            )

    def bind(self) -> None:
        """Bind for drawing (the multisampled buffer when there is one)."""
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self.draw_fbo)

    def resolve(self, rect: tuple[int, int, int, int] | None = None) -> None:
        """Resolve the multisampled colour into the single-sampled buffer: all of it, or the
        rectangle ``(x, y, w, h)`` (window pixels, y up) when only that was drawn."""
        if self.draw_fbo != self.resolve_fbo:
            x0, y0, w, h = rect if rect is not None else (0, 0, self.width, self.height)
            GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, self.draw_fbo)
            GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, self.resolve_fbo)
            GL.glBlitFramebuffer(x0, y0, x0 + w, y0 + h, x0, y0, x0 + w, y0 + h,
                                 GL.GL_COLOR_BUFFER_BIT, GL.GL_NEAREST)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self.resolve_fbo)

    def read(self) -> np.ndarray:
        """The resolved image ``(h, w, 3) uint8``, top row first (call :meth:`resolve` first)."""
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, self.resolve_fbo)
        GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
        data = GL.glReadPixels(0, 0, self.width, self.height, GL.GL_RGB, GL.GL_UNSIGNED_BYTE)
        image = np.frombuffer(data, dtype=np.uint8).reshape(self.height, self.width, 3)
        return np.ascontiguousarray(image[::-1])

    def blit_to(self, target: int = 0, width: int | None = None, height: int | None = None) -> None:
        """Copy the resolved image into framebuffer ``target`` (0 = the window)."""
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, self.resolve_fbo)
        GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, target)
        GL.glBlitFramebuffer(0, 0, self.width, self.height, 0, 0, width or self.width,
                             height or self.height, GL.GL_COLOR_BUFFER_BIT, GL.GL_NEAREST)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, target)

    def release(self) -> None:
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, 0)
        if self._buffers:
            GL.glDeleteRenderbuffers(len(self._buffers), self._buffers)
        if self._fbos:
            GL.glDeleteFramebuffers(len(self._fbos), self._fbos)
        self._buffers, self._fbos = [], []
