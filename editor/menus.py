"""The editor's menus, keys and tools (data), and the menu bar made from them.

An item runs a Tcl command, ``:method`` (a method of the window) or ``!tool`` (picks a tool):
see :meth:`editor.window.EditorWindow.do`.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from editor.window import EditorWindow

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


def make_menubar(window: EditorWindow) -> tuple[Any, dict[str, Any], dict[str, Any]]:
    """The menu bar of ``window``, set on its root: :data:`MENUS`, then "Parts shown" and
    "Select part" for the window's character, and the tools.  Returns the bar, the menus by
    label and the parts' "shown" variables by part name."""
    import tkinter as tk

    from olga.app.menus import add_menus

    bar = tk.Menu(window.root)
    menus = add_menus(bar, MENUS, window.do)
    e = window.ctx.editor
    part_vars: dict[str, Any] = {}
    shown = tk.Menu(bar, tearoff=False)
    pick = tk.Menu(bar, tearoff=False)

    def show(name: str, var: tk.BooleanVar) -> None:
        window.command(f"olga::edit::part {'show' if var.get() else 'hide'} {name}")

    def select(name: str) -> None:
        window.command(f"olga::edit::select part {name}")

    for p in e.character.parts:
        var = tk.BooleanVar(window.root, value=p.name not in e.hidden)
        shown.add_checkbutton(label=p.name, variable=var,
                              command=functools.partial(show, p.name, var))
        pick.add_command(label=p.name, command=functools.partial(select, p.name))
        part_vars[p.name] = var
    menus["View"].add_cascade(label="Parts shown", menu=shown)
    menus["Edit"].add_cascade(label="Select part", menu=pick)
    tools = tk.Menu(bar, tearoff=False)
    for name, text, key in TOOLS:
        tools.add_radiobutton(label=text, value=name, variable=window.tools_var(),
                              accelerator=key)
    bar.add_cascade(label="Tools", menu=tools)
    window.root.configure(menu=bar)
    return bar, menus, part_vars
