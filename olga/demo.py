"""``python -m olga.demo`` (``make demo``): Olga greets you, in a video and, with a display, live.

1. Renders the greeting offscreen (no display needed) into ``demo.mp4``: the Tcl script below
   run on a manual clock by :func:`olga.video.render_script`, the same script and the same
   ``Session`` path as the window, frame ``k`` at ``k / fps``, with the speech audio (AAC).
2. Where a display is reachable (``DISPLAY`` set and Tk can open it) opens the main window and
   says it live; otherwise says so.  ``--no-window`` skips this step.

The gestures (smile, wave on "Hello", looking at the camera) come from the template library
(``tcl/lib``); with a character or a library that lacks them the greeting is only spoken.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

GREETING = ("Hello! <mark name='hi'/>I am Olga. I can talk, smile and wave, and I am "
            "happy to meet you!")

SCRIPT = """\
# the demo greeting (olga.demo): the same script in the video and in the window
catch {olga::camera preset body; olga::camera zoom 1.35; olga::camera pan 0 0.12}
set marks {}
if {[info commands lookat] ne ""} { lookat camera }
if {[info commands smile] ne ""} { smile -intensity 0.7 }
if {[info commands wave] ne ""} { set marks {hi {wave -times 3}} }
olga::say {%s} -marks $marks
"""


def parse(argv=None):
    p = argparse.ArgumentParser(prog="python -m olga.demo", description=__doc__.splitlines()[0])
    p.add_argument("-o", "--output", default="demo.mp4", help="video to write (default demo.mp4)")
    p.add_argument("--character", default=None, help="character file (default: Olga)")
    p.add_argument("--fps", type=float, default=25.0)
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    p.add_argument("--no-window", action="store_true", help="only the video, never the window")
    return p.parse_args(argv)


def display_reason() -> str | None:
    """None if a display can be used, else why not."""
    if not os.environ.get("DISPLAY"):
        return "no display (DISPLAY is not set)"
    try:
        import tkinter

        root = tkinter.Tk()
        root.destroy()
    except Exception as exc:  # noqa: BLE001 - TclError, ImportError: any reason is reported
        return f"the display {os.environ['DISPLAY']} cannot be opened ({exc})"
    return None


def main(argv=None) -> int:
    from olga.render import offscreen

    offscreen.prepare_platform()
    import warnings

    from olga import paths, video
    from olga.cli import warning_printer
    from olga.errors import OlgaError

    args = parse(argv)
    warnings.showwarning = warning_printer("demo")  # one line, as the olga command prints them
    character = Path(args.character) if args.character else paths.default_character()
    with tempfile.TemporaryDirectory(prefix="olga-demo-") as tmp:
        script = Path(tmp) / "greeting.tcl"
        script.write_text(SCRIPT % GREETING, encoding="utf-8")
        print(f"rendering {args.output} with {character.name} ...", flush=True)
        try:
            info = video.render_script(script, args.output, character=character, fps=args.fps,
                                       width=args.width, height=args.height)
        except OlgaError as exc:
            print(f"demo: {exc}", file=sys.stderr)
            return 2
        if isinstance(info, int):
            print(f"demo: the greeting script failed (status {info})", file=sys.stderr)
            return info or 1
        print(f"wrote {info.path.resolve()}\n"
              f"  {info.duration:.2f} s, {info.frames} frames at {info.fps:g} fps, "
              f"{info.width}x{info.height} H.264 + AAC (sound until {info.sound_end:.2f} s)\n"
              f"  {info.size_bytes / 1024:.0f} KiB, rendered in {info.render_s:.1f} s "
              f"({info.frames_per_second:.1f} frames/s)")
        if args.no_window:
            return 0
        reason = display_reason()
        if reason is not None:
            print(f"{reason}: not opening the window; the greeting is in {info.path}")
            return 0
        from olga.app import window

        print("opening the main window: Olga says it live (close the window to end)")
        try:
            return window.run(character, script, [])
        except window.NoDisplay as exc:
            print(f"cannot open the window ({exc}); the greeting is in {info.path}")
            return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
