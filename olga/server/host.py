"""The main-thread side of ``olga serve``: requests between frames, replies, events.

The network thread (:mod:`olga.server.net`) hands over messages through :meth:`Host.deliver`,
which queues them and writes a byte into a pipe.  The main thread watches that pipe (a Tk file
handler in the window, ``select`` in the headless loop) and calls :meth:`Host.pump`, which runs
queued requests for at most a few milliseconds and then returns, so that frames keep their
rate however many clients send.  Clients take turns (one request each, round robin), so one
that sends many slow requests does not make the others wait behind all of them.  Each client's Tcl runs in its safe interpreter
(:mod:`olga.server.safe`) under a time limit.

Events go to the clients that subscribed to their kind (``subscribe``):

========== ==============================================================================
kind       events
========== ==============================================================================
speech     ``speech_start`` ``{utterance, text}``, ``speech_end`` ``{utterance}``
phoneme    ``phoneme`` ``{utterance, phoneme, viseme, duration}`` as each one starts
mark       ``mark`` ``{utterance, name}`` as each SSML ``<mark>`` (or BML ``<sync>``) is spoken
gesture    ``gesture_start|gesture_stroke|gesture_end`` ``{block, id, lexeme}`` (BML)
bml        ``blockProgress`` ``{block, status}``, ``syncPointProgress`` ``{block, id, sync}``,
           ``warning`` ``{block, message}``
========== ==============================================================================

Each has ``time``: the session's clock (which follows the sound card while speech plays),
seconds.  A client always gets its own ``output`` (``puts`` of scheduled scripts) and ``error``
(errors of its scheduled scripts) events.
"""

from __future__ import annotations

import logging
import os
import queue
import select
import time
from collections import deque
from collections.abc import Callable
from typing import TYPE_CHECKING

from olga.errors import OlgaError
from olga.server import PROTOCOL
from olga.server.safe import TIME_LIMIT, Registry

if TYPE_CHECKING:
    from olga.server.net import Server

log = logging.getLogger("olga.server")

EVENT_KINDS = ("speech", "phoneme", "mark", "gesture", "bml")
#: a reply's result may be this long (characters); longer is an error
MAX_RESULT = 4 << 20
#: the main thread runs requests this long (s) before it lets a frame through
PUMP_BUDGET = 0.006


