"""olga serve under load and with misbehaving clients: no lost or duplicated reply, the
animation loop keeps its frame rate, a killed client or one that never reads does not stop the
server or the others.  A real server process on 127.0.0.1 (it stops by itself)."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import time

import pytest
from serverhelp import ServerProcess, server_fixture

from olga.errors import OlgaError

pytestmark = pytest.mark.slow


server = server_fixture()


def test_fifty_clients_while_speaking(server):
    from olga.server.bench import load

    r = load(server.port, server.token, clients=50, commands=200)
    print(r)
    assert r["replies"] == 10000 and r["lost"] == 0 and r["wrong"] == 0, r
    assert r["speaking_during_load"], r
    # >= 90 % of the loop's own rate (measured just before, on this machine now) while 10000
    # requests come in
    assert r["fps"] >= 0.9 * r["fps_before_load"], r
    assert server.alive()


def _witness_latency(agent, n: int = 20) -> float:
    worst = 0.0
    for i in range(n):
        t0 = time.perf_counter()
        assert agent.run_tcl(f"expr {{{i} + 1}}") == str(i + 1)
        worst = max(worst, time.perf_counter() - t0)
    return worst


def test_client_killed_mid_command(server):
    witness = server.agent(events=())
    code = textwrap.dedent(f"""
        import json, socket, time
        s = socket.create_connection(("127.0.0.1", {server.port}))
        s.sendall((json.dumps({{"token": {server.token!r}}}) + "\\n").encode())
        s.recv(4096)
        busy = "set t [clock milliseconds]; while {{[clock milliseconds] - $t < 400}} {{}}"
        for i in range(30):
            s.sendall((json.dumps({{"id": i, "tcl": busy if i == 0 else "olga::say {{Hello there.}}"}}) + "\\n").encode())
        print("sent", flush=True)
        time.sleep(60)
    """)
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "sent"
    p.kill()  # mid-command: its first script is still running in the server
    p.wait()
    time.sleep(0.2)
    assert _witness_latency(witness) < 5.0
    assert server.alive()
    for _ in range(100):
        if "gone: the client closed the connection" in server.log() or \
                "gone: read failed" in server.log():
            break
        time.sleep(0.1)
    witness.run_tcl("olga::stop")
    witness.close()


def test_client_that_never_reads(server):
    """It asks for every event and for big replies and reads nothing: its own buffer fills,
    its events are dropped, at 32 MiB it is disconnected; the others are served meanwhile."""
    witness = server.agent(events=())
    hog = server.raw()
    hog.send({"id": 0, "subscribe": "all"})
    hog.sock.setblocking(False)
    line = b'{"id": 1, "tcl": "string repeat x 3000000"}\n'
    sent = 0
    t_end = time.monotonic() + 60
    while sent < 60 and time.monotonic() < t_end:
        try:
            hog.sock.send(line)
            sent += 1
        except BlockingIOError:
            time.sleep(0.05)
    witness.run_tcl("olga::say {I keep talking to the others.} -rate 300")
    assert _witness_latency(witness) < 5.0
    for _ in range(300):
        if "does not read" in server.log():
            break
        time.sleep(0.1)
    assert "does not read" in server.log(), server.log()[-2000:]
    assert server.alive()
    assert _witness_latency(witness) < 5.0
    hog.close()
    witness.close()


def test_queue_and_rate_limits(tmp_path):
    """A client may have 64 requests waiting; beyond its rate it is told so at once."""
    srv = ServerProcess(tmp_path / "rt", "--rate", "20", max_time=120)
    try:
        c = srv.raw()
        for i in range(60):
            c.send({"id": i, "tcl": "expr 1"})
        replies = [c.reply() for _ in range(60)]
        refused = [r for r in replies if not r["ok"]]
        assert refused and all("too many requests" in r["error"] for r in refused)
        assert sorted(r["id"] for r in replies) == list(range(60))  # each answered once
        time.sleep(1.5)
        c.send({"id": 99, "tcl": "expr 2"})
        assert c.reply() == {"id": 99, "ok": True, "result": "2"}
    finally:
        srv.stop()


def test_idle_timeout(tmp_path):
    srv = ServerProcess(tmp_path / "rt", "--idle-timeout", "1", max_time=120)
    try:
        c = srv.raw()
        msg = c.recv()
        assert msg["event"] == "closing" and "idle" in msg["why"]
        assert c.closed_by_server()
        assert srv.alive()
    finally:
        srv.stop()


def test_python_client_say_wait_and_events(server):
    with server.agent(events=("speech", "mark", "phoneme")) as olga:
        t0 = time.monotonic()
        ident = olga.say("Hello <mark name='m1'/>there.", wait=True, rate=260, ssml=True)
        assert time.monotonic() - t0 > 0.3  # it waited for the speech
        events = [e for e in olga.events(timeout=0.3) if e.get("utterance") == ident]
        kinds = [e["event"] for e in events]
        assert kinds[0] == "speech_start" and kinds[-1] == "speech_end", kinds
        assert "mark" in kinds and kinds.count("phoneme") >= 5
        times = [e["time"] for e in events]
        assert times == sorted(times)  # on the session clock, in order
        mark = next(e for e in events if e["event"] == "mark")
        assert mark["name"] == "m1"
        assert any(e.get("viseme") == "DD" or e.get("viseme") for e in events
                   if e["event"] == "phoneme")


def test_python_client_says_its_own_text_file(server, tmp_path):
    """A client's 130 kB file, read on its side (``Agent.say_file``, the reader of ``olga say
    --text-file``), is said by the server sentence by sentence: speech_start carries the whole
    text and the first phonemes come while the rest waits; a bad file is refused by the
    client, naming it and the byte offset, before anything is sent."""
    sentence = "Bob bought a lamp and a papaya at the market. "
    text = sentence * (130_000 // len(sentence))
    src = tmp_path / "long.txt"
    src.write_bytes(b"\xef\xbb\xbf" + text.encode("utf-8"))
    with server.agent(events=("speech", "phoneme")) as olga:
        try:
            ident = olga.say_file(str(src), rate=300)
            events = []
            for e in olga.events(timeout=10.0):
                if e.get("utterance") == ident:
                    events.append(e)
                if sum(x["event"] == "phoneme" for x in events) >= 5:
                    break
            assert events[0]["event"] == "speech_start", events[:3]
            assert events[0]["text"] == text
            assert [e["phoneme"] for e in events if e["event"] == "phoneme"][:3] == \
                ["b", "0", "b"]
            assert olga.run_tcl("olga::saying") == "1"
        finally:
            olga.run_tcl("olga::stop")
        bad = tmp_path / "bad.txt"
        bad.write_bytes(b"fine \xff")
        with pytest.raises(OlgaError, match=f"{bad}: not valid UTF-8 .*byte offset 5"):
            olga.say_file(str(bad))
        with pytest.raises(OlgaError, match=f"{tmp_path / 'none.txt'}: no such file"):
            olga.say_file(str(tmp_path / "none.txt"))
        assert olga.run_tcl("expr {6 * 7}") == "42"  # the connection is still open


def _book(n_bytes: int) -> str:
    """Prose of about ``n_bytes`` (ASCII): sentences of varied length, paragraphs."""
    sentences = ["It was a bright cold day in April, and the clocks were striking thirteen.",
                 "Bob bought a lamp.", "A papa, a baba, a mama.",
                 "Nobody knew why the old man kept a map of the moon above his bed; perhaps "
                 "he had been there once, or meant to go.", "Stop!", "Really?"]
    out, size, k = [], 0, 0
    while size < n_bytes:
        s = sentences[k % len(sentences)] + ("\n\n" if k % 17 == 16 else " ")
        out.append(s)
        size += len(s)
        k += 1
    return "".join(out)


def test_a_book_goes_to_the_server_in_parts_cut_at_sentence_ends(server, tmp_path):
    """A 2.5 MB text (more than the server's 1 MiB request line, which it was refused for)
    goes as olga::say requests of under a line each, cut at sentence ends, in order: the
    parts put together are the text; the server takes them all (the first is being said, the
    others wait: olga::stop cuts them all) and the connection stays open."""
    from olga.client import request_size, say_requests
    from olga.server.net import Limits

    text = _book(2_500_000)
    src = tmp_path / "book.txt"
    src.write_text(text, encoding="utf-8")
    max_line = Limits().max_line
    scripts = say_requests(text, {"rate": 300}, max_line)
    assert len(scripts) == 3
    assert all(request_size(s) < max_line for s in scripts)
    with server.agent(events=("speech",)) as olga:
        parts = [olga.run_tcl(f"lindex [list {s[len('olga::say '):]}] 0") for s in scripts]
        assert "".join(parts) == text
        assert all(p.rstrip().endswith((".", "!", "?")) for p in parts)
        try:
            ident = olga.say_file(str(src), rate=300)
            start = next(e for e in olga.events(timeout=30.0) if e["event"] == "speech_start")
            assert start["text"] == parts[0] and start["utterance"] == ident - 2
            assert olga.run_tcl("olga::saying") == "1"
        finally:
            cut = olga.run_tcl("olga::stop")
        assert int(cut) >= 3  # the three parts (the server may cut a part further)
        assert olga.run_tcl("expr {6 * 7}") == "42"
    assert server.alive()


def test_a_server_with_a_shorter_line_is_sent_shorter_parts(tmp_path):
    """``olga serve --max-line 65536``: the greeting tells the client, which cuts a 300 kB text
    into parts under 64 KiB (a line over it is refused and the connection closed, as it was
    for the client that assumed 1 MiB); out of range is refused with the bounds named."""
    from olga.client import request_size, say_requests

    text = _book(300_000)
    srv = ServerProcess(tmp_path / "rt", "--max-line", "65536", max_time=120)
    try:
        with srv.agent(events=("speech",)) as olga:
            assert olga.info["max_line"] == olga.max_line == 65536
            scripts = say_requests(text, {"rate": 300}, olga.max_line)
            assert len(scripts) >= 5 and all(request_size(s) < 65536 for s in scripts)
            try:
                ident = olga.say(text, rate=300)
                start = next(e for e in olga.events(timeout=30.0)
                             if e["event"] == "speech_start")
                assert start["utterance"] == ident - len(scripts) + 1
            finally:
                olga.run_tcl("olga::stop")
            assert olga.run_tcl("expr {6 * 7}") == "42"  # not closed for a long line
        raw = srv.raw()
        raw.send({"id": 1, "tcl": "set x {" + "a" * 70_000 + "}"})
        assert raw.closed_by_server()
        assert srv.alive()
    finally:
        srv.stop()
    for bad in ("100", "999999999999"):
        r = subprocess.run([sys.executable, "-m", "olga.cli", "serve", "--headless", "--port", "0",
                            "--max-line", bad, "--max-time", "5"],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode != 0
        assert "--max-line must be within 4096..67108864 bytes" in r.stderr
        assert "Traceback" not in r.stderr


def test_the_parts_of_a_long_text_are_said_one_after_the_other(server, tmp_path):
    """Parts said in order, each after the one before has ended, with the options of the
    whole (-command only after the last): a text of over 1 MiB that is quick to say (five
    sentences, 400 kB of white space after each)."""
    said = ["Bob bought a lamp.", "A papa, a baba, a mama.", "Maybe the baby bought a map.",
            "Keep the map up, Pam.", "Stop it."]
    text = "".join(s + " " * 400_000 for s in said)
    src = tmp_path / "spaced.txt"
    src.write_text(text, encoding="utf-8")
    with server.agent(events=("speech",)) as olga:
        olga.run_tcl("set done 0")
        last = olga.say_file(str(src), rate=300, command="incr done")
        starts, ends = [], []
        for e in olga.events(timeout=60.0):
            if e["event"] == "speech_start":
                starts.append(e)
            elif e["event"] == "speech_end":
                ends.append(e)
                if e["utterance"] == last:
                    break
        assert len(starts) == len(ends) == 3
        assert [e["utterance"] for e in starts] == [e["utterance"] for e in ends]
        assert starts[-1]["utterance"] == last
        assert "".join(e["text"] for e in starts) == text
        for end, nxt in zip(ends, starts[1:], strict=False):
            assert nxt["time"] >= end["time"] - 1e-6
        deadline = time.monotonic() + 5.0
        while olga.run_tcl("set done") == "0" and time.monotonic() < deadline:
            time.sleep(0.05)
        assert olga.run_tcl("set done") == "1"  # -command once, after the last part


def test_olga_send_says_a_file(server, tmp_path):
    """``olga send --say-file FILE``: the reader and errors of Agent.say_file (a bad file named
    before any connection is made, no traceback); --wait returns when it has been said."""
    src = tmp_path / "short.txt"
    src.write_bytes(b"\xef\xbb\xbfBob bought a lamp. A papa, a baba, a mama.\n")
    base = [sys.executable, "-m", "olga.cli", "send", "--port", str(server.port),
            "--token", server.token]
    t0 = time.monotonic()
    r = subprocess.run([*base, "--say-file", str(src), "--rate", "300", "--wait"],
                       capture_output=True, text=True, timeout=120, env=server.env)
    assert r.returncode == 0, r.stderr
    assert int(r.stdout.strip()) > 0 and time.monotonic() - t0 > 1.0  # it waited
    bad = tmp_path / "bad.txt"
    bad.write_bytes(b"fine \xff")
    for args, message in ((["--say-file", str(bad)], f"{bad}: not valid UTF-8"),
                          (["--say-file", str(tmp_path / "none.txt")], "no such file"),
                          (["--say-file", str(src), "--port", "1"], "olga serve"),
                          (["olga::saying", "--rate", "300"], "go with --say-file"),
                          (["--say-file", str(src), "olga::saying"], "one of them")):
        r = subprocess.run([*base, *args], capture_output=True, text=True, timeout=60,
                           env=server.env)
        assert r.returncode != 0 and message in r.stderr, (args, r.stderr)
        assert "Traceback" not in r.stderr
    r = subprocess.run([*base[:4], "--port", "1", "--say-file", str(bad)], capture_output=True,
                       text=True, timeout=60, env=server.env)
    assert r.returncode != 0 and "not valid UTF-8" in r.stderr, r.stderr


def test_tcl_example_client(server):
    import shutil

    from olga import paths

    if shutil.which("tclsh") is None:
        pytest.skip("no tclsh")
    r = subprocess.run(["tclsh", str(paths.TCL / "examples" / "client.tcl"), str(server.port),
                        "expr {6 * 7}"], capture_output=True, text=True, timeout=60,
                       env=server.env)
    assert r.returncode == 0, r.stderr
    assert 'reply: {"id":1,"ok":true,"result":"42"}' in r.stdout, r.stdout


def test_shell_example_with_dev_tcp(server):
    script = (f'TOKEN=$(cat "$XDG_RUNTIME_DIR/olga/server-{server.port}.token")\n'
              f"exec 3<>/dev/tcp/127.0.0.1/{server.port}\n"
              """printf '{"token":"%s"}\\n{"id":1,"tcl":"expr {6 * 7}"}\\n' "$TOKEN" >&3\n"""
              "head -n 2 <&3\n")
    r = subprocess.run(["bash", "-c", script], capture_output=True, text=True, timeout=60,
                       env=server.env)
    assert r.stdout.splitlines()[-1] == '{"id":1,"ok":true,"result":"42"}', r


def test_olga_send(server):
    cmd = [sys.executable, "-m", "olga.cli", "send", "--port", str(server.port)]
    r = subprocess.run(cmd + ["puts hi; expr {6 * 7}"], capture_output=True, text=True,
                       env=server.env, timeout=60)
    assert r.returncode == 0 and r.stdout == "hi\n42\n", r
    r = subprocess.run(cmd + ["exec ls"], capture_output=True, text=True, env=server.env,
                       timeout=60)
    assert r.returncode == 1 and 'invalid command name "exec"' in r.stderr
    assert "Traceback" not in r.stderr


def test_bml_over_the_server(server):
    with server.agent(events=("bml", "gesture", "mark")) as olga:
        olga.run_tcl("olga::target oven1 {-400 -150 650}")
        ns = 'xmlns="http://www.bml-initiative.org/bml/bml-1.0"'
        r = olga.bml(f'<bml {ns} id="srv1"><speech id="s1"><text>This <sync id="tm1"/>one.'
                     '</text></speech><gesture id="g1" lexeme="POINT" target="oven1" '
                     'stroke="s1:tm1"/></bml>', wait=True, timeout=60)
        assert r["sync"]["g1:stroke"] == pytest.approx(r["sync"]["s1:tm1"], abs=1e-6)
        events = list(olga.events(timeout=0.3))
        names = [e["event"] for e in events]
        assert "gesture_stroke" in names and "blockProgress" in names
        stroke = next(e for e in events if e["event"] == "gesture_stroke")
        mark = next(e for e in events if e["event"] == "mark" and e["name"].endswith("tm1"))
        assert abs(stroke["time"] - mark["time"]) < 0.02  # both on the session clock
        reply = olga.request(bml=f'<bml {ns} id="srv2"><head id="h1" lexeme="WOBBLE"/></bml>')
        assert reply["ok"] is False
        assert '<head id="h1">, attribute lexeme: "WOBBLE"' in reply["error"]
