"""The Tcl argument fuzzer: every command of a command table, with arguments made from its spec.

For each row of the table (Python commands and the Tcl procedures documented with
``olga::doc``) a baseline call is made from its argument spec (a plausible value for each
required word), then variants: each argument word and each option value replaced by each of
:data:`HOSTILE` (NaN, infinities, 1e308, huge integers, words, the empty string, unicode, lists,
unbalanced braces, a long string), no arguments, an extra argument, an unknown option, an
option without its value.

Each call runs in a worker process (:func:`worker`) so that a hang is caught: the parent
(:func:`run`) gives each call ``timeout`` seconds of CPU time (or ten times that of wall-clock
time, whatever the load), kills a worker that overruns and goes on with the next call in a new
one.  The outcome of a call is

- ``ok`` / ``error``: a result, or a Tcl error with a message;
- ``traceback``: an error carrying a Python traceback (a bug in a command);
- ``foreign``: a Python exception out of the interpreter itself;
- ``state``: an error that changed the session (mixer channels, base values, layers, camera,
  targets, scheduled scripts, idle life, the character, the command table) or the edited model;
- ``accepted``: a number argument given NaN, an infinity, a huge value or not a number at all,
  and the command succeeded;
- ``hang``: no answer within the timeout.
"""

from __future__ import annotations

import json
import os
import select
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: hostile values for any argument word
HOSTILE = ["nan", "NaN", "inf", "-inf", "Infinity", "1e308", "-1e308", "1e400", "1e13",
           "99999999999999999999999999", "1000000000", "-1", "0", "abc", "", "\u00e9\u4e2d\U0001f600",
           "1 2", "nan nan nan", "{", "[exit 7]", "$x", "x" * 2000, "0x7fffffffffffffff", "\u0663"]
#: the ones a number argument must refuse (besides the empty string and lists)
NOT_A_NUMBER = {"nan", "NaN", "inf", "-inf", "Infinity", "1e308", "-1e308", "1e400", "1e13",
                "99999999999999999999999999", "abc", "", "\u00e9\u4e2d\U0001f600", "1 2",
                "nan nan nan", "{", "[exit 7]", "$x", "x" * 2000, "\u0663"}

#: spec words (metavariables) of Tcl procedures that stand for numbers
NUMERIC_WORDS = {"s", "seconds", "deg", "n", "e", "f", "share", "percent", "fraction", "mm",
                 "pixels", "P", "value", "effort", "factor", "yaw", "pitch", "dx", "dy", "delay",
                 "id", "r", "p", "x", "y", "radius", "amount", "weight", "strength"}

#: plausible values of argument words, by name
BASELINE = {
    "name": "jaw_rotation", "path": "fuzz.glb", "file": "fuzz.png", "o": "fuzz.png",
    "script": "set ::fuzz 1", "text": "hello", "layer": "gesture", "keys": "0.2 5",
    "target": "left", "xyz": "10 20 30", "values": "jaw_rotation 5", "steps": "0.1 {set ::fuzz 1}",
    "arglist": "-a 2", "defaults": "-a 1", "pattern": "jaw*", "offsets": "jaw_rotation 3",
    "usage": "?x?", "help": "help text", "command": "olga::param", "effort": "0.5",
    "state": "on", "params": "jaw_rotation", "dict": "m1 {set ::fuzz 1}", "seconds": "0.5",
}


def _arg_type(row, arg):
    """``"number"``, ``"numbers"`` (a list of them), ``"flag"`` or ``"text"``."""
    if arg.kind == "flag":
        return "flag"
    if arg.choices:
        return "text"
    if row.func is not None:
        import typing

        from olga.tclbridge import _hints, _unwrap_optional

        tp = _unwrap_optional(_hints(row.func).get(arg.name, str))
        if typing.get_origin(tp) is typing.Annotated:
            tp = typing.get_args(tp)[0]
        if tp in (float, int):
            return "number"
        if typing.get_origin(tp) is list and typing.get_args(tp) and typing.get_args(tp)[0] in (float, int):
            return "numbers"
        return "text"
    word = arg.metavar if arg.kind in ("option", "reqoption") else arg.word
    return "number" if word in NUMERIC_WORDS or arg.name in NUMERIC_WORDS else "text"