class Host:
    """Runs the clients' requests on the main thread.  ``interp``: the main interpreter
    (:class:`olga.tclbridge.Interp`, its context's session is what clients drive)."""

    def __init__(self, interp, time_limit: float = TIME_LIMIT):
        self.interp = interp
        self.session = interp.context.session
        self.registry = Registry(interp)
        self.time_limit = time_limit
        self.server: Server | None = None
        self.max_line = 0  # bytes in one request line, told to clients in the greeting
        self.queue: queue.SimpleQueue = queue.SimpleQueue()
        self._inbox: dict[int, deque] = {}  # per client, in order
        self._turns: deque[int] = deque()  # clients with messages, whose turn is next
        self.wake_fd, self._wake_w = os.pipe()
        os.set_blocking(self.wake_fd, False)
        os.set_blocking(self._wake_w, False)
        self.subs: dict[int, set[str]] = {}
        self.handled = 0
        self.latencies: list[float] = []  # seconds from delivery to reply (last 20000)
        #: BML realizer (made on the first ``bml`` request)
        self.bml = None
        from olga.speech.speaker import Speaker

        self.speaker = Speaker.of(self.session)
        self.speaker.subscribe(self._on_speech, ("start", "mark", "end", "cut"))
        #: the phoneme subscription (its unsubscribe), while some client wants them
        self._phonemes: Callable[[], object] | None = None
        self._warm_up()

    def _warm_up(self) -> None:
        """Compute the inverse kinematics once now, so that a client's first gesture does not
        spend its time limit on it."""
        for script in ("olga::armpose auto right", "olga::armpose auto left",
                       "olga::gazepose camera"):
            self.interp.evaluate(script)

    # ------------------------------------------------------------------ from the network thread

    def deliver(self, message: tuple) -> None:
        self.queue.put((time.perf_counter(), message))
        try:
            os.write(self._wake_w, b"x")
        except BlockingIOError:  # the pipe is full: the main thread is being woken anyway
            pass

    def listen(self, host: str = "127.0.0.1", port: int = 7474, token: str | None = None,
               limits=None):
        from olga.server.net import Server

        self.server = server = Server(self.deliver, host, port, token, limits)
        self.max_line = server.limits.max_line
        server.start()
        return self.server

    def close(self) -> None:
        if self.server is not None:
            self.server.stop()
        self.registry.close()
        for fd in (self.wake_fd, self._wake_w):
            try:
                os.close(fd)
            except OSError:
                pass

    # ------------------------------------------------------------------ on the main thread

    def pump(self, budget: float = PUMP_BUDGET) -> bool:
        """Run queued requests for up to ``budget`` seconds; True if some are left."""
        try:
            while os.read(self.wake_fd, 4096):
                pass
        except (BlockingIOError, OSError):
            pass
        t0 = time.perf_counter()
        while True:  # each client's messages in order, the clients in turn (round robin)
            try:
                while True:
                    stamp, message = self.queue.get_nowait()
                    cid = message[1]
                    if cid not in self._inbox:
                        self._inbox[cid] = deque()
                        self._turns.append(cid)
                    self._inbox[cid].append((stamp, message))
            except queue.Empty:
                pass
            if not self._turns:
                return False
            cid = self._turns.popleft()
            box = self._inbox[cid]
            self._handle(*box.popleft())
            if box:
                self._turns.append(cid)
            else:
                del self._inbox[cid]
            if time.perf_counter() - t0 > budget:
                return bool(self._turns) or not self.queue.empty()

    def _handle(self, stamp: float, message: tuple) -> None:
        kind, cid, payload = message
        if kind == "open":
            self.subs[cid] = set()
            try:
                self.registry.add(cid, time_limit=self.time_limit,
                                  on_output=lambda chan, text, c=cid: self._own(
                                      c, {"event": "output", "channel": chan, "text": text}),
                                  on_error=lambda text, c=cid: self._own(
                                      c, {"event": "error", "message": text}))
            except Exception as exc:  # noqa: BLE001 - refuse this client, keep the others
                log.exception("cannot make client %d's interpreter", cid)
                if self.server is not None:
                    self.server.close(cid, f"cannot make its interpreter: {exc}")
        elif kind == "close":
            self.registry.remove(cid)
            self.subs.pop(cid, None)
            self._update_phonemes()
            if self.bml is not None:
                self.bml.forget(cid)
        elif kind == "request":
            self._request(stamp, cid, payload)

    def _reply(self, stamp: float, cid: int, ident, ok: bool, value, **extra) -> None:
        msg = {"id": ident, "ok": ok, "result" if ok else "error": value}
        msg.update(extra)
        self.handled += 1
        if self.server is not None:
            self.server.send(cid, msg, reply=True)
        self.latencies.append(time.perf_counter() - stamp)
        if len(self.latencies) > 40000:
            del self.latencies[:20000]

    def _request(self, stamp: float, cid: int, req: dict) -> None:
        ident = req.get("id")
        client = self.registry.clients.get(cid)
        if client is None:
            self._reply(stamp, cid, ident, False, "the client's interpreter is gone")
            return
        try:
            if req.get("hello"):
                self._subscribe(cid, req.get("subscribe") or [], True)
                self._reply(stamp, cid, ident, True, {
                    "server": "olga", "protocol": PROTOCOL, "client": cid,
                    "events": sorted(self.subs[cid]), "time": self.session.now(),
                    "max_line": self.max_line})
            elif "tcl" in req:
                self._tcl(stamp, cid, client, ident, req["tcl"])
            elif "bml" in req:
                result = self._realizer().submit(cid, req["bml"])
                self._reply(stamp, cid, ident, True, result)
            elif "subscribe" in req:
                self._subscribe(cid, req["subscribe"], True)
                self._reply(stamp, cid, ident, True, sorted(self.subs[cid]))
            elif "unsubscribe" in req:
                self._subscribe(cid, req["unsubscribe"], False)
                self._reply(stamp, cid, ident, True, sorted(self.subs[cid]))
            elif "ping" in req:
                self._reply(stamp, cid, ident, True, {"time": self.session.now()})
            else:  # the network thread checked the shape; a bug if it gets here
                self._reply(stamp, cid, ident, False, "unknown request")
        except OlgaError as exc:
            self._reply(stamp, cid, ident, False, str(exc))
        except Exception as exc:  # a bug: logged with its traceback, the server goes on
            log.exception("request of client %d failed", cid)
            self._reply(stamp, cid, ident, False, f"internal error: {type(exc).__name__}: {exc}")

    def _tcl(self, stamp, cid, client, ident, script: str) -> None:
        client.collect = []
        try:
            r = client.evaluate(script)
        finally:
            output, client.collect = "".join(client.collect), None
        extra = {"output": output} if output else {}
        if r.code in (3, 4):
            word = "break" if r.code == 3 else "continue"
            self._reply(stamp, cid, ident, False, f'invoked "{word}" outside of a loop', **extra)
        elif r.code == 1:
            self._reply(stamp, cid, ident, False, r.result, errorinfo=r.errorinfo,
                        errorcode=r.errorcode, **extra)
        elif len(r.result) > MAX_RESULT:
            self._reply(stamp, cid, ident, False, f"the result is {len(r.result)} characters "
                        f"long; at most {MAX_RESULT} go into a reply", **extra)
        else:
            self._reply(stamp, cid, ident, True, r.result, **extra)

    def _subscribe(self, cid: int, kinds, on: bool) -> None:
        names = list(EVENT_KINDS) if kinds == "all" else list(kinds)
        bad = [k for k in names if k not in EVENT_KINDS]
        if bad:
            raise OlgaError(f"unknown event kind {bad[0]!r}: must be one of "
                            f"{', '.join(EVENT_KINDS)} (or \"all\")")
        subs = self.subs.setdefault(cid, set())
        if on:
            subs.update(names)
        else:
            subs.difference_update(names)
        self._update_phonemes()

    def _realizer(self):
        if self.bml is None:
            from olga.bml.realizer import Realizer

            self.bml = Realizer(self.interp, emit=self.emit,
                                client_interp=lambda cid: self.registry.clients.get(cid))
        return self.bml

    # ------------------------------------------------------------------ events

    def wants(self, kind: str) -> bool:
        return any(kind in s for s in self.subs.values())

    def emit(self, kind: str, event: dict, only: int | None = None) -> None:
        """Send an event of ``kind`` to the clients subscribed to it (``only``: to that
        client, if subscribed).  ``time`` defaults to the session's clock."""
        if self.server is None:
            return
        event.setdefault("time", round(self.session.now(), 4))
        for cid, subs in list(self.subs.items()):
            if kind in subs and (only is None or cid == only):
                self.server.send(cid, event, reply=False)

    def _own(self, cid: int, event: dict) -> None:
        if self.server is not None:
            event.setdefault("time", round(self.session.now(), 4))
            self.server.send(cid, event, reply=False)

    def _on_speech(self, event) -> None:
        """The speaker's events (on the session clock) as server events."""
        if event.kind == "start":
            self.emit("speech", {"event": "speech_start", "utterance": event.id,
                                 "text": event.spoken.text if event.spoken else "",
                                 "time": round(event.time, 4)})
        elif event.kind == "mark":
            self.emit("mark", {"event": "mark", "utterance": event.id, "name": event.name,
                               "time": round(event.time, 4)})
        elif event.kind == "phoneme":
            self.emit("phoneme", {"event": "phoneme", "utterance": event.id,
                                  "phoneme": event.name, "viseme": viseme(event.name),
                                  "time": round(event.time, 4)})
        elif event.kind in ("end", "cut"):
            self.emit("speech", {"event": "speech_end", "utterance": event.id,
                                 "cut": event.kind == "cut", "time": round(event.time, 4)})

    def _update_phonemes(self) -> None:
        """Phoneme events are scheduled only while some client subscribes to them."""
        want = self.wants("phoneme")
        if want and self._phonemes is None:
            self._phonemes = self.speaker.subscribe(self._on_speech, ("phoneme",))
        elif not want and self._phonemes is not None:
            self._phonemes()
            self._phonemes = None

    # ------------------------------------------------------------------ figures

    def latency_figures(self) -> dict:
        import numpy as np

        if not self.latencies:
            return {"n": 0}
        a = np.asarray(self.latencies) * 1000.0
        return {"n": int(a.size), "p50_ms": round(float(np.percentile(a, 50)), 3),
                "p99_ms": round(float(np.percentile(a, 99)), 3),
                "max_ms": round(float(a.max()), 3)}


