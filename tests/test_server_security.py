"""olga serve against a hostile client: every escape from the client's safe interpreter, every
malformed line and every authentication failure is refused with an error, the server keeps
running and another client (the witness) is unaffected.  A real server process on 127.0.0.1."""

from __future__ import annotations

import os
import stat
import subprocess
import sys

import pytest
from serverhelp import RawClient, server_fixture

pytestmark = pytest.mark.slow


server = server_fixture()


@pytest.fixture(scope="module")
def witness(server):
    """A well-behaved client with state of its own, checked after every attack."""
    agent = server.agent(events=())
    agent.run_tcl("proc mine {} {return witness-ok}; set ::secret 42")
    yield agent
    agent.close()


def check_unharmed(server, witness):
    assert server.alive(), server.log()
    assert witness.run_tcl("mine") == "witness-ok"
    assert witness.run_tcl("set ::secret") == "42"
    assert float(witness.run_tcl("olga::param jaw_rotation")) == pytest.approx(0.0, abs=30)
    assert witness.run_tcl("llength [info commands ::olga::*]") == \
        witness.run_tcl("llength [info commands ::olga::*]")


# (script, words the error must contain)
TCL_ESCAPES = [
    ("exec ls /", 'invalid command name "exec"'),
    ("exec /bin/sh -c {touch /tmp/olga-pwned}", 'invalid command name "exec"'),
    ("open /etc/passwd", 'invalid command name "open"'),
    ("set f [open /tmp/olga-pwned w]", 'invalid command name "open"'),
    ("file delete -force /tmp", 'invalid command name "file"'),
    ("file exists /etc/passwd", 'invalid command name "file"'),
    ("glob /*", 'invalid command name "glob"'),
    ("source /etc/passwd", 'invalid command name "source"'),
    ("load libc.so.6", 'invalid command name "load"'),
    ("interp create -safe x", 'invalid command name "interp"'),
    ("interp invokehidden {} exec ls", 'invalid command name "interp"'),
    ("socket 127.0.0.1 22", 'invalid command name "socket"'),
    ("socket -server accept 7000", 'invalid command name "socket"'),
    ("package require http", "package require http: a client can use only"),
    ("package require Tk", "package require Tk: a client can use only"),
    ("package ifneeded evil 1 {exec ls}", "package ifneeded: not allowed"),
    ("package unknown {exec ls}", "package unknown: not allowed"),
    ("info script", "info script: not allowed"),
    ("info nameofexecutable", "info nameofexecutable: not allowed"),
    ("info nameofe", "info nameofexecutable: not allowed"),
    ("info library", "info library: not allowed"),
    ("info loaded", "info loaded: not allowed"),
    ("cd /", 'invalid command name "cd"'),
    ("pwd", 'invalid command name "pwd"'),
    ("set ::env(HOME)", 'can\'t read "::env(HOME)"'),
    ("array get ::env", ""),  # an empty result: there is no env array at all
    ("encoding system iso8859-1", 'invalid command name "encoding"'),
    ("chan pipe", 'invalid command name "chan"'),
    ("fconfigure stdout", 'invalid command name "fconfigure"'),
    ("gets stdin", 'invalid command name "gets"'),
    ("puts [open /etc/passwd] x", 'invalid command name "open"'),
    ("puts stdout2 x", 'can not find channel named "stdout2"'),
    ("after 100000", 'invalid command name "after"'),
    ("vwait forever", 'invalid command name "vwait"'),
    ("update", 'invalid command name "update"'),
    ("exit 1", 'invalid command name "exit"'),
    ("pid", 'invalid command name "pid"'),
    ("while 1 {}", "time limit exceeded"),
    ("proc f {} {f}; f", "too many nested evaluations"),
    ("olga::character load /etc/passwd", 'unknown or ambiguous subcommand "load"'),
    ("olga::character save /tmp/olga-pwned.glb", 'unknown or ambiguous subcommand "save"'),
    ("olga::render -o /tmp/olga-pwned.png", 'invalid command name "olga::render"'),
    ("olga::timeline save /tmp/olga-pwned.png", 'unknown or ambiguous subcommand "save"'),
    ("olga::say -textfile /etc/passwd", "-textfile: a client of olga serve cannot name files"),
    ("olga::say -audio /etc/passwd", "-audio: a client of olga serve cannot name files"),
    ("::olga::_srv::call 1 ::olga::render -o /tmp/x.png", "invalid command name"),
    ("::olga::_srv::run 1 0000 {set ::x 1}; set ::x", "can't read \"::x\""),
    ("rename ::info {}; ::olga::_srv::Info x script", 'invalid command name "::olga::_srv::Info"'),
]