def _baseline(row, arg, kind: str) -> str:
    if arg.choices:
        return arg.choices[-1] if arg.choices[-1] != "auto" else arg.choices[0]
    if arg.name in BASELINE:
        return BASELINE[arg.name]
    return {"number": "1", "numbers": "1 2 3"}.get(kind, "x")


#: the hostile values of the quick run (the test suite); the full run uses all of HOSTILE
QUICK = ["nan", "inf", "1e308", "99999999999999999999999999", "abc", "", "\u00e9\u4e2d\U0001f600",
         "1 2", "{"]


#: variants of the quick run (besides every row's baseline), sampled with a fixed seed
QUICK_SAMPLE = {"toolkit": 700, "editor": 350}


def cases(table, which: str = "toolkit", quick: bool = False) -> list[tuple[str, list[str], str]]:
    """``(row name, words, "number"|"any")``: the calls to make (the words start with the
    command's name); the last item says whether the variant put a hostile value into a number
    argument.  ``which="editor"``: only the editor's own rows (the toolkit's are fuzzed with
    ``which="toolkit"``)."""
    hostile = QUICK if quick else HOSTILE
    out = []
    first = []  # the baseline call of each row: always made
    for row in table:
        if which == "editor" and not (row.name.startswith("olga::edit") or
                                      row.name == "olga::character load"):
            continue
        prefix = row.name.split()
        slots = []  # (index in the words, type)
        words: list[str] = list(prefix)
        for arg in row.args:
            kind = _arg_type(row, arg)
            if arg.kind == "required":
                slots.append((len(words), kind))
                words.append(_baseline(row, arg, kind))
            elif arg.kind == "reqoption":
                words.append(arg.word)
                slots.append((len(words), kind))
                words.append(_baseline(row, arg, kind))
        first.append(len(out))
        out.append((row.name, words, "any"))
        out.append((row.name, list(prefix), "any"))
        out.append((row.name, [*words, "extra", "words"], "any"))
        if any(a.kind in ("option", "flag", "reqoption") for a in row.args):
            out.append((row.name, [*words, "-nosuch", "1"], "any"))
        for index, kind in slots:
            for value in hostile:
                variant = list(words)
                variant[index] = value
                out.append((row.name, variant, _hostile_kind(kind, value)))
        for arg in row.args:
            kind = _arg_type(row, arg)
            if arg.kind == "optional":
                for value in hostile:
                    out.append((row.name, [*words, value], _hostile_kind(kind, value)))
            elif arg.kind == "option":
                out.append((row.name, [*words, arg.word], "any"))
                for value in hostile:
                    hostile_kind = _hostile_kind(kind, value)
                    if (row.name, arg.word, value) in EMPTY_MEANS_DEFAULT:
                        hostile_kind = "any"
                    out.append((row.name, [*words, arg.word, value], hostile_kind))
            elif arg.kind == "flag":
                out.append((row.name, [*words, arg.word], "any"))
            elif arg.kind == "rest":
                for value in hostile[:8]:
                    out.append((row.name, [*words, value, value], "any"))
    if quick:  # the suite's run: every row's baseline and a seeded sample of the variants
        import random

        keep = set(first) | set(random.Random(11).sample(range(len(out)), QUICK_SAMPLE[which]))
        out = [case for i, case in enumerate(out) if i in keep]
    return out


#: options documented to take the empty string as "the default" (olga::stroke -rest {}: back
#: to where the parameter was set before)
EMPTY_MEANS_DEFAULT = {("olga::stroke", "-rest", "")}


def _hostile_kind(kind: str, value: str) -> str:
    if kind == "number" and value in NOT_A_NUMBER:
        return "number"
    if kind == "numbers" and value in NOT_A_NUMBER - {"1 2", ""}:  # "": the empty list
        return "number"
    return "any"


# ---------------------------------------------------------------------------- the worker


def toolkit_setup(folder: Path):
    """An interpreter on the test humanoid (arms, gaze, face) with a camera, in ``folder``."""
    sys.path.insert(0, str(HERE))
    from rigs import humanoid
    from tclhelp import headless_interp

    from olga import charfile

    character = humanoid()
    charfile.save(character, folder / "fuzz.glb")
    interp = headless_interp(character)
    interp.eval("olga::camera preset face")
    return interp


