"""The editor window: a thin Tk layer over the ``olga::edit::`` commands.

Every click, drag, menu item, button and slider runs a Tcl command of ``editor.commands`` in the
window's interpreter (shown in the console when it is an edit), so whatever the mouse does can
be typed or scripted.  The model (``editor.model.EditorSession``) knows nothing of Tk.

Layout: tools and brush settings on the left; the 3D view (``olga.render.tkview.TkView``, the
same renderer as the main window) in the middle; parameters (a slider each), the current
parameter's properties, its deformators and their control points on the right; the Tcl console
and a status line below.

Mouse in the view: the left button uses the current tool (select: click picks the vertex
under the cursor, drag selects a rectangle, Shift adds, Ctrl removes; brush: paint weights;
pivot / prototype / target / landmark: click a vertex, Shift-click a surface point, pivot:
plain click puts it half-way through the mesh); the middle button (or Alt + left) orbits, the
right button pans, the wheel zooms.

Nothing is lost: edits are autosaved to the recovery file a short time after they are made;
closing with unsaved edits asks; at start a recovery file left by a crash is offered.
"""

from __future__ import annotations

import time
from pathlib import Path

from editor.files import AUTOSAVE_POLL
from olga.errors import OlgaError

TOOLS = (("select", "Select", "S"), ("brush", "Brush", "B"), ("pivot", "Pivot", "P"),
         ("prototype", "Prototype", "O"), ("target", "Target", "T"),
         ("landmark", "Landmark", "L"))

#: menu label -> items (label, Tcl command or window method name, accelerator); None separates
MENUS = [
    ("File", [("Open…", ":open", "Ctrl+O"), ("Save", ":save", "Ctrl+S"),
              ("Save as…", ":save_as", "Ctrl+Shift+S"), None, ("Quit", ":quit", "Ctrl+Q")]),
    ("Edit", [("Undo", "olga::edit::undo", "Ctrl+Z"), ("Redo", "olga::edit::redo", "Ctrl+Y"),
              None, ("Select all", "olga::edit::select all", "Ctrl+A"),
              ("Select none", "olga::edit::select none", "Escape"),
              ("Invert selection", "olga::edit::select invert", "Ctrl+I"),
              ("Grow selection", "olga::edit::select grow", "+"),
              ("Shrink selection", "olga::edit::select shrink", "-"),
              ("Select influence", "olga::edit::select influence", ""),
              None, ("Weights of selection = 1", "olga::edit::weights set 1", ""),
              ("Weights of selection = 0", "olga::edit::weights set 0", ""),
              None, ("Mirror weights left → right", "olga::edit::mirror weights -source left", ""),
              ("Mirror weights right → left", "olga::edit::mirror weights -source right", ""),
              ("Add mirrored deformator", "olga::edit::mirror deformator", ""),
              ("Mirror parameter as…", ":mirror_parameter", ""),
              None, ("Weights: falloff from the pivot (brush radius)", ":falloff_from_pivot", ""),
              ("Name a landmark at the selected vertex…", ":landmark_at_selection", "")]),
    ("Rig", [("Rig wizard: landmarks → standard parameters…", ":open_rig_wizard", "")]),
    ("View", [("Face", "olga::edit::view preset face", "F1"),
              ("From the left side", "olga::edit::view preset face -yaw 90", "F2"),
              ("Body", "olga::edit::view preset body", "F3"), None,
              ("Wireframe", ":toggle_wireframe", "W"),
              ("Show weights", "olga::edit::overlay weights", ""),
              ("Show selection only", "olga::edit::overlay selection", ""),
              ("No overlay", "olga::edit::overlay none", ""),
              None, ("Reset pose", "olga::edit::values reset", "")]),
    ("Help", [("Commands", "olga::help", "")]),
]

KEYS = {"<Control-o>": ":open", "<Control-s>": ":save", "<Control-S>": ":save_as",
        "<Control-q>": ":quit", "<Control-z>": "olga::edit::undo", "<Control-y>": "olga::edit::redo",
        "<Control-Z>": "olga::edit::redo", "<F1>": "olga::edit::view preset face",
        "<F2>": "olga::edit::view preset face -yaw 90", "<F3>": "olga::edit::view preset body"}

#: keys that only act when the console does not have the focus
VIEW_KEYS = {"w": ":toggle_wireframe", "plus": "olga::edit::select grow",
             "minus": "olga::edit::select shrink", "Escape": "olga::edit::select none",
             "a": "olga::edit::select all", "s": "!select", "b": "!brush", "p": "!pivot",
             "o": "!prototype", "t": "!target", "l": "!landmark"}

#: how often the window checks whether the recovery file is due (ms)
AUTOSAVE_POLL_MS = int(AUTOSAVE_POLL * 1000)
CLICK_PIXELS = 4

#: the most pixels the parameter sliders take before they scroll
LIST_HEIGHT = 290
BG = "#e9ebef"
PANEL = "#f4f5f7"
ACCENT = "#2f6fb5"


