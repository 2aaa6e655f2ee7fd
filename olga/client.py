"""Drive a running ``olga serve`` from Python.

::

    from olga.client import Agent

    with Agent(7474) as olga:                    # reads the token from the runtime folder
        olga.say("Hello! I am Olga.", wait=True)  # returns when she has finished speaking
        olga.run_tcl("point right; nod")
        olga.bml('<bml id="b1" xmlns="http://www.bml-initiative.org/bml/bml-1.0">'
                 '<speech id="s1"><text>Look <sync id="t1"/>there.</text></speech>'
                 '<gesture id="g1" lexeme="POINT" target="right" stroke="s1:t1"/></bml>',
                 wait=True)
        for event in olga.events(timeout=1.0):
            print(event)

One connection, one reader thread: replies are matched to requests by id (so several threads
may share an Agent), events go into a queue read by :meth:`Agent.events`.  Errors of the
server's side raise :class:`AgentError` with the server's message (and Tcl's ``errorinfo``).
Only the standard library is used.
"""

from __future__ import annotations

import itertools
import json
import queue
import socket
import threading
import time
from collections.abc import Iterator

from olga.errors import OlgaError

DEFAULT_EVENTS = ("speech", "mark", "gesture", "bml")


class AgentError(OlgaError):
    """A request the server refused or that failed there."""

    def __init__(self, message: str, errorinfo: str = "", errorcode: str = ""):
        super().__init__(message)
        self.errorinfo = errorinfo or message
        self.errorcode = errorcode


def _quote(s: str) -> str:
    """``s`` as one Tcl word: in braces where that keeps it as it is (no backslash, braces
    balanced: prose, a third of the bytes of escaping every space), else escaped."""
    if s and "\\" not in s and _balanced(s):
        return "{" + s + "}"
    from olga.tclbridge import quote

    return quote(s)


def _balanced(s: str) -> bool:
    """Whether the braces of ``s`` pair up (never more closed than opened, all closed)."""
    if "{" not in s and "}" not in s:
        return True
    depth = 0
    for c in s:
        if c == "{":
            depth += 1
        elif c == "}":
            depth -= 1
            if depth < 0:
                return False
    return depth == 0


def _say_script(text: str, options: dict) -> str:
    """``olga::say TEXT -option value ...`` (``True``: a flag; ``None``/``False``: left out)."""
    words = ["olga::say", _quote(text)]
    for key, value in options.items():
        flag = "-" + key.replace("_", "-")
        if value is True:
            words.append(flag)
        elif value not in (None, False):
            words += [flag, _quote(str(value))]
    return " ".join(words)


def read_text_file(path: str) -> str:
    """The text of a file (``-``: standard input) as ``olga say --text-file`` reads it: UTF-8
    with or without a byte-order mark, at most the streamed path's
    ``olga.speech.streaming.MAX_STREAM_TEXT`` characters; a missing, empty, too long or
    undecodable file is an :class:`~olga.errors.OlgaError` naming it (and the byte offset)."""
    from olga.speech import textfile
    from olga.speech.streaming import MAX_STREAM_TEXT

    return textfile.read(path, MAX_STREAM_TEXT, label="standard input" if path == "-" else path)


def request_size(script: str) -> int:
    """Bytes of the request line that carries ``script`` (with the largest id a client sends)."""
    return len(json.dumps({"id": 2**31, "tcl": script}, ensure_ascii=False).encode("utf-8")) + 1


def say_requests(text: str, options: dict, max_line: int) -> list[str]:
    """The ``olga::say`` scripts that say ``text`` with ``options`` (as :meth:`Agent.say`
    takes them), each in a request line shorter than ``max_line`` bytes: one script where it
    fits, else the text cut at sentence ends (``olga.speech.sentences``, SSML too: each part
    a document of its own) into parts that fill the lines.  The parts are said one after the
    other (a second ``olga::say`` waits for the first); ``interrupt`` goes with the first part
    only and ``command`` with the last (it runs when the whole text has been said)."""
    whole = _say_script(text, options)
    if request_size(whole) < max_line:
        return [whole]
    from olga.speech import sentences

    ssml = bool(options.get("ssml"))
    first = {k: v for k, v in options.items() if k != "command"}
    middle = {k: v for k, v in first.items() if k != "interrupt"}
    last = {k: v for k, v in options.items() if k != "interrupt"}
    pieces = sentences.split(text, ssml=ssml)
    budget = max_line - request_size(_say_script("", options)) - 64
    groups: list[list[str]] = []
    size = 0
    for k, piece in enumerate(pieces):
        # plain text: a part runs up to the next part's start (the white space between stays)
        body = piece.text if ssml else text[piece.start:pieces[k + 1].start
                                            if k + 1 < len(pieces) else len(text)]
        n = _json_bytes(_quote(body))
        if n > budget:
            raise OlgaError(f"the sentence at character {piece.start} makes a request of {n} "
                            f"bytes, more than the {max_line} bytes of one line olga serve "
                            f"takes")
        if ssml or not groups or size + n > budget:
            groups.append([])
            size = 0
        groups[-1].append(body)
        size += n
    scripts: list[str] = []
    for i, group in enumerate(groups):
        opts = first if i == 0 else last if i == len(groups) - 1 else middle
        scripts += _fitted(group, opts, max_line)
    return scripts