def toolkit_state(interp) -> str:
    from olga.anim import idle
    from olga.anim.commands import targets

    s = interp.session
    m = s.mixer
    return repr((
        id(s.character), str(s.path),
        sorted((c.param, c.layer.name, c.mode, c.kind, c.id) for c in m.channels()),
        sorted(m.base.items()),
        sorted((lay.name, lay.priority, sorted(lay.owns)) for lay in m.layers.values()),
        repr(s.camera.as_dict()) if s.camera is not None else None,
        sorted(targets(s).items()), s.pending(), idle.active(s),
        [id(r) for r in interp.table],
    ))


def editor_setup(folder: Path):
    sys.path.insert(0, str(HERE))
    from rigs import humanoid

    from editor.commands import make_interp
    from editor.model import EditorSession
    from olga import charfile

    charfile.save(humanoid(), folder / "fuzz.glb")
    editor = EditorSession.open(folder / "fuzz.glb")
    interp = make_interp(editor)
    interp.write = lambda chan, text: None
    interp.eval("olga::edit::param create fuzzp; olga::edit::select part head; "
                "olga::edit::deformator add translation")
    return interp


def editor_state(interp) -> str:
    from olga import charfile

    e = interp.context.editor
    if e is None:
        return "none"
    return repr((charfile.to_bytes(e.character), e.selection.tobytes(), e.current_param,
                 e.current_def, len(e.undo_stack), toolkit_state_of_session(interp)))


def toolkit_state_of_session(interp) -> str:
    s = interp.context.session
    if s is None:
        return ""
    m = s.mixer
    return repr((sorted((c.param, c.layer.name, c.mode, c.id) for c in m.channels()),
                 sorted(m.base.items()),
                 sorted((lay.name, lay.priority, sorted(lay.owns)) for lay in m.layers.values())))


SETUPS = {"toolkit": (toolkit_setup, toolkit_state), "editor": (editor_setup, editor_state)}


def table_of(interp):
    return interp.table


def worker(which: str, folder: str, start: int, quick: bool = False, extra: str = "",
           only: str = "", limit: int = 0) -> None:
    """Run the calls from ``start`` on, one JSON line per call on stdout (first the number of
    calls).  ``extra``: a Tcl script run after the setup; ``only``: fuzz the rows whose name
    starts with it."""
    from olga.tclbridge import quote

    setup, state = SETUPS[which]
    reset = "olga::reset; olga::camera preset face" if which == "toolkit" else None
    os.chdir(folder)
    interp = setup(Path(folder))
    interp.write = lambda chan, text: None
    if extra:
        interp.eval(extra)
    all_cases = [c for c in cases(interp.table, which, quick) if c[0].startswith(only)]
    all_cases = all_cases[:limit] if limit else all_cases
    emit = sys.__stdout__
    emit.write(json.dumps([-1, "total", len(all_cases)]) + "\n")
    for i in range(start, len(all_cases)):
        name, words, kind = all_cases[i]
        emit.write(json.dumps([i, "start", " ".join(words)]) + "\n")
        emit.flush()
        before = state(interp)
        t0 = time.perf_counter()
        try:
            r = interp.evaluate(" ".join(quote(w) for w in words))
        except Exception as exc:  # noqa: BLE001 - what the fuzzer looks for
            outcome, detail = "foreign", f"{type(exc).__name__}: {exc}"
        else:
            if r.code == 1:
                detail = r.result[:300]
                if r.errorcode.startswith("PYTHON") or "(Python traceback of" in r.errorinfo:
                    outcome = "traceback"
                elif not r.result.strip():
                    outcome, detail = "traceback", "an error without a message"
                elif state(interp) != before:
                    outcome = "state"
                else:
                    outcome = "error"
            else:
                outcome, detail = ("accepted" if kind == "number" else "ok"), r.result[:200]
                if reset is not None:  # back to the start, so the next call sees the same stage
                    interp.evaluate(reset)
        emit.write(json.dumps([i, outcome, detail, time.perf_counter() - t0]) + "\n")
        emit.flush()
        if interp.exit_code is not None:  # a script ran `exit`: a fresh interpreter
            emit.write(json.dumps([i, "restart"]) + "\n")
            emit.flush()
            return