class EditorWindow:
    """The window over an :class:`~editor.model.EditorSession` and its interpreter."""

    def __init__(self, root, interp, *, autosave_delay: float | None = None,
                 autosave_interval: float | None = None, size: tuple[int, int] = (1280, 800)):
        import tkinter as tk
        from tkinter import ttk

        from olga.app.console import ConsoleModel, ConsoleView

        self.root = root
        self.interp = interp
        self.ctx = interp.context
        self.ctx.window = self
        self.ctx.open_listeners.append(lambda e: self._opened())
        self.ctx.editor.files.configure(autosave_delay, autosave_interval)
        self.ask = _ask_save  # replaced by tests
        self.ask_conflict = _ask_conflict  # replaced by tests
        self.closed = False
        self.frames_at_value: list[float] = []
        root.geometry(f"{size[0]}x{size[1]}")
        root.configure(background=BG)
        root.protocol("WM_DELETE_WINDOW", self.quit)
        style = ttk.Style(root)
        if "clam" in style.theme_names():
            style.theme_use("clam")
        style.configure(".", background=PANEL, font=("DejaVu Sans", 9))
        style.configure("Tool.TRadiobutton", padding=(6, 2))
        style.configure("Head.TLabel", font=("DejaVu Sans", 10, "bold"), foreground="#223")
        style.configure("TLabelframe.Label", font=("DejaVu Sans", 9, "bold"), foreground="#234")

        self._make_menu()
        self.status = tk.Label(root, anchor="w", text="", relief="flat", background="#dde1e8",
                               font=("DejaVu Sans", 9), padx=6)
        self.status.pack(fill="x", side="bottom")
        outer = ttk.PanedWindow(root, orient="vertical")
        outer.pack(fill="both", expand=True)
        top = ttk.Frame(outer)
        self.tools = ToolPanel(top, self)
        self.tools.frame.pack(side="left", fill="y")
        self.side = SidePanel(top, self)
        self.side.frame.pack(side="right", fill="y")
        self.view_frame = tk.Frame(top, width=700, height=540, background="#c8ced8")
        self.view_frame.pack(side="left", fill="both", expand=True)
        self.view = self._make_view()
        self.legend = weight_legend(self.view_frame)  # over the view's bottom left corner
        self.legend.place(x=6, rely=1.0, y=-6, anchor="sw")
        self.console_model = ConsoleModel(interp)
        self.console = ConsoleView(outer, self.console_model, height=6)
        outer.add(top, weight=4)
        outer.add(self.console.frame, weight=1)
        self._rect = [tk.Frame(self.view_frame, background="#ffd21f") for _ in range(4)]
        for key, what in KEYS.items():
            root.bind_all(key, lambda ev, w=what: (self.do(w), "break")[1])
        for key, what in VIEW_KEYS.items():
            root.bind_all(f"<KeyPress-{key}>", lambda ev, w=what: self._view_key(ev, w))
        interp.on_exit.append(lambda code: root.after_idle(lambda: self.quit(force=True)))
        self._refresh_job = None
        self._pending: set[str] = set()
        self._structure = None
        self._attach(self.ctx.editor)
        # the session's animation loop: what olga::traj, olga::say, gestures play is drawn
        from olga.app.window import Animator

        self.animator = Animator(self.ctx.editor.session, self._draw_tick, root.after,
                                 root.after_cancel)
        self.console_model.after_eval.append(self.animator.wake)  # a command may start motion
        self.console_model.sink("stdout", "Olga deformation editor — olga::help lists the "
                                          "commands: the editor's (olga::edit::...) and the "
                                          "toolkit's (olga::param, olga::say ...)\n")
        for line in self.ctx.editor.messages:
            self.console_model.sink("stdout", line + "\n")
        self._autosave_failed: str | None = None
        self._autosave_shown: Path | None = None
        self._autosave_job = self.root.after(AUTOSAVE_POLL_MS, self._autosave_tick)

    # ------------------------------------------------------------------ building

    def _make_menu(self):
        import tkinter as tk

        bar = tk.Menu(self.root)
        from olga.app.menus import add_menus

        self.menus = add_menus(bar, MENUS, self.do)
        e = self.ctx.editor
        self.part_vars = {}
        shown = tk.Menu(bar, tearoff=False)
        pick = tk.Menu(bar, tearoff=False)
        for p in e.character.parts:
            var = tk.BooleanVar(self.root, value=p.name not in e.hidden)
            shown.add_checkbutton(label=p.name, variable=var, command=lambda n=p.name, v=var:
                                  self.command(f"olga::edit::part {'show' if v.get() else 'hide'} {n}"))
            pick.add_command(label=p.name, command=lambda n=p.name: self.command(
                f"olga::edit::select part {n}"))
            self.part_vars[p.name] = var
        self.menus["View"].add_cascade(label="Parts shown", menu=shown)
        self.menus["Edit"].add_cascade(label="Select part", menu=pick)
        tools = tk.Menu(bar, tearoff=False)
        for name, text, key in TOOLS:
            tools.add_radiobutton(label=text, value=name, variable=self.tools_var(),
                                  accelerator=key)
        bar.add_cascade(label="Tools", menu=tools)
        self.root.configure(menu=bar)
        self.menubar = bar

    def tools_var(self):
        import tkinter as tk

        if not hasattr(self, "_tool"):
            self._tool = tk.StringVar(self.root, value="select")
        return self._tool

    @property
    def tool(self) -> str:
        return self._tool.get()

    def _make_view(self):
        from olga.render.tkview import TkView

        e = self.ctx.editor
        view = TkView(self.view_frame, e.character, width=700, height=540,
                      renderer_options={"outline": True})
        view.pack(fill="both", expand=True)
        self._bind_view(view)
        return view

    def _attach(self, e) -> None:
        """Show editor session ``e`` (at start and after olga::edit::open)."""
        e.listeners.append(self._changed)
        e.files.start_autosave()
        self.view.update_idletasks()
        w, h = self.view.winfo_width(), self.view.winfo_height()
        if w > 1 and h > 1:
            e.view_size = (w, h)
        e.require_camera()
        self.view.set_camera(e.camera)
        self._pending = {"character", "view", "current"}
        self._structure = None
        self._schedule_refresh()
        self._title()

    def _draw_tick(self, vertices, values) -> None:
        """A frame of the animation loop: the session ticked; show its pose."""
        if self.closed:
            return
        e = self.ctx.editor
        if vertices is not None and e.session.character is e.character:
            e.show_tick(vertices, values)
        self._changed("values")

    def _opened(self) -> None:
        e = self.ctx.editor
        self._make_menu()  # the parts are the new character's
        self.view.set_character(e.character, e.camera)
        self._attach(e)

    # ------------------------------------------------------------------ commands

    def open_rig_wizard(self):
        """Open the Rig wizard (:mod:`editor.rigwizard`): clicks on the model place landmarks
        while it is open."""
        from editor.rigwizard import RigWizard

        if getattr(self, "rig_wizard", None) is not None:
            self.rig_wizard.top.lift()
            return self.rig_wizard
        self.rig_wizard = RigWizard(self)
        return self.rig_wizard

    def do(self, what: str):
        """Run a menu or key action: a Tcl command, ``:method`` of the window, ``!tool``."""
        if what.startswith(":"):
            return getattr(self, what[1:])()
        if what.startswith("!"):
            self._tool.set(what[1:])
            if what != "!brush":
                self._set_cursor(None)
            self.tools.update_hint()
            return None
        return self.command(what)

    def command(self, script: str, echo: bool = True):
        """Evaluate a Tcl command (echoed in the console); an error is shown there."""
        if echo:
            self.console_model.add_history(script)
            self.echo(f"% {script}\n")
        r = self.interp.evaluate(script)
        if r.code == 1:
            self.console.append("error", r.errorinfo.rstrip() + "\n")
            self.status.configure(text=r.result.splitlines()[0] if r.result else "error",
                                  foreground="#a00")
            return None
        if echo and r.result and len(r.result) < 400:
            self.console.append("result", r.result + "\n")
        return r.result

    def echo(self, text: str) -> None:
        """Show a command the window ran in the console, as if typed."""
        self.console.text.insert("prompt_start", text, ("input",))
        self.console.text.see("end")

    def _view_key(self, event, what: str):
        if event.widget is self.console.text or event.widget.winfo_class() in ("Entry", "TEntry",
                                                                              "TCombobox", "Text"):
            return None
        self.do(what)
        return "break"

    # ------------------------------------------------------------------ mouse

    def _bind_view(self, view) -> None:
        view.bind("<ButtonPress-1>", lambda ev: self._press(ev, "tool"))
        view.bind("<Shift-ButtonPress-1>", lambda ev: self._press(ev, "tool", "shift"))
        view.bind("<Control-ButtonPress-1>", lambda ev: self._press(ev, "tool", "ctrl"))
        view.bind("<Alt-ButtonPress-1>", lambda ev: self._press(ev, "orbit"))
        view.bind("<ButtonPress-2>", lambda ev: self._press(ev, "orbit"))
        view.bind("<ButtonPress-3>", lambda ev: self._press(ev, "pan"))
        for button in (1, 2, 3):
            view.bind(f"<B{button}-Motion>", self._motion)
            view.bind(f"<ButtonRelease-{button}>", self._release)
        view.bind("<Configure>", self._configured, add="+")
        view.bind("<Motion>", self._hover)
        view.bind("<Leave>", lambda ev: self._set_cursor(None))
        view.bind("<MouseWheel>", lambda ev: self._wheel(1 if ev.delta > 0 else -1))
        view.bind("<Button-4>", lambda ev: self._wheel(1))
        view.bind("<Button-5>", lambda ev: self._wheel(-1))

    def _wheel(self, steps: int) -> None:
        from olga.render.camera import ZOOM_STEP

        self.command(f"olga::edit::view zoom {ZOOM_STEP ** steps:.5f}", echo=False)

    def _hover(self, ev) -> None:
        """Show the brush where it would paint."""
        if self.tool != "brush":
            self._set_cursor(None)
            return
        hit = self.ctx.editor.pick(ev.x, ev.y)
        self._set_cursor(None if hit is None else tuple(float(c) for c in hit[0]))

    def _set_cursor(self, point) -> None:
        e = self.ctx.editor
        if point != e.brush_cursor:
            e.brush_cursor = point
            self._changed("cursor")

    def _configured(self, event) -> None:
        e = self.ctx.editor
        if event.width > 1 and event.height > 1:
            e.view_size = (event.width, event.height)

    def _press(self, ev, kind: str, modifier: str = "") -> None:
        self.view.focus_set()
        self._drag = {"kind": kind, "x0": ev.x, "y0": ev.y, "x": ev.x, "y": ev.y,
                      "modifier": modifier, "moved": False}
        if kind == "tool" and self.tool == "brush":
            if self.command("olga::edit::stroke begin") is not None:
                self._drag["stroke"] = True
                self.command(f"olga::edit::stroke pixel {ev.x} {ev.y}", echo=False)

    def _motion(self, ev) -> None:
        d = getattr(self, "_drag", None)
        if d is None:
            return
        dx, dy = ev.x - d["x"], ev.y - d["y"]
        d["x"], d["y"] = ev.x, ev.y
        if abs(ev.x - d["x0"]) + abs(ev.y - d["y0"]) > CLICK_PIXELS:
            d["moved"] = True
        from olga.render.camera import ORBIT_PER_PIXEL

        if d["kind"] == "orbit":
            self.command(f"olga::edit::view orbit {-dx * ORBIT_PER_PIXEL:.3f} "
                         f"{dy * ORBIT_PER_PIXEL:.3f}", echo=False)
        elif d["kind"] == "pan":
            h = max(self.view.winfo_height(), 1)
            self.command(f"olga::edit::view pan {-dx / h:.5f} {dy / h:.5f}", echo=False)
        elif self.tool == "brush" and d.get("stroke"):
            self.command(f"olga::edit::stroke pixel {ev.x} {ev.y}", echo=False)
            self._hover(ev)
        elif self.tool == "select" and d["moved"]:
            self._show_rect(d["x0"], d["y0"], ev.x, ev.y)

    def _release(self, ev) -> None:
        d = getattr(self, "_drag", None)
        self._drag = None
        if d is None or d["kind"] != "tool":
            return
        mode = {"shift": "add", "ctrl": "remove"}.get(d["modifier"], "replace")
        tool = self.tool
        if tool == "brush":
            if d.get("stroke"):
                self.command("olga::edit::stroke end", echo=False)
                self.echo("% (brush stroke: olga::edit::stroke begin, pixel ..., end)\n")
            return
        wizard = getattr(self, "rig_wizard", None)
        if wizard is not None and not d["moved"] and tool == "select":
            self._hide_rect()
            wizard.click(ev.x, ev.y)
            return
        if tool == "select":
            self._hide_rect()
            if d["moved"]:
                self.command(f"olga::edit::select rect {d['x0']} {d['y0']} {ev.x} {ev.y} "
                             f"-mode {mode}")
            else:
                self.command(f"olga::edit::select pick {ev.x} {ev.y} -mode {mode}")
            return
        if d["moved"]:
            return
        x, y = ev.x, ev.y
        wizard = getattr(self, "rig_wizard", None)
        if wizard is not None and wizard.click(x, y):
            return
        if tool == "landmark":
            name = self.ask_name("Landmark", "Name of the landmark at this vertex:")
            if name:
                self.command(f"olga::edit::landmark pick {name} {x} {y}")
            return
        how = ""
        if d["modifier"] == "shift":
            how = " -surface"
        elif tool == "pivot" and d["modifier"] != "ctrl":
            how = " -inside"
        self.command(f"olga::edit::{tool} pick {x} {y}{how}")

    def _show_rect(self, x0, y0, x1, y1) -> None:
        lx, hx = sorted((x0, x1))
        ly, hy = sorted((y0, y1))
        top, bottom, left, right = self._rect
        top.place(x=lx, y=ly, width=hx - lx + 1, height=2)
        bottom.place(x=lx, y=hy, width=hx - lx + 1, height=2)
        left.place(x=lx, y=ly, width=2, height=hy - ly + 1)
        right.place(x=hx, y=ly, width=2, height=hy - ly + 1)
        for f in self._rect:
            f.lift()

    def _hide_rect(self) -> None:
        for f in self._rect:
            f.place_forget()

    def ask_name(self, title: str, prompt: str) -> str | None:
        from tkinter import simpledialog

        return simpledialog.askstring(title, prompt, parent=self.root)

    # ------------------------------------------------------------------ refreshing

    def _changed(self, what: str) -> None:
        self._pending.add(what)
        self._schedule_refresh()

    def _schedule_refresh(self) -> None:
        if self._refresh_job is None and not self.closed:
            self._refresh_job = self.root.after_idle(self.refresh)

    def refresh(self) -> None:
        """Bring the view and the panels up to date with the model (coalesced on idle)."""
        self._refresh_job = None
        if self.closed:
            return
        pending, self._pending = self._pending, set()
        e = self.ctx.editor
        view = self.view
        shape = {"character", "weights", "values", "selection", "current"}
        if pending & shape:
            v = e.vertices()
            view.update_vertices(v, e.character.normals(v))
        if pending & {"character", "weights", "selection", "current", "view"}:
            from editor.commands import markers, overlay_colors

            view.set_overlay_colors(overlay_colors(e))
            view.set_markers(markers(e))
        elif pending & {"values", "cursor", "brush"}:
            from editor.commands import markers

            view.set_markers(markers(e))
        if "values" in pending and e.camera is not None and view.camera is not e.camera:
            view.set_camera(e.camera)  # olga::camera preset made a new one
        elif "values" in pending:
            view.request_redraw()  # olga::camera orbit ... changed the camera in place
        if "view" in pending or "character" in pending:
            view.set_wireframe(e.wireframe)
            for p in e.character.parts:
                view.set_part_visible(p.name, p.name not in e.hidden)
            if view.camera is not e.camera:
                view.set_camera(e.camera)
            view.request_redraw()
        structure = (tuple((p.name, p.unit, p.min, p.max, p.neutral, len(p.deformators))
                           for p in e.character.parameters), e.current_param, e.current_def)
        if structure != self._structure:
            self._structure = structure
            self.side.rebuild()
        elif pending & {"character", "weights", "current"}:
            self.side.show_deformator()
        if "values" in pending:
            self.side.follow_values()
        if "brush" in pending:
            self.tools.show_brush()
        self._title()

    def _title(self) -> None:
        e = self.ctx.editor
        name = e.path.name if e.path else f"{e.source.name} (imported)"
        self.root.title(f"{'• ' if e.dirty else ''}{name} — Olga editor")
        info = e.info()
        deformator = ""
        if e.current_param is not None and e.current_def is not None:
            d = e.deformator()
            deformator = f"  ·  {e.current_param} [{e.current_def}] {d.kind}, {d.indices.size} vertices"
        self.status.configure(
            text=f"{info['vertices']} vertices  ·  {info['selected']} selected{deformator}  ·  "
                 f"undo {info['undo']}  ·  {'unsaved' if e.dirty else 'saved'}",
            foreground="#223")

    # ------------------------------------------------------------------ files

    def open(self) -> None:
        from tkinter import filedialog

        if not self._may_drop_edits():
            return
        path = filedialog.askopenfilename(parent=self.root, title="Open a character or a mesh",
                                          filetypes=[("Characters and meshes",
                                                      "*.glb *.gltf *.obj *.ply *.stl *.off"),
                                                     ("All files", "*")])
        if path:
            self.command(f"olga::edit::open {_quote(path)} -force")

    def save(self) -> bool:
        e = self.ctx.editor
        if e.path is None:
            return self.save_as()
        if e.changed_on_disk():
            choice = self.ask_conflict(self.root, e)
            if choice == "overwrite":
                return self.command("olga::edit::save -force") is not None
            if choice == "reload":
                return self.command("olga::edit::reload") is not None
            if choice == "save as":
                return self.save_as()
            return False
        return self.command("olga::edit::save") is not None

    def save_as(self) -> bool:
        from tkinter import filedialog

        e = self.ctx.editor
        initial = e.path or e.source.with_suffix(".glb")
        if e.path is None and e.source.suffix.lower() == ".glb":  # do not offer the mesh itself
            initial = e.source.with_name(e.source.stem + "_olga.glb")
        path = filedialog.asksaveasfilename(parent=self.root, title="Save the character",
                                            defaultextension=".glb", initialdir=str(initial.parent),
                                            initialfile=initial.name,
                                            filetypes=[("Olga character", "*.glb")])
        if not path:
            return False
        return self.command(f"olga::edit::save {_quote(path)}") is not None

    def _may_drop_edits(self) -> bool:
        """Ask about unsaved edits: True when it is all right to drop the session."""
        e = self.ctx.editor
        if not e.dirty:
            return True
        answer = self.ask(self.root, e)
        if answer is None:
            return False
        if answer:
            return self.save()
        return True

    def quit(self, force: bool = False) -> None:
        """Close the window; with unsaved edits ask first (unless ``force``)."""
        if self.closed:
            return
        e = self.ctx.editor
        if not force and not self._may_drop_edits():
            return
        e.files.stop_autosave()
        e.discard_recovery()
        self.closed = True
        self.animator.stop()
        for job in (self._refresh_job, self._autosave_job):
            if job is not None:
                self.root.after_cancel(job)
        self._refresh_job = self._autosave_job = None
        if self.interp.exit_code is None:
            self.interp.exit_code = 0
        try:
            self.view.release()
        except Exception:  # the context may be gone with the display
            pass
        self.root.destroy()

    def mirror_parameter(self) -> None:
        e = self.ctx.editor
        if e.current_param is None:
            return
        name = self.ask_name("Mirror parameter", f"Name of the mirror image of {e.current_param}:")
        if name:
            self.command(f"olga::edit::mirror parameter {_quote(name)}")

    def falloff_from_pivot(self) -> None:
        """Weights of the selection (or of all vertices) from their distance to the pivot, over
        the brush radius with the brush falloff."""
        e = self.ctx.editor
        centre = e.control_points().get("pivot") or e.control_points().get("prototype")
        if centre is None:
            self.console.append("error", "the current deformator has no pivot or prototype\n")
            return
        x, y, z = centre
        self.command(f"olga::edit::weights falloff {x:.3f} {y:.3f} {z:.3f} "
                     f"-radius {e.brush.radius:g} -falloff {e.brush.falloff}")

    def landmark_at_selection(self) -> None:
        e = self.ctx.editor
        sel = e.selected()
        if len(sel) != 1:
            self.console.append("error", "select exactly one vertex to name it\n")
            return
        name = self.ask_name("Landmark", f"Name of vertex {sel[0]}:")
        if name:
            self.command(f"olga::edit::landmark set {_quote(name)} {sel[0]}")

    def toggle_wireframe(self) -> None:
        e = self.ctx.editor
        self.command(f"olga::edit::wireframe {int(not e.wireframe)}")

    def _autosave_tick(self) -> None:
        """Show what the autosave thread did (it writes the recovery file by itself)."""
        if self.closed:
            return
        e = self.ctx.editor
        failed = e.files.last_error
        rec = e.files.last_recovery
        if failed is not None and failed != self._autosave_failed:
            self.console.append("error", f"autosave failed: {failed}\n")
        elif rec is not None and e.dirty and e.files.up_to_date() and rec != self._autosave_shown:
            self.status.configure(text=f"unsaved edits kept in {rec.name}")
            self._autosave_shown = rec
        self._autosave_failed = failed
        self._autosave_job = self.root.after(AUTOSAVE_POLL_MS, self._autosave_tick)

    @property
    def autosave_delay(self) -> float:
        """Seconds after the last edit at which the recovery file is written."""
        return self.ctx.editor.files.delay

    @autosave_delay.setter
    def autosave_delay(self, seconds: float) -> None:
        self.ctx.editor.files.configure(delay=seconds)

    # ------------------------------------------------------------------ pictures and timing

    def screenshot(self, path: Path) -> Path:
        """The whole window as a PNG (X server grab)."""
        from PIL import ImageGrab

        self.root.update()
        self.view.redraw_now()
        self.root.update_idletasks()
        x, y = self.root.winfo_rootx(), self.root.winfo_rooty()
        w, h = self.root.winfo_width(), self.root.winfo_height()
        image = ImageGrab.grab(bbox=(x, y, x + w, y + h), xdisplay=None)
        from olga.fileio import write_png

        write_png(path, image)
        return path

    def measure_slider(self, name: str, frames: int = 120) -> float:
        """Drag parameter ``name``'s slider through its range, one Tk event per step, drawing
        every frame; returns the updates per second reached (deform + normals + upload + draw)."""
        self.root.update()
        slider = self.side.sliders[name]
        p = self.ctx.editor.param(name)
        start_frames = self.view.frames_drawn
        t0 = time.perf_counter()
        for k in range(frames):
            value = p.min + (p.max - p.min) * (0.5 - 0.5 * __import__("math").cos(k / 9.0))
            slider.set(value)
            self.root.update()  # the slider's command, the refresh and the redraw
        elapsed = time.perf_counter() - t0
        drawn = self.view.frames_drawn - start_frames
        return min(drawn, frames) / elapsed


