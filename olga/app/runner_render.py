"""``olga render [SCRIPT.tcl] -o out.png [--character FILE] [--width W --height H]``.

Runs the script headless (a Tcl interpreter without Tk) on a manual clock, lets the animation
run until the scheduled work is done (``--time T``: until animation time ``T`` instead), then
renders the character as it is then, offscreen (EGL, no X server needed), into a PNG.  An error
in the script prints ``errorInfo`` and exits with status 1; ``exit`` in the script stops it
without rendering, with that status.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from olga.errors import OlgaError


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("script", nargs="?", help="Tcl script to run first (optional)")
    parser.add_argument("-o", "--output", required=True, metavar="OUT.png",
                        help="PNG to write (or OUT.mp4: a video of the whole script)")
    parser.add_argument("--character", metavar="FILE", default=None,
                        help="character file (default: the default character)")
    parser.add_argument("--width", type=int, default=800, help="image width (default %(default)s)")
    parser.add_argument("--height", type=int, default=600,
                        help="image height (default %(default)s)")
    parser.add_argument("--time", type=float, default=None, metavar="T",
                        help="render at animation time T s instead of when the script is done "
                             "(mp4: the video's length)")
    parser.add_argument("--fps", type=float, default=60.0,
                        help="frame rate of the animation clock while the script runs")


def main(args) -> int:
    from olga.render import offscreen

    offscreen.prepare_platform()  # before anything imports OpenGL
    from olga import commands
    from olga.app.runner import Headless, character_path

    out = Path(args.output)
    if out.suffix.lower() == ".mp4":  # a video of the whole script: olga.video
        from olga import video

        result = video.render_script(args.script, out, character=args.character,
                                     fps=args.fps, width=args.width, height=args.height,
                                     duration=args.time)
        if isinstance(result, int):
            return result
        print(result.summary())
        return 0
    if out.suffix.lower() != ".png":
        raise OlgaError(f"{out}: olga render writes PNG files (name ending in .png)")
    if not (16 <= args.width <= 8192 and 16 <= args.height <= 8192):
        raise OlgaError(f"image size {args.width}x{args.height}: each side must be within 16..8192")
    script = Path(args.script) if args.script else None
    if script is not None and not script.is_file():
        raise OlgaError(f"{script}: no such script")
    h = Headless(character_path(args.character), fps=args.fps)
    if script is not None:
        h.set_argv(script, [])
        status = h.source(script)
        if status is not None:
            return status
    if args.time is not None:
        while h.session.now() + 1e-9 < args.time and h.interp.exit_code is None:
            h.process_tcl_events()
            h.session.tick()
            h.clock.advance()
        h.session.tick(args.time)
    else:
        status = h.animate()
        if h.interp.exit_code is not None or status:
            return status
    commands.render_png(h.session, out, args.width, args.height)
    commands.release_offscreen()
    print(out)
    return 0
