"""``olga edit FILE``: the graphical deformation editor.

FILE is a character file (.glb) or any mesh trimesh reads (OBJ, PLY, STL, OFF, glTF ...),
imported through ``olga.importer``; an imported mesh is saved with Save As to a new .glb.

Unsaved edits are kept in a recovery file (``FILE.<instance>.olga-recovery``): written 2 s
after the last edit, and while edits keep coming at least every 5 s (``--autosave-delay``,
``--autosave-interval``).  One left by a crash is offered at start in the window; headless, a
notice on stderr says how to use it; ``--recover`` restores it without asking, ``--no-recover``
leaves it alone.  ``--script FILE.tcl`` runs editor commands after opening (in the window, or
``--headless`` without one: then the command ends after the script, status 1 on a Tcl error;
it is autosaved as the window is, whatever the script does).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from olga import cliargs


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="a character file (.glb) or a mesh to import")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--recover", dest="recover", action="store_true", default=None,
                       help="restore the recovery file of an earlier crash without asking")
    group.add_argument("--no-recover", dest="recover", action="store_false",
                       help="leave a recovery file alone (it is offered again next time)")
    parser.add_argument("--script", metavar="FILE.tcl", help="editor commands to run after opening")
    cliargs.add_headless(parser, "no window: run --script and end (for scripts and tests)")
    parser.add_argument("--autosave-delay", type=float, default=None, metavar="SECONDS",
                        help="write the recovery file this long after the last edit (default 2)")
    parser.add_argument("--autosave-interval", type=float, default=None, metavar="SECONDS",
                        help="while edits keep coming, write it at least this often (default 5)")
    parser.add_argument("--size", default="1280x800", metavar="WxH", help="window size")
    parser.add_argument("--scale", type=float, default=None, metavar="FACTOR",
                        help="an imported mesh's units to mm (default: guessed from its width; a "
                             "warning when a face would be under 50 or over 500 mm wide)")


def main(args) -> int:
    from editor.model import EditorSession
    from olga.errors import OlgaError

    path = Path(args.file).expanduser()
    headless = args.headless or not os.environ.get("DISPLAY")
    if headless:
        if not args.script:
            raise OlgaError("no display to open the editor on: give --script FILE.tcl to run "
                            "headless (or run under xvfb-run)")
        if args.scale is not None and not (0 < args.scale < 1e9):
            raise OlgaError(f"--scale {args.scale}: expected a positive number")
        editor = EditorSession.open(path, recover=args.recover, scale=args.scale)
        editor.files.configure(args.autosave_delay, args.autosave_interval)
        for line in editor.messages:
            print(line, file=sys.stderr)
        return run_script(editor, Path(args.script))
    from editor import window

    return window.run(path, recover=args.recover, script=Path(args.script) if args.script else None,
                      autosave_delay=args.autosave_delay, autosave_interval=args.autosave_interval,
                      size=args.size, scale=args.scale)


def run_script(editor, script: Path) -> int:
    from editor.commands import make_interp
    from olga.tclbridge import quote

    interp = make_interp(editor)
    editor.files.start_autosave()  # a thread: the script may sleep, loop or wait in vwait
    r = interp.evaluate(f"source {quote(str(script))}")
    if interp.exit_code is not None:
        return interp.exit_code
    if r.code == 1:
        sys.stderr.write(r.errorinfo.rstrip() + "\n")
        return 1
    if interp.context.editor is not None:  # edits not saved by the script are kept
        interp.context.editor.autosave(delay=0.0)
    return 0