def _json_bytes(word: str) -> int:
    """Bytes of ``word`` inside a JSON string (UTF-8, escapes counted)."""
    return len(json.dumps(word, ensure_ascii=False).encode("utf-8")) - 2


def _fitted(group: list[str], options: dict, max_line: int) -> list[str]:
    """``olga::say`` scripts of the joined ``group`` of sentences, halved until each request is
    under ``max_line`` (the sentences were counted one by one; joined, one with a backslash or
    an odd brace makes the whole escaped, which is longer)."""
    script = _say_script("".join(group), options)
    if request_size(script) < max_line:
        return [script]
    if len(group) == 1:
        raise OlgaError(f"a sentence makes a request of {request_size(script)} bytes, more "
                        f"than the {max_line} bytes of one line olga serve takes")
    half = len(group) // 2
    return _fitted(group[:half], options, max_line) + _fitted(group[half:], options, max_line)


class Agent:
    """A connection to ``olga serve`` on ``host:port``.  ``token``: default read from the
    runtime folder (``olga.server.token.read(port)``); ``events``: the event kinds to
    subscribe to (``"all"``, or a list of ``speech phoneme mark gesture bml``)."""

    def __init__(self, port: int = 7474, host: str = "127.0.0.1", token: str | None = None,
                 events=DEFAULT_EVENTS, timeout: float = 30.0, name: str = "olga.client"):
        if token is None:
            from olga.server import token as tokens

            token = tokens.read(port)
        self.timeout = timeout
        self._ids = itertools.count(1)
        self._lock = threading.Lock()
        self._waiting: dict = {}
        self._events: queue.Queue = queue.Queue(maxsize=100000)
        self._ended: dict[str, set] = {"speech": set(), "bml": set()}
        self._cond = threading.Condition()
        self.closed = False
        self.close_reason = ""
        try:
            self._sock = socket.create_connection((host, port), timeout=timeout)
        except OSError as exc:
            raise AgentError(f"cannot connect to olga serve at {host}:{port}: "
                             f"{exc.strerror or exc}") from None
        self._sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._file = self._sock.makefile("rb")
        hello = {"id": 0, "token": token, "client": name,
                 "events": events if events == "all" else list(events or ())}
        self._send(hello)
        self._sock.settimeout(timeout)
        line = self._file.readline()
        if not line:
            raise AgentError("olga serve closed the connection during the greeting")
        reply = json.loads(line)
        if not reply.get("ok"):
            self._sock.close()
            raise AgentError(f"olga serve refused the connection: {reply.get('error')}")
        self.info = reply["result"]
        self._sock.settimeout(None)
        self._reader = threading.Thread(target=self._read, name="olga-client", daemon=True)
        self._reader.start()

    @property
    def max_line(self) -> int:
        """Bytes in one request line of the server: what its greeting said (servers before
        24 Dec 2026 did not say: their 1 MiB)."""
        from olga.server.net import Limits

        told = self.info.get("max_line") if isinstance(self.info, dict) else None
        if isinstance(told, int) and not isinstance(told, bool) and 1024 <= told <= 1 << 30:
            return told
        return Limits().max_line

    # ------------------------------------------------------------------ plumbing

    def _send(self, obj: dict) -> None:
        data = (json.dumps(obj, ensure_ascii=False) + "\n").encode("utf-8")
        with self._lock:
            try:
                self._sock.sendall(data)
            except OSError as exc:
                raise AgentError(f"the connection to olga serve is gone: {exc}") from None

    def _read(self) -> None:
        try:
            for line in self._file:
                msg = json.loads(line)
                if "event" in msg:
                    self._event(msg)
                    continue
                slot = self._waiting.get(msg.get("id"))
                if slot is not None:
                    slot[1] = msg
                    slot[0].set()
        except (OSError, ValueError) as exc:
            self.close_reason = str(exc)
        finally:
            self.closed = True
            for slot in list(self._waiting.values()):
                slot[0].set()
            with self._cond:
                self._cond.notify_all()

    def _event(self, msg: dict) -> None:
        kind = msg.get("event")
        if kind == "speech_end":
            with self._cond:
                self._ended["speech"].add(msg.get("utterance"))
                self._cond.notify_all()
        elif kind == "blockProgress" and msg.get("status") in ("end", "failed", "cancelled"):
            with self._cond:
                self._ended["bml"].add(msg.get("block"))
                self._cond.notify_all()
        try:
            self._events.put_nowait(msg)
        except queue.Full:  # nobody reads them: keep the newest
            try:
                self._events.get_nowait()
                self._events.put_nowait(msg)
            except queue.Empty:
                pass

    def request(self, timeout: float | None = None, **fields) -> dict:
        """Send one request (``tcl=...``, ``bml=...``, ``subscribe=...``) and return the
        server's reply as a dict (raises :class:`AgentError` if the reply does not come)."""
        ident = next(self._ids)
        slot: list = [threading.Event(), None]  # the event, then the reply
        self._waiting[ident] = slot
        try:
            self._send({"id": ident, **fields})
            if not slot[0].wait(self.timeout if timeout is None else timeout):
                raise AgentError(f"no reply from olga serve within {self.timeout:g} s")
            if slot[1] is None:
                raise AgentError("the connection to olga serve closed"
                                 + (f": {self.close_reason}" if self.close_reason else ""))
            return slot[1]
        finally:
            self._waiting.pop(ident, None)

    def result(self, reply: dict):
        """A reply's result; :class:`AgentError` if it is an error."""
        if not reply.get("ok"):
            raise AgentError(reply.get("error", "error"), reply.get("errorinfo", ""),
                             reply.get("errorcode", ""))
        return reply.get("result")

    # ------------------------------------------------------------------ the API

    def run_tcl(self, script: str, timeout: float | None = None) -> str:
        """Evaluate a Tcl script in this client's interpreter; returns its result."""
        return self.result(self.request(timeout, tcl=script))

    def say(self, text: str, wait: bool = False, timeout: float | None = None, **options) -> int:
        """``olga::say`` the text (options as keywords: ``voice="en-us"``, ``rate=160``,
        ``ssml=True`` ...); returns the utterance id.  ``wait``: return when it has been
        spoken (needs the ``speech`` events, subscribed by default).  A text too long for one
        request line of the server (its greeting's ``max_line``; by default
        :data:`olga.server.net.Limits.max_line`, 1 MiB: a book) goes as several ``olga::say`` requests cut at sentence ends (:func:`say_requests`),
        which the server says one after the other; the id is then the last part's (it ends
        when the whole text has been said)."""
        ident = 0
        for script in say_requests(text, options, self.max_line):
            ident = int(self.run_tcl(script))
        if wait:
            self.wait_for("speech", ident, timeout)
        return ident

    def say_file(self, path: str, wait: bool = False, timeout: float | None = None,
                 **options) -> int:
        """:meth:`say` the text of a file of this client's (:func:`read_text_file`; ``-``:
        standard input); the server says it sentence by sentence, a text over one request
        line in parts.  (``olga::say -textfile`` would read a file on the server, which
        clients may not name.)"""
        return self.say(read_text_file(path), wait, timeout, **options)

    def bml(self, xml: str, wait: bool = False, timeout: float | None = None) -> dict:
        """Realise a BML block; returns ``{block, start, end, sync: {...}}`` as scheduled
        (session times).  ``wait``: return when the block has ended (``bml`` events)."""
        result = self.result(self.request(timeout, bml=xml))
        if wait:
            self.wait_for("bml", result["block"], timeout)
        return result

    def wait_for(self, kind: str, ident, timeout: float | None = None) -> None:
        """Wait until utterance ``ident`` has ended (``kind="speech"``) or BML block ``ident``
        (``kind="bml"``)."""
        end = time.monotonic() + (120.0 if timeout is None else timeout)
        with self._cond:
            while ident not in self._ended[kind]:
                if self.closed:
                    raise AgentError("the connection to olga serve closed while waiting")
                left = end - time.monotonic()
                if left <= 0:
                    raise AgentError(f"{kind} {ident} did not end within the time given")
                self._cond.wait(left)

    def subscribe(self, kinds="all") -> list:
        return self.result(self.request(subscribe=kinds))

    def events(self, timeout: float | None = None) -> Iterator[dict]:
        """The events received, in order; stops after ``timeout`` seconds without one (None:
        waits for ever, until the connection closes)."""
        while True:
            try:
                yield self._events.get(timeout=timeout if timeout is not None else 0.5)
            except queue.Empty:
                if timeout is not None or self.closed:
                    return

    def close(self) -> None:
        try:
            self._sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        self._sock.close()

    def __enter__(self) -> Agent:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