def viseme(phoneme: str) -> str | None:
    """The Oculus viseme of an eSpeak phoneme (``olga/export/tables/visemes.json``: by the
    phoneme, else by its first target class); None where the table leaves it undefined."""
    try:
        from olga.export.visemes import table
        from olga.speech.phonemes import lookup

        data = table()
        ph = lookup(phoneme)
        vis = data["phonemes"].get(ph.name)
        if vis is None and ph.classes:
            vis = data["classes"].get(ph.classes[0], data["classes"]["consonant"])
        return None if vis in (None, "-") else vis
    except Exception:  # noqa: BLE001 - the table is optional for events
        return None


# ---------------------------------------------------------------------------- headless


class HeadlessLoop:
    """The animation loop without a window: frames on a grid of ``1 / rate`` s while
    something moves (as the window's loop), requests handled the moment they come (``select``
    on the host's wake pipe), requests given only the time until the next frame is due."""

    def __init__(self, host: Host, rate: float = 60.0):
        self.host = host
        self.session = host.session
        self.interval = 1.0 / rate
        self.stopped = False
        self.kind = "headless"
        self._starts: deque[float] = deque(maxlen=121)
        self._ticks: deque[float] = deque(maxlen=120)

    def _moving(self) -> bool:
        from olga.anim import idle

        return self.session.busy() or idle.active(self.session)

    def frame_stats(self) -> dict:
        """``olga::stats`` of the headless loop: medians over its last 120 frames."""
        import numpy as np

        out: dict = {"frames": len(self._ticks), "view": "headless"}
        periods = np.diff(np.asarray(self._starts))
        periods = periods[np.isfinite(periods)]
        if len(periods):
            period = float(np.median(periods)) * 1000.0
            out["period_ms"] = round(period, 2)
            out["fps"] = round(1000.0 / period, 1) if period > 0 else 0.0
        if self._ticks:
            out["tick_ms"] = round(float(np.median(self._ticks)) * 1000.0, 3)
        out["load_average"] = round(os.getloadavg()[0], 2)
        return out

    def stop(self) -> None:
        self.stopped = True
        try:
            os.write(self.host._wake_w, b"x")
        except OSError:
            pass

    def run(self, until: float | None = None) -> None:
        """Run until :meth:`stop` (or ``exit`` in the main interpreter, or ``until`` seconds
        of wall-clock time)."""
        import _tkinter

        tk = self.host.interp.tk
        end = None if until is None else time.perf_counter() + until
        due = time.perf_counter()
        more = False
        while not self.stopped and self.host.interp.exit_code is None:
            now = time.perf_counter()
            if end is not None and now >= end:
                break
            moving = self._moving()
            if not moving:
                nxt = self.session.next_event()
                wait = 0.25 if nxt is None else min(0.25, max(0.0, nxt - self.session.now()))
                due = now + wait
                self._starts.append(float("nan"))  # no period across an idle gap
            else:
                if due < now - self.interval:  # more than a frame late: a new grid
                    due = now
                wait = max(0.0, due - now)
            if more:
                wait = 0.0
            if end is not None:
                wait = min(wait, max(0.0, end - now))
            select.select([self.host.wake_fd], [], [], wait)
            # requests get the time until the next frame is due (at least a little)
            budget = min(PUMP_BUDGET, max(0.0005, due - time.perf_counter() - 0.001))
            more = self.host.pump(budget)
            while tk.dooneevent(_tkinter.ALL_EVENTS | _tkinter.DONT_WAIT):
                pass
            now = time.perf_counter()
            if now >= due:
                start = now
                self.session.tick()
                self._ticks.append(time.perf_counter() - start)
                if self._moving():
                    self._starts.append(start)
                due += self.interval
