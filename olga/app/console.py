"""The interactive Tcl console: a widget-free model and a thin Tk text widget over it.

:class:`ConsoleModel` is the logic (no Tk widgets, testable without a display): lines typed are
collected until they form complete Tcl commands (``info complete``), then evaluated at global
level in the toolkit's interpreter; ``puts`` to stdout/stderr, results and errors (with
``errorInfo``) go to a *sink*, a callable ``sink(kind, text)`` with ``kind`` one of
``"input"``, ``"stdout"``, ``"stderr"``, ``"result"``, ``"error"``.  History: every command
evaluated is added (also to Tcl's ``history``); ``previous``/``next`` walk it, keeping what was
being typed.  ``complete_word`` completes command and variable names (Tab).

:class:`ConsoleView` shows a model in a ``tk.Text``: prompt, coloured output, Return to submit
(a Return inside an incomplete command continues it), Up/Down for history, Tab to complete,
Ctrl-L to clear, Ctrl-C to drop an incomplete command.
"""

from __future__ import annotations

from collections.abc import Callable

PROMPT = "% "
CONTINUE = "> "


class ConsoleModel:
    """The console's logic over an ``olga.tclbridge.Interp``.  See the module docstring."""

    def __init__(self, interp, sink: Callable[[str, str], object] | None = None,
                 capture: bool = True):
        self.interp = interp
        self.sink = sink or (lambda kind, text: None)
        self.history: list[str] = []
        self.pending: list[str] = []  # lines of an incomplete command
        self._pos: int | None = None  # position in history while walking it
        self._draft = ""
        #: called after each command evaluated (the window wakes its animation loop)
        self.after_eval: list[Callable[[], object]] = []
        if capture:
            interp.write = self.write

    # ------------------------------------------------------------------ output

    def write(self, chan: str, text: str) -> None:
        """Where ``puts`` output goes (the interpreter's ``write``)."""
        self.sink("stderr" if chan == "stderr" else "stdout", text)

    @property
    def prompt(self) -> str:
        return CONTINUE if self.pending else PROMPT

    # ------------------------------------------------------------------ input

    def submit(self, line: str) -> str | None:
        """One line typed.  Returns the command evaluated, or None while it is incomplete."""
        self.sink("input", line + "\n")
        self.pending.append(line)
        script = "\n".join(self.pending)
        if not self.interp.complete(script):
            return None
        self.pending = []
        self._pos, self._draft = None, ""
        if not script.strip():
            return script
        self.add_history(script)
        self.evaluate(script)
        return script

    def evaluate(self, script: str):
        """Evaluate a whole command and send its result or error to the sink."""
        r = self.interp.evaluate(script)
        for hook in list(self.after_eval):
            hook()
        if r.code == 1:
            if self.interp.exit_code is None:
                self.sink("error", r.errorinfo.rstrip() + "\n")
        elif r.result:
            self.sink("result", r.result + "\n")
        return r

    def cancel(self) -> None:
        """Drop an incomplete command (Ctrl-C)."""
        self.pending = []

    # ------------------------------------------------------------------ completion

    def complete_word(self, line: str) -> tuple[str, list[str]]:
        """Tab: complete the command name being typed at the end of ``line``.

        Returns the new line and the candidates (several: the line gets their common prefix).
        Names of commands (``info commands``, also inside ``olga::``), subcommands of the
        table's ensembles (``olga::camera pre`` -> ``preset``), variables after ``$``."""

        start = max(line.rfind(c) for c in " \t[{;") + 1
        word = line[start:]
        if not word:
            return line, []
        tk = self.interp.tk
        words = line[max(line.rfind(c) for c in "[;") + 1:].split()
        if len(words) == 2 and not word.startswith("$"):
            subs = self._subcommands(words[0])
            if subs:  # olga::camera pre<Tab> -> preset
                names = [n for n in subs if n.startswith(word)]
                return self._common(line, start, word, names)
        if word.startswith("$"):
            names = [f"${n}" for n in tk.splitlist(tk.call("info", "vars", word[1:] + "*"))]
        else:
            patterns = [word] if "::" in word else [f"::{word}", f"::olga::{word}"]
            found = set()
            for pattern in patterns:  # olga::pa<Tab> and pa<Tab> both find olga::param
                for n in tk.splitlist(tk.call("info", "commands", pattern + "*")):
                    found.add(str(n) if word.startswith("::") else str(n).lstrip(":"))
            names = [n for n in found if not n.split("::")[-1][:1].isupper()
                     and not n.split("::")[-1].startswith("_")]
        return self._common(line, start, word, names)

    @staticmethod
    def _common(line: str, start: int, word: str, names) -> tuple[str, list[str]]:
        import os

        names = sorted(set(names))
        if not names:
            return line, []
        common = os.path.commonprefix(names)
        if len(names) == 1:
            common += " "
        return (line[:start] + common if len(common) >= len(word) else line), names

    def _subcommands(self, command: str) -> list[str]:
        """Subcommand words of an ensemble of the command table (``olga::camera``)."""
        table = getattr(self.interp, "table", None)
        if table is None:
            return []
        return [r.sub for r in table.find(command) if r.sub is not None]

    # ------------------------------------------------------------------ history

    def add_history(self, script: str) -> None:
        if not self.history or self.history[-1] != script:
            self.history.append(script)
        try:
            self.interp.tk.call("history", "add", script)
        except Exception:  # Tcl's history library missing: our own list still works
            pass

    def previous(self, current: str = "") -> str:
        """The history entry before the one shown (the first call keeps ``current``)."""
        if not self.history:
            return current
        if self._pos is None:
            self._draft = current
            self._pos = len(self.history)
        self._pos = max(0, self._pos - 1)
        return self.history[self._pos]

    def next(self, current: str = "") -> str:
        """The history entry after the one shown; past the last, what was being typed."""
        if self._pos is None:
            return current
        self._pos += 1
        if self._pos >= len(self.history):
            self._pos = None
            return self._draft
        return self.history[self._pos]


