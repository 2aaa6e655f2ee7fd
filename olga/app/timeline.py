"""The timeline panel of the main window: the last utterance's waveform, phonemes and
articulation curves, with a playhead.

:class:`TimelinePanel` is the thin Tk part over ``olga.speech.timeline.TimelineModel`` (the
widget-free model and the ``olga::timeline`` commands): a canvas with the plot as a photo image,
the playhead as a canvas line that follows the session clock (the main window calls
:meth:`TimelinePanel.follow` each frame), clicks and drags that call ``olga::timeline scrub``.
Pixels from the panel's top left.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from olga.errors import OlgaError
from olga.speech.timeline import model

#: height of the panel in the main window (pixels)
PANEL_HEIGHT = 360


# ---------------------------------------------------------------------------- the Tk panel


class TimelinePanel:
    """The timeline in a Tk canvas: the plot as a photo, the playhead as a canvas line.

    ``command(script)`` runs a Tcl command for the panel (the window's ``command``, so errors go
    to the console)."""

    def __init__(self, parent, session, command: Callable[[str], object],
                 height: int = PANEL_HEIGHT):
        import tkinter as tk

        self.session = session
        self.model = model(session)
        self.command = command
        self.height = height
        self.frame = tk.Frame(parent, height=height, background="white")
        self.canvas = tk.Canvas(self.frame, height=height, background="white",
                                highlightthickness=0, cursor="sb_h_double_arrow")
        self.canvas.pack(fill="both", expand=True)
        self._image_item = self.canvas.create_image(0, 0, anchor="nw")
        self._empty = self.canvas.create_text(
            20, 20, anchor="nw", fill="#606060", font=("TkDefaultFont", 11),
            text='Nothing said yet.  olga::say "Hello" draws its waveform, phonemes and '
                 "articulation here; click to scrub.")
        self.playhead = self.canvas.create_line(0, 0, 0, 0, fill="#d62728", width=2,
                                                state="hidden")
        self.readout = self.canvas.create_text(0, 0, anchor="sw", fill="#d62728",
                                               font=("TkDefaultFont", 9, "bold"), state="hidden")
        self._photo: Any = None  # ImageTk.PhotoImage once drawn
        self._drawn: tuple | None = None
        self._size = (0, 0)
        self._pending: str | None = None
        self.redraws = 0
        self.canvas.bind("<Configure>", self._configured)
        self.canvas.bind("<ButtonPress-1>", self._clicked)
        self.canvas.bind("<B1-Motion>", self._clicked)

    @property
    def size(self) -> tuple[int, int]:
        w, h = self.canvas.winfo_width(), self.canvas.winfo_height()
        return (w, h) if w > 1 and h > 1 else (self.canvas.winfo_reqwidth(),
                                                 int(self.canvas.cget("height")))

    def _configured(self, event) -> None:
        if (event.width, event.height) != self._size:
            self._size = (event.width, event.height)
            if self._pending is not None:
                self.canvas.after_cancel(self._pending)
            self._pending = self.canvas.after(60, self.redraw)

    def redraw(self) -> None:
        """Draw the plot of the last utterance at the canvas's size."""
        from PIL import ImageTk

        self._pending = None
        w, h = self.size
        image = self.model.image(w, h)
        self._drawn = (self.model.key(), (w, h))
        if image is None:
            self.canvas.itemconfigure(self._empty, state="normal")
            self.canvas.itemconfigure(self._image_item, image="")
            self._photo = None
        else:
            self.canvas.itemconfigure(self._empty, state="hidden")
            self._photo = ImageTk.PhotoImage(image, master=self.canvas)
            self.canvas.itemconfigure(self._image_item, image=self._photo)
        self.redraws += 1
        self.follow()

    def follow(self, now: float | None = None) -> None:
        """Move the playhead to the session time ``now`` (default: the clock); redraw first if
        a new utterance (or part of one) has come."""
        if self._drawn is None or self._drawn != (self.model.key(), self.size):
            if self._pending is None:
                self._pending = self.canvas.after_idle(self.redraw)
        t = self.model.playhead(now)
        w, h = self.size
        lay = self.model.layout(w, h) if t is not None else None
        if lay is None:
            self.canvas.itemconfigure(self.playhead, state="hidden")
            self.canvas.itemconfigure(self.readout, state="hidden")
            return
        x = float(lay.x(t))
        self.canvas.coords(self.playhead, x, lay.top, x, lay.bottom)
        colour = "#d62728" if self.model.playing() else "#1f4e9c"
        self.canvas.itemconfigure(self.playhead, state="normal", fill=colour)
        anchor = "sw" if x < lay.x1 - 60 else "se"
        self.canvas.coords(self.readout, x + (4 if anchor == "sw" else -4), lay.top - 1)
        self.canvas.itemconfigure(self.readout, state="normal", fill=colour, anchor=anchor,
                                  text=f"{t:.3f} s")
        self.canvas.tag_raise(self.playhead)
        self.canvas.tag_raise(self.readout)

    def _clicked(self, event) -> None:
        if self.model.playing():
            return
        w, h = self.size
        t = self.model.t_of(event.x, w, h)
        if t is not None:
            self.command(f"olga::timeline scrub {t:.4f}")
            self.follow()

    def save(self, path: Path) -> Path:
        """The panel's picture (plot and playhead as shown) as PNG."""
        from PIL import ImageDraw

        w, h = self.size
        image = self.model.image(w, h)
        if image is None:
            raise OlgaError("nothing to save: nothing has been said yet (olga::say TEXT)")
        t = self.model.playhead()
        if t is not None:
            lay = self.model.layout(w, h)
            x = float(lay.x(t))
            ImageDraw.Draw(image).line([(x, lay.top), (x, lay.bottom)], fill=(214, 39, 40),
                                       width=2)
        from olga.fileio import write_png

        write_png(path, image)
        return path
