"""The main window: the character in the OpenGL view, parameter sliders, a Tcl console, a menu.

A thin layer over the Tcl commands (IDLE-style): menu items are virtual events mapped to Tcl
commands in one table (``MENUS`` and ``EVENT_COMMANDS``), a slider calls ``olga::param``, the
console evaluates what is typed in the same interpreter.  The logic that needs no widgets lives
in widget-free classes tested without a display: :class:`Animator` (the animation loop),
:func:`group_parameters` and :func:`slider_resolution`.

The animation loop runs on Tk's event loop: each frame ticks the session against its clock,
draws the vertices and moves the sliders to the values shown; it schedules the next frame at the
display rate while something moves, sleeps until the next scheduled script when only those are
pending, and stops when nothing is left (it wakes up on the next change).  Idle life
(``olga::idle``, on by default in the window) is not scheduled work but moves: while it plays the
loop keeps drawing.

The 3D view is ``olga.render.tkview.TkView`` (OpenGL in a Tk frame, pyopengltk).  Where no
OpenGL context can be made on the display, :class:`ImageView` shows the same renderer's
offscreen (EGL) images in a Tk photo instead, and failing that :class:`PlaceholderView` a plain
frame with a message; the window says which one it uses (``MainWindow.view_kind``).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from olga.errors import OlgaError

#: the display rate the loop aims at
FRAME_RATE = 60.0
#: sliders follow a moving character at most this often (Hz); the eye reads no more
SLIDER_RATE = 15.0
#: the status bar's figures are refreshed this often (Hz)
STATUS_RATE = 4.0
#: frames over which the loop's per-stage figures are medians
STATS_FRAMES = 120
GROUP_ORDER = ("speech", "face", "body", "other")

#: menu label -> items (label, virtual event, accelerator); None is a separator
MENUS: list[tuple[str, list[tuple[str, str, str] | None]]] = [
    ("File", [
        ("Open character…", "<<open-character>>", "Ctrl+O"),
        ("Save character as…", "<<save-character>>", ""),
        ("Run script…", "<<run-script>>", "Ctrl+R"),
        None,
        ("Quit", "<<quit>>", "Ctrl+Q"),
    ]),
    ("Camera", [
        ("Face", "<<camera-face>>", "F1"),
        ("Body", "<<camera-body>>", "F2"),
    ]),
    ("Animation", [
        ("Reset pose", "<<reset-pose>>", ""),
        ("Stop all movement", "<<stop-all>>", "Escape"),
        None,
        ("Timeline", "<<timeline>>", "F3"),
    ]),
    ("Help", [
        ("Commands", "<<help-commands>>", ""),
    ]),
]

#: virtual events that are exactly one Tcl command
EVENT_COMMANDS = {
    "<<camera-face>>": "olga::camera preset face",
    "<<camera-body>>": "olga::camera preset body",
    "<<reset-pose>>": "olga::reset",
    "<<stop-all>>": "olga::stop",
    "<<timeline>>": "olga::timeline toggle",
    "<<help-commands>>": "olga::help",
}

KEYS = {"<Control-o>": "<<open-character>>", "<Control-r>": "<<run-script>>",
        "<Control-q>": "<<quit>>", "<F1>": "<<camera-face>>", "<F2>": "<<camera-body>>",
        "<F3>": "<<timeline>>"}


class NoDisplay(OlgaError):
    """Tk could not open a window (no X display)."""


# ---------------------------------------------------------------------------- widget-free logic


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


class Animator:
    """The animation loop, without widgets.

    ``schedule(ms, fn) -> token`` and ``unschedule(token)`` are Tk's ``after`` and
    ``after_cancel`` in the window (fakes in tests); ``draw(vertices, values)`` shows a frame.
    """

    def __init__(self, session, draw: Callable, schedule: Callable, unschedule: Callable,
                 rate: float = FRAME_RATE, keep_alive: Callable[[], bool] | None = None):
        self.session = session
        #: something that moves without being scheduled work (idle life): keep drawing
        self.keep_alive = keep_alive or (lambda: False)
        self.draw = draw
        self.schedule = schedule
        self.unschedule = unschedule
        self.interval = 1.0 / rate
        self.token = None
        self.frames = 0
        self.frame_times: list[float] = []
        #: per frame: the start (s, perf_counter) and the stages (ms) of the frame
        self.starts: list[float] = []
        self.stages: list[dict] = []
        #: called when the loop goes idle (nothing moves any more)
        self.on_idle: Callable[[], object] | None = None
        self._due: float | None = None  # when the frame being drawn was due (perf_counter)
        session.change_listeners.append(self.wake)

    @property
    def running(self) -> bool:
        return self.token is not None

    def wake(self) -> None:
        """Something changed: draw a frame soon (if none is scheduled yet)."""
        if self.token is None:
            self.token = self.schedule(0, self.frame)

    def frame(self) -> None:
        self.token = None
        start = time.perf_counter()
        vertices = self.session.tick()
        ticked = time.perf_counter()
        stages = self.draw(vertices, self.session.values)
        self.frames += 1
        end = time.perf_counter()
        self.frame_times.append(end - start)
        self.starts.append(start)
        self.stages.append({"tick_ms": 1000.0 * (ticked - start), **(stages or {})})
        del self.frame_times[:-240]
        del self.starts[:-STATS_FRAMES - 1]
        del self.stages[:-STATS_FRAMES]
        t = self.session.time  # decide on the time drawn, not on after drawing
        nxt = self.session.next_event(t)
        if nxt is None:
            if not self.keep_alive():
                self.starts.append(float("nan"))  # no period across an idle gap
                self._due = None
                if self.on_idle is not None:
                    self.on_idle()
                return  # idle until the next change
            nxt = t
        # frames are due on a grid of the display interval, not an interval after the last one
        # ended (Tk's `after` counts whole ms and fires late: that alone held the loop at
        # 57 fps); a frame more than an interval late starts a new grid instead of a burst
        due = (self._due if self._due is not None else start) + self.interval
        if due < start:
            due = start + self.interval
        self._due = due
        # at least 2 ms, so that Tk's event loop gets its turn between frames
        wait = max(due - time.perf_counter(), nxt - self.session.now(), 0.002)
        if self.token is not None:  # woken while drawing: one next frame, not two
            self.unschedule(self.token)  # (an orphan would also outlive stop())
        self.token = self.schedule(int(wait * 1000), self.frame)

    def stop(self) -> None:
        if self.token is not None:
            self.unschedule(self.token)
            self.token = None

    def mean_frame_ms(self) -> float:
        return 1000.0 * sum(self.frame_times) / max(1, len(self.frame_times))

    def stats(self) -> dict:
        """Medians over the last frames (up to :data:`STATS_FRAMES`): ``fps`` and ``period_ms``
        (start to start of consecutive frames while moving), and each stage in ms as the
        ``draw`` callback reported it (``tick_ms`` = mixer + deformation)."""
        import numpy as np

        out: dict = {"frames": len(self.stages)}
        periods = np.diff(np.asarray(self.starts, dtype=float))
        periods = periods[np.isfinite(periods)]
        if len(periods):
            period = float(np.median(periods)) * 1000.0
            out["period_ms"] = round(period, 2)
            out["fps"] = round(1000.0 / period, 1) if period > 0 else 0.0
        keys = dict.fromkeys(k for st in self.stages for k, v in st.items()
                             if isinstance(v, (int, float)))
        for key in keys:
            values = [st[key] for st in self.stages if isinstance(st.get(key), (int, float))]
            out[key] = round(float(np.median(values)), 3)
        texts = [v for st in self.stages[-1:] for v in st.values() if isinstance(v, str)]
        if texts:
            out["path"] = texts[0]
        return out


# ---------------------------------------------------------------------------- views


class ImageView:
    """The renderer's offscreen images shown in a Tk photo: for displays without OpenGL."""

    kind = "offscreen-image"

    def __init__(self, parent, session, width: int = 640, height: int = 480):
        import tkinter as tk

        self.session = session
        self.widget = tk.Label(parent, width=width, height=height, background="#c8ced8",
                               borderwidth=0, highlightthickness=0)
        self.width, self.height = width, height
        self._photo = None
        self.widget.bind("<Configure>", self._on_configure)

    @property
    def aspect(self) -> float:
        return self.width / max(1, self.height)

    def _on_configure(self, event) -> None:
        w, h = max(64, event.width), max(64, event.height)
        if (w, h) != (self.width, self.height):
            self.width, self.height = w, h
            self.session.changed()

    def show(self, vertices) -> None:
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

    def show(self, vertices) -> None:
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

    def show(self, vertices) -> dict:
        """Hand new vertices (and their normals) to the view; returns the stages in ms: the
        normals of this frame, and the view's figures of the frame it drew last."""
        if self.session.camera is not None and self.view.camera is not self.session.camera:
            self.view.set_camera(self.session.camera)
        stages = {}
        if vertices is not None and vertices is not self._shown:
            t0 = time.perf_counter()
            normals = self.session.character.normals(vertices)
            stages["normals_ms"] = 1000.0 * (time.perf_counter() - t0)
            self.view.update_vertices(vertices, normals)
            self._shown = vertices
        stats = self.view.stats
        for key in ("upload_ms", "draw_ms", "blit_ms", "swap_ms", "tk_idle_ms", "display_ms"):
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


