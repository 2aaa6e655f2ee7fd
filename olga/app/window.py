"""The main window: the character in the OpenGL view, parameter sliders, a Tcl console, a menu.

A thin layer over the Tcl commands (IDLE-style): menu items are virtual events mapped to Tcl
commands in one table (``MENUS`` and ``EVENT_COMMANDS``), a slider calls ``olga::param``, the
console evaluates what is typed in the same interpreter.  The logic that needs no widgets lives
in widget-free code tested without a display: ``olga.app.animator.Animator`` (the animation
loop), ``olga.app.sliders.group_parameters`` and ``slider_resolution``.  The parts: the loop
(``olga.app.animator``), the 3D views (``olga.app.views``), the sliders (``olga.app.sliders``).

The animation loop runs on Tk's event loop: each frame ticks the session against its clock,
draws the vertices and moves the sliders to the values shown; it schedules the next frame at the
display rate while something moves, sleeps until the next scheduled script when only those are
pending, and stops when nothing is left (it wakes up on the next change).  Idle life
(``olga::idle``, on by default in the window) is not scheduled work but moves: while it plays the
loop keeps drawing.

The 3D view is ``olga.render.tkview.TkView`` (OpenGL in a Tk frame, pyopengltk).  Where no
OpenGL context can be made on the display, ``ImageView`` shows the same renderer's offscreen
(EGL) images in a Tk photo instead, and failing that ``PlaceholderView`` a plain frame with a
message; the window says which one it uses (``MainWindow.view_kind``).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from olga.app.animator import FRAME_RATE, STATS_FRAMES, Animator
from olga.app.sliders import (
    GROUP_ORDER,
    SLIDER_RATE,
    ParameterPanel,
    group_parameters,
    slider_resolution,
)
from olga.app.views import GLView, ImageView, PlaceholderView, make_view
from olga.errors import OlgaError

#: the status bar's figures are refreshed this often (Hz)
STATUS_RATE = 4.0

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



class MainWindow:
    """The main window over a session and its interpreter (whose root is this Tk)."""

    def __init__(self, root, session, interp, *, view: str = "opengl",
                 size: tuple[int, int] = (1180, 820), pipelined: bool = True):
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
        self.timeline: Any = None  # olga.app.timeline.TimelinePanel, made when first shown
        outer.add(top, weight=3)
        outer.add(self.console.frame, weight=1)
        if self.view.kind != "opengl":  # the GL view handles the mouse itself
            self._bind_mouse(self.view.widget)

        if self.session.camera is None and session.character is not None:
            self.interp.evaluate("olga::camera preset face")
        from olga.anim.frameloop import PosePipeline

        self.poses = PosePipeline(pipelined=pipelined)
        self.animator = Animator(session, self._draw, root.after, root.after_cancel,
                                 keep_alive=self._idle_life_on, poses=self.poses,
                                 defer=self._after_upload)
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
        from olga.render.camera import ORBIT_PER_PIXEL, ZOOM_STEP

        state = {}

        def press(e):
            state["xy"] = (e.x, e.y)

        def drag(e, how):
            x0, y0 = state.get("xy", (e.x, e.y))
            state["xy"] = (e.x, e.y)
            dx, dy = e.x - x0, e.y - y0
            if how == "orbit":
                self.command(f"olga::camera orbit {-dx * ORBIT_PER_PIXEL:.3f} "
                             f"{dy * ORBIT_PER_PIXEL:.3f}", echo=False)
            else:
                h = max(1, widget.winfo_height())
                self.command(f"olga::camera pan {-dx / h:.5f} {dy / h:.5f}", echo=False)

        widget.bind("<ButtonPress-1>", press)
        widget.bind("<B1-Motion>", lambda e: drag(e, "orbit"))
        widget.bind("<ButtonPress-2>", press)
        widget.bind("<B2-Motion>", lambda e: drag(e, "pan"))
        widget.bind("<Shift-B1-Motion>", lambda e: drag(e, "pan"))
        def zoom(steps: int) -> None:
            self.command(f"olga::camera zoom {ZOOM_STEP ** steps:.5f}", echo=False)

        widget.bind("<Button-4>", lambda e: zoom(1))
        widget.bind("<Button-5>", lambda e: zoom(-1))
        widget.bind("<MouseWheel>", lambda e: zoom(1 if e.delta > 0 else -1))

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
        self.poses.close()
        self.panel.stop()
        try:
            self.root.destroy()
        except Exception:  # already gone
            pass

    # ------------------------------------------------------------------ frames

    def _after_upload(self, fn) -> bool:
        """Call ``fn`` once the view has uploaded the frame handed to it (see Animator)."""
        view = getattr(self.view, "view", None)  # the GL view's TkView
        after_upload = getattr(view, "after_upload", None)
        return bool(after_upload(fn)) if after_upload is not None else False

    def _draw(self, vertices, values, normals=None) -> dict:
        stages = self.view.show(vertices, normals) or {}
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
                ("tick_ms", "tick"), ("deform_ms", "deform"), ("normals_ms", "normals"),
                ("upload_ms", "upload"),
                ("draw_ms", "draw"), ("blit_ms", "blit"), ("swap_ms", "swap"),
                ("tk_idle_ms", "tk"), ("sliders_ms", "sliders")) if key in st)
            ahead = " (posed ahead)" if st.get("ahead", 0.0) >= 0.5 else ""
            parts.append(f"{st['fps']:.0f} fps ({st['period_ms']:.1f} ms: {stages} ms{ahead})")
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



__all__ = ["MainWindow", "NoDisplay", "open_root", "run", "MENUS", "EVENT_COMMANDS", "KEYS",
           "Animator", "ParameterPanel", "GLView", "ImageView", "PlaceholderView", "make_view",
           "group_parameters", "slider_resolution", "FRAME_RATE", "SLIDER_RATE", "STATUS_RATE",
           "STATS_FRAMES", "GROUP_ORDER"]