class ConsoleView:
    """A ``tk.Text`` showing a :class:`ConsoleModel` (made inside ``parent``)."""

    COLORS = {"input": "#1d3f73", "stdout": "#202020", "stderr": "#9a4a00",
              "result": "#0b5d1e", "error": "#b00020", "prompt": "#606060"}

    def __init__(self, parent, model: ConsoleModel, height: int = 10):
        import tkinter as tk

        self.model = model
        self.frame = tk.Frame(parent)
        self.text = tk.Text(self.frame, height=height, wrap="char", undo=False,
                            font="TkFixedFont", background="#fbfbf8",
                            highlightthickness=0, borderwidth=1, relief="sunken")
        scroll = tk.Scrollbar(self.frame, command=self.text.yview)
        self.text.configure(yscrollcommand=scroll.set)
        scroll.pack(side="right", fill="y")
        self.text.pack(side="left", fill="both", expand=True)
        for kind, color in self.COLORS.items():
            self.text.tag_configure(kind, foreground=color)
        self.text.tag_configure("error", foreground=self.COLORS["error"])
        model.sink = self.append
        self.text.bind("<Return>", self._on_return)
        self.text.bind("<KP_Enter>", self._on_return)
        self.text.bind("<Tab>", self._on_tab)
        self.text.bind("<Up>", self._on_up)
        self.text.bind("<Down>", self._on_down)
        self.text.bind("<Control-l>", self._on_clear)
        self.text.bind("<Control-c>", self._on_cancel)
        self.text.bind("<Home>", self._on_home)
        self.text.bind("<BackSpace>", self._on_backspace)
        self.text.bind("<Key>", self._on_key)
        self._show_prompt()

    def pack(self, **kw):
        self.frame.pack(**kw)

    def grid(self, **kw):
        self.frame.grid(**kw)

    # ------------------------------------------------------------------ text

    def append(self, kind: str, text: str) -> None:
        """Insert output before the input line, keeping what is being typed."""
        if kind == "input":
            return  # the typed line is already in the widget
        self.text.insert("prompt_start", text, (kind,))
        self.text.see("end")

    def _show_prompt(self) -> None:
        # output is inserted at "prompt_start" (right gravity: it stays before the prompt)
        start = self.text.index("end-1c")
        self.text.insert("end", self.model.prompt, ("prompt",))
        self.text.mark_set("prompt_start", start)
        self.text.mark_gravity("prompt_start", "right")
        self.text.mark_set("input", "end-1c")
        self.text.mark_gravity("input", "left")
        self.text.mark_set("insert", "end")
        self.text.see("end")

    @property
    def line(self) -> str:
        return self.text.get("input", "end-1c")

    def set_line(self, text: str) -> None:
        self.text.delete("input", "end-1c")
        self.text.insert("input", text)
        self.text.mark_set("insert", "end")

    # ------------------------------------------------------------------ keys

    def type_command(self, command: str) -> None:
        """Type ``command`` and press Return (what a person does; used by tests and menus)."""
        for i, line in enumerate(command.split("\n")):
            if i:
                self._on_return()
            self.set_line(line)
        self._on_return()

    def _on_return(self, event=None):
        line = self.line
        self.text.insert("end", "\n")
        self.text.mark_set("prompt_start", "end-1c")
        self.text.mark_gravity("prompt_start", "right")
        self.model.submit(line)
        self._show_prompt()
        return "break"

    def _on_tab(self, event=None):
        line, names = self.model.complete_word(self.line)
        if len(names) > 1 and line == self.line:
            self.append("result", "  ".join(names) + "\n")
        self.set_line(line)
        return "break"

    def _on_up(self, event=None):
        self.set_line(self.model.previous(self.line))
        return "break"

    def _on_down(self, event=None):
        self.set_line(self.model.next(self.line))
        return "break"

    def _on_clear(self, event=None):
        line = self.line
        self.text.delete("1.0", "end")
        self._show_prompt()
        self.set_line(line)
        return "break"

    def _on_cancel(self, event=None):
        if self.text.tag_ranges("sel"):
            return None  # copy
        self.model.cancel()
        self.text.insert("end", "\n")
        self._show_prompt()
        return "break"

    def _on_home(self, event=None):
        self.text.mark_set("insert", "input")
        return "break"

    def _on_backspace(self, event=None):
        if self.text.compare("insert", "<=", "input") and not self.text.tag_ranges("sel"):
            return "break"
        return None

    def _on_key(self, event):
        # typing outside the input line moves to its end first
        if event.char and self.text.compare("insert", "<", "input"):
            self.text.mark_set("insert", "end")
        return None