# ---------------------------------------------------------------------------- sliders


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
        self.sliders: dict[str, object] = {}
        self.vars: dict[str, object] = {}
        self.dragging: set[str] = set()
        self._setting = False
        self._latest: dict[str, float] = {}
        self._followed_at = -1.0
        self._follow_job = None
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
                    command=lambda value, name=p.name: self._moved(name, value),
                    showvalue=True, highlightthickness=0, font=("TkDefaultFont", 9))
                scale.pack(fill="x")
                scale.bind("<ButtonPress-1>", lambda e, n=p.name: self.dragging.add(n))
                scale.bind("<ButtonRelease-1>", lambda e, n=p.name: self.dragging.discard(n))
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


# ---------------------------------------------------------------------------- the window


class MainWindow:
    """The main window over a session and its interpreter (whose root is this Tk)."""

    def __init__(self, root, session, interp, *, view: str = "opengl",
                 size: tuple[int, int] = (1180, 820)):
        import tkinter as tk
        from tkinter import ttk

        from olga.app.console import ConsoleModel, ConsoleView

        self.root = root
        self.session = session
        self.interp = interp
        root.title(self._title())
        root.geometry(f"{size[0]}x{size[1]}")
        root.protocol("WM_DELETE_WINDOW", self.quit)

        self.menubar = self._make_menu()
        self.status = tk.Label(root, anchor="w", text="", relief="sunken", borderwidth=1,
                               font=("TkDefaultFont", 9))
        self.status.pack(fill="x", side="bottom")  # packed first: never squeezed out
        outer = self.outer = ttk.PanedWindow(root, orient="vertical")
        outer.pack(fill="both", expand=True)
        top = ttk.PanedWindow(outer, orient="horizontal")
        self.view_frame = tk.Frame(top, width=820, height=560, background="#c8ced8")
        self.view_frame.pack_propagate(False)
        self.view = make_view(self.view_frame, session, prefer=view)
        self.view.widget.pack(fill="both", expand=True)
        self.console_model = ConsoleModel(interp)
        self.panel = ParameterPanel(top, session, interp, self._report)
        top.add(self.view_frame, weight=3)
        top.add(self.panel.frame, weight=1)
        self.console = ConsoleView(outer, self.console_model, height=11)
        self.timeline = None  # olga.app.timeline.TimelinePanel, made when first shown
        outer.add(top, weight=3)
        outer.add(self.console.frame, weight=1)
        if self.view.kind != "opengl":  # the GL view handles the mouse itself
            self._bind_mouse(self.view.widget)

        if self.session.camera is None and session.character is not None:
            self.interp.evaluate("olga::camera preset face")
        self.animator = Animator(session, self._draw, root.after, root.after_cancel,
                                 keep_alive=self._idle_life_on)
        self.animator.on_idle = self._came_to_rest
        self.console_model.after_eval.append(self.animator.wake)  # a command may start motion
        session.character_listeners.append(self._character_changed)
        interp.on_exit.append(lambda code: root.after_idle(self.quit))
        for key, event in KEYS.items():
            root.bind_all(key, lambda e, ev=event: self.root.event_generate(ev))
        self.console_model.sink("stdout", f"Olga {self._version()} — type olga::help for the "
                                          "commands\n")
        self.console.text.focus_set()
        self.animator.wake()

    # ------------------------------------------------------------------ parts

    @property
    def aspect(self) -> float:
        """Width / height of the 3D view (camera presets frame for it)."""
        w, h = self.view_frame.winfo_width(), self.view_frame.winfo_height()
        return w / h if w > 1 and h > 1 else 4 / 3

    def render_image(self, width: int, height: int):
        """``(h, w, 3) uint8`` of the scene now, for ``olga::render`` (in the GL view's own
        context when there is one, else offscreen)."""
        if hasattr(self.view, "render_image"):
            return self.view.render_image(width, height)
        from olga import commands

        return commands.render_image(self.session, width, height)

    @property
    def timeline_shown(self) -> bool:
        return self.timeline is not None and str(self.timeline.frame) in self.outer.panes()

    def show_timeline(self, show: bool | None = None) -> bool:
        """Show (True), hide (False) or toggle (None) the timeline panel between the 3D view
        and the console (``olga::timeline show|hide|toggle``); returns whether it is shown."""
        if show is None:
            show = not self.timeline_shown
        if show and not self.timeline_shown:
            if self.timeline is None:
                from olga.app.timeline import TimelinePanel

                self.timeline = TimelinePanel(self.outer, self.session,
                                              lambda script: self.command(script, echo=False))
            self.outer.insert(1, self.timeline.frame, weight=0)
            self._grow(self.timeline.height)
            self.timeline.redraw()
        elif not show and self.timeline_shown:
            self.outer.forget(self.timeline.frame)
            self._grow(-self._grown)
        return self.timeline_shown

    _grown = 0

    def _grow(self, dy: int) -> None:
        """Make the window ``dy`` pixels higher, as far as the screen allows (the timeline gets
        room of its own instead of squeezing the 3D view)."""
        self.root.update_idletasks()
        w, h = self.root.winfo_width(), self.root.winfo_height()
        if dy > 0:
            room = self.root.winfo_screenheight() - 60 - self.root.winfo_rooty() - h
            dy = max(0, min(dy, room))
        if dy:
            self.root.geometry(f"{w}x{h + dy}")
            self._grown += dy

    @property
    def view_kind(self) -> str:
        return self.view.kind

    def _title(self) -> str:
        c = self.session.character
        return f"Olga — {c.name}" if c is not None else "Olga"

    @staticmethod
    def _version() -> str:
        import olga

        return olga.__version__

    def _make_menu(self):
        import tkinter as tk

        from olga.app.menus import add_menus

        menubar = tk.Menu(self.root)
        add_menus(menubar, MENUS, self.root.event_generate)
        self.root.configure(menu=menubar)
        for event, script in EVENT_COMMANDS.items():
            self.root.bind(event, lambda e, s=script: self.command(s))
        self.root.bind("<<open-character>>", lambda e: self.open_character())
        self.root.bind("<<save-character>>", lambda e: self.save_character())
        self.root.bind("<<run-script>>", lambda e: self.ask_script())
        self.root.bind("<<quit>>", lambda e: self.quit())
        return menubar

    def _bind_mouse(self, widget) -> None:
        state = {}

        def press(e):
            state["xy"] = (e.x, e.y)

        def drag(e, how):
            x0, y0 = state.get("xy", (e.x, e.y))
            state["xy"] = (e.x, e.y)
            dx, dy = e.x - x0, e.y - y0
            if how == "orbit":
                self.command(f"olga::camera orbit {-dx * 0.4:.3f} {dy * 0.4:.3f}", echo=False)
            else:
                h = max(1, widget.winfo_height())
                self.command(f"olga::camera pan {-dx / h:.5f} {dy / h:.5f}", echo=False)

        widget.bind("<ButtonPress-1>", press)
        widget.bind("<B1-Motion>", lambda e: drag(e, "orbit"))
        widget.bind("<ButtonPress-2>", press)
        widget.bind("<B2-Motion>", lambda e: drag(e, "pan"))
        widget.bind("<Shift-B1-Motion>", lambda e: drag(e, "pan"))
        widget.bind("<Button-4>", lambda e: self.command("olga::camera zoom 1.1", echo=False))
        widget.bind("<Button-5>", lambda e: self.command("olga::camera zoom 0.909", echo=False))
        widget.bind("<MouseWheel>", lambda e: self.command(
            f"olga::camera zoom {1.1 if e.delta > 0 else 0.909}", echo=False))

    # ------------------------------------------------------------------ actions

    def command(self, script: str, echo: bool = True):
        """Run a Tcl command for the GUI; results go to the console when ``echo``."""
        if echo:
            self.console_model.sink("input", script + "\n")
            self.console.text.insert("prompt_start", script + "\n", ("input",))
        r = self.interp.evaluate(script)
        self.animator.wake()
        if r.code == 1:
            self._report(r.errorinfo)
        elif echo and r.result:
            self.console_model.sink("result", r.result + "\n")
        return r

    def _idle_life_on(self) -> bool:
        """Whether idle life (blinks, breathing: ``olga::idle``) plays, so frames must go on."""
        try:
            from olga.anim import idle
        except ImportError:
            return False
        return idle.active(self.session)

    def _report(self, text: str) -> None:
        self.console_model.sink("error", text.rstrip() + "\n")

    def open_character(self) -> None:
        from tkinter import filedialog

        from olga import paths
        from olga.tclbridge import quote

        path = filedialog.askopenfilename(
            parent=self.root, title="Open character", initialdir=str(paths.CHARACTERS),
            filetypes=[("Olga characters", "*.glb"), ("all files", "*")])
        if path:
            self.command(f"olga::character load {quote(path)}")

    def save_character(self) -> None:
        from tkinter import filedialog

        from olga.tclbridge import quote

        path = filedialog.asksaveasfilename(parent=self.root, title="Save character",
                                            defaultextension=".glb")
        if path:
            self.command(f"olga::character save {quote(path)}")

    def ask_script(self) -> None:
        from tkinter import filedialog

        path = filedialog.askopenfilename(parent=self.root, title="Run Tcl script",
                                          filetypes=[("Tcl scripts", "*.tcl"), ("all", "*")])
        if path:
            self.run_script(Path(path))

    def run_script(self, script: Path) -> bool:
        """Source a script in the interpreter; errors go to the console and stderr."""
        from olga.tclbridge import quote

        r = self.interp.evaluate(f"source {quote(str(script))}")
        if r.code == 1 and self.interp.exit_code is None:
            self._report(r.errorinfo)
            print(r.errorinfo, file=sys.stderr)
            return False
        return True

    def quit(self) -> None:
        self.animator.stop()
        self.panel.stop()
        try:
            self.root.destroy()
        except Exception:  # already gone
            pass

    # ------------------------------------------------------------------ frames

    def _draw(self, vertices, values) -> dict:
        stages = self.view.show(vertices) or {}
        t0 = time.perf_counter()
        self.panel.follow(values)
        if self.timeline_shown:
            self.timeline.follow(self.session.time)
        if t0 - self._status_at >= 1.0 / STATUS_RATE:
            self._status_at = t0
            self.status.configure(text=self._status_text())
        stages["sliders_ms"] = 1000.0 * (time.perf_counter() - t0)
        return stages

    _status_at = 0.0

    def frame_stats(self) -> dict:
        """The animation loop's figures (``olga::stats``): medians over the last frames of the
        frame rate and of each stage in ms (see :meth:`Animator.stats`), the view's kind and
        drawing path, and the load average (figures are wall-clock)."""
        import os

        out = self.animator.stats()
        out["view"] = self.view.kind
        out["load_average"] = round(os.getloadavg()[0], 2)
        return out

    def _status_text(self) -> str:
        s = self.session
        moving = "moving" if s.busy() else "idle life" if self._idle_life_on() else "still"
        st = self.animator.stats()
        parts = [f"t = {s.now():7.2f} s", moving]
        if "fps" in st and (s.busy() or self._idle_life_on()):
            stages = "  ".join(f"{label} {st[key]:.1f}" for key, label in (
                ("tick_ms", "tick"), ("normals_ms", "normals"), ("upload_ms", "upload"),
                ("draw_ms", "draw"), ("blit_ms", "blit"), ("swap_ms", "swap"),
                ("tk_idle_ms", "tk"), ("sliders_ms", "sliders")) if key in st)
            parts.append(f"{st['fps']:.0f} fps ({st['period_ms']:.1f} ms: {stages} ms)")
        view = self.view.kind + (f" ({st['path']})" if "path" in st else "")
        parts.append(f"view: {view}")
        return "   ".join(parts)

    def _came_to_rest(self) -> None:
        """Nothing moves any more: every slider (also those scrolled away) shows its value,
        and the status bar the still state."""
        self.panel.follow(self.session.values, force=True, hidden=True)
        self.status.configure(text=self._status_text())

    def _character_changed(self) -> None:
        self.root.title(self._title())
        self.panel.rebuild()
        self.interp.evaluate("olga::camera preset face")
        if hasattr(self.view, "set_character"):
            self.view.set_character(self.session.character)
            return
        self.view.widget.destroy()
        self.view = make_view(self.view_frame, self.session, prefer=self.view.kind)
        self.view.widget.pack(fill="both", expand=True)
        if self.view.kind != "opengl":
            self._bind_mouse(self.view.widget)


