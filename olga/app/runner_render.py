"""``olga render [SCRIPT.tcl] -o out.png [--character FILE] [--width W --height H]``.

Runs the script headless (a Tcl interpreter without Tk) on a manual clock, lets the animation
run until the scheduled work is done (``--time T``: until animation time ``T`` instead), then
renders the character as it is then, offscreen (EGL, no X server needed), into a PNG.  Any
other ``-o`` suffix goes to the exporter of that suffix (``olga.export``: ``.mp4`` video,
``.glb`` animated glTF, ``.arkit.json``, ``.visemes.json``; docs/export.md), which takes the
whole script.  An error in the script prints ``errorInfo`` and exits with status 1; ``exit``
in the script stops it without rendering, with that status.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from olga.errors import OlgaError


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("script", nargs="?", help="Tcl script to run first (optional)")
    parser.add_argument("-o", "--output", required=True, metavar="OUT.png",
                        help="PNG to write (or OUT.mp4, OUT.glb, OUT.arkit.json, "
                             "OUT.visemes.json: the whole script, see docs/export.md)")
    parser.add_argument("--character", metavar="FILE", default=None,
                        help="character file (default: the default character)")
    parser.add_argument("--width", type=int, default=800, help="image width (default %(default)s)")
    parser.add_argument("--height", type=int, default=600,
                        help="image height (default %(default)s)")
    parser.add_argument("--time", type=float, default=None, metavar="T",
                        help="render at animation time T s instead of when the script is done "
                             "(mp4: the video's length)")
    parser.add_argument("--fps", type=float, default=None,
                        help="frame rate of the animation clock while the script runs "
                             "(default 60; glb and the .json weights: 25)")


def main(args) -> int:
    from olga.render import offscreen

    offscreen.prepare_platform()  # before anything imports OpenGL
    from olga import commands
    from olga.fileio import check_output
    from olga.headless import Headless, character_path

    out = check_output(Path(args.output))  # refused before the script runs
    if out.suffix.lower() != ".png":  # the whole script, through its exporter (olga.export)
        from olga import export

        try:
            exporter = export.for_path(out)
        except OlgaError:
            raise OlgaError(f"{out}: olga render writes PNG files (name ending in .png) or "
                            f"exports ({', '.join(export.suffixes())})") from None
        result = exporter.script(export.Script(
            Path(args.script) if args.script else None, character=args.character, fps=args.fps,
            width=args.width, height=args.height, duration=args.time), out)
        if isinstance(result, int):
            return result
        print(result)
        return 0
    if not (16 <= args.width <= 8192 and 16 <= args.height <= 8192):
        raise OlgaError(f"image size {args.width}x{args.height}: each side must be within 16..8192")
    script = Path(args.script) if args.script else None
    if script is not None and not script.is_file():
        raise OlgaError(f"{script}: no such script")
    h = Headless(character_path(args.character), fps=60.0 if args.fps is None else args.fps)
    if script is not None:
        h.set_argv(script, [])
        status = h.source(script)
        if status is not None:
            return status
    if args.time is not None:
        from olga.anim.clock import ManualClock

        clock = h.clock
        assert isinstance(clock, ManualClock)  # a Headless with an fps steps a manual clock
        while h.session.now() + 1e-9 < args.time and h.interp.exit_code is None:
            h.process_tcl_events()
            h.session.tick()
            clock.advance()
        h.session.tick(args.time)
    else:
        status = h.animate()
        if h.interp.exit_code is not None or status:
            return status
    commands.render_png(h.session, out, args.width, args.height)
    commands.release_offscreen()
    print(out)
    return 0
