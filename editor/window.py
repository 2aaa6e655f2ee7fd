"""The editor window: a thin Tk layer over the ``olga::edit::`` commands.

Every click, drag, menu item, button and slider runs a Tcl command of ``editor.commands`` in the
window's interpreter (shown in the console when it is an edit), so whatever the mouse does can
be typed or scripted.  The model (``editor.model.EditorSession``) knows nothing of Tk.

Layout: tools and brush settings on the left; the 3D view (``olga.render.tkview.TkView``, the
same renderer as the main window) in the middle; parameters (a slider each), the current
parameter's properties, its deformators and their control points on the right; the Tcl console
and a status line below.

The parts: the menus, keys and tools (``editor.menus``), the side panels (``editor.panels``),
the mouse in the view (``editor.viewmouse``), the questions to the user (``editor.dialogs``).

Nothing is lost: edits are autosaved to the recovery file a short time after they are made;
closing with unsaved edits asks; at start a recovery file left by a crash is offered.
"""

from __future__ import annotations

import time
from pathlib import Path

from editor import dialogs
from editor.files import AUTOSAVE_POLL
from editor.menus import KEYS, VIEW_KEYS, make_menubar
from editor.panels import PANEL, SidePanel, ToolPanel, weight_legend
from editor.viewmouse import ViewMouse
from olga.errors import OlgaError
from olga.tclbridge import quote

#: how often the window checks whether the recovery file is due (ms)
AUTOSAVE_POLL_MS = int(AUTOSAVE_POLL * 1000)

BG = "#e9ebef"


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
        self.ask = dialogs.ask_save  # replaced by tests
        self.ask_conflict = dialogs.ask_conflict  # replaced by tests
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

        self.menubar, self.menus, self.part_vars = make_menubar(self)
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
        for key, what in KEYS.items():
            root.bind_all(key, lambda ev, w=what: (self.do(w), "break")[1])
        for key, what in VIEW_KEYS.items():
            root.bind_all(f"<KeyPress-{key}>", lambda ev, w=what: self._view_key(ev, w))
        interp.on_exit.append(lambda code: root.after_idle(lambda: self.quit(force=True)))
        self._refresh_job = None
        self._pending: set[str] = set()
        self._structure: tuple | None = None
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
        self.mouse = ViewMouse(self, view)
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
        self.menubar, self.menus, self.part_vars = make_menubar(self)  # the new parts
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
                self.mouse.set_cursor(None)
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

    def ask_name(self, title: str, prompt: str) -> str | None:
        return dialogs.ask_name(self.root, title, prompt)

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
            self.command(f"olga::edit::open {quote(path)} -force")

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
        return self.command(f"olga::edit::save {quote(path)}") is not None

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
            self.command(f"olga::edit::mirror parameter {quote(name)}")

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
            self.command(f"olga::edit::landmark set {quote(name)} {sel[0]}")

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
        from olga.app.grab import save_window_png

        self.root.update()
        self.view.redraw_now()
        return save_window_png(self.root, path)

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


# ---------------------------------------------------------------------------- running


def run(path: Path, recover: bool | None = None, script: Path | None = None,
        autosave_delay: float | None = None, autosave_interval: float | None = None,
        size: str = "1280x800", scale: float | None = None) -> int:
    """Open the editor on ``path``; returns the exit status when the window closes."""
    import tkinter

    from editor.commands import make_interp
    from editor.model import EditorSession, discard_recovery_for, recovery_for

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

