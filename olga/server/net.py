"""The network thread of ``olga serve``: sockets, lines, limits, the token.

It runs beside the animation loop and never touches Tcl or the session: it reads
newline-delimited JSON, checks each line (size, UTF-8, JSON, the request's shape, the client's
rate and queue) and hands the requests to the main thread through ``deliver(message)`` (a
thread-safe callable, :class:`olga.server.host.Host` queues them and wakes its loop).  Replies
and events come back through :meth:`Server.send` from any thread; each client has its own
output buffer, so a client that does not read only fills its own buffer: its events are dropped
beyond :attr:`Limits.max_out` (it is told how many), and it is disconnected beyond
:attr:`Limits.max_out_hard`.  Nothing here blocks on a client.

Messages to ``deliver``: ``("open", cid, peer)``, ``("request", cid, request_dict)``,
``("close", cid, reason)``.
"""

from __future__ import annotations

import hmac
import ipaddress
import json
import logging
import selectors
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from olga.errors import OlgaError

log = logging.getLogger("olga.server")

#: the keys a request may have (besides "id"), each naming what the request is
REQUEST_KINDS = ("tcl", "bml", "subscribe", "unsubscribe", "ping")


class ServerError(OlgaError):
    """The server cannot start as asked (address, port, token)."""


@dataclass
class Limits:
    """What one client may do.  Figures are per client unless said otherwise."""

    max_line: int = 1 << 20  # bytes in one request line (1 MiB)
    max_queue: int = 64  # requests waiting or running; more are refused at once
    rate: float = 500.0  # requests per second, sustained (token bucket) ...
    burst: float = 500.0  # ... with this many at once
    idle_timeout: float = 900.0  # seconds without a request before the connection is closed
    auth_timeout: float = 10.0  # seconds to send the token after connecting
    max_out: int = 4 << 20  # bytes waiting to be sent before events are dropped
    max_out_hard: int = 32 << 20  # ... before the client is disconnected (it does not read)
    max_clients: int = 200  # connections at once (all clients)
    max_id: int = 200  # characters of a request id


def is_loopback(host: str) -> bool:
    if host in ("localhost",):
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _reject_constant(name: str):
    raise ValueError(f"{name} is not allowed in a request")


