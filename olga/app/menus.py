"""Menus from a table: the main window and the editor build their menu bars the same way (and
:func:`calling`, the one way a widget's command or binding calls a function with arguments).

A table is ``[(label, [(text, action, accelerator) | None, ...]), ...]``; ``None`` is a
separator.  Each item calls ``invoke(action)``: the main window generates a virtual event, the
editor runs one of its commands, so a menu item is never more than a name for a command.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence


def calling(fn: Callable[..., object], *args: object) -> Callable[..., object]:
    """A Tk command or event binding that calls ``fn(*args)``, whatever Tk passes it (an event,
    a slider's value: nothing of it is used)."""

    def handler(*_given: object) -> object:
        return fn(*args)

    return handler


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
            menu.add_command(label=text, accelerator=accel, command=functools.partial(invoke, action))
        bar.add_cascade(label=label, menu=menu)
        menus[label] = menu
    return menus
