"""One Tcl safe interpreter per client.

Each client of ``olga serve`` gets a child of the main interpreter made with
``interp create -safe``: pure Tcl (``expr list string dict proc namespace ...``) and, as its
only other commands, aliases to the rows of the one command table (``olga::say``,
``olga::traj``, ``olga::lookat`` ...), called with a context of its own.  On top of what a safe
interpreter already hides (``exec open file glob source load cd socket exit encoding pwd``),
these are hidden too: ``interp`` (no nested interpreters), ``after vwait update`` (no event
loop of its own: timing goes through ``olga::at`` on the animation clock), every channel
command (``chan gets read close ...``: a safe interpreter could still make pipes), ``pid``;
``info script|nameofexecutable|library|loaded|sharedlibextension`` and ``package`` beyond the
packages already there (``Tcl``, ``olga``) are refused.  ``puts`` to stdout/stderr goes back
to the client (in the reply, or as an ``output`` event).

Rows that read or write files (an argument named ``path``, ``file``, ``-o`` ...:
``olga::character load|save``, ``olga::render``, ``olga::timeline save``) are not aliased.
Scripts given to commands (``olga::at delay script``, ``olga::say -command|-mark|-marks``) are
wrapped so that they run in the client's own interpreter whoever fires them, never in the main
one; if the client has gone they do nothing.

The gesture and expression templates (``tcl/olga.tcl``, ``tcl/lib/*.tcl``) are read by the
server and evaluated in each child, so a client's gesture procedures, and anything it renames
or redefines, live in its own interpreter only.

Each evaluation runs under a time limit (``interp limit ... time``, default 1 s of the
client's own Tcl; time spent inside the toolkit's commands, such as the first inverse
kinematics of a gesture, moves the limit on): a ``while 1 {}`` ends with "time limit
exceeded" instead of stopping the animation.
"""

from __future__ import annotations

import dataclasses
import functools
import hmac
import secrets
import time
from collections.abc import Callable
from pathlib import Path

from olga.errors import OlgaError
from olga.tclbridge import WRAPPER, Interp, Result, TclArgError, puts_proc, quote
from olga.tclbridge.interp import dispatcher

#: words of a safe interpreter hidden from clients on top of Tcl's own safe set
HIDE = ("interp", "after", "vwait", "update", "pid", "chan", "close", "eof", "fblocked",
        "fcopy", "fileevent", "flush", "gets", "read", "seek", "tell", "puts", "info", "package")
#: ``info`` subcommands a client may not call (they show the server's files)
INFO_REFUSED = ("script", "nameofexecutable", "library", "loaded", "sharedlibextension")
#: argument names of rows that touch files: such rows are not given to clients
FILE_ARGS = frozenset({"path", "file", "o", "out", "output", "dir", "directory", "folder",
                       "filename"})
#: argument words whose values are Tcl scripts run later (``olga::at delay script``,
#: ``olga::say -command|-mark|-marks``)
SCRIPT_WORDS = ("script", "-script", "-command", "-mark")
#: default time limit of one evaluation (seconds; the first gesture of a kind computes its
#: inverse kinematics, which takes a while on a loaded machine)
TIME_LIMIT = 1.0
#: at most this much (s) of the toolkit's own commands' time moves the limit on, per evaluation
MAX_EXTEND = 10.0

