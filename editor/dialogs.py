"""The editor's questions to the user: unsaved edits, a file changed on disk, a name.  Each is
a function of the root window (and the editor session), so that tests can replace it."""

from __future__ import annotations

import functools


def ask_save(root, e) -> bool | None:
    from tkinter import messagebox

    name = e.path.name if e.path else e.source.name
    return messagebox.askyesnocancel("Unsaved edits", f"Save the edits of {name}?", parent=root)


def ask_conflict(root, e) -> str | None:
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
        ttk.Button(row, text=label, command=functools.partial(pick, value)).pack(side="left",
                                                                                 padx=3)
    top.protocol("WM_DELETE_WINDOW", lambda: pick(None))
    top.geometry(f"+{root.winfo_rootx() + 120}+{root.winfo_rooty() + 120}")  # over the window
    top.grab_set()
    root.wait_window(top)
    return choice[0]


def ask_name(root, title: str, prompt: str) -> str | None:
    from tkinter import simpledialog

    return simpledialog.askstring(title, prompt, parent=root)
