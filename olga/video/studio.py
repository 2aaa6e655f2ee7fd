"""What a process that makes many exports keeps between them (``olga batch``'s workers).

An export made alone loads its character file, makes an EGL context, a framebuffer and a
renderer (its shaders compiled and its mesh uploaded), and throws them all away at the end:
about 0.2-0.4 s of set-up on this machine's llvmpipe, a tenth of a short sentence's export.  A
:class:`Studio` keeps them for the exports made while it is active::

    studio = Studio()
    with studio:                       # active on this thread (a context variable)
        for job in jobs:
            export_mp4(job.text, job.path, ...)   # the same call, the same pixels
    studio.release()

Inside the block :func:`olga.video.frames.manual_session` takes a character file's
:class:`~olga.character.Character` from :meth:`Studio.character` (loaded once per file, again
when the file changed on disk), and :func:`olga.video.render.render_session` draws into the
studio's one offscreen view (resized as needed) with its renderer of that character
(:meth:`Studio.stage`).  A character is data: a session puts it on stage and evaluates it,
never changes it, so two exports of one character share it.  After a failed export the GL
objects are released (:meth:`Studio.spoil`) and made anew by the next one.

The studio is active only on the thread (and context) that entered it, so exports elsewhere
in the process are not affected.  Sizes in pixels.
"""

from __future__ import annotations

import contextvars
import os
from collections import OrderedDict
from pathlib import Path
from typing import Any

_current: contextvars.ContextVar[Studio | None] = contextvars.ContextVar("olga_studio",
                                                                          default=None)


def current() -> Studio | None:
    """The studio active in this context, or None."""
    return _current.get()


class Studio:
    """Characters by file, one offscreen view and a renderer per character, kept between
    exports (see the module docstring).  ``keep``: how many characters (and their renderers)
    to keep; the least recently used one goes first."""

    def __init__(self, keep: int = 4):
        self.keep = max(1, int(keep))
        #: (resolved path, size, mtime_ns) -> Character
        self._characters: OrderedDict[tuple, Any] = OrderedDict()
        #: id(character) -> (character, Renderer)
        self._renderers: OrderedDict[int, tuple[Any, Any]] = OrderedDict()
        self._view: Any = None
        self._second: Studio | None = None  # the view and renderers of the second GL thread
        self._tokens: list[contextvars.Token] = []
        #: how often each thing was made (for tests and the benchmark's report)
        self.made = {"characters": 0, "views": 0, "renderers": 0}

    def __enter__(self) -> Studio:
        self._tokens.append(_current.set(self))
        return self

    def __exit__(self, *exc) -> None:
        _current.reset(self._tokens.pop())

    def character(self, file) -> Any:
        """The character of ``file``, loaded once (and again when the file's size or time of
        modification changed)."""
        from olga import charfile

        path = Path(file).expanduser().resolve()
        st = os.stat(path)
        key = (str(path), st.st_size, st.st_mtime_ns)
        found = self._characters.get(key)
        if found is None:
            for old in [k for k in self._characters if k[0] == key[0]]:
                self._drop_character(old)
            found = charfile.load(path)
            self._characters[key] = found
            self.made["characters"] += 1
            while len(self._characters) > self.keep:
                self._drop_character(next(iter(self._characters)))
        self._characters.move_to_end(key)
        return found

    def _drop_character(self, key) -> None:
        character = self._characters.pop(key)
        for studio in (self, self._second):
            entry = studio._renderers.pop(id(character), None) if studio is not None else None
            if entry is not None and studio is not None:
                studio._release_renderer(entry[1])

    def stage(self, character, width: int, height: int, slot: int = 0) -> tuple[Any, Any]:
        """``(view, renderer)``: the studio's offscreen view at ``width x height``, current,
        and its renderer of ``character`` (made on first use).  ``slot`` 1: those of the
        export's second GL thread (its own context; :func:`olga.video.render.render_session`)."""
        from olga.render import offscreen

        if slot:
            if self._second is None:
                self._second = Studio(self.keep)
            return self._second.stage(character, width, height)

        if self._view is None:
            self._view = offscreen.OffscreenView(width, height)
            self.made["views"] += 1
        view = self._view
        view.make_current()
        view.resize(width, height)
        entry = self._renderers.get(id(character))
        if entry is None or entry[0] is not character:
            from olga.render.renderer import Renderer

            entry = (character, Renderer(character))
            self._renderers[id(character)] = entry
            self.made["renderers"] += 1
            while len(self._renderers) > self.keep:
                _, (_, old) = self._renderers.popitem(last=False)
                self._release_renderer(old)
        self._renderers.move_to_end(id(character))
        return view, entry[1]

    def _release_renderer(self, renderer) -> None:
        if self._view is not None:
            self._view.make_current()
            renderer.release()

    def spoil(self) -> None:
        """Release the GL objects (after an export failed half-way); the characters stay."""
        second, self._second = self._second, None
        if second is not None:
            second.spoil()
        view, self._view = self._view, None
        renderers, self._renderers = self._renderers, OrderedDict()
        if view is None:
            return
        try:
            view.make_current()
            for _, renderer in renderers.values():
                renderer.release()
        finally:
            view.release()

    def release(self) -> None:
        """Release everything (the studio may be used again: it makes them anew)."""
        self.spoil()
        self._characters.clear()