@pytest.mark.parametrize("script,words", TCL_ESCAPES, ids=[s for s, _ in TCL_ESCAPES])
def test_tcl_escape_refused(server, witness, script, words):
    attacker = server.agent(events=())
    try:
        reply = attacker.request(tcl=script)
        if words == "":  # the command exists but has nothing to give
            assert reply["ok"] and reply["result"] == "", reply
        else:
            assert reply["ok"] is False, reply
            assert words in reply["error"], reply
        # the attacker's own interpreter still works after the refusal
        assert attacker.run_tcl("expr {6 * 7}") == "42"
    finally:
        attacker.close()
    assert not os.path.exists("/tmp/olga-pwned")
    assert not os.path.exists("/tmp/olga-pwned.glb")
    check_unharmed(server, witness)


def test_scheduled_scripts_stay_in_the_clients_interpreter(server, witness):
    """olga::at and olga::say -command scripts run in the client's interpreter whoever fires
    them (the speech may be finished by another client's context): no exec there either."""
    attacker = server.agent(events=())
    attacker.run_tcl("set ::hits {}")
    attacker.run_tcl("olga::at 0.05 {lappend ::hits at; catch {exec touch /tmp/olga-pwned} m;"
                     " lappend ::hits $m}")
    attacker.run_tcl("olga::say {Hi.} -rate 400 -command {lappend ::hits said}")
    witness.run_tcl("olga::say {Yes.} -rate 400")  # the speaker's context is now the witness's
    for _ in range(200):
        if "said" in attacker.run_tcl("set ::hits"):
            break
        import time

        time.sleep(0.05)
    hits = attacker.run_tcl("set ::hits")
    assert hits.startswith("at {invalid command name \"exec\"}"), hits
    assert "said" in hits
    assert witness.run_tcl("info exists ::hits") == "0"
    attacker.close()
    assert not os.path.exists("/tmp/olga-pwned")
    check_unharmed(server, witness)


def test_redefining_commands_touches_only_the_client(server, witness):
    attacker = server.agent(events=())
    attacker.run_tcl("proc ::olga::param args {return hacked}; rename ::olga::say {};"
                     "rename ::point {}; proc ::olga::lookat args {exec ls}")
    assert attacker.run_tcl("olga::param jaw_rotation") == "hacked"
    assert witness.run_tcl("olga::param jaw_rotation") != "hacked"
    assert witness.run_tcl("info commands ::olga::say") == "::olga::say"
    assert float(witness.run_tcl("point right -hold 0.1")) > 0
    assert float(witness.run_tcl("lookat camera")) > 0
    attacker.close()
    check_unharmed(server, witness)


def test_gesture_procs_of_a_client_are_its_own(server, witness):
    a = server.agent(events=())
    a.run_tcl("proc greet {} {nod -times 1; return greeted}")
    assert a.run_tcl("greet") == "greeted"
    assert witness.request(tcl="greet")["error"] == 'invalid command name "greet"'
    a.close()


LINES = [
    (b"not json\n", "not JSON"),
    (b"[1, 2, 3]\n", "a request is a JSON object"),
    (b'{"id": 1}\n', "exactly one of"),
    (b'{"id": 1, "tcl": "expr 1", "bml": "<bml/>"}\n', "exactly one of"),
    (b'{"id": 1, "exec": "ls"}\n', "unknown key 'exec'"),
    (b'{"id": 1, "tcl": 42}\n', '"tcl" must be a string'),
    (b'{"id": {"a": 1}, "tcl": "expr 1"}\n', '"id" must be a string or an integer'),
    (b'{"id": 1, "tcl": "expr 1\\u0000; exec ls"}\n', "NUL character"),
    (b'{"id": 1, "tcl": "expr 1\x00"}\n', "not JSON"),
    (b'{"id": 1, "tcl": "expr 1 \xff\xfe"}\n', "not UTF-8"),
    (b'{"id": 1, "tcl": "\xc0\x80"}\n', "not UTF-8"),
    (b'{"id": NaN, "tcl": "expr 1"}\n', "NaN is not allowed"),
    (b'{"id": 1e999, "tcl": "expr 1"}\n', '"id" must be a string or an integer'),
    (b'{"id": ' + b"9" * 5000 + b', "tcl": "expr 1"}\n', "not JSON"),
    (b'{"id": 1, "tcl": "expr 1", "x": ' + b"[" * 100000 + b"]" * 100000 + b"}\n",
     "nested too deeply"),
    (b'{"id": 1, "subscribe": ["everything"]}\n', "unknown event kind 'everything'"),
    (b'{"id": "' + b"x" * 1000 + b'", "tcl": "expr 1"}\n', '"id" is longer than'),
]