def _ask_save(root, e) -> bool | None:
    from tkinter import messagebox

    name = e.path.name if e.path else e.source.name
    return messagebox.askyesnocancel("Unsaved edits", f"Save the edits of {name}?", parent=root)


def _ask_conflict(root, e) -> str | None:
    """The file changed on disk since it was opened: ``"reload"``, ``"overwrite"``,
    ``"save as"`` or None (cancel)."""
    import tkinter as tk
    from tkinter import ttk

    top = tk.Toplevel(root)
    top.title("File changed on disk")
    top.transient(root)
    choice: list[str | None] = [None]
    text = (f"{e.path.name} changed on disk since you opened it (another editor or program "
            "saved it).\n\nReload it (your edits stay in the history: Undo brings them back), "
            "overwrite it with your version, or save yours as another file?")
    ttk.Label(top, text=text, wraplength=420, justify="left", padding=12).pack(fill="x")
    row = ttk.Frame(top, padding=(12, 0, 12, 12))
    row.pack(fill="x")

    def pick(value):
        choice[0] = value
        top.destroy()

    for label, value in (("Reload", "reload"), ("Overwrite", "overwrite"),
                         ("Save as…", "save as"), ("Cancel", None)):
        ttk.Button(row, text=label, command=lambda v=value: pick(v)).pack(side="left", padx=3)
    top.protocol("WM_DELETE_WINDOW", lambda: pick(None))
    top.geometry(f"+{root.winfo_rootx() + 120}+{root.winfo_rooty() + 120}")  # over the window
    top.grab_set()
    root.wait_window(top)
    return choice[0]


