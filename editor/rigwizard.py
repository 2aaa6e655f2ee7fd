"""The Rig wizard of the editor window: shows where each landmark goes, lets you click it on
the model, finds the rest, and rigs (``olga::edit::rig ...``, docs/rigging.md).

One click selects a landmark in the list, one click on the model places it (the next one not
placed is then selected, so placing all in order is one click each); "Find the rest" places the
missing ones from the surface and from proportions; "Rig" builds the character and opens it.
"""

from __future__ import annotations


class RigWizard:
    def __init__(self, window):
        import tkinter as tk
        from tkinter import ttk

        from olga.rig.landmarks import NAMES

        self.w = window
        self.names = list(NAMES)
        self.top = tk.Toplevel(window.root)
        self.top.title("Rig: landmarks")
        self.top.protocol("WM_DELETE_WINDOW", self.close)
        ttk.Label(self.top, text="Click a landmark, then click it on the model.\n"
                                 "Or let the wizard find the rest, then Rig.",
                  justify="left").pack(anchor="w", padx=8, pady=(8, 4))
        self.listbox = tk.Listbox(self.top, height=len(self.names), width=44,
                                  exportselection=False)
        self.listbox.pack(fill="x", padx=8)
        self.listbox.bind("<<ListboxSelect>>", lambda ev: self._chosen())
        self.hint = ttk.Label(self.top, text="", wraplength=320, justify="left")
        self.hint.pack(anchor="w", padx=8, pady=4)
        row = ttk.Frame(self.top)
        row.pack(fill="x", padx=8, pady=(0, 8))
        self.buttons = {
            "auto": ttk.Button(row, text="Find the rest", command=self.auto),
            "rig": ttk.Button(row, text="Rig", command=self.rig),
            "close": ttk.Button(row, text="Close", command=self.close),
        }
        for b in self.buttons.values():
            b.pack(side="left", padx=2)
        self.current = self.names[0]
        self.refresh()
        self.listbox.selection_set(0)
        self._chosen()

    # ------------------------------------------------------------------ state

    def placed(self) -> dict:
        from editor.cmds.rig import marks_of

        return marks_of(self.w.ctx)

    def refresh(self) -> None:
        marks = self.placed()
        self.listbox.delete(0, "end")
        for n in self.names:
            m = marks.get(n)
            self.listbox.insert("end", f"{'✓' if m else '·'} {n}" + (f"  ({m.source})" if m else ""))
        if self.current in self.names:
            i = self.names.index(self.current)
            self.listbox.selection_clear(0, "end")
            self.listbox.selection_set(i)

    def _chosen(self) -> None:
        from olga.rig.landmarks import NAMES

        sel = self.listbox.curselection()
        if sel:
            self.current = self.names[sel[0]]
        self.hint.configure(text=f"{self.current}: {NAMES[self.current]}")

    # ------------------------------------------------------------------ actions

    def click(self, x: int, y: int) -> bool:
        """A click on the model (from the window): place the current landmark there and select
        the next one not placed.  Returns whether it was taken."""
        if self.current is None:
            return False
        if self.w.command(f"olga::edit::rig mark {self.current} {x} {y}") is None:
            return True
        marks = self.placed()
        rest = [n for n in self.names if n not in marks]
        self.current = rest[0] if rest else self.current
        self.refresh()
        self._chosen()
        return True

    def auto(self) -> None:
        self.w.command("olga::edit::rig auto")
        self.refresh()

    def rig(self) -> None:
        result = self.w.command("olga::edit::rig run")
        if result is not None:
            self.close()

    def close(self) -> None:
        if getattr(self.w, "rig_wizard", None) is self:
            self.w.rig_wizard = None
        try:
            self.top.destroy()
        except Exception:  # noqa: BLE001 - already gone with the main window
            pass