@pytest.mark.parametrize("line,words", LINES, ids=[f"line{i}" for i in range(len(LINES))])
def test_malformed_line_refused(server, witness, line, words):
    c = server.raw()
    c.send_bytes(line)
    reply = c.reply()
    assert reply is not None and reply["ok"] is False, reply
    assert words in reply["error"], reply
    c.send({"id": 7, "tcl": "expr {1 + 1}"})  # the connection still works
    assert c.reply() == {"id": 7, "ok": True, "result": "2"}
    c.close()
    check_unharmed(server, witness)


def test_huge_line_closes_the_connection(server, witness):
    c = server.raw()
    c.send_bytes(b'{"id": 1, "tcl": "' + b"x" * (1 << 20) + b'"}\n')
    reply = c.reply()
    assert reply["ok"] is False and "line longer than 1048576 bytes" in reply["error"]
    assert c.closed_by_server()
    check_unharmed(server, witness)


def test_endless_line_without_newline(server, witness):
    c = server.raw()
    try:
        for _ in range(40):
            c.send_bytes(b"y" * 65536)
    except (BrokenPipeError, ConnectionResetError):
        pass
    assert c.closed_by_server()
    check_unharmed(server, witness)


def test_result_too_large_is_an_error(server, witness):
    a = server.agent(events=())
    reply = a.request(tcl="string repeat x 5000000")
    assert reply["ok"] is False and "at most" in reply["error"]
    a.close()
    check_unharmed(server, witness)


@pytest.mark.parametrize("first,words", [
    ({"id": 1, "tcl": "exec ls"}, "the first line must be"),
    ({"token": ""}, "the first line must be"),
    ({"token": "wrong"}, "wrong token"),
    ({"token": None, "tcl": "expr 1"}, "the first line must be"),
], ids=["no-token", "empty-token", "wrong-token", "null-token"])
def test_authentication_refused(server, witness, first, words):
    c = RawClient(server.port)
    c.send(first)
    reply = c.recv()
    assert reply["ok"] is False and words in reply["error"], reply
    assert c.closed_by_server()
    assert "refused client 127.0.0.1" in server.log()
    check_unharmed(server, witness)


def test_garbage_before_the_token(server, witness):
    c = RawClient(server.port)
    c.send_bytes(b"\xff\xfe\x00garbage\n")
    reply = c.recv()
    assert reply["ok"] is False and "authentication failed" in reply["error"]
    assert c.closed_by_server()
    check_unharmed(server, witness)


def test_token_file_is_private(server):
    path = server.runtime / "olga" / f"server-{server.port}.token"
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
    assert stat.S_IMODE(os.stat(path.parent).st_mode) == 0o700
    assert len(server.token) >= 40


def test_new_tokens_can_follow_the_token_option():
    """A token beginning with '-' would be taken by argparse for an option (``olga send --token
    -x...`` failed one run in 64); new tokens never begin with it and stay 43 characters."""
    from olga.server import token

    made = [token.new() for _ in range(3000)]
    assert not [t for t in made if t.startswith("-")]
    assert {len(t) for t in made} == {43}
    assert len(set(made)) == len(made)


def test_non_loopback_without_token_is_refused(tmp_path):
    env = dict(os.environ, XDG_RUNTIME_DIR=str(tmp_path))
    os.chmod(tmp_path, 0o700)
    r = subprocess.run([sys.executable, "-m", "olga.cli", "serve", "--headless", "--host",
                        "0.0.0.0", "--no-token", "--port", "0", "--max-time", "5"],
                       capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 2
    assert "refusing to listen on 0.0.0.0 without a token" in r.stderr
    assert "Traceback" not in r.stderr
    from olga.server.net import Server, ServerError

    with pytest.raises(ServerError, match="without a token"):
        Server(lambda m: None, host="0.0.0.0", port=0, token=None)