def open_root(class_name: str = "Olga"):
    import tkinter

    try:
        return tkinter.Tk(className=class_name)
    except tkinter.TclError as exc:
        raise NoDisplay(str(exc)) from None


def run(character: Path | None, script: Path | None = None, argv: Sequence[str] = (),
        view: str = "opengl", setup: Callable | None = None) -> int:
    """Open the main window (with ``character``), run ``script`` once it shows, and return the
    exit status when the window closes (``exit`` in Tcl closes it).  ``setup(window)`` is
    called once the window is made, before the loop starts (``olga serve`` starts its server
    there)."""
    from olga import toolkit
    from olga.anim.clock import RealClock
    from olga.session import Session
    from olga.tclbridge import quote

    root = open_root()
    session = Session(clock=RealClock())
    if character is not None:
        session.load(character)
    interp = toolkit.make_interp(session, root=root)
    words = " ".join(quote(str(a)) for a in argv)
    interp.eval(f"set ::argv [list {words}]; set ::argc {len(list(argv))}")
    window = MainWindow(root, session, interp, view=view)
    interp.context.view = window
    if setup is not None:
        setup(window)
    if script is not None:
        interp.eval(f"set ::argv0 {quote(str(script))}")
        root.after(50, lambda: window.run_script(script))
    root.mainloop()
    return interp.exit_code or 0
