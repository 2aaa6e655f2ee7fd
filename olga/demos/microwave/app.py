"""``olga demo microwave``: the window, the states, the modes.

    olga demo microwave                       # the window: Olga, the ovens, entry, push-to-talk
    olga demo microwave --remote 7474         # the same against a running `olga serve`
    olga demo microwave --audio-in q.wav      # questions from WAV files (no microphone)
    olga demo microwave --headless --ask "which one is the cheapest" --json
                                              # no window, a manual clock: what she heard,
                                              # understood, said, and where she looked and pointed

Everything Olga does is a public Tcl command sent through a :class:`Stage` (the local
interpreter, or ``olga.client`` for ``--remote``): ``olga::target`` for each oven, ``lookat``,
``point``, ``think``, ``listen``, ``nod``, ``olga::say -marks``, ``olga::at``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from olga import cliargs
from olga.demos.microwave import dialogue, layout
from olga.demos.microwave.ovens import BY_KEY, OVENS
from olga.errors import OlgaError
from olga.tclbridge import quote

if TYPE_CHECKING:
    from olga.demos.microwave.asr import Recognizer

#: Tcl procedures the demo defines in its interpreter (its own: in a client's interpreter
#: when remote) and then uses
PROCS = r"""
set ::demo_marks {}
proc demo_show {oven} {
    # at the oven's mark: look and point at it; remember when (for the tests)
    lappend ::demo_marks [list $oven [olga::time]]
    lookat $oven -duration 0.35 -head 0.7 -hold 1.6
    point $oven -look 0 -hold 1.2 -duration 0.5
}
proc demo_think {} {
    # thinking: gaze aversion (up and away), a short pause
    think -duration 1.4 -onset 0.4 -arm none -side right
}
proc demo_listen {} {
    # listening: look at the user, attentive
    lookat camera -duration 0.3
    listen -duration 2.5 -intensity 0.6
}
proc demo_backchannel {} {
    nod -times 1 -amplitude 4
}
proc demo_done {} {
    # end of her turn: back to the user (turn-taking gaze)
    lookat camera -duration 0.5
}
"""


class Stage:
    """Olga through the public Tcl commands: ``tcl(script) -> result``."""

    def __init__(self, interp=None, agent=None):
        self.interp = interp
        self.agent = agent

    def tcl(self, script: str) -> str:
        if self.agent is not None:
            return self.agent.run_tcl(script)
        return self.interp.eval(script)


class Controller:
    """The dialogue on a stage: questions in, answers out (spoken, with looks and points)."""

    def __init__(self, stage: Stage, geometry: layout.Layout, report=print, think: float = 0.8):
        self.stage = stage
        self.layout = geometry
        self.dm = dialogue.Dialogue()
        self.report = report
        self.think = think
        self.camera = None
        self.highlighted: str | None = None

    def setup(self) -> None:
        self.stage.tcl(PROCS)
        self.stage.tcl("catch {olga::camera preset body}")
        self.place_targets()

    def place_targets(self) -> None:
        """``olga::target ovenK {x y z}`` for each oven, where it is on the window now."""
        words = self.stage.tcl("olga::camera get").split()
        d = _tcl_dict(self.stage, self.stage.tcl("olga::camera get"))
        self.camera = layout.camera_from(d)
        eyes = [float(v) for v in self.stage.tcl("olga::locate forward").split()]
        del words
        # olga::locate forward is 1 m ahead of the eyes: the eyes are 1 m behind it
        eyes[2] -= 1000.0
        self.eyes = eyes
        for o in OVENS:
            px, py = self.layout.centre(o.key)
            p = layout.target_point(self.camera, self.layout, eyes, px, py)
            self.stage.tcl(f"olga::target {o.key} {{{p[0]:.1f} {p[1]:.1f} {p[2]:.1f}}}")

    # -- turns -----------------------------------------------------------------------------
    def listening(self) -> None:
        self.stage.tcl("demo_listen")

    def backchannel(self) -> None:
        self.stage.tcl("demo_backchannel")

    def ask(self, text: str, source: str = "typed") -> dialogue.Answer:
        self.report(f"you ({source}): {text}")
        return self.respond(self.dm.ask(text))

    def click(self, key: str) -> dialogue.Answer:
        self.report(f"you (clicked): the {BY_KEY[key].name}")
        self.stage.tcl(f"lookat {key} -duration 0.3")
        return self.respond(self.dm.click(key), think=False)

    def respond(self, answer: dialogue.Answer, think: bool = True) -> dialogue.Answer:
        self.report(f"Olga: {answer.plain}   [{answer.frame.intent}"
                    + (f" {' '.join(answer.ovens)}" if answer.ovens else "") + "]")
        marks = " ".join(f"{o.key} {{demo_show {o.key}}}" for o in OVENS
                         if f"name='{o.key}'" in answer.text)
        say = (f"olga::say {quote(answer.text)} -marks {{{marks}}} -command demo_done -interrupt"
               if marks else f"olga::say {quote(answer.text)} -ssml -command demo_done -interrupt")
        if think and self.think > 0:
            self.stage.tcl("demo_think")
            self.stage.tcl(f"olga::at {self.think} {quote(say)}")
        else:
            self.stage.tcl(say)
        if answer.ovens:
            self.highlighted = answer.ovens[-1]
        return answer


def _tcl_dict(stage: Stage, text: str) -> dict:
    """A Tcl dict of numbers and number lists (``olga::camera get``) as a Python dict."""
    n = int(stage.tcl(f"llength {quote(text)}"))
    out = {}
    for i in range(0, n, 2):
        key = stage.tcl(f"lindex {quote(text)} {i}")
        value = stage.tcl(f"lindex {quote(text)} {i + 1}")
        parts = value.split()
        out[key] = [float(v) for v in parts] if len(parts) > 1 else float(parts[0])
    return out


# ---------------------------------------------------------------------------- the CLI


def configure(parser) -> None:
    parser.add_argument("--remote", type=int, nargs="?", const=7474, default=None,
                        metavar="PORT", help="drive a running `olga serve` (default port 7474)")
    parser.add_argument("--audio-in", action="append", default=[], metavar="FILE.wav",
                        help="a spoken question from a WAV file (repeat for several)")
    parser.add_argument("--ask", action="append", default=[], metavar="TEXT",
                        help="a typed question (repeat for several)")
    cliargs.add_headless(parser, "no window: a manual clock, each answer played to its end")
    parser.add_argument("--json", action="store_true",
                        help="headless: one JSON line per question (heard, intent, answer, "
                             "where the gaze and the pointing went)")
    parser.add_argument("--screenshot", metavar="FILE.png",
                        help="window: save a picture of the window after the questions, then quit")
    cliargs.add_character(parser, None)


def main(args) -> int:
    inputs = [("typed", t) for t in args.ask] + [("spoken", p) for p in args.audio_in]
    for _, p in inputs:
        if _ == "spoken" and not Path(p).is_file():
            raise OlgaError(f"{p}: no such WAV file")
    if args.headless:
        return run_headless(inputs, args)
    from olga.demos.microwave import window

    return window.run(inputs, args)


def recogniser() -> Recognizer:
    from olga.demos.microwave.asr import Recognizer

    return Recognizer(dialogue.jsgf())


def hear(rec, path) -> str:
    return rec.recognise_file(path)


def run_headless(inputs, args) -> int:
    from olga import toolkit
    from olga.anim import ik
    from olga.anim.clock import ManualClock
    from olga.headless import character_path
    from olga.session import Session

    clock = ManualClock(fps=50)
    session = Session(clock=clock)
    session.load(character_path(args.character))
    interp = toolkit.make_interp(session)
    interp.eval("olga::idle off")
    lines: list[str] = []
    geom = layout.Layout()
    ctl = Controller(Stage(interp), geom, report=lines.append)
    ctl.setup()
    rec = recogniser() if any(kind == "spoken" for kind, _ in inputs) else None
    character = session.character
    gaze = ik.cached(character, "gaze")
    status = 0
    for kind, item in inputs:
        heard = hear(rec, item) if kind == "spoken" else item
        interp.eval("set ::demo_marks {}")
        t_ask = session.now()
        answer = ctl.ask(heard, kind)
        checks = []
        # play it to its end, checking gaze and pointing 0.9 s after each oven's mark
        pending: list[tuple[str, float]] = []
        seen = 0
        end = t_ask + 30.0
        while session.now() < end:
            clock.advance()
            session.tick()
            marks = interp.eval("set ::demo_marks")
            items = interp.tk.splitlist(marks)
            for m in items[seen:]:
                key, t = interp.tk.splitlist(m)
                pending.append((str(key), float(t) + 0.9))
            seen = len(items)
            for key, due in list(pending):
                if session.now() >= due:
                    pending.remove((key, due))
                    checks.append(_check(ctl, gaze, session, key))
            if session.now() > t_ask + 1.2 and not pending and \
                    interp.eval("olga::saying") == "0":
                break
        record = {"input": str(item), "kind": kind, "heard": heard,
                  "intent": answer.frame.intent, "ovens": answer.ovens,
                  "answer": answer.plain, "checks": checks}
        if args.json:
            print(json.dumps(record), flush=True)
        else:
            print(f"{kind}: {item}\n  heard: {heard}\n  {answer.frame.intent}: {answer.plain}")
            for c in checks:
                print(f"  {c['oven']}: gaze at {c['gaze']}, pointing at {c['point']} "
                      f"({'inside' if c['gaze_inside'] and c['point_inside'] else 'MISSED'})")
    return status


def _check(ctl: Controller, gaze, session, key: str) -> dict:
    """Where Olga's gaze and pointing rays meet the screen (window pixels) now."""
    import numpy as np

    from olga.anim import ik

    values = session.values
    g_hit = layout.hit(ctl.camera, ctl.layout, ctl.eyes, gaze.origin(values),
                       gaze.looking(values))
    best = None
    for side in ik.SIDES:
        try:
            arm = ik.cached(session.character, "arm", side)
        except ik.IKError:
            continue
        tip = arm.tip(values)
        d = tip - arm.shoulder
        lift = float(np.dot(d / np.linalg.norm(d), [0.0, 1.0, 0.0]))  # the raised arm
        if best is None or lift > best[0]:
            best = (lift, arm.shoulder, tip)
    p_hit = layout.hit(ctl.camera, ctl.layout, ctl.eyes, best[1], best[2] - best[1]) \
        if best else None
    r = lambda h: None if h is None else [round(h[0], 1), round(h[1], 1)]  # noqa: E731
    return {"oven": key, "time": round(session.now(), 3), "gaze": r(g_hit), "point": r(p_hit),
            "box": [round(v, 1) for v in ctl.layout.box(key)],
            "gaze_inside": g_hit is not None and ctl.layout.inside(key, *g_hit),
            "point_inside": p_hit is not None and ctl.layout.inside(key, *p_hit)}


if __name__ == "__main__":  # pragma: no cover
    sys.exit(0)
