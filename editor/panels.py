"""The editor window's side panels: tools and brush settings on the left (:class:`ToolPanel`);
parameters, the current parameter's properties, its deformators and their control points on the
right (:class:`SidePanel`); the legend of the weight colours over the view.  Each widget runs a
Tcl command through the window; the window calls :meth:`SidePanel.rebuild` and the
``show_*``/``follow_*`` methods when it refreshes."""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Any

from editor.menus import TOOLS
from olga.app.menus import calling
from olga.tclbridge import quote

if TYPE_CHECKING:
    from editor.window import EditorWindow

#: the most pixels the parameter sliders take before they scroll
LIST_HEIGHT = 290
PANEL = "#f4f5f7"
ACCENT = "#2f6fb5"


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
                                            command=calling(window.command, cmd))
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
        self.sliders: dict[str, Any] = {}  # tk.Scale
        self._current_row: Any = None  # tk.Frame
        self.vars: dict[str, Any] = {}  # tk.DoubleVar
        self._setting = False
        head = ttk.Frame(self.frame)
        head.pack(fill="x")
        ttk.Label(head, text="Parameters", style="Head.TLabel").pack(side="left")
        self.buttons = {}
        for text, what in (("▼", "down"), ("▲", "up"), ("✕", "delete"), ("✎", "rename"),
                           ("+", "new")):
            self.buttons[what] = ttk.Button(head, text=text, width=2,
                                            command=calling(self._param_action, what))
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
            self.list_canvas.bind(seq, calling(self.list_canvas.yview_scroll, step, "units"))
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
            label.bind("<Button-1>", calling(self.w.command, f"olga::edit::param current {p.name}"))
            var = tk.DoubleVar(row, value=e.value(p.name))
            span = p.max - p.min
            scale = tk.Scale(row, from_=p.min, to=p.max, orient="horizontal", variable=var,
                             resolution=0.1 if span <= 50 else 0.5, length=120, showvalue=True,
                             highlightthickness=0, background=row["background"], sliderlength=14,
                             width=10, font=("DejaVu Sans", 7), borderwidth=0,
                             command=functools.partial(self._moved, p.name))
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
            wdg: ttk.Entry  # a Combobox is an Entry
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
            lab.bind("<Button-1>", calling(self.w.command, f"olga::edit::deformator current {i}"))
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
            ent.bind("<Return>", calling(self._apply_point_of, role, var))
            ttk.Button(grid, text="pick", width=4,
                       command=calling(self.w.do, f"!{role}")).grid(row=r, column=3)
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
            ent.bind("<Return>", calling(self._apply_def, name))
            self.dvars[name] = var
        ttk.Label(grid, text=f"mode: {info['mode']}" + ("  (target clear → direct)"
                                                       if info["mode"] == "target" else ""),
                  foreground="#556").grid(row=6, column=1, columnspan=3, sticky="w")

    def _apply_point_of(self, role: str, var) -> None:
        self._apply_point(role, var.get())

    def _apply_point(self, role: str, text: str) -> None:
        """A control point typed: ``x y z`` (mm), ``vertex N``, ``⚑ name`` / ``landmark name``,
        or nothing (clear)."""
        words = text.replace("⚑", "landmark").replace("point", "").split()
        if not words or words == ["—"]:
            self.w.command(f"olga::edit::{role} clear")
        elif len(words) == 3:
            self.w.command(f"olga::edit::{role} point {' '.join(words)}")
        elif len(words) == 2 and words[0] in ("vertex", "landmark"):
            self.w.command(f"olga::edit::{role} {words[0]} {quote(words[1])}")
        elif len(words) == 1 and words[0].isdigit():
            self.w.command(f"olga::edit::{role} vertex {words[0]}")
        else:
            self.w.command(f"olga::edit::{role} landmark {quote(' '.join(words))}")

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
                self.w.command(f"olga::edit::param create {quote(name)}")
            return
        if e.current_param is None:
            return
        name = e.current_param
        if action == "rename":
            new = self.w.ask_name("Rename parameter", f"New name of {name}:")
            if new:
                self.w.command(f"olga::edit::param rename {name} {quote(new)}")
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