MASTER_SETUP = r"""
namespace eval ::olga::_srv {}
proc ::olga::_srv::Eval {child ms script} {
    # evaluate in a client's interpreter under a time limit (unless one is running already)
    set limited 0
    if {$ms > 0 && [interp limit $child time -seconds] eq ""} {
        set t [expr {[clock milliseconds] + $ms}]
        interp limit $child time -seconds [expr {$t / 1000}] -milliseconds [expr {$t % 1000}]
        set limited 1
    }
    set code [catch {interp eval $child $script} result opts]
    if {$limited} {
        interp limit $child time -seconds {} -milliseconds {}
    }
    if {$code == 1} {
        return [list 1 $result [dict get $opts -errorinfo] [dict get $opts -errorcode]]
    }
    return [list $code $result {} {}]
}
proc ::olga::_srv::Extend {child ms} {
    # move a running time limit on by ms (the time spent in the toolkit's own commands)
    set s [interp limit $child time -seconds]
    if {$s ne ""} {
        set t [expr {$s * 1000 + [interp limit $child time -milliseconds] + $ms}]
        interp limit $child time -seconds [expr {$t / 1000}] -milliseconds [expr {$t % 1000}]
    }
}
proc ::olga::_srv::Info {child args} {
    if {![llength $args]} {
        return -code error -errorcode {TCL WRONGARGS} \
            {wrong # args: should be "info subcommand ?arg ...?"}
    }
    set sub [lindex $args 0]
    set names [dict keys [namespace ensemble configure ::info -map]]
    if {$sub ni $names} {
        set found {}
        foreach n $names {
            if {[string equal -length [string length $sub] $sub $n]} {lappend found $n}
        }
        if {[llength $found] == 1} {set sub [lindex $found 0]}
    }
    if {$sub in {@REFUSED@}} {
        return -code error -errorcode {OLGA NotAllowed} \
            "info $sub: not allowed in a client's interpreter"
    }
    tailcall interp invokehidden $child info $sub {*}[lrange $args 1 end]
}
proc ::olga::_srv::Package {child args} {
    set sub [lindex $args 0]
    switch -- $sub {
        require {
            set rest [lrange $args 1 end]
            if {[lindex $rest 0] eq "-exact"} {set rest [lrange $rest 1 end]}
            set name [lindex $rest 0]
            if {[catch {interp invokehidden $child package present $name}]} {
                return -code error -errorcode {OLGA NotAllowed} \
                    "package require $name: a client can use only the packages already loaded\
 ([join [interp invokehidden $child package names] {, }])"
            }
            tailcall interp invokehidden $child package {*}$args
        }
        present - provide - vcompare - vsatisfies - names - versions - prefer {
            tailcall interp invokehidden $child package {*}$args
        }
        default {
            return -code error -errorcode {OLGA NotAllowed} \
                "package $sub: not allowed in a client's interpreter (require, present,\
 provide, names, versions, vcompare, vsatisfies are)"
        }
    }
}
""".replace("@REFUSED@", " ".join(INFO_REFUSED))

CHILD_SETUP = r"""
namespace eval ::olga {namespace eval _py {}}
""" + puts_proc(r"""
    return -code error -errorcode [list TCL LOOKUP CHANNEL $chan] \
        "can not find channel named \"$chan\""
""")

_TAIL = '\n    invoked from within\n"interp eval $child $script"'


#: options that name files to read (``olga::say -audio FILE -textgrid FILE -textfile FILE``):
#: refused for clients, the rest of the command stays (a client's own text file:
#: ``olga.client.Agent.say_file``)
FILE_OPTIONS = frozenset({"audio", "textgrid", "textfile"}) | FILE_ARGS


def touches_files(row) -> bool:
    """Whether a row of the table reads or writes files through a positional argument (then
    clients do not get it; file options are refused one by one: :func:`file_options`)."""
    return any(a.name in FILE_ARGS for a in row.args
               if a.kind in ("required", "optional", "rest", "reqoption"))


def file_options(row) -> list:
    return [a for a in row.args if a.kind in ("option", "reqoption") and a.name in FILE_OPTIONS]


def _refuse_files(func, options):
    names = {a.name: a.word for a in options}

    @functools.wraps(func)
    def call(ctx, **kw):
        for name, word in names.items():
            if kw.get(name) is not None:
                raise OlgaError(f"{word}: a client of olga serve cannot name files on the "
                                "server")
        return func(ctx, **kw)

    return call


def script_wrapper(cid: int, seal: str, script: str) -> str:
    """``script`` as a script that runs in client ``cid``'s interpreter wherever it is
    evaluated: in the main interpreter, in the client's, or in another client's (the speech
    runs a request's ``-command`` with the context of whoever spoke last).  ``seal`` is the
    client's secret: a client cannot forge a script that runs in another one."""
    return f"::olga::_srv::run {cid} {seal} {quote(script)}"


def _script_args(row) -> tuple[list[str], bool]:
    names = [a.name for a in row.args if a.word in SCRIPT_WORDS]
    return names, any(a.word == "-marks" for a in row.args)


def _wrap(func, cid: int, seal: str, names, marks_too: bool):
    @functools.wraps(func)
    def call(ctx, **kw):
        for name in names:
            if isinstance(kw.get(name), str):
                kw[name] = script_wrapper(cid, seal, kw[name])
        marks = kw.get("marks") if marks_too else None
        if isinstance(marks, list):
            kw["marks"] = [m if i % 2 == 0 else script_wrapper(cid, seal, str(m))
                           for i, m in enumerate(marks)]
        return func(ctx, **kw)

    return call


def client_table(table, cid: int, seal: str):
    """The client's copy of ``table``: rows touching files left out, script arguments wrapped."""
    out = table.copy()
    out._rows = {}
    for row in table:
        if row.func is not None and touches_files(row):
            continue
        names, marks_too = _script_args(row) if row.func is not None else ([], False)
        if names or marks_too:
            row = dataclasses.replace(row, func=_wrap(row.func, cid, seal, names, marks_too))
        files = file_options(row) if row.func is not None else []
        if files:
            row = dataclasses.replace(row, func=_refuse_files(row.func, files))
        out._rows[row.name] = row
    return out


