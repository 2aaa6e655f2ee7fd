"""The embedded interpreter and the one command table (olga.tclbridge)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from olga import paths
from olga.errors import OlgaError
from olga.tclbridge import (
    Arg,
    CommandTable,
    Interp,
    TclError,
    parse_spec,
    quote,
    render_markdown,
    standard_markdown,
)


def make_table():
    table = CommandTable()

    @table.command("olga::param", "name ?value?")
    def param(ctx, name: str, value: float | None = None):
        """Get or set."""
        return {"name": name, "value": value}

    @table.command("olga::traj", "name keys ?-interp linear|smooth|step? ?-force?")
    def traj(ctx, name: str, keys: list[float], interp: str = "linear", force: bool = False):
        return [name, keys, interp, force]

    @table.command("olga::traj -cancel", "name")
    def traj_cancel(ctx, name: str):
        return f"cancelled {name}"

    @table.command("olga::thing load", "path")
    def thing_load(ctx, path: str):
        return path

    @table.command("olga::thing info")
    def thing_info(ctx):
        return 3

    @table.command("olga::sum", "?n ...?")
    def total(ctx, n: list[int]):
        return sum(n)

    @table.command("olga::img", "-o file ?-width w?")
    def img(ctx, o: str, width: int = 10):
        return [o, width]

    @table.command("olga::fail", "how")
    def fail(ctx, how: str):
        if how == "olga":
            raise OlgaError("character 'x' has no parameter 'y'")
        raise KeyError("oops")

    return table


@pytest.fixture(scope="module")
def interp():
    it = Interp(make_table())
    out = []
    it.write = lambda chan, text: out.append((chan, text))
    it.out = out
    return it


def test_parse_spec():
    args = parse_spec("name ?value? ?-interp a|b? ?-force? ?rest ...?")
    assert args == (
        Arg("name", "required", "name"),
        Arg("value", "optional", "value"),
        Arg("interp", "option", "-interp", ("a", "b"), "a|b"),
        Arg("force", "flag", "-force"),
        Arg("rest", "rest", "rest"),
    )
    with pytest.raises(ValueError):
        parse_spec("?a ...? b")


def test_spec_words_must_match_the_function():
    table = CommandTable()
    with pytest.raises(ValueError, match="spec word 'value'"):
        table.add("olga::x", "name value", lambda ctx, name: None)


def test_wrong_args_read_like_tcl(interp):
    r = interp.evaluate("olga::param")
    assert r.code == 1
    assert r.result == 'wrong # args: should be "olga::param name ?value?"'
    assert r.errorcode == "TCL WRONGARGS"
    assert r.errorinfo.startswith(r.result + '\n    while executing\n"olga::param"')
    assert interp.evaluate("olga::param a 1 2").result == r.result


def test_conversions(interp):
    assert interp.eval("olga::param jaw") == "name jaw value {}"
    assert interp.eval("dict get [olga::param jaw 1e1] value") == "10.0"
    r = interp.evaluate("olga::param jaw abc")
    assert r.result == 'expected floating-point number but got "abc"'
    assert interp.eval("olga::sum 1 2 3") == "6"
    assert interp.evaluate("olga::sum 1 x").result == 'expected integer but got "x"'
    assert interp.eval("olga::param jaw -5") == "name jaw value -5.0"  # a number, not an option


def test_options(interp):
    assert interp.eval("olga::traj jaw {0 1 2 3}") == "jaw {0.0 1.0 2.0 3.0} linear 0"
    assert interp.eval("olga::traj jaw {0 1} -interp smooth -force") == "jaw {0.0 1.0} smooth 1"
    assert interp.eval("olga::traj -interp step jaw {0 1}") == "jaw {0.0 1.0} step 0"
    assert interp.eval("olga::traj jaw {0 1} -int step") == "jaw {0.0 1.0} step 0"  # prefix
    r = interp.evaluate("olga::traj jaw {0 1} -intrp smooth")
    assert r.result == 'bad option "-intrp": must be -interp or -force'
    r = interp.evaluate("olga::traj jaw {0 1} -interp cubic")
    assert r.result == 'bad interp "cubic": must be linear, smooth, or step'
    r = interp.evaluate("olga::traj jaw {0 1} -interp")
    assert r.result == 'value for "-interp" missing'
    r = interp.evaluate("olga::traj jaw {0 {1}")
    assert r.code == 1  # Tcl's own parse error of the script
    assert interp.evaluate("olga::traj jaw \"0 \\{1\"").result == "unmatched open brace in list"
    assert interp.eval("olga::img -o a.png") == "a.png 10"
    assert interp.evaluate("olga::img -width 3").result.startswith("wrong # args")


def test_subcommands_and_forms(interp):
    assert interp.eval("olga::thing info") == "3"
    assert interp.eval("olga::thing lo x.glb") == "x.glb"  # unique prefix
    r = interp.evaluate("olga::thing save")
    assert r.result == 'unknown or ambiguous subcommand "save": must be info or load'
    r = interp.evaluate("olga::thing")
    assert r.result == 'wrong # args: should be "olga::thing subcommand ?arg ...?"'
    r = interp.evaluate("olga::thing load")
    assert r.result == 'wrong # args: should be "olga::thing load path"'
    assert interp.eval("olga::traj -cancel jaw") == "cancelled jaw"


def test_python_exceptions_become_tcl_errors(interp):
    r = interp.evaluate("olga::fail olga")
    assert r.result == "character 'x' has no parameter 'y'"
    assert r.errorcode == "OLGA OlgaError"
    r = interp.evaluate("proc f {} {olga::fail bug}; f")
    assert r.result == "KeyError: 'oops'"
    assert "Traceback" in r.errorinfo and 'raise KeyError("oops")' in r.errorinfo
    assert '(procedure "f" line 1)' in r.errorinfo
    with pytest.raises(TclError) as info:
        interp.eval("olga::fail olga")
    assert "while executing" in info.value.errorinfo
    assert interp.eval("catch {olga::fail olga} m; set m") == "character 'x' has no parameter 'y'"


def test_puts_is_captured(interp):
    interp.out.clear()
    interp.eval('puts hello; puts -nonewline stderr "no newline"; puts stdout [expr {1+1}]')
    assert interp.out == [("stdout", "hello\n"), ("stderr", "no newline"), ("stdout", "2\n")]
    assert interp.evaluate("puts a b c d").result.startswith("wrong # args")


def test_exit_stops_without_killing():
    it = Interp(make_table())
    codes = []
    it.on_exit.append(codes.append)
    r = it.evaluate("set x 1; exit 3; set x 2")
    assert it.exit_code == 3 and codes == [3]
    assert r.code == 1 and it.eval("set x") == "1"


def test_help_from_the_table(interp):
    text = interp.eval("olga::help")
    assert "olga::param name ?value?" in text and "Get or set." in text
    assert interp.eval("olga::help param").startswith("olga::param name ?value?\n    Get or set.")
    assert "olga::thing load path" in interp.eval("olga::help thing")
    assert interp.evaluate("olga::help nothing").code == 1
    interp.eval('olga::doc olga::wave "?-arm left|right?" {Wave a hand.}')
    assert "olga::wave ?-arm left|right?" in interp.eval("olga::help wave")


def test_quote_round_trip(interp):
    for word in ["a b", "x{", "}{", "a\nb", "$x[y]", "back\\slash", "#c", "tab\tx", "", "{}"]:
        assert interp.eval("lindex [list " + quote(word) + "] 0") == word


def test_info_complete(interp):
    assert interp.complete("set a 1")
    assert not interp.complete("proc f {} {")


def test_markdown_lists_every_row():
    md = render_markdown(make_table())
    assert "### `olga::traj name keys ?-interp linear|smooth|step? ?-force?`" in md
    assert "| `olga::param name ?value?` | Get or set. |" in md


def test_committed_command_doc_is_up_to_date():
    committed = (paths.DOCS / "tcl-commands.md").read_text(encoding="utf-8")
    assert committed == standard_markdown(), (
        "docs/tcl-commands.md is out of date: run  .venv/bin/python -m olga.tclbridge --write-docs")


def test_import_olga_loads_no_tk_or_gl():
    code = ("import sys, olga, olga.tclbridge, olga.commands, olga.session, olga.anim.mixer; "
            "print(sorted(m for m in ('tkinter', '_tkinter', 'OpenGL') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
