"""The Tcl boundary refuses bad arguments (issue 11, items 4-7): NaN, infinities, huge and
malformed values give a Tcl error with a message and change nothing; olga::doc cannot replace a
command; gesture counts are bounded, so nothing hangs; and every command of the table survives
the argument fuzzer (tests/argfuzz.py)."""

from __future__ import annotations

import time

import argfuzz
import pytest
from rigs import humanoid
from tclhelp import headless_interp

from olga.tclbridge import MAX_NUMBER, tcl_float, tcl_int, to_tcl


@pytest.fixture(scope="module")
def body():
    return humanoid()


@pytest.fixture
def tcl(body):
    interp = headless_interp(body)
    interp.eval("olga::camera preset face")
    return interp


def state(tcl) -> str:
    return argfuzz.toolkit_state(tcl)


# ---------------------------------------------------------------------------- conversions


@pytest.mark.parametrize("word", ["nan", "NaN", "inf", "-Inf", "infinity", "1e400", "1e308",
                                  f"{MAX_NUMBER * 10:g}", "\u0663", "1,5", "", " "])
def test_numbers_refuse_non_finite_huge_and_foreign_digits(word):
    with pytest.raises(Exception) as err:
        tcl_float(word)
    assert type(err.value).__name__ == "TclValueError"
    assert f'"{word}"' in str(err.value)


@pytest.mark.parametrize("word", ["9" * 30, "9" * 5000, "0x" + "f" * 40, "\u0663", "1.5", "nan"])
def test_integers_refuse_huge_and_malformed(word):
    with pytest.raises(Exception) as err:
        tcl_int(word)
    assert type(err.value).__name__ == "TclValueError"


def test_plain_numbers_still_read_as_tcl_reads_them():
    assert tcl_float(" -1.5e3 ") == -1500.0 and tcl_float(".5") == 0.5
    assert tcl_int("0x10") == 16 and tcl_int(" 7 ") == 7


def test_results_of_nan_and_inf_do_not_break_the_conversion():
    assert to_tcl([float("nan"), float("inf"), -float("inf"), 1e300, 2.0]) == (
        "NaN", "Inf", "-Inf", "1e+300", "2.0")


# ---------------------------------------------------------------------------- the named cases


BAD_CALLS = [
    "olga::camera orbit nan 5", "olga::camera orbit 0 nan", "olga::camera orbit 1e308 0",
    "olga::camera pan inf 0", "olga::camera zoom inf", "olga::camera set -distance 1e308",
    "olga::camera set -distance 1e11", "olga::camera set -target {1 2 nan}",
    "olga::camera set -target {1 2 3} -distance -5", "olga::camera set -yaw inf",
    "olga::layer gesture -priority inf", "olga::layer gesture -owns {no_such_param}",
    "olga::layer newlayer -priority 5 -owns {jaw_rotation nope}",
    "olga::gazepose {nan nan nan}", "olga::gazepose {1e308 0 0}", "olga::lookat {nan nan nan}",
    "olga::lookat {inf 0}", "olga::locate {nan 0 0}", "olga::target t {nan 0 0}",
    "olga::armpose auto {nan 0}", "olga::moveto jaw_rotation 1e308", "olga::moveto jaw_rotation 500",
    "olga::moveto jaw_rotation nan", "olga::param jaw_rotation 1e308",
    "olga::traj jaw_rotation {0.1 nan}", "olga::traj jaw_rotation {0.1 5} -priority nan",
    "olga::traj jaw_rotation {0.1 nan} -layer brandnew -priority 3", "olga::at inf {set x 1}",
    "olga::pose {jaw_rotation inf}", "olga::idle on -seed 99999999999999999999999",
    "olga::nod -times abc", "olga::nod -times inf", "olga::nod -times 1e308",
    "olga::nod -times 99999999999999999999", "olga::nod -times \u0663", "olga::nod -times {1 2}",
    "olga::nod -times 1000000000", "olga::shake -times abc", "olga::shake -times 0",
    "olga::wave -times abc", "olga::wave -times inf", "olga::nod -duration inf",
    "olga::nod -amplitude nan", "olga::point left -arm bogus", "olga::beat -arm bogus",
    "olga::effort inf", "olga::blink -duration nan",
]