def read_templates() -> list[tuple[str, str]]:
    """``(name, text)`` of ``tcl/olga.tcl`` and ``tcl/lib/*.tcl`` (in the order olga.tcl
    sources them)."""
    from olga import paths

    root = Path(paths.TCL)
    files = [root / "olga.tcl"] + sorted((root / "lib").glob("*.tcl"))
    return [(f.name, f.read_text(encoding="utf-8")) for f in files]


class ClientInterp:
    """A client's safe interpreter, a child of ``master`` (an :class:`olga.tclbridge.Interp`).

    Quacks like an :class:`~olga.tclbridge.Interp` where the command rows need it
    (``table``, ``context``, ``splitlist``, ``evaluate``, ``background_error``), so that the
    table's functions and ``Context.run_script`` work on it unchanged.
    """

    def __init__(self, master: Interp, cid: int, templates=None, time_limit: float = TIME_LIMIT,
                 on_output=None, on_error=None, registry: Registry | None = None):
        self.master = master
        self.cid = cid
        self.name = f"olga_client_{cid}"
        self.time_limit = float(time_limit)
        self.seal = secrets.token_hex(16)
        self.table = client_table(master.table, cid, self.seal)
        self.exit_code = None
        self.background_errors = 0
        self.on_output = on_output or (lambda chan, text: None)
        self.on_error = on_error or (lambda text: None)
        #: output of ``puts`` during the request being run (None: none running)
        self.collect: list[str] | None = None
        #: the master's argument matching and dispatch, on this interpreter's table and context
        self._dispatchers: dict[str, Callable] = {}
        self._depth = 0  # evaluations running (nested through scheduled scripts)
        self._extended = 0  # ms the limit was moved on in the outermost one
        mctx = master.context
        self.context = type(mctx)(getattr(mctx, "session", None), self, getattr(mctx, "view", None))
        tk = self.tk = master.tk
        self.alive = True
        tk.call("interp", "create", "-safe", self.name)
        if registry is not None:  # its aliases find it while the templates load
            registry.clients[cid] = self
        try:
            self._setup(templates if templates is not None else read_templates())
        except BaseException:
            self.delete()
            if registry is not None:
                registry.clients.pop(cid, None)
            raise

    # ------------------------------------------------------------------ making it

    def _setup(self, templates) -> None:
        tk, name = self.tk, self.name
        for word in HIDE:
            tk.call("interp", "hide", name, word)
        tk.call("interp", "alias", name, "::info", "", "::olga::_srv::Info", name)
        tk.call("interp", "alias", name, "::package", "", "::olga::_srv::Package", name)
        self._raw_eval(CHILD_SETUP)
        tk.call("interp", "alias", name, "::olga::_py::write", "", "::olga::_srv::write",
                self.cid)
        tk.call("interp", "alias", name, "::olga::_srv::run", "", "::olga::_srv::runas",
                self.cid)
        for tcl_name in self.table.tcl_commands():
            namespace = ("::" + tcl_name.lstrip(":")).rsplit("::", 1)[0]
            if namespace:
                self._raw_eval(f"namespace eval {namespace} {{}}")
            key = tcl_name.replace("::", "_").strip("_")
            tk.call("interp", "alias", name, f"::olga::_py::{key}", "", "::olga::_srv::call",
                    self.cid, tcl_name)
            self._raw_eval(WRAPPER % {"name": "::" + tcl_name.lstrip(":"), "key": key})
        for fname, text in templates:
            r = self.evaluate(text, limit=False)
            if r.code == 1:
                raise OlgaError(f"loading {fname} into a client's interpreter: {r.result}")

    def _raw_eval(self, script: str) -> str:
        return str(self.tk.call("interp", "eval", self.name, script))

    def delete(self) -> None:
        if self.alive:
            self.alive = False
            try:
                self.tk.call("interp", "delete", self.name)
            except Exception:  # noqa: BLE001 - already gone
                pass

    # ------------------------------------------------------------------ calls from the child

    def dispatch(self, tcl_name: str, argv) -> tuple:
        fn = self._dispatchers.get(tcl_name)
        if fn is None:
            if tcl_name not in self.table.tcl_commands():
                return (1, f'invalid command name "{tcl_name}"', "TCL LOOKUP COMMAND", "")
            fn = self._dispatchers[tcl_name] = dispatcher(self, tcl_name)
        t0 = time.perf_counter()
        try:
            return fn(*argv)
        finally:
            # the limit is for the client's Tcl: time in the toolkit's commands (inverse
            # kinematics, synthesis) does not count against it
            # (at most MAX_EXTEND s per evaluation: a loop over slow commands still ends)
            ms = min(int((time.perf_counter() - t0) * 1000),
                     int(MAX_EXTEND * 1000) - self._extended)
            if ms > 0:
                self._extended += ms
                self.tk.call("::olga::_srv::Extend", self.name, ms)

    def write(self, chan: str, text: str) -> None:
        if self.collect is not None:
            self.collect.append(text)
        else:
            self.on_output(chan, text)

    # ------------------------------------------------------------------ evaluation

    def splitlist(self, s: str) -> list[str]:
        try:
            return [str(x) for x in self.tk.splitlist(s)]
        except Exception as exc:  # _tkinter.TclError
            raise TclArgError(str(exc)) from None

    def evaluate(self, script: str, limit: bool = True) -> Result:
        """Evaluate ``script`` at the child's global level under the time limit; never
        raises."""
        if not self.alive:
            return Result(1, "the client has gone", "", "OLGA Gone")
        ms = int(round(self.time_limit * 1000)) if limit else 0
        outer = self._depth == 0
        if outer:
            self._extended = 0
        self._depth += 1
        try:
            return self._evaluate(script, ms)
        finally:
            self._depth -= 1

    def _evaluate(self, script: str, ms: int) -> Result:
        # (eval, not call: a string back, whatever object the result is)
        out = self.tk.eval(f"::olga::_srv::Eval {self.name} {ms} {quote(script)}")
        status, result, info, errcode = (str(x) for x in self.tk.splitlist(out))
        code = int(status)
        if code == 1:
            if info.endswith(_TAIL):
                info = info[: -len(_TAIL)]
            if result in ("time limit exceeded", "limit exceeded"):
                result = (f"time limit exceeded: a client's script may run "
                          f"{self.time_limit:g} s at a time (use olga::at for later work)")
            return Result(1, result, info, errcode)
        return Result(code, result)

    def eval(self, script: str) -> str:
        from olga.tclbridge import TclError

        r = self.evaluate(script)
        if r.code == 1:
            raise TclError(r.result, r.errorinfo, r.errorcode)
        return r.result

    def run_later(self, script: str) -> None:
        """Run a script scheduled earlier (``olga::at``, speech marks): errors become the
        client's ``error`` events."""
        r = self.evaluate(script)
        if r.code == 1:
            self.background_error(r.errorinfo or r.result, "error in scheduled script")

    def background_error(self, errorinfo: str, what: str = "background error") -> str:
        self.background_errors += 1
        self.on_error(f"{what}: {errorinfo.rstrip()}")
        return ""