def _quote(s: str) -> str:
    from olga.tclbridge import quote

    return quote(str(s))


# ---------------------------------------------------------------------------- left: tools


def weight_legend(parent, width: int = 150):
    """A small legend of the weight colours (``editor.colors``): the ramp from 0 to 1, the
    selection's tint, the markers' colours."""
    import tkinter as tk
    from tkinter import ttk

    from editor.colors import legend_hex

    box = ttk.LabelFrame(parent, text="Weights", padding=(6, 4))
    bar = tk.Canvas(box, width=width, height=14, highlightthickness=0, background=PANEL)
    bar.pack(fill="x")
    ramp = legend_hex(width)
    for x, color in enumerate(ramp):
        bar.create_line(x, 0, x, 14, fill=color)
    ends = ttk.Frame(box)
    ends.pack(fill="x")
    ttk.Label(ends, text="0+", font=("DejaVu Sans", 8)).pack(side="left")
    ttk.Label(ends, text="0.5", font=("DejaVu Sans", 8)).pack(side="left", expand=True)
    ttk.Label(ends, text="1", font=("DejaVu Sans", 8)).pack(side="right")
    keys = tk.Canvas(box, width=width, height=30, highlightthickness=0, background=PANEL)
    keys.pack(fill="x", pady=(2, 0))
    keys.create_rectangle(1, 2, 11, 12, fill="#e8e8e8", outline="#999")
    keys.create_text(15, 7, text="selected   0: no colour", anchor="w", font=("DejaVu Sans", 8))
    for i, (text, color) in enumerate((("pivot", "#ff6a00"), ("proto", "#1f6fe0"),
                                       ("target", "#d0007a"))):
        x = 1 + 50 * i
        keys.create_oval(x, 18, x + 10, 28, fill=color, outline="")
        keys.create_text(x + 13, 23, text=text, anchor="w", font=("DejaVu Sans", 8))
    return box


