"""The mouse in the editor's 3D view: what a press, a drag, a release, the wheel and hovering do.

Every action is a Tcl command of ``editor.commands`` run through the window (so it can be typed
or scripted).  The left button uses the current tool (select: click picks the vertex under the
cursor, drag selects a rectangle, Shift adds, Ctrl removes; brush: paint weights; pivot /
prototype / target / landmark: click a vertex, Shift-click a surface point, pivot: plain click
puts it half-way through the mesh); the middle button (or Alt + left) orbits, the right button
pans, the wheel zooms.  Coordinates are the view's pixels.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from editor.window import EditorWindow

#: a press and release this many pixels apart (or fewer) are a click, not a drag
CLICK_PIXELS = 4


class ViewMouse:
    """The mouse bindings of ``window``'s view; ``_rect`` outlines a selection rectangle."""

    def __init__(self, window: EditorWindow, view) -> None:
        import tkinter as tk

        self.w = window
        self.view = view
        self._drag: dict[str, Any] | None = None
        self._rect = [tk.Frame(window.view_frame, background="#ffd21f") for _ in range(4)]
        self.bind(view)

    def bind(self, view) -> None:
        view.bind("<ButtonPress-1>", lambda ev: self.press(ev, "tool"))
        view.bind("<Shift-ButtonPress-1>", lambda ev: self.press(ev, "tool", "shift"))
        view.bind("<Control-ButtonPress-1>", lambda ev: self.press(ev, "tool", "ctrl"))
        view.bind("<Alt-ButtonPress-1>", lambda ev: self.press(ev, "orbit"))
        view.bind("<ButtonPress-2>", lambda ev: self.press(ev, "orbit"))
        view.bind("<ButtonPress-3>", lambda ev: self.press(ev, "pan"))
        for button in (1, 2, 3):
            view.bind(f"<B{button}-Motion>", self.motion)
            view.bind(f"<ButtonRelease-{button}>", self.release)
        view.bind("<Configure>", self.configured, add="+")
        view.bind("<Motion>", self.hover)
        view.bind("<Leave>", lambda ev: self.set_cursor(None))
        view.bind("<MouseWheel>", lambda ev: self.wheel(1 if ev.delta > 0 else -1))
        view.bind("<Button-4>", lambda ev: self.wheel(1))
        view.bind("<Button-5>", lambda ev: self.wheel(-1))

    def wheel(self, steps: int) -> None:
        from olga.render.camera import ZOOM_STEP

        self.w.command(f"olga::edit::view zoom {ZOOM_STEP ** steps:.5f}", echo=False)

    def hover(self, ev) -> None:
        """Show the brush where it would paint."""
        if self.w.tool != "brush":
            self.set_cursor(None)
            return
        hit = self.w.ctx.editor.pick(ev.x, ev.y)
        self.set_cursor(None if hit is None else tuple(float(c) for c in hit[0]))

    def set_cursor(self, point) -> None:
        e = self.w.ctx.editor
        if point != e.brush_cursor:
            e.brush_cursor = point
            self.w._changed("cursor")

    def configured(self, event) -> None:
        e = self.w.ctx.editor
        if event.width > 1 and event.height > 1:
            e.view_size = (event.width, event.height)

    def press(self, ev, kind: str, modifier: str = "") -> None:
        self.view.focus_set()
        self._drag = {"kind": kind, "x0": ev.x, "y0": ev.y, "x": ev.x, "y": ev.y,
                      "modifier": modifier, "moved": False}
        if kind == "tool" and self.w.tool == "brush":
            if self.w.command("olga::edit::stroke begin") is not None:
                self._drag["stroke"] = True
                self.w.command(f"olga::edit::stroke pixel {ev.x} {ev.y}", echo=False)

    def motion(self, ev) -> None:
        d = self._drag
        if d is None:
            return
        dx, dy = ev.x - d["x"], ev.y - d["y"]
        d["x"], d["y"] = ev.x, ev.y
        if abs(ev.x - d["x0"]) + abs(ev.y - d["y0"]) > CLICK_PIXELS:
            d["moved"] = True
        from olga.render.camera import ORBIT_PER_PIXEL

        if d["kind"] == "orbit":
            self.w.command(f"olga::edit::view orbit {-dx * ORBIT_PER_PIXEL:.3f} "
                         f"{dy * ORBIT_PER_PIXEL:.3f}", echo=False)
        elif d["kind"] == "pan":
            h = max(self.view.winfo_height(), 1)
            self.w.command(f"olga::edit::view pan {-dx / h:.5f} {dy / h:.5f}", echo=False)
        elif self.w.tool == "brush" and d.get("stroke"):
            self.w.command(f"olga::edit::stroke pixel {ev.x} {ev.y}", echo=False)
            self.hover(ev)
        elif self.w.tool == "select" and d["moved"]:
            self.show_rect(d["x0"], d["y0"], ev.x, ev.y)

    def release(self, ev) -> None:
        d = self._drag
        self._drag = None
        if d is None or d["kind"] != "tool":
            return
        mode = {"shift": "add", "ctrl": "remove"}.get(d["modifier"], "replace")
        tool = self.w.tool
        if tool == "brush":
            if d.get("stroke"):
                self.w.command("olga::edit::stroke end", echo=False)
                self.w.echo("% (brush stroke: olga::edit::stroke begin, pixel ..., end)\n")
            return
        wizard = getattr(self.w, "rig_wizard", None)
        if wizard is not None and not d["moved"] and tool == "select":
            self.hide_rect()
            wizard.click(ev.x, ev.y)
            return
        if tool == "select":
            self.hide_rect()
            if d["moved"]:
                self.w.command(f"olga::edit::select rect {d['x0']} {d['y0']} {ev.x} {ev.y} "
                             f"-mode {mode}")
            else:
                self.w.command(f"olga::edit::select pick {ev.x} {ev.y} -mode {mode}")
            return
        if d["moved"]:
            return
        x, y = ev.x, ev.y
        wizard = getattr(self.w, "rig_wizard", None)
        if wizard is not None and wizard.click(x, y):
            return
        if tool == "landmark":
            name = self.w.ask_name("Landmark", "Name of the landmark at this vertex:")
            if name:
                self.w.command(f"olga::edit::landmark pick {name} {x} {y}")
            return
        how = ""
        if d["modifier"] == "shift":
            how = " -surface"
        elif tool == "pivot" and d["modifier"] != "ctrl":
            how = " -inside"
        self.w.command(f"olga::edit::{tool} pick {x} {y}{how}")

    def show_rect(self, x0, y0, x1, y1) -> None:
        lx, hx = sorted((x0, x1))
        ly, hy = sorted((y0, y1))
        top, bottom, left, right = self._rect
        top.place(x=lx, y=ly, width=hx - lx + 1, height=2)
        bottom.place(x=lx, y=hy, width=hx - lx + 1, height=2)
        left.place(x=lx, y=ly, width=2, height=hy - ly + 1)
        right.place(x=hx, y=ly, width=2, height=hy - ly + 1)
        for f in self._rect:
            f.lift()

    def hide_rect(self) -> None:
        for f in self._rect:
            f.place_forget()
