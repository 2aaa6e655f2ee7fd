"""The main window's parameter sliders (:class:`ParameterPanel`) and their widget-free logic:
:func:`group_parameters` and :func:`slider_resolution`."""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from typing import Any

from olga.app.menus import calling

#: sliders follow a moving character at most this often (Hz); the eye reads no more
SLIDER_RATE = 15.0
GROUP_ORDER = ("speech", "face", "body", "other")


def group_parameters(parameters) -> dict[str, list]:
    """Parameters by ``group`` in the order speech, face, body, other (empty groups left out),
    each group in the character's order."""
    out: dict[str, list] = {}
    for g in GROUP_ORDER:
        members = [p for p in parameters if (p.group if p.group in GROUP_ORDER else "other") == g]
        if members:
            out[g] = members
    return out


def slider_resolution(p) -> float:
    """The step of a parameter's slider: about 1/500 of its range, a round number."""
    span = float(p.max - p.min)
    for step in (0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0):
        if span / step <= 1000:
            return step
    return 10.0


class ParameterPanel:
    """Sliders of the character's parameters, grouped (speech, face, body), in a scrolled
    frame.  Moving a slider calls ``olga::param``; :meth:`follow` moves them to values shown."""

    def __init__(self, parent, session, interp, report: Callable[[str], object]):
        import tkinter as tk

        self.session = session
        self.interp = interp
        self.report = report
        self.frame = tk.Frame(parent)
        self.canvas = tk.Canvas(self.frame, width=290, highlightthickness=0)
        scroll = tk.Scrollbar(self.frame, command=self.canvas.yview)

        def scrolled(first, last):
            scroll.set(first, last)
            self._stale_shown()  # sliders scrolled into view show their values

        self.canvas.configure(yscrollcommand=scrolled)
        scroll.pack(side="right", fill="y")
        self.canvas.pack(side="left", fill="both", expand=True)
        self.inner = tk.Frame(self.canvas)
        self.canvas.create_window(0, 0, window=self.inner, anchor="nw")
        self.inner.bind("<Configure>", lambda e: self.canvas.configure(
            scrollregion=self.canvas.bbox("all")))
        self.sliders: dict[str, Any] = {}  # tk.Scale
        self.vars: dict[str, Any] = {}  # tk.DoubleVar
        self.dragging: set[str] = set()
        self._setting = False
        self._latest: dict[str, float] = {}
        self._followed_at = -1.0
        self._follow_job: str | None = None  # Tk's after id
        self._stale: set[str] = set()  # scrolled out of view while their values moved
        self.rebuild()

    def rebuild(self) -> None:
        import tkinter as tk

        for child in self.inner.winfo_children():
            child.destroy()
        self.sliders.clear()
        self.vars.clear()
        self._steps = {}
        if self.session.character is None:
            return
        values = self.session.values
        for group, params in group_parameters(self.session.character.parameters).items():
            box = tk.LabelFrame(self.inner, text=group, padx=4, pady=2)
            box.pack(fill="x", padx=4, pady=3)
            for p in params:
                var = tk.DoubleVar(self.inner, value=values.get(p.name, p.neutral))
                unit = "°" if p.unit == "deg" else p.unit
                scale = tk.Scale(
                    box, from_=p.min, to=p.max, resolution=slider_resolution(p),
                    orient="horizontal", length=260, variable=var, label=f"{p.name} ({unit})",
                    command=functools.partial(self._moved, p.name),
                    showvalue=True, highlightthickness=0, font=("TkDefaultFont", 9))
                scale.pack(fill="x")
                scale.bind("<ButtonPress-1>", calling(self.dragging.add, p.name))
                scale.bind("<ButtonRelease-1>", calling(self.dragging.discard, p.name))
                self.sliders[p.name] = scale
                self.vars[p.name] = var
                self._steps[p.name] = slider_resolution(p)
        self._bind_wheel(self.canvas)
        self._bind_wheel(self.inner)

    def _bind_wheel(self, widget) -> None:
        """The mouse wheel scrolls the panel, wherever the pointer is over it."""
        for w in [widget, *widget.winfo_children()]:
            w.bind("<Button-4>", lambda e: self.canvas.yview_scroll(-2, "units"), add="+")
            w.bind("<Button-5>", lambda e: self.canvas.yview_scroll(2, "units"), add="+")
            w.bind("<MouseWheel>", lambda e: self.canvas.yview_scroll(
                -2 if e.delta > 0 else 2, "units"), add="+")
            if w is not widget:
                self._bind_wheel(w)

    def _moved(self, name: str, value: str) -> None:
        if self._setting:
            return
        r = self.interp.evaluate(f"olga::param {name} {value}")
        if r.code == 1:
            self.report(r.errorinfo)

    def follow(self, values: dict[str, float], force: bool = False, hidden: bool = False) -> None:
        """Show ``values`` on the sliders not being dragged.

        While the character moves this is called every frame, but the sliders move at most
        :data:`SLIDER_RATE` times a second (the latest values are shown at the end of the
        interval), and only those in view: a slider scrolled away is brought up to date when
        it scrolls into view, or with ``hidden=True`` (when the motion stops).  ``force``
        shows the values now."""
        self._latest = dict(values)
        now = time.perf_counter()
        wait = 1.0 / SLIDER_RATE - (now - self._followed_at)
        if not force and wait > 0:
            if self._follow_job is None:
                self._follow_job = self.frame.after(max(1, int(wait * 1000)), self._follow_due)
            return
        if self._follow_job is not None:
            self.frame.after_cancel(self._follow_job)
            self._follow_job = None
        self._followed_at = now
        names = self.vars if hidden else self.visible()
        if not hidden:
            self._stale.update(n for n in self.vars if n in values and n not in names)
        self._show(values, names)

    def stop(self) -> None:
        """Cancel a pending slider update (before the window goes)."""
        if self._follow_job is not None:
            self.frame.after_cancel(self._follow_job)
            self._follow_job = None

    def _follow_due(self) -> None:
        self._follow_job = None
        self.follow(self._latest, force=True)

    def _stale_shown(self) -> None:
        if self._stale and self._latest:
            self._show(self._latest, [n for n in self.visible() if n in self._stale])

    def _show(self, values: dict[str, float], names) -> None:
        self._setting = True
        try:
            for name in names:
                self._stale.discard(name)
                if name in self.dragging or name not in values:
                    continue
                var, v = self.vars[name], values[name]
                # a slider shows steps of its resolution: smaller changes would redraw nothing
                if abs(var.get() - v) >= 0.5 * self._steps[name]:
                    var.set(v)
        finally:
            self._setting = False

    def visible(self) -> list[str]:
        """The sliders at least partly inside the panel's visible area."""
        top = self.canvas.canvasy(0)
        bottom = top + max(self.canvas.winfo_height(), 1)
        out = []
        for name, scale in self.sliders.items():
            y = scale.winfo_y() + scale.master.winfo_y()  # in its group's box, in the frame
            if y + scale.winfo_height() > top and y < bottom:
                out.append(name)
        return out