class ToolPanel:
    """Tool buttons and brush settings."""

    def __init__(self, parent, window: EditorWindow):
        import tkinter as tk
        from tkinter import ttk

        self.w = window
        self.frame = ttk.Frame(parent, padding=(6, 6))
        ttk.Label(self.frame, text="Tools", style="Head.TLabel").pack(anchor="w", pady=(0, 4))
        for name, text, key in TOOLS:
            ttk.Radiobutton(self.frame, text=f"{text}  ({key})", value=name,
                            variable=window.tools_var(), style="Tool.TRadiobutton",
                            command=self.update_hint).pack(fill="x")
        self.hint = ttk.Label(self.frame, text="", wraplength=150, foreground="#456",
                              justify="left")
        self.hint.pack(fill="x", pady=(6, 8))
        box = ttk.LabelFrame(self.frame, text="Brush", padding=(6, 4))
        box.pack(fill="x")
        e = window.ctx.editor
        self.radius = tk.DoubleVar(self.frame, value=e.brush.radius)
        self.strength = tk.DoubleVar(self.frame, value=e.brush.strength)
        self.falloff = tk.StringVar(self.frame, value=e.brush.falloff)
        self.mode = tk.StringVar(self.frame, value=e.brush.mode)
        self.only = tk.BooleanVar(self.frame, value=e.brush.selection_only)
        self.surface = tk.BooleanVar(self.frame, value=e.brush.distance == "surface")
        ttk.Label(box, text="radius (mm)").pack(anchor="w")
        self.radius_scale = tk.Scale(box, from_=1, to=max(10.0, round(e.size() / 3)),
                                     resolution=0.5, orient="horizontal", variable=self.radius,
                                     length=140, highlightthickness=0, background=PANEL,
                                     command=lambda v: self._brush("radius", v))
        self.radius_scale.pack(fill="x")
        ttk.Label(box, text="strength").pack(anchor="w")
        tk.Scale(box, from_=0.05, to=1.0, resolution=0.05, orient="horizontal",
                 variable=self.strength, length=140, highlightthickness=0, background=PANEL,
                 command=lambda v: self._brush("strength", v)).pack(fill="x")
        ttk.Label(box, text="falloff").pack(anchor="w")
        ttk.Combobox(box, textvariable=self.falloff, state="readonly", width=10,
                     values=("smooth", "linear", "constant", "sphere")).pack(fill="x")
        self.falloff.trace_add("write", lambda *a: self._brush("falloff", self.falloff.get()))
        modes = ttk.Frame(box)
        modes.pack(fill="x", pady=(4, 0))
        for m in ("add", "subtract", "smooth"):
            ttk.Radiobutton(modes, text=m, value=m, variable=self.mode,
                            command=lambda: self._brush("mode", self.mode.get())).pack(side="left")
        self.only_button = ttk.Checkbutton(
            box, text="selection only", variable=self.only,
            command=lambda: self._brush("selection", int(self.only.get())))
        self.only_button.pack(anchor="w")
        self.surface_button = ttk.Checkbutton(
            box, text="over the surface", variable=self.surface,
            command=lambda: self._brush("distance", "surface" if self.surface.get() else "straight"))
        self.surface_button.pack(anchor="w")
        box2 = ttk.LabelFrame(self.frame, text="Selection", padding=(6, 4))
        box2.pack(fill="x", pady=(8, 0))
        grid = ttk.Frame(box2)
        grid.pack(fill="x")
        self.buttons = {}
        for i, (text, cmd) in enumerate((("grow", "olga::edit::select grow"),
                                         ("shrink", "olga::edit::select shrink"),
                                         ("all", "olga::edit::select all"),
                                         ("none", "olga::edit::select none"),
                                         ("weight 1", "olga::edit::weights set 1"),
                                         ("weight 0", "olga::edit::weights set 0"))):
            self.buttons[text] = ttk.Button(grid, text=text, width=8,
                                            command=lambda c=cmd: window.command(c))
            self.buttons[text].grid(row=i // 2, column=i % 2, padx=1, pady=1, sticky="ew")
        self.update_hint()

    HINTS = {"select": "Click: the vertex under the cursor. Drag: a rectangle. Shift adds, Ctrl removes.",
             "brush": "Drag over the mesh to paint weights of the current deformator.",
             "pivot": "Click: a point inside the mesh under the cursor. Shift: on the surface. "
                      "Ctrl: the vertex.",
             "prototype": "Click the vertex that is to reach the target.",
             "target": "Click a vertex (Shift: a surface point) the prototype goes to.",
             "landmark": "Click a vertex and name it."}

    def update_hint(self) -> None:
        self.hint.configure(text=self.HINTS.get(self.w.tool, ""))

    def _brush(self, option: str, value) -> None:
        if getattr(self, "_showing", False):
            return
        self.w.command(f"olga::edit::brush -{option} {value}", echo=False)

    def show_brush(self) -> None:
        b = self.w.ctx.editor.brush
        self._showing = True
        try:
            self.radius.set(b.radius)
            self.strength.set(b.strength)
            self.falloff.set(b.falloff)
            self.mode.set(b.mode)
            self.only.set(b.selection_only)
            self.surface.set(b.distance == "surface")
        finally:
            self._showing = False


# ---------------------------------------------------------------------------- right: parameters


class SidePanel:
    """Parameters (a slider each, the current one highlighted), the current parameter's
    properties, its deformators and the current deformator's control points."""

    def __init__(self, parent, window: EditorWindow):
        import tkinter as tk
        from tkinter import ttk

        self.w = window
        self.frame = ttk.Frame(parent, padding=(6, 6), width=330)
        self.sliders: dict[str, object] = {}
        self._current_row = None
        self.vars: dict[str, object] = {}
        self._setting = False
        head = ttk.Frame(self.frame)
        head.pack(fill="x")
        ttk.Label(head, text="Parameters", style="Head.TLabel").pack(side="left")
        self.buttons = {}
        for text, what in (("▼", "down"), ("▲", "up"), ("✕", "delete"), ("✎", "rename"),
                           ("+", "new")):
            self.buttons[what] = ttk.Button(head, text=text, width=2,
                                            command=lambda a=what: self._param_action(a))
            self.buttons[what].pack(side="right", padx=1)
        # the sliders scroll when there are many (Olga has 49 parameters)
        holder = ttk.Frame(self.frame)
        holder.pack(fill="x", pady=(4, 6))
        self.list_canvas = tk.Canvas(holder, highlightthickness=0, background=PANEL, height=20,
                                     width=310)
        self.list_bar = ttk.Scrollbar(holder, orient="vertical", command=self.list_canvas.yview)
        self.list_canvas.configure(yscrollcommand=self.list_bar.set)
        self.list_canvas.pack(side="left", fill="x", expand=True)
        self.list_frame = ttk.Frame(self.list_canvas)
        self._list_item = self.list_canvas.create_window(0, 0, window=self.list_frame, anchor="nw")
        self.list_frame.bind("<Configure>", lambda ev: self._list_resized())
        self.list_canvas.bind("<Configure>", lambda ev: self.list_canvas.itemconfigure(
            self._list_item, width=ev.width))
        for seq, step in (("<Button-4>", -2), ("<Button-5>", 2)):
            self.list_canvas.bind(seq, lambda ev, k=step: self.list_canvas.yview_scroll(k, "units"))
        self.props = ttk.LabelFrame(self.frame, text="Parameter", padding=(6, 4))
        self.props.pack(fill="x")
        self.defs = ttk.LabelFrame(self.frame, text="Deformators", padding=(6, 4))
        self.defs.pack(fill="both", expand=True, pady=(6, 0))
        self.rebuild()

    @property
    def e(self):
        return self.w.ctx.editor

    def _list_resized(self) -> None:
        """Fit the slider list's height to its rows, up to LIST_HEIGHT (then it scrolls)."""
        need = self.list_frame.winfo_reqheight()
        self.list_canvas.configure(height=min(need, LIST_HEIGHT),
                                   scrollregion=(0, 0, self.list_frame.winfo_reqwidth(), need))
        if need > LIST_HEIGHT:
            self.list_bar.pack(side="right", fill="y")
        else:
            self.list_bar.pack_forget()
        row = self._current_row
        if row is not None and row.winfo_exists() and need > LIST_HEIGHT:
            y = row.winfo_y()
            top, bottom = (f * need for f in self.list_canvas.yview())
            if not top <= y <= bottom - row.winfo_height():
                self.list_canvas.yview_moveto(max(0.0, (y - LIST_HEIGHT / 2) / need))

    def rebuild(self) -> None:
        import tkinter as tk
        from tkinter import ttk

        for box in (self.list_frame, self.props):
            for child in box.winfo_children():
                child.destroy()
        self.sliders.clear()
        self.vars.clear()
        self._current_row = None
        e = self.e
        if not e.character.parameters:
            ttk.Label(self.list_frame, text="No parameters yet: + creates one.",
                      foreground="#667").pack(anchor="w")
        for p in e.character.parameters:
            current = p.name == e.current_param
            row = tk.Frame(self.list_frame, background="#d9e6f5" if current else PANEL)
            row.pack(fill="x", pady=1)
            if current:
                self._current_row = row
            unit = "°" if p.unit == "deg" else p.unit
            label = tk.Label(row, text=f"{p.name}", width=19, anchor="w",
                             background=row["background"],
                             font=("DejaVu Sans", 9, "bold" if current else "normal"),
                             foreground=ACCENT if current else "#222", cursor="hand2")
            label.pack(side="left")
            label.bind("<Button-1>", lambda ev, n=p.name: self.w.command(f"olga::edit::param current {n}"))
            var = tk.DoubleVar(row, value=e.value(p.name))
            span = p.max - p.min
            scale = tk.Scale(row, from_=p.min, to=p.max, orient="horizontal", variable=var,
                             resolution=0.1 if span <= 50 else 0.5, length=120, showvalue=True,
                             highlightthickness=0, background=row["background"], sliderlength=14,
                             width=10, font=("DejaVu Sans", 7), borderwidth=0,
                             command=lambda v, n=p.name: self._moved(n, v))
            scale.pack(side="left", fill="x", expand=True)
            tk.Label(row, text=unit, width=3, background=row["background"]).pack(side="left")
            self.sliders[p.name] = scale
            self.vars[p.name] = var
        if e.current_param is not None:
            self._build_props(e.param())
        self.show_deformator()

    def _build_props(self, p) -> None:
        import tkinter as tk
        from tkinter import ttk

        self.props.configure(text=f"Parameter  {p.name}")
        self.pvars = {}
        fields = (("unit", p.unit, ("deg", "%", "mm")), ("group", p.group,
                                                          ("speech", "face", "body", "other")),
                  ("min", f"{p.min:g}", None), ("max", f"{p.max:g}", None),
                  ("neutral", f"{p.neutral:g}", None))
        for i, (name, value, choices) in enumerate(fields):
            ttk.Label(self.props, text=name).grid(row=i // 2, column=2 * (i % 2), sticky="w", padx=(0, 3))
            var = tk.StringVar(self.props, value=value)
            if choices:
                wdg = ttk.Combobox(self.props, textvariable=var, values=choices, width=7,
                                   state="readonly")
                wdg.bind("<<ComboboxSelected>>", lambda ev: self._apply_props())
            else:
                wdg = ttk.Entry(self.props, textvariable=var, width=8)
                wdg.bind("<Return>", lambda ev: self._apply_props())
            wdg.grid(row=i // 2, column=2 * (i % 2) + 1, sticky="ew", pady=1)
            self.pvars[name] = var
        ttk.Button(self.props, text="apply", command=self._apply_props).grid(
            row=2, column=3, sticky="e")

    def _apply_props(self) -> None:
        v = self.pvars
        p = self.e.param()
        self.w.command(f"olga::edit::param configure {p.name} -unit {v['unit'].get()} "
                       f"-group {v['group'].get()} -min {v['min'].get()} -max {v['max'].get()} "
                       f"-neutral {v['neutral'].get()}")

    def show_deformator(self) -> None:
        """The deformator list of the current parameter and the current one's settings."""
        import tkinter as tk
        from tkinter import ttk

        for child in self.defs.winfo_children():
            child.destroy()
        e = self.e
        if e.current_param is None:
            return
        p = e.param()
        bar = ttk.Frame(self.defs)
        bar.pack(fill="x")
        self.kind = tk.StringVar(self.defs, value="rotation")
        ttk.Combobox(bar, textvariable=self.kind, width=10, state="readonly",
                     values=("rotation", "scaling", "translation", "pull")).pack(side="left")
        self.add_button = ttk.Button(bar, text="add", width=4, command=lambda: self.w.command(
            f"olga::edit::deformator add {self.kind.get()}"))
        self.add_button.pack(side="left", padx=2)
        ttk.Button(bar, text="✕", width=2, command=lambda: self.w.command(
            "olga::edit::deformator delete")).pack(side="right")
        k = e.current_def
        n = len(p.deformators)
        if k is not None and n > 1:
            ttk.Button(bar, text="▼", width=2, command=lambda: self.w.command(
                f"olga::edit::deformator move {k} {min(k + 1, n - 1)}")).pack(side="right")
            ttk.Button(bar, text="▲", width=2, command=lambda: self.w.command(
                f"olga::edit::deformator move {k} {max(k - 1, 0)}")).pack(side="right")
        ttk.Button(bar, text="mirror", width=6, command=lambda: self.w.command(
            "olga::edit::mirror deformator")).pack(side="right", padx=2)
        for i, d in enumerate(p.deformators):
            current = i == e.current_def
            text = f"{i}  {d.kind:<11} {'target' if not d.direct else 'direct'}  {d.indices.size} v"
            if d.name:
                text += f"  {d.name}"
            lab = tk.Label(self.defs, text=text, anchor="w", cursor="hand2",
                           background="#d9e6f5" if current else PANEL,
                           foreground=ACCENT if current else "#222",
                           font=("DejaVu Sans Mono", 8, "bold" if current else "normal"))
            lab.pack(fill="x")
            lab.bind("<Button-1>", lambda ev, k=i: self.w.command(f"olga::edit::deformator current {k}"))
        if e.current_def is None:
            return
        info = e.describe_deformator()
        grid = ttk.Frame(self.defs)
        grid.pack(fill="x", pady=(6, 0))
        colors = {"pivot": "#ff6a00", "prototype": "#1f6fe0", "target": "#d0007a"}
        self.point_entries = {}
        for r, role in enumerate(("pivot", "prototype", "target")):
            tk.Label(grid, text="●", foreground=colors[role], background=PANEL).grid(row=r, column=0)
            ttk.Label(grid, text=role, width=9).grid(row=r, column=1, sticky="w")
            var = tk.StringVar(grid, value=_ref_text(info[role]))
            ent = ttk.Entry(grid, textvariable=var, width=22)
            self.point_entries[role] = (ent, var)
            ent.grid(row=r, column=2, sticky="ew", pady=1)
            ent.bind("<Return>", lambda ev, ro=role, v=var: self._apply_point(ro, v.get()))
            ttk.Button(grid, text="pick", width=4,
                       command=lambda ro=role: (self.w._tool.set(ro), self.w.tools.update_hint())).grid(
                row=r, column=3)
        self.dvars = {}
        rows = (("axis", " ".join(f"{a:g}" for a in info["axis"]) if info["axis"] != "" else "none"),
                ("amount", " ".join(f"{a:g}" for a in info["amount"]) if isinstance(info["amount"], list)
                 else (f"{info['amount']:g}" if info["amount"] != "" else "")),
                ("drive", " ".join(f"{a:g}" for a in info["drive"])))
        for k, (name, value) in enumerate(rows):
            ttk.Label(grid, text=name).grid(row=3 + k, column=1, sticky="w")
            var = tk.StringVar(grid, value=value)
            ent = ttk.Entry(grid, textvariable=var, width=20)
            ent.grid(row=3 + k, column=2, columnspan=2, sticky="ew", pady=1)
            ent.bind("<Return>", lambda ev, n=name: self._apply_def(n))
            self.dvars[name] = var
        ttk.Label(grid, text=f"mode: {info['mode']}" + ("  (target clear → direct)"
                                                       if info["mode"] == "target" else ""),
                  foreground="#556").grid(row=6, column=1, columnspan=3, sticky="w")

    def _apply_point(self, role: str, text: str) -> None:
        """A control point typed: ``x y z`` (mm), ``vertex N``, ``⚑ name`` / ``landmark name``,
        or nothing (clear)."""
        words = text.replace("⚑", "landmark").replace("point", "").split()
        if not words or words == ["—"]:
            self.w.command(f"olga::edit::{role} clear")
        elif len(words) == 3:
            self.w.command(f"olga::edit::{role} point {' '.join(words)}")
        elif len(words) == 2 and words[0] in ("vertex", "landmark"):
            self.w.command(f"olga::edit::{role} {words[0]} {_quote(words[1])}")
        elif len(words) == 1 and words[0].isdigit():
            self.w.command(f"olga::edit::{role} vertex {words[0]}")
        else:
            self.w.command(f"olga::edit::{role} landmark {_quote(' '.join(words))}")

    def _apply_def(self, name: str) -> None:
        value = self.dvars[name].get().strip()
        if name == "axis":
            self.w.command(f"olga::edit::axis {value}")
        elif name == "amount":
            self.w.command(f"olga::edit::amount {value}")
        else:
            self.w.command(f"olga::edit::drive {value}")

    def _param_action(self, action: str) -> None:
        e = self.e
        if action == "new":
            name = self.w.ask_name("New parameter", "Name of the new parameter:")
            if name:
                self.w.command(f"olga::edit::param create {_quote(name)}")
            return
        if e.current_param is None:
            return
        name = e.current_param
        if action == "rename":
            new = self.w.ask_name("Rename parameter", f"New name of {name}:")
            if new:
                self.w.command(f"olga::edit::param rename {name} {_quote(new)}")
        elif action == "delete":
            self.w.command(f"olga::edit::param delete {name}")
        else:
            i = e.character.parameter_names.index(name)
            j = max(0, i - 1) if action == "up" else min(len(e.character.parameters) - 1, i + 1)
            self.w.command(f"olga::edit::param move {name} {j}")

    def _moved(self, name: str, value) -> None:
        if self._setting:
            return
        scale = self.sliders.get(name)
        step = float(scale.cget("resolution")) if scale is not None else 0.0
        if abs(float(value) - self.e.value(name)) <= 0.5 * step:
            return  # the slider following the session (speech, olga::traj), not the user
        r = self.w.interp.evaluate(f"olga::edit::value {name} {value}")
        if r.code == 1:
            self.w.console.append("error", r.errorinfo + "\n")

    def follow_values(self) -> None:
        self._setting = True
        try:
            for name, var in self.vars.items():
                v = self.e.value(name)
                if abs(var.get() - v) > 1e-9:
                    var.set(v)
        finally:
            self._setting = False


def _ref_text(ref) -> str:
    if ref == "" or ref is None:
        return "—"
    if "landmark" in ref:
        return f"⚑ {ref['landmark']}"
    if "vertex" in ref:
        return f"vertex {ref['vertex']}"
    return "point " + " ".join(f"{c:g}" for c in ref["point"])


# ---------------------------------------------------------------------------- running


def run(path: Path, recover: bool | None = None, script: Path | None = None,
        autosave_delay: float | None = None, autosave_interval: float | None = None,
        size: str = "1280x800", scale: float | None = None) -> int:
    """Open the editor on ``path``; returns the exit status when the window closes."""
    import tkinter

    from editor.commands import make_interp
    from editor.model import EditorSession, discard_recovery_for, recovery_for
    from olga.tclbridge import quote

    try:
        root = tkinter.Tk(className="OlgaEditor")
    except tkinter.TclError as exc:
        raise OlgaError(f"cannot open the editor window: {exc}") from None
    if recover is None and recovery_for(path) is not None:
        from tkinter import messagebox

        root.withdraw()
        recover = messagebox.askyesno(
            "Restore unsaved edits?",
            f"The editor was not closed properly the last time {Path(path).name} was edited.\n\n"
            "Restore the unsaved edits from the recovery file?", parent=root)
        if not recover and messagebox.askyesno(
                "Discard the unsaved edits?",
                "Delete the recovery file? (No keeps it: the editor offers it again next "
                "time.)", parent=root):
            discard_recovery_for(path)
        root.deiconify()
    editor = EditorSession.open(path, recover=bool(recover), scale=scale)
    if editor.recovery_problem:  # the file opens as saved; the recovery file stays
        from tkinter import messagebox

        messagebox.showwarning("Unsaved edits not restored", editor.recovery_problem, parent=root)
    interp = make_interp(editor, root=root)
    try:
        w, h = (int(x) for x in size.lower().split("x"))
    except ValueError:
        raise OlgaError(f"--size {size!r}: expected WIDTHxHEIGHT, e.g. 1280x800") from None
    window = EditorWindow(root, interp, autosave_delay=autosave_delay,
                          autosave_interval=autosave_interval, size=(w, h))
    if script is not None:
        def run_script():
            r = interp.evaluate(f"source {quote(str(script))}")
            if r.code == 1 and interp.exit_code is None:
                window.console.append("error", r.errorinfo.rstrip() + "\n")
                print(r.errorinfo, file=__import__("sys").stderr)
        root.after(200, run_script)
    root.mainloop()
    return interp.exit_code or 0