@pytest.mark.parametrize("script", BAD_CALLS)
def test_bad_arguments_are_a_tcl_error_and_change_nothing(tcl, script):
    before = state(tcl)
    t0 = time.perf_counter()
    r = tcl.evaluate(script)
    assert time.perf_counter() - t0 < 5.0  # never the hang of issue 11 item 5
    assert r.code == 1, f"{script} was accepted: {r.result}"
    assert r.result and "Traceback" not in r.errorinfo
    assert not r.errorcode.startswith("PYTHON")
    assert state(tcl) == before
    assert tcl.evaluate("olga::camera get").code == 0  # nothing is left broken
    assert tcl.evaluate("olga::layer gesture").code == 0


def test_a_bad_camera_value_leaves_the_camera_working(tcl):
    before = tcl.eval("olga::camera get")
    for script in ("olga::camera orbit nan 5", "olga::camera orbit 0 nan", "olga::camera pan inf 0"):
        assert tcl.evaluate(script).code == 1
    assert tcl.eval("olga::camera get") == before
    assert "nan" not in tcl.eval("olga::camera orbit 10 5").lower()


def test_doc_cannot_clobber_a_command(tcl):
    r = tcl.evaluate("olga::doc olga::param x y")
    assert r.code == 1 and "built-in command" in r.result
    assert tcl.eval("olga::param jaw_rotation 5") == "5.0"
    r = tcl.evaluate("olga::doc {olga::camera orbit} x y")
    assert r.code == 1 and "built-in" in r.result
    assert tcl.evaluate("olga::camera orbit 1 1").code == 0
    r = tcl.evaluate("olga::doc {} {} {}")
    assert r.code == 1 and "must not be empty" in r.result and "Traceback" not in r.errorinfo
    r = tcl.evaluate("olga::doc myproc {?bad spec} text")
    assert r.code == 1 and "bad usage" in r.result
    # a Tcl procedure may be documented (again)
    assert tcl.evaluate("olga::doc olga::nod {?-times n?} {Nod.}").code == 0
    assert "Nod." in tcl.eval("olga::help nod")


def test_nod_times_are_bounded_and_still_work(tcl):
    assert float(tcl.eval("olga::nod -times 3")) > 0
    r = tcl.evaluate("olga::nod -times 101")
    assert r.code == 1 and r.result == 'expected an integer 1..100 for -times but got "101"'


def test_moveto_refuses_what_param_refuses(tcl):
    a = tcl.evaluate("olga::moveto jaw_rotation 500")
    b = tcl.evaluate("olga::param jaw_rotation 500")
    assert a.code == b.code == 1
    assert "outside its range" in a.result and "outside its range" in b.result
    assert tcl.evaluate("olga::moveto jaw_rotation 10").code == 0


# ---------------------------------------------------------------------------- the fuzzer


@pytest.mark.parametrize("which", ["toolkit", "editor"])
def test_every_command_survives_hostile_arguments(tmp_path, which):
    """Every row of the command table (from its spec): hostile values in every argument and
    option, wrong counts, unknown options.  No traceback, no hang, no state change on error, no
    number argument accepting NaN, Inf, a huge value or a word."""
    result = argfuzz.run(which, tmp_path, quick=True)
    assert result["cases"] >= {"toolkit": 700, "editor": 400}[which]
    assert result["problems"] == []
    assert result["counts"].get("error", 0) > result["cases"] / 2


def test_the_fuzzer_catches_a_hang_and_goes_on(tmp_path):
    """The timeout works: a command that never returns is counted as a hang, its worker killed
    and the next call made in a new one."""
    spin = ("proc ::olga::spin {{n 1}} {while 1 {}}; "
            "olga::doc olga::spin {?n?} {Spins for ever (a test of the fuzzer).}")
    result = argfuzz.run("toolkit", tmp_path, timeout=2.0, quick=True, extra=spin,
                         only="olga::spin", limit=2)
    assert result["cases"] == 2
    assert result["counts"]["hang"] >= 1  # the baseline call spins
    assert sum(result["counts"].values()) == 2  # and the next call was made after it
    assert all(outcome == "hang" for _, outcome, _ in result["problems"])


def test_a_file_error_is_a_tcl_error_in_tcls_words(tcl):
    r = tcl.evaluate("olga::character save " + "x" * 2000 + ".glb")
    assert r.code == 1 and "Traceback" not in r.errorinfo and not r.errorcode.startswith("PYTHON")