class Registry:
    """The clients' interpreters of one main interpreter, and the main interpreter's side of
    their aliases (``::olga::_srv::call|write|run|runas``)."""

    def __init__(self, master: Interp):
        self.master = master
        self.clients: dict[int, ClientInterp] = {}
        self.templates = read_templates()
        tk = master.tk
        tk.eval(MASTER_SETUP)
        tk.createcommand("::olga::_srv::call", self._call)
        tk.createcommand("::olga::_srv::write", self._write)
        tk.createcommand("::olga::_srv::run", self._run)
        tk.createcommand("::olga::_srv::runas", self._runas)

    def add(self, cid: int, **kw) -> ClientInterp:
        return ClientInterp(self.master, cid, self.templates, registry=self, **kw)

    def remove(self, cid: int) -> None:
        client = self.clients.pop(cid, None)
        if client is not None:
            client.delete()

    def close(self) -> None:
        for cid in list(self.clients):
            self.remove(cid)

    # -- the aliases' targets (called by Tcl with strings) --------------------------------------
    def _call(self, cid, tcl_name, *argv):
        client = self.clients.get(int(cid))
        if client is None:
            return (1, "the client has gone", "OLGA Gone", "")
        return client.dispatch(str(tcl_name), [str(a) for a in argv])

    def _write(self, cid, chan, text):
        client = self.clients.get(int(cid))
        if client is not None:
            client.write(str(chan), str(text))
        return ""

    def _run(self, cid, seal, script, *extra):
        try:
            client = self.clients.get(int(cid))
        except ValueError:
            return ""
        if client is None or not client.alive:
            return ""  # its scripts end with it
        if not hmac.compare_digest(str(seal).encode(), client.seal.encode()):
            return ""  # forged: not a script this server wrapped for that client
        words = " ".join(quote(str(e)) for e in extra)
        client.run_later(f"{script} {words}" if words else str(script))
        return ""

    def _runas(self, cid, given=None, seal=None, script=None, *extra):
        # in a client's interpreter: the named client's script if sealed for it, else nothing
        if script is None:
            return ""
        return self._run(given, seal, script, *extra)
