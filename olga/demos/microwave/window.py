"""The demo's Tk window: Olga (the 3D view) beside the oven panel, a text entry, a
push-to-talk button and the transcript.  Clicking an oven highlights it and Olga describes
it.  With ``--remote`` Olga is in the server's window and this one shows the rest."""

from __future__ import annotations

import functools
import threading
from pathlib import Path
from typing import TYPE_CHECKING

from olga.demos.microwave import app, layout
from olga.demos.microwave.ovens import OVENS
from olga.errors import OlgaError

if TYPE_CHECKING:
    import numpy as np
    import sounddevice as sd

    from olga.demos.microwave.asr import Recognizer

BG = "#f4f1ea"


def draw_oven(canvas, o, x: int, y: int) -> None:
    w, h = layout.OVEN_W, layout.OVEN_H
    dark = "#2b2f36" if o.colour != "#3a3f47" else "#15171b"
    canvas.create_rectangle(x, y, x + w, y + h, fill=o.colour, outline="#555", width=2,
                            tags=(o.key, f"{o.key}-body", "oven"))
    canvas.create_rectangle(x + 8, y + 10, x + w - 48, y + h - 10, fill=dark, outline="#222",
                            tags=(o.key, "oven"))  # the door
    canvas.create_rectangle(x + 16, y + 18, x + w - 56, y + h - 18, fill="#5a6a78",
                            outline="", tags=(o.key, "oven"))  # its window
    canvas.create_rectangle(x + w - 40, y + 12, x + w - 8, y + 26, fill="#10261a",
                            outline="#333", tags=(o.key, "oven"))  # the display
    canvas.create_text(x + w - 24, y + 19, text="12:00", fill="#5dff8a",
                       font=("TkFixedFont", 7), tags=(o.key, "oven"))
    for i in range(3):
        canvas.create_oval(x + w - 30, y + 36 + 17 * i, x + w - 18, y + 48 + 17 * i,
                           fill="#999", outline="#444", tags=(o.key, "oven"))
    canvas.create_text(x + w / 2, y + h + 14, text=f"the {o.name}",
                       font=("TkDefaultFont", 11, "bold"), tags=(o.key, "oven"))
    canvas.create_text(x + w / 2, y + h + 32,
                       text=f"€{o.price}  ·  {o.power} W  ·  {o.volume} L",
                       font=("TkDefaultFont", 9), tags=(o.key, "oven"))
    feats = ", ".join(f.removeprefix("a ") for f in o.features) or "no extras"
    canvas.create_text(x + w / 2, y + h + 48, text=feats, fill="#555",
                       font=("TkDefaultFont", 8), tags=(o.key, "oven"))


