"""The console's logic, without widgets (olga.app.console.ConsoleModel)."""

from __future__ import annotations

import pytest

from olga import paths, toolkit
from olga.anim.clock import ManualClock
from olga.app.console import CONTINUE, PROMPT, ConsoleModel
from olga.session import Session


@pytest.fixture(scope="module")
def interp():
    s = Session(clock=ManualClock())
    s.load(paths.default_character())
    return toolkit.make_interp(s)


@pytest.fixture
def console(interp):
    out = []
    model = ConsoleModel(interp, sink=lambda kind, text: out.append((kind, text)))
    model.out = out
    return model


def shown(console, kinds=("stdout", "stderr", "result", "error")):
    return [(k, t) for k, t in console.out if k in kinds]


def test_result_and_puts(console):
    console.submit("puts hello; expr {6 * 7}")
    assert shown(console) == [("stdout", "hello\n"), ("result", "42\n")]
    console.out.clear()
    console.submit("puts stderr oops")
    assert shown(console) == [("stderr", "oops\n")]


def test_multi_line_input_waits_for_a_complete_command(console):
    assert console.submit("proc twice {x} {") is None
    assert console.prompt == CONTINUE
    assert console.submit("    expr {2 * $x}") is None
    assert console.submit("}") == "proc twice {x} {\n    expr {2 * $x}\n}"
    assert console.prompt == PROMPT
    console.out.clear()
    console.submit("twice 21")
    assert shown(console) == [("result", "42\n")]


def test_errors_show_error_info(console):
    console.submit("proc f {} {olga::param}")
    console.out.clear()
    console.submit("f")
    [(kind, text)] = shown(console)
    assert kind == "error"
    assert text.startswith('wrong # args: should be "olga::param name ?value?"')
    assert '(procedure "f" line 1)' in text


def test_history_walks_back_and_forth(console):
    for cmd in ("set a 1", "set b 2", "set b 2", "set c 3"):
        console.submit(cmd)
    assert console.history[-3:] == ["set a 1", "set b 2", "set c 3"]  # no repeats
    assert console.previous("typing") == "set c 3"
    assert console.previous() == "set b 2"
    assert console.next() == "set c 3"
    assert console.next() == "typing"  # back to what was being typed
    assert "set c 3" in console.interp.eval("history info 2")  # Tcl's history too


def test_cancel_drops_an_incomplete_command(console):
    console.submit("foreach x {1 2} {")
    console.cancel()
    assert console.prompt == PROMPT
    console.out.clear()
    console.submit("set x done")
    assert shown(console) == [("result", "done\n")]


def test_commands_move_the_character(console):
    console.submit("olga::param jaw_rotation 12")
    assert console.interp.context.session.value("jaw_rotation") == 12


def test_tab_completes_command_names(console):
    assert console.complete_word("olga::par") == ("olga::param", ["olga::param", "olga::params"])
    line, names = console.complete_word("olga::showp")
    assert line == "olga::showparams " and names == ["olga::showparams"]
    line, names = console.complete_word("puts [showpa")  # without the namespace
    assert line == "puts [olga::showparams "
    console.submit("set my_variable 1")
    assert console.complete_word("puts $my_v")[0] == "puts $my_variable "
    assert console.complete_word("nothing_like_this") == ("nothing_like_this", [])
    assert console.complete_word("olga::camera pre") == ("olga::camera preset ", ["preset"])
    assert console.complete_word("camera p")[1] == ["pan", "preset"]
    assert console.complete_word("set x [olga::character i")[0] == "set x [olga::character info "
