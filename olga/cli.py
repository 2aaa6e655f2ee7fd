"""The ``olga`` command.

One table lists the subcommands.  Each row names a module that provides
``configure(parser)`` (adds its arguments) and ``main(args) -> int``; modules are imported only
when their subcommand runs, so ``olga check`` never loads Tk, OpenGL or eSpeak.

Errors of the ``OlgaError`` family (and operating-system errors such as a file that cannot be
written) end the command with their message and exit status 2, never with a traceback.  Any
other exception is a bug: one line naming it, a hint to run again with ``--debug`` and to report
it, exit status 1.  ``olga --debug ...`` (or ``--debug`` after the subcommand, or the
environment variable ``OLGA_DEBUG=1``) prints the Python traceback as well.

``--detail full`` after any subcommand draws every triangle of a big character in the window,
the exports and the rendered images (``OLGA_DETAIL=full`` for the process and the workers it
starts; the default ``auto`` draws a level of detail where it is not seen:
:mod:`olga.render.detail`).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback
import warnings

from olga.errors import OlgaError

#: name -> (module, one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "check": ("olga.tools.check", "validate a character file and print a summary"),
    "pose": ("olga.tools.pose", "write a posed mesh, or print posed landmarks"),
    "import": ("olga.tools.import_", "turn any static mesh into a character file"),
    "export": ("olga.tools.export_avatar", "bake a character into a blendshape avatar (ARKit)"),
    "subdivide": ("olga.tools.subdivide_cli", "a denser character with the same rig (subdivision)"),
    "rig": ("olga.tools.rig", "rig a head mesh from landmarks: the standard parameters, a mouth"),
    "bench": ("olga.tools.bench", "benchmarks: deform, render, speech, export, long, serve, scale, batch"),
    "run": ("olga.app.runner", "run a Tcl script (with the window where a display exists)"),
    "render": ("olga.app.runner_render", "run a script headless and render a PNG offscreen"),
    "say": ("olga.speech.say_cli", "speak a text: video, audio, timing JSON or a plot"),
    "batch": ("olga.batch.cli", "many olga say jobs from a JSON Lines file, on worker processes or Dask"),
    "align": ("olga.speech.align_cli", "align a recording with its transcript: timing, TextGrid"),
    "listen": ("olga.app.listen", "lips from the microphone (or a file played live)"),
    "edit": ("editor.cli", "open the graphical deformation editor"),
    "avtest": ("olga.evaluation.cli", "the audio-visual intelligibility test (VCV in noise)"),
    "serve": ("olga.server.cli", "Olga as a service: other programs drive her over TCP (JSON, Tcl, BML)"),
    "send": ("olga.server.send_cli", "send one Tcl script or BML block to a running olga serve"),
    "demo": ("olga.demos.cli", "demonstration applications: microwave (the spoken dialogue system)"),
    "doctor": ("olga.tools.doctor", "check the installation; print what a bug report needs"),
}


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="olga",
        description="Olga: build and animate talking agents. With no subcommand, opens the main window.",
    )
    parser.add_argument("--debug", action="store_true",
                        help="print the Python traceback of an error (for bug reports)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module_name, help_text) in SUBCOMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help="print the Python traceback of an error (for bug reports)")
        p.add_argument("--detail", choices=("auto", "full"), default=argparse.SUPPRESS,
                       help="full: draw every triangle of a big character (default auto: a "
                            "level of detail where its error is under half a pixel)")
        p.set_defaults(_module=module_name)
        if only is None or name == only:
            module = importlib.import_module(module_name)
            module.configure(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = os.environ.get("OLGA_DEBUG", "") not in ("", "0")
    if argv[:1] == ["--debug"]:
        debug, argv = True, argv[1:]
    if not argv:
        argv = ["run"]  # the main window with the default character
    first = argv[0]
    only = first if first in SUBCOMMANDS else "__none__"
    if first in ("-h", "--help"):
        only = "__none__"
    name = f"olga {first}" if first in SUBCOMMANDS else "olga"
    shown = warnings.showwarning
    try:
        parser = build_parser(only=only)
        args = parser.parse_args(argv)
        debug = debug or getattr(args, "debug", False)
        if not debug:
            warnings.showwarning = warning_printer(name)
        if args.command is None:
            parser.print_help()
            return 0
        if getattr(args, "detail", None):
            os.environ["OLGA_DETAIL"] = args.detail  # every renderer made from here on
        module = importlib.import_module(args._module)
        return int(module.main(args) or 0)
    except OlgaError as exc:
        _traceback(debug)
        print(f"{name}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # e.g. piped into head
        return 0
    except OSError as exc:  # a file or device the user named: their error, not a bug
        _traceback(debug)
        what = f"{exc.strerror or exc}" + (f": {exc.filename}" if exc.filename else "")
        print(f"{name}: {what}", file=sys.stderr)
        return 2
    except MemoryError:
        _traceback(debug)
        print(f"{name}: out of memory (an input too large for this machine?)", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug: one line, the traceback only with --debug
        _traceback(debug)
        print(f"{name}: internal error: {type(exc).__name__}: {str(exc)[:300]}", file=sys.stderr)
        if not debug:
            print(f"{name}: this is a bug; run it again with --debug for the details and "
                  "please report it with them", file=sys.stderr)
        return 1
    finally:
        warnings.showwarning = shown


def warning_printer(name: str):
    """A ``warnings.showwarning`` that prints ``NAME: warning: MESSAGE``, one line, without
    the file and source line of Python's own format (which ``--debug`` keeps)."""

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        text = " ".join(str(message).split())
        try:
            print(f"{name}: warning: {text}", file=file or sys.stderr)
        except (OSError, ValueError):  # stderr closed: nothing to tell
            pass

    return show


def _traceback(debug: bool) -> None:
    if debug:
        traceback.print_exc()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