def parse_line(raw: bytes, max_id: int = 200) -> dict:
    """A request line as a dict; ``ValueError`` with a message naming what is wrong."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"the line is not UTF-8 (byte {exc.start}: {raw[exc.start:exc.start + 1]!r})") from None
    try:
        obj = json.loads(text, parse_constant=_reject_constant)
    except RecursionError:
        raise ValueError("the JSON is nested too deeply") from None
    except ValueError as exc:
        raise ValueError(f"the line is not JSON: {exc}") from None
    if not isinstance(obj, dict):
        raise ValueError(f"a request is a JSON object, got {type(obj).__name__}")
    ident = obj.get("id")
    if ident is not None and (isinstance(ident, bool) or not isinstance(ident, str | int)):
        raise ValueError(f"\"id\" must be a string or an integer, got {type(ident).__name__}")
    if isinstance(ident, str) and len(ident) > max_id:
        raise ValueError(f"\"id\" is longer than {max_id} characters")
    if isinstance(ident, int) and abs(ident) >= 2 ** 63:
        raise ValueError("\"id\" is out of range (|id| < 2**63)")
    return obj


def check_request(obj: dict) -> str:
    """The kind of a request (``tcl``, ``bml``, ...); ``ValueError`` if it is not one."""
    kinds = [k for k in REQUEST_KINDS if k in obj]
    unknown = sorted(set(obj) - set(REQUEST_KINDS) - {"id", "token", "client", "events"})
    if unknown:
        raise ValueError(f"unknown key {unknown[0]!r} in the request (keys: id and one of "
                         f"{', '.join(REQUEST_KINDS)})")
    if len(kinds) != 1:
        raise ValueError(f"a request has exactly one of {', '.join(REQUEST_KINDS)}"
                         + (f", got {', '.join(kinds)}" if kinds else ""))
    kind = kinds[0]
    value = obj[kind]
    if kind in ("tcl", "bml"):
        if not isinstance(value, str):
            raise ValueError(f"\"{kind}\" must be a string, got {type(value).__name__}")
        if "\x00" in value:
            raise ValueError(f"\"{kind}\" contains a NUL character (at {value.index(chr(0))})")
    if kind in ("subscribe", "unsubscribe"):
        if not (value == "all" or (isinstance(value, list)
                                   and all(isinstance(v, str) for v in value))):
            raise ValueError(f"\"{kind}\" is \"all\" or a list of event kinds")
    return kind


@dataclass(eq=False)
class Connection:
    cid: int
    sock: socket.socket
    peer: str
    inbuf: bytearray = field(default_factory=bytearray)
    out: bytearray = field(default_factory=bytearray)
    authed: bool = False
    closing: bool = False  # close once the output is sent
    close_at: float = 0.0
    opened: float = field(default_factory=time.monotonic)
    last: float = field(default_factory=time.monotonic)
    pending: int = 0
    tokens: float = 0.0
    stamp: float = field(default_factory=time.monotonic)
    dropped: int = 0
    mask: int = 0


class Server:
    """The listening socket and its thread.  ``token=None`` only on a loopback address."""

    def __init__(self, deliver: Callable[[tuple], object], host: str = "127.0.0.1",
                 port: int = 7474, token: str | None = None, limits: Limits | None = None):
        if not is_loopback(host) and not token:
            raise ServerError(f"refusing to listen on {host} (not a loopback address) without "
                              "a token: clients elsewhere must authenticate")
        self.deliver = deliver
        self.host = host
        self.limits = limits or Limits()
        self.token = token
        self._lock = threading.Lock()
        self._conns: dict[int, Connection] = {}
        self._next = 1
        self._stop = False
        self._sel = selectors.DefaultSelector()
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._wake_w.setblocking(False)
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        self._listen = socket.socket(family, socket.SOCK_STREAM)
        self._listen.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self._listen.bind((host, port))
        except OSError as exc:
            self._listen.close()
            raise ServerError(f"cannot listen on {host}:{port}: {exc.strerror}") from None
        self._listen.listen(64)
        self._listen.setblocking(False)
        self.port = self._listen.getsockname()[1]
        self._sel.register(self._listen, selectors.EVENT_READ, "listen")
        self._sel.register(self._wake_r, selectors.EVENT_READ, "wake")
        self._thread = threading.Thread(target=self._run, name="olga-server", daemon=True)
        #: counters for logs and tests
        self.refused = 0
        self.accepted = 0

    # ------------------------------------------------------------------ control

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop = True
        self._wake()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=5)

    def clients(self) -> list[int]:
        with self._lock:
            return [c.cid for c in self._conns.values() if c.authed]

    def _wake(self) -> None:
        try:
            self._wake_w.send(b"x")
        except (BlockingIOError, OSError):
            pass

    # ------------------------------------------------------------------ sending (any thread)

    def send(self, cid: int, message: dict, reply: bool = True) -> bool:
        """Queue ``message`` for client ``cid``; ``reply`` (a reply to one of its requests,
        never dropped) or an event (dropped while the client's output is over
        :attr:`Limits.max_out`).  False if the client is gone or the event was dropped."""
        line = (json.dumps(message, ensure_ascii=False, separators=(",", ":"),
                           allow_nan=False) + "\n").encode("utf-8")
        with self._lock:
            conn = self._conns.get(cid)
            if conn is None or conn.closing and not reply:
                return False
            if reply:
                conn.pending = max(0, conn.pending - 1)
            elif len(conn.out) > self.limits.max_out:
                conn.dropped += 1
                return False
            if conn.dropped and len(conn.out) <= self.limits.max_out // 2:
                note = {"event": "dropped", "count": conn.dropped,
                        "why": "the client did not read its events"}
                conn.out += (json.dumps(note) + "\n").encode()
                conn.dropped = 0
            conn.out += line
        self._wake()
        return True

    def close(self, cid: int, why: str = "closed by the server") -> None:
        with self._lock:
            conn = self._conns.get(cid)
            if conn is not None:
                conn.closing = True
                conn.close_at = time.monotonic() + 2.0
        self._wake()

    # ------------------------------------------------------------------ the thread

    def _run(self) -> None:
        try:
            while not self._stop:
                self._update_masks()
                for key, mask in self._sel.select(timeout=0.25):
                    what = key.data
                    if what == "listen":
                        self._accept()
                    elif what == "wake":
                        try:
                            while self._wake_r.recv(4096):
                                pass
                        except (BlockingIOError, OSError):
                            pass
                    else:
                        if mask & selectors.EVENT_READ:
                            self._read(what)
                        if mask & selectors.EVENT_WRITE:
                            self._write(what)
                self._flush_all()
                self._timeouts()
        except Exception:  # a bug: say so loudly, the main thread notices the thread died
            log.exception("the network thread stopped")
            raise
        finally:
            for conn in list(self._conns.values()):
                self._drop(conn, "the server stops")
            self._sel.close()
            self._listen.close()

    def _update_masks(self) -> None:
        with self._lock:
            conns = list(self._conns.values())
        for conn in conns:
            want = selectors.EVENT_READ | (selectors.EVENT_WRITE if conn.out else 0)
            if conn.closing:
                want = selectors.EVENT_WRITE if conn.out else selectors.EVENT_READ
            if want != conn.mask:
                self._sel.modify(conn.sock, want, conn)
                conn.mask = want

    def _accept(self) -> None:
        while True:
            try:
                sock, addr = self._listen.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError as exc:  # e.g. out of file descriptors: keep serving the others
                log.warning("accept failed: %s", exc)
                return
            sock.setblocking(False)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            peer = f"{addr[0]}:{addr[1]}"
            with self._lock:
                cid = self._next
                self._next += 1
                conn = Connection(cid, sock, peer, tokens=self.limits.burst)
                self._conns[cid] = conn
                n = len(self._conns)
            conn.mask = selectors.EVENT_READ
            self._sel.register(sock, selectors.EVENT_READ, conn)
            if n > self.limits.max_clients:
                self._refuse(conn, f"too many clients (at most {self.limits.max_clients})")

    def _refuse(self, conn: Connection, why: str, ident=None) -> None:
        self.refused += 1
        log.warning("refused client %s: %s", conn.peer, why)
        with self._lock:
            conn.out += (json.dumps({"id": ident, "ok": False, "error": why}) + "\n").encode()
            conn.closing = True
            conn.close_at = time.monotonic() + 2.0

    def _read(self, conn: Connection) -> None:
        try:
            data = conn.sock.recv(65536)
        except (BlockingIOError, InterruptedError):
            return
        except OSError as exc:
            self._drop(conn, f"read failed: {exc.strerror}")
            return
        if not data:
            self._drop(conn, "the client closed the connection")
            return
        if conn.closing:  # ignore what comes after a refusal
            return
        conn.last = time.monotonic()
        conn.inbuf += data
        while not conn.closing:
            nl = conn.inbuf.find(b"\n")
            if nl < 0:
                if len(conn.inbuf) > self.limits.max_line:
                    self._refuse(conn, f"line longer than {self.limits.max_line} bytes: "
                                       "connection closed")
                    conn.inbuf.clear()
                return
            line = bytes(conn.inbuf[:nl]).rstrip(b"\r")
            del conn.inbuf[:nl + 1]
            if len(line) > self.limits.max_line:
                self._refuse(conn, f"line longer than {self.limits.max_line} bytes: "
                                   "connection closed")
                conn.inbuf.clear()
                return
            if line.strip():
                self._line(conn, line)

    def _reply_now(self, conn: Connection, ident, error: str) -> None:
        with self._lock:
            conn.out += (json.dumps({"id": ident, "ok": False, "error": error},
                                    ensure_ascii=False) + "\n").encode("utf-8")

    def _line(self, conn: Connection, line: bytes) -> None:
        try:
            obj = parse_line(line, self.limits.max_id)
        except ValueError as exc:
            if not conn.authed:
                self._refuse(conn, f"authentication failed: {exc}")
            else:
                self._reply_now(conn, None, str(exc))
            return
        ident = obj.get("id")
        if not conn.authed:
            self._authenticate(conn, obj)
            return
        try:
            check_request(obj)
        except ValueError as exc:
            self._reply_now(conn, ident, str(exc))
            return
        now = time.monotonic()
        lim = self.limits
        conn.tokens = min(lim.burst, conn.tokens + (now - conn.stamp) * lim.rate)
        conn.stamp = now
        if conn.tokens < 1.0:
            self._reply_now(conn, ident, f"too many requests: at most {lim.rate:g} a second")
            return
        with self._lock:
            if conn.pending >= lim.max_queue:
                full = True
            else:
                full = False
                conn.pending += 1
        if full:
            self._reply_now(conn, ident, f"too many requests waiting (at most {lim.max_queue}):"
                                         " wait for replies before sending more")
            return
        conn.tokens -= 1.0
        self.deliver(("request", conn.cid, obj))

    def _authenticate(self, conn: Connection, obj: dict) -> None:
        given = obj.get("token")
        if self.token is not None:
            if not isinstance(given, str) or not given:
                self._refuse(conn, "authentication failed: the first line must be "
                                   "{\"token\": \"...\"} (olga.client reads it from the "
                                   "runtime folder)", obj.get("id"))
                return
            if not hmac.compare_digest(given.encode("utf-8", "replace"), self.token.encode()):
                self._refuse(conn, "authentication failed: wrong token", obj.get("id"))
                return
        conn.authed = True
        self.accepted += 1
        name = obj.get("client")
        log.info("client %d connected from %s%s", conn.cid, conn.peer,
                 f" ({name})" if isinstance(name, str) else "")
        self.deliver(("open", conn.cid, conn.peer))
        with self._lock:
            conn.pending += 1
        events = obj.get("events")
        self.deliver(("request", conn.cid, {"id": obj.get("id"), "hello": True,
                                            "subscribe": events if events is not None else []}))

    def _write(self, conn: Connection) -> None:
        with self._lock:
            data = bytes(conn.out[:1 << 20])
        if not data:
            return
        try:
            n = conn.sock.send(data)
        except (BlockingIOError, InterruptedError):
            return
        except OSError as exc:
            self._drop(conn, f"write failed: {exc.strerror}")
            return
        with self._lock:
            del conn.out[:n]

    def _flush_all(self) -> None:
        with self._lock:
            conns = [c for c in self._conns.values() if c.out]
        for conn in conns:
            self._write(conn)

    def _timeouts(self) -> None:
        now = time.monotonic()
        lim = self.limits
        with self._lock:
            conns = list(self._conns.values())
        for conn in conns:
            if conn.cid not in self._conns:
                continue
            if conn.closing:
                if not conn.out or now > conn.close_at:
                    self._drop(conn, "closed")
            elif len(conn.out) > lim.max_out_hard:
                log.warning("client %d (%s) does not read: %d bytes waiting, disconnected",
                            conn.cid, conn.peer, len(conn.out))
                self._drop(conn, "it did not read its replies")
            elif not conn.authed and now - conn.opened > lim.auth_timeout:
                self._refuse(conn, f"authentication failed: no token within "
                                   f"{lim.auth_timeout:g} s")
            elif conn.authed and now - conn.last > lim.idle_timeout and conn.pending == 0:
                log.info("client %d idle for %g s: closing", conn.cid, lim.idle_timeout)
                with self._lock:
                    conn.out += (json.dumps({"event": "closing", "why": f"idle for "
                                             f"{lim.idle_timeout:g} s"}) + "\n").encode()
                    conn.closing = True
                    conn.close_at = now + 2.0

    def _drop(self, conn: Connection, why: str) -> None:
        with self._lock:
            if self._conns.pop(conn.cid, None) is None:
                return
        try:
            self._sel.unregister(conn.sock)
        except (KeyError, ValueError):
            pass
        try:
            conn.sock.close()
        except OSError:
            pass
        if conn.authed:
            log.info("client %d (%s) gone: %s", conn.cid, conn.peer, why)
            self.deliver(("close", conn.cid, why))