def run(which: str, folder: Path, timeout: float = 10.0, quick: bool = False, extra: str = "",
        only: str = "", limit: int = 0) -> dict:
    """Every call of :func:`cases` for ``which`` (``toolkit`` or ``editor``) through workers;
    ``{"cases": n, "counts": {outcome: n}, "problems": [(words, outcome, detail)]}``."""
    counts: dict[str, int] = {}
    seconds: dict[str, float] = {}
    problems = []
    start, total = 0, None
    names = None
    while total is None or start < total:
        proc = subprocess.Popen(
            [sys.executable, "-c", f"import sys; sys.path.insert(0, {str(HERE)!r}); import argfuzz; "
                                   f"argfuzz.worker({which!r}, {str(folder)!r}, {start}, {quick}, "
                                   f"{extra!r}, {only!r}, {limit})"],
            stdout=subprocess.PIPE, stderr=open(folder / "worker.err", "w"), bufsize=0)
        pending = b""  # bytes read but not yet a whole line (select sees only the pipe)
        names = names if names is not None else {}
        current, deadline = None, time.monotonic() + 600.0  # start-up may be slow under load
        done_current = True
        cpu0 = 0.0
        try:
            while True:
                ready = b"\n" in pending
                if not ready:
                    ready = bool(select.select([proc.stdout], [], [], 0.5)[0])
                    if ready:
                        chunk = os.read(proc.stdout.fileno(), 1 << 16)
                        pending += chunk
                        if chunk:
                            continue  # (an empty read: the pipe closed, handled below)
                if not ready:
                    # A hang is a call that keeps the CPU busy for `timeout` seconds (or waits
                    # ten times that): CPU time, so that a machine busy with other work (a
                    # starved worker) is not taken for a hang.
                    busy = _cpu_seconds(proc.pid) - cpu0
                    waiting = current is None or done_current  # starting up, or between calls
                    if time.monotonic() < deadline and (waiting or busy < timeout):
                        continue
                    if waiting:
                        raise RuntimeError(f"the {which} fuzz worker stopped answering: "
                                           + (folder / "worker.err").read_text()[-2000:])
                    counts["hang"] = counts.get("hang", 0) + 1
                    problems.append((names[current], "hang", f"no answer after {busy:.0f} s of "
                                                             "CPU time"))
                    start = current + 1
                    break
                if b"\n" in pending:
                    line, pending = pending.split(b"\n", 1)
                    line = line.decode()
                else:  # the pipe closed: the worker ended
                    line = ""
                if not line:  # the worker ended
                    if current is None:
                        raise RuntimeError(f"the {which} fuzz worker failed to start: "
                                           + (folder / "worker.err").read_text()[-2000:])
                    start = current + 1
                    if current is not None and not done_current:
                        counts["foreign"] = counts.get("foreign", 0) + 1
                        problems.append((names[current], "foreign", "the worker died"))
                    break
                i, outcome, *detail = json.loads(line)
                if outcome == "total":
                    total = detail[0]
                    if start >= total:
                        break
                    continue
                if outcome == "start":
                    names[i] = detail[0]
                    current, done_current = i, False
                    deadline = time.monotonic() + 10 * timeout
                    cpu0 = _cpu_seconds(proc.pid)
                    continue
                if outcome == "restart":
                    start = i + 1
                    break
                done_current = True
                deadline = time.monotonic() + 600.0
                counts[outcome] = counts.get(outcome, 0) + 1
                command = names[i].split(" -")[0].split(" ")[0]
                seconds[command] = seconds.get(command, 0.0) + (detail[1] if len(detail) > 1 else 0)
                if outcome not in ("ok", "error"):
                    problems.append((names[i], outcome, detail[0] if detail else ""))
                if i == total - 1:
                    start = total
        finally:
            proc.kill()
            proc.wait()
    return {"cases": total, "counts": counts, "problems": problems, "seconds": seconds}


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far (Linux /proc)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return 0.0


if __name__ == "__main__":  # figures for docs/reliability.md: python tests/argfuzz.py toolkit
    import tempfile

    for which in [a for a in sys.argv[1:] if not a.startswith("--")] or ["toolkit", "editor"]:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            result = run(which, Path(tmp), quick="--quick" in sys.argv)
            print(f"{which}: {result['cases']} calls in {time.perf_counter() - t0:.1f} s: "
                  f"{result['counts']}")
            slow = sorted(result["seconds"].items(), key=lambda kv: -kv[1])[:8]
            print("  slowest commands (s):", ", ".join(f"{k} {v:.1f}" for k, v in slow))
            for words, outcome, detail in result["problems"]:
                print(f"  {outcome}: {words[:100]!r}: {detail[:160]}")