class DemoWindow:
    def __init__(self, root, stage: app.Stage, session=None, args=None):
        import tkinter as tk

        self.root = root
        self.stage = stage
        self.session = session
        geom = layout.Layout()
        root.title("Olga — microwave ovens")
        root.configure(background=BG)
        top = tk.Frame(root, background=BG)
        top.pack(fill="both", expand=True)
        self.view = None
        self.view_frame = tk.Frame(top, width=geom.view_w, height=geom.view_h,
                                   background="#c8ced8")
        self.view_frame.pack_propagate(False)
        self.view_frame.pack(side="left")
        if session is not None:
            from olga.app.window import Animator, make_view

            view = self.view = make_view(self.view_frame, session)
            view.widget.pack(fill="both", expand=True)
            from olga.anim import idle

            self.animator = Animator(session, lambda v, vals: view.show(v), root.after,
                                     root.after_cancel, keep_alive=lambda: idle.active(session))
            self.animator.wake()
        else:
            tk.Label(self.view_frame, text="Olga is in the olga serve window",
                     background="#c8ced8").pack(expand=True)
        self.canvas = tk.Canvas(top, width=geom.panel_w, height=geom.panel_h, background=BG,
                                highlightthickness=0)
        self.canvas.pack(side="left")
        self.canvas.create_text(geom.panel_w / 2, 30, text="Microwave ovens",
                                font=("TkDefaultFont", 16, "bold"))
        for o, (x, y) in zip(OVENS, layout.SLOTS, strict=True):
            draw_oven(self.canvas, o, x, y)
            self.canvas.tag_bind(o.key, "<Button-1>", functools.partial(self._click, o.key))
        bottom = tk.Frame(root, background=BG)
        bottom.pack(fill="x")
        self.entry = tk.Entry(bottom, font=("TkDefaultFont", 12))
        self.entry.pack(side="left", fill="x", expand=True, padx=6, pady=6)
        self.entry.bind("<Return>", lambda e: self.typed())
        tk.Button(bottom, text="Ask", command=self.typed).pack(side="left", padx=4)
        self.ptt = tk.Button(bottom, text="Hold to talk")
        self.ptt.pack(side="left", padx=6)
        self.ptt.bind("<ButtonPress-1>", lambda e: self.talk_start())
        self.ptt.bind("<ButtonRelease-1>", lambda e: self.talk_end())
        self.transcript = tk.Text(root, height=7, font=("TkDefaultFont", 10), wrap="word",
                                  background="#fffdf8")
        self.transcript.pack(fill="x", padx=6, pady=(0, 6))
        self.controller = app.Controller(stage, geom, report=self.say)
        self.recorder: sd.InputStream | None = None  # while the talk button is held
        self._chunks: list[np.ndarray] = []  # (k, 1) int16 blocks recorded so far
        self._rec: Recognizer | None = None
        root.update_idletasks()
        self.controller.setup()

    # -- the transcript --------------------------------------------------------------------
    def say(self, line: str) -> None:
        self.transcript.insert("end", line + "\n")
        self.transcript.see("end")

    def highlight(self, key: str | None) -> None:
        for o in OVENS:
            self.canvas.itemconfigure(f"{o.key}-body", outline="#555", width=2)
        if key is not None:
            self.canvas.itemconfigure(f"{key}-body", outline="#f2b705", width=5)

    def _after_answer(self) -> None:
        self.highlight(self.controller.highlighted)
        if self.view is not None:
            self.animator.wake()

    # -- input -----------------------------------------------------------------------------
    def typed(self) -> None:
        text = self.entry.get().strip()
        if text:
            self.entry.delete(0, "end")
            self.ask(text, "typed")

    def ask(self, text: str, source: str) -> None:
        try:
            self.controller.ask(text, source)
        except OlgaError as exc:
            self.say(f"(error: {exc})")
        self._after_answer()

    def _click(self, key: str, _event) -> None:
        self.clicked(key)

    def clicked(self, key: str) -> None:
        self.highlight(key)
        self.controller.click(key)
        self._after_answer()

    def talk_start(self) -> None:
        try:
            import sounddevice as sd

            self._chunks = []
            self.recorder = sd.InputStream(samplerate=16000, channels=1, dtype="int16",
                                           callback=lambda d, *a: self._chunks.append(d.copy()))
            self.recorder.start()
        except Exception as exc:  # noqa: BLE001 - no microphone: say so, typing still works
            self.recorder = None
            self.say(f"(no microphone: {exc}; type your question, or use --audio-in)")
            return
        self.controller.listening()
        self._nodding = self.root.after(1600, self._nod)

    def _nod(self) -> None:
        if self.recorder is not None:
            self.controller.backchannel()
            self._nodding = self.root.after(1600, self._nod)

    def talk_end(self) -> None:
        if self.recorder is None:
            return
        import numpy as np

        rec, self.recorder = self.recorder, None
        rec.stop()
        rec.close()
        samples = np.concatenate(self._chunks)[:, 0] if self._chunks else np.zeros(0, np.int16)
        self.say("(recognising ...)")

        def work():
            text = self.recognise(samples, 16000)
            self.root.after(0, lambda: self.ask(text, "spoken") if text else
                            self.say("(I heard nothing I understand)"))

        threading.Thread(target=work, daemon=True).start()

    def recognise(self, samples, rate) -> str:
        if self._rec is None:
            self._rec = app.recogniser()
        return self._rec.recognise(samples, rate)


def run(inputs, args) -> int:
    import tkinter

    from olga.app.window import NoDisplay, open_root

    try:
        root = open_root("OlgaDemo")
    except NoDisplay as exc:
        raise OlgaError(f"no display for the demo window ({exc}); use --headless") from None
    session = None
    if args.remote is not None:
        from olga.client import Agent

        stage = app.Stage(agent=Agent(args.remote, events=()))
    else:
        from olga import toolkit
        from olga.anim.clock import RealClock
        from olga.headless import character_path
        from olga.session import Session

        session = Session(clock=RealClock())
        session.load(character_path(args.character))
        interp = toolkit.make_interp(session, root=root)
        stage = app.Stage(interp)
    win = DemoWindow(root, stage, session, args)
    win.say("Olga: Hello! Ask me about these microwave ovens, or click one.")
    delay = 400
    for kind, item in inputs:
        if kind == "typed":
            root.after(delay, lambda t=item: win.ask(t, "typed"))
        else:
            def spoken(p=item):
                from olga.demos.microwave.asr import read_wav

                samples, rate = read_wav(p)
                text = win.recognise(samples, rate)
                win.say(f"(heard from {Path(p).name}: {text or 'nothing'})")
                if text:
                    win.ask(text, "spoken")
            root.after(delay, spoken)
        delay += 4500
    if args.screenshot:
        def shoot_and_close() -> None:
            _screenshot(root, args.screenshot)
            root.destroy()

        root.after(delay + 1200, shoot_and_close)
    try:
        root.mainloop()
    except tkinter.TclError:
        pass
    return 0


def _screenshot(root, path: str) -> None:
    """The window as it is on the X screen, saved as PNG (atomically)."""
    from olga.app.grab import save_window_png

    save_window_png(root, path)
