"""Menus from a table: the main window and the editor build their menu bars the same way.

A table is ``[(label, [(text, action, accelerator) | None, ...]), ...]``; ``None`` is a
separator.  Each item calls ``invoke(action)``: the main window generates a virtual event, the
editor runs one of its commands, so a menu item is never more than a name for a command.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence


def add_menus(bar, table: Sequence, invoke: Callable[[str], object]) -> dict:
    """Add one cascade per table row to the Tk menu ``bar``; returns ``{label: menu}``."""
    import tkinter as tk

    menus = {}
    for label, items in table:
        menu = tk.Menu(bar, tearoff=False)
        for item in items:
            if item is None:
                menu.add_separator()
                continue
            text, action, accel = item
            menu.add_command(label=text, accelerator=accel, command=lambda a=action: invoke(a))
        bar.add_cascade(label=label, menu=menu)
        menus[label] = menu
    return menus
