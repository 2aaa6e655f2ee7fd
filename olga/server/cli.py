"""``olga serve`` and ``olga send``.

``olga serve [--port 7474] [--host 127.0.0.1] [--headless]`` opens the main window (or, with
``--headless`` or without a display, an offscreen session that still speaks through the sound
card) and listens for clients (docs/server.md).  It prints where it listens and where the
token is, and logs connections, refusals and errors on stderr.  It stops when the window is
closed, on Ctrl-C / SIGTERM, or after ``--max-time`` seconds.

``olga send 'TCL'`` / ``olga send --bml FILE.xml`` sends one request to a running server,
prints the result and exits 0 (1 if the server answered with an error).
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
from pathlib import Path

from olga import cliargs
from olga.errors import OlgaError
from olga.server import DEFAULT_PORT

log = logging.getLogger("olga.server")


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", type=int, default=DEFAULT_PORT,
                        help="TCP port (default %(default)s; 0: any free port, printed)")
    parser.add_argument("--host", default="127.0.0.1",
                        help="address to listen on (default 127.0.0.1, this machine only; "
                             "another address always requires the token)")
    cliargs.add_headless(parser, "no window: an offscreen session (speech still plays)")
    cliargs.add_character(parser)
    parser.add_argument("--no-token", action="store_true",
                        help="accept clients without the token (only on a loopback address)")
    parser.add_argument("--time-limit", type=float, default=None, metavar="S",
                        help="seconds one client script may run at a time (default 1)")
    parser.add_argument("--idle-timeout", type=float, default=None, metavar="S",
                        help="close a client's connection after S seconds without a request")
    parser.add_argument("--rate", type=float, default=None, metavar="N",
                        help="requests per second one client may send (default 500)")
    parser.add_argument("--max-clients", type=int, default=None, metavar="N",
                        help="connections at once (default 200)")
    parser.add_argument("--max-line", type=int, default=None, metavar="BYTES",
                        help="bytes in one request line (default 1 MiB; 4 KiB..64 MiB); the "
                             "greeting tells clients, and olga send / olga.client cut longer "
                             "texts to say at sentence ends")
    parser.add_argument("--max-time", type=float, default=None, metavar="S",
                        help="stop by itself after S seconds (tests, demos)")
    parser.add_argument("--quiet", action="store_true", help="log only warnings")


MIN_LINE, MAX_LINE = 4096, 64 << 20  # --max-line: a request of any command fits; RAM bounded


def _limits(args):
    from olga.server.net import Limits

    lim = Limits()
    for name, attr in (("idle_timeout", "idle_timeout"), ("rate", "rate"),
                       ("max_clients", "max_clients")):
        value = getattr(args, name)
        if value is not None:
            if not value > 0:
                raise OlgaError(f"--{name.replace('_', '-')} must be positive, got {value}")
            setattr(lim, attr, value)
    if args.rate is not None:
        lim.burst = args.rate  # a second's worth at once
    if args.max_line is not None:
        if not MIN_LINE <= args.max_line <= MAX_LINE:
            raise OlgaError(f"--max-line must be within {MIN_LINE}..{MAX_LINE} bytes, "
                            f"got {args.max_line}")
        lim.max_line = args.max_line
    return lim


def main(args) -> int:

    from olga.headless import character_path
    from olga.server import net
    from olga.server import token as tokens

    # the network thread holds the GIL at most 1 ms at a time: frames keep their rate
    sys.setswitchinterval(0.001)
    logging.basicConfig(level=logging.WARNING if args.quiet else logging.INFO,
                        format="olga serve: %(message)s", stream=sys.stderr)
    if not 0 <= args.port <= 65535:
        raise OlgaError(f"--port must be within 0..65535, got {args.port}")
    if args.no_token and not net.is_loopback(args.host):
        raise OlgaError(f"refusing to listen on {args.host} without a token: --no-token is "
                        "only for loopback addresses (127.0.0.1, ::1)")
    time_limit = args.time_limit if args.time_limit is not None else None
    if time_limit is not None and not 0.01 <= time_limit <= 60:
        raise OlgaError(f"--time-limit must be within 0.01..60 s, got {time_limit}")
    limits = _limits(args)
    character = character_path(args.character)
    state: dict = {}

    def start(host_obj, stop):
        secret = None if args.no_token else tokens.new()
        server = host_obj.listen(args.host, args.port, secret, limits)  # refuses at once
        if secret is not None:
            path = tokens.create(server.port, secret)[1]
            state["token"] = (path, secret)
            where = f"token in {path}"
        else:
            where = "no token: any local program may connect"
        print(f"olga serve: listening on {args.host}:{server.port} ({where})",
              file=sys.stderr, flush=True)
        signal.signal(signal.SIGTERM, lambda *a: stop())
        signal.signal(signal.SIGINT, lambda *a: stop())

    try:
        from olga.app.runner import window_or_none

        status = window_or_none("olga serve", character, headless=args.headless,
                                setup=lambda w: _attach_window(w, time_limit, start,
                                                               args.max_time))
        if status is not None:
            return status
        return _headless(character, time_limit, start, args.max_time)
    finally:
        if "token" in state:
            tokens.remove(*state["token"])


def _make_host(interp, time_limit):
    from olga.server.host import Host

    return Host(interp, **({} if time_limit is None else {"time_limit": time_limit}))


def _attach_window(window, time_limit, start, max_time) -> None:
    import tkinter

    host = _make_host(window.interp, time_limit)
    root = window.root
    pending = {"job": None}

    def pump(*_):
        pending["job"] = None
        if host.pump() and pending["job"] is None:
            pending["job"] = root.after(1, pump)

    root.tk.createfilehandler(host.wake_fd, tkinter.READABLE, pump)

    def stop():
        root.after_idle(window.quit)

    start(host, stop)
    if max_time:
        root.after(int(max_time * 1000), window.quit)
    window.server_host = host
    root.bind("<Destroy>", lambda e: host.close() if e.widget is root else None, add="+")


def _headless(character: Path, time_limit, start, max_time) -> int:
    from olga import toolkit
    from olga.anim.clock import RealClock
    from olga.server.host import HeadlessLoop
    from olga.session import Session

    session = Session(clock=RealClock())
    session.load(character)
    interp = toolkit.make_interp(session)
    host = _make_host(interp, time_limit)
    loop = HeadlessLoop(host)
    interp.context.view = loop  # olga::stats reports the headless loop
    start(host, loop.stop)
    try:
        loop.run(until=max_time)
    finally:
        log.info("stopping: %d requests handled, latency %s", host.handled,
                 host.latency_figures())
        host.close()
    return interp.exit_code or 0


# ---------------------------------------------------------------------------- olga send


def configure_send(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("script", nargs="?", help="Tcl to evaluate in the client's interpreter")
    parser.add_argument("--bml", metavar="FILE", help="send a BML block (a file; - for stdin)")
    parser.add_argument("--say-file", metavar="FILE",
                        help="say the text of a file of yours (UTF-8; - for stdin), as olga say "
                             "--text-file reads it; a text over one request line of the server "
                             "(1 MiB unless olga serve --max-line says else) goes in parts cut "
                             "at sentence ends")
    parser.add_argument("--voice", help="with --say-file: the voice (olga::say -voice)")
    parser.add_argument("--rate", type=int, help="with --say-file: words per minute")
    parser.add_argument("--ssml", action="store_true", help="with --say-file: the text is SSML")
    parser.add_argument("--port", type=int, default=DEFAULT_PORT)
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--token", default=None,
                        help="the token (default: read from the runtime folder; a token beginning "
                             "with - goes as --token=VALUE)")
    parser.add_argument("--wait", action="store_true",
                        help="wait until the speech (or the BML block) has ended")
    parser.add_argument("--events", type=float, default=None, metavar="S",
                        help="print the events (JSON lines) for S seconds after the reply")


def main_send(args) -> int:
    import json
    import time

    from olga.client import Agent, AgentError, read_text_file

    given = [args.script is not None, args.bml is not None, args.say_file is not None]
    if sum(given) != 1:
        raise OlgaError("give a Tcl script, --bml FILE or --say-file FILE (one of them)")
    say_options = {"voice": args.voice, "rate": args.rate, "ssml": args.ssml}
    if args.say_file is None and any(v not in (None, False) for v in say_options.values()):
        raise OlgaError("--voice, --rate and --ssml go with --say-file (in a script: "
                        "olga::say TEXT -voice V -rate R)")
    if args.bml is not None:
        try:
            xml = sys.stdin.read() if args.bml == "-" else Path(args.bml).read_text("utf-8")
        except OSError as exc:
            raise OlgaError(f"{args.bml}: {exc.strerror}") from None
        except UnicodeDecodeError as exc:
            raise OlgaError(f"{args.bml}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    if args.say_file is not None:  # a bad file is named before any connection is made
        text = read_text_file(args.say_file)
    events = "all" if args.events else ("speech", "bml")
    try:
        agent = Agent(args.port, args.host, token=args.token, events=events)
    except AgentError as exc:
        raise OlgaError(str(exc)) from None
    status = 0
    with agent:
        try:
            if args.bml is not None:
                result = agent.bml(xml, wait=args.wait)
                print(json.dumps(result))
            elif args.say_file is not None:
                print(agent.say(text, wait=args.wait, **say_options))
            else:
                reply = agent.request(tcl=args.script)
                sys.stdout.write(reply.get("output", ""))
                result = agent.result(reply)
                if result:
                    print(result)
                if args.wait:
                    while agent.run_tcl("olga::saying") == "1":
                        time.sleep(0.05)
        except AgentError as exc:
            print(exc.errorinfo, file=sys.stderr)
            status = 1
        if args.events:
            for event in agent.events(timeout=args.events):
                print(json.dumps(event), flush=True)
    return status
