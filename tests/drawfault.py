"""A drawing that fails on one GL thread of an export (tests that an error on either thread
reaches the caller, leaves no file and stops every thread)."""

from __future__ import annotations

import threading

import pytest

#: the names of the export's two GL threads (olga.video.render.PipelinedFrames)
GL_THREADS = ("olga-draw-0", "olga-draw-1")


def fail_third_draw_on(monkeypatch: pytest.MonkeyPatch, failing: str) -> list[str]:
    """Make ``Renderer.draw`` raise ``ValueError("drawing fell over on NAME")`` the third time
    it runs on the thread named ``failing``; returns the list it fills with the name of the
    thread each draw ran on."""
    from olga.render.renderer import Renderer

    real = Renderer.draw
    seen: list[str] = []

    def draw(self, *args, **kwargs):
        name = threading.current_thread().name
        seen.append(name)
        if name == failing and seen.count(name) == 3:
            raise ValueError(f"drawing fell over on {name}")
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Renderer, "draw", draw)
    return seen


def export_threads_left() -> list[str]:
    """The export's threads (encoder, GL, audio) still running."""
    return [t.name for t in threading.enumerate()
            if t.name.startswith(("olga-encoder", "olga-draw", "olga-audio"))]
