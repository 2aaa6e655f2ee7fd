"""``olga listen --window``: the live chain of :mod:`olga.speech.listen` driving the main
window's lips (microphone, or ``--file take.wav`` played as if live).

The chain (audio blocks -> incremental phone decoding -> tracks -> lip frames) runs in a child
process (:class:`olga.speech.listen.ChildChain`: the decoder and the window's drawing do not
share one GIL; :class:`InProcess` runs it in a thread instead); the Tk loop takes the newest frame every few milliseconds (:class:`WindowLips`) and
poses the session's articulation parameters with it, so the 3D view shows it at its next
frame.  For every frame it records when it was put on the face and when the view had drawn
it: :meth:`WindowLips.report` gives the latency from the sound to the lip frame (median, 95th
percentile, largest), both "posed" and "drawn", and, where the phones of the sound are known
(:func:`closure_latency`), from each acoustic /p b m/ closure to the first drawn frame showing
the lips closed.  Times: seconds of sound from the start of the source; latencies in ms.
"""

from __future__ import annotations

import queue
import threading
import time

import numpy as np

from olga.errors import OlgaError

POLL_MS = 5


class InProcess:
    """The chain in this process (a thread of it): ``source`` feeding ``lips``."""

    def __init__(self, source, lips):
        self.source = source
        self.lips = lips
        self.latency = lips.latency

    @property
    def t0(self):
        return self.source.t0

    def frames(self):
        from olga.speech import listen

        frames: queue.SimpleQueue = queue.SimpleQueue()
        done = object()

        def work() -> None:
            try:
                listen.run(self.source, self.lips, frames.put)
            finally:
                frames.put(done)

        threading.Thread(target=work, daemon=True).start()
        while (f := frames.get()) is not done:
            yield f


class WindowLips:
    """Drive ``window``'s session from ``chain`` (:class:`olga.speech.listen.ChildChain`, or
    :class:`InProcess`): see the module docstring.  ``on_done()`` is called in the Tk thread
    once the sound has ended and the last frame is drawn."""

    def __init__(self, window, chain, on_done=None):
        self.window = window
        self.session = window.session
        self.chain = chain
        self.on_done = on_done
        self.frames: list = []  # every frame, in order
        self.posed: list[float] = []  # perf_counter when each frame was put on the face
        self.drawn: list[float | None] = []  # perf_counter when the view had drawn it
        self.error: str | None = None
        self.done = False
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._undrawn: list[int] = []
        self._drawn_count = 0
        known = set(self.session.mixer.parameters) if self.session.mixer is not None else set()
        self._known = known

    def start(self) -> None:
        threading.Thread(target=self._run, name="olga-listen", daemon=True).start()
        self.window.root.after(POLL_MS, self._poll)

    def _run(self) -> None:
        try:
            for frame in self.chain.frames():
                self._queue.put(frame)
        except OlgaError as exc:
            self.error = str(exc)
        except Exception as exc:  # noqa: BLE001 - reported in the window, never a traceback
            self.error = f"{type(exc).__name__}: {exc}"
        self._queue.put(None)

    def _frames_drawn(self) -> int:
        view = getattr(self.window.view, "view", None)
        n = getattr(view, "frames_drawn", None)
        return int(n) if n is not None else -1

    def _shown_at(self) -> float | None:
        """When the vertices the view has drawn last were handed to it (None: a view that
        does not say)."""
        view = getattr(self.window.view, "view", None)
        at = getattr(view, "drawn_vertices_at", None)
        return float(at) if at is not None else None

    def _poll(self) -> None:
        now = time.perf_counter()
        shown = self._shown_at()
        if shown is not None:  # drawn: the view's last frame shows vertices made after it
            still = [k for k in self._undrawn if self.posed[k] >= shown]
            for k in self._undrawn:
                if self.posed[k] < shown:
                    self.drawn[k] = now
            self._undrawn = still
        else:
            drawn = self._frames_drawn()
            if drawn != self._drawn_count and self._undrawn:  # the view drew something
                for k in self._undrawn:
                    self.drawn[k] = now
                self._undrawn = []
            self._drawn_count = drawn
        newest, ended = None, False
        while True:
            try:
                frame = self._queue.get_nowait()
            except queue.Empty:
                break
            if frame is None:
                ended = True
                break
            self.frames.append(frame)
            self.posed.append(now)
            self.drawn.append(None)
            self._undrawn.append(len(self.frames) - 1)
            newest = frame
        if newest is not None:
            self.session.pose({k: v for k, v in newest.values.items() if k in self._known})
            view = getattr(self.window.view, "view", None)
            animator = getattr(self.window, "animator", None)
            if getattr(view, "draw_queued", False) and animator is not None:
                # the view is about to draw vertices ticked before this pose: tick again now,
                # so that draw shows it (else it waits for the draw after: a frame more)
                animator.frame_now()
        if ended and not self._undrawn:
            self.done = True
            if self.on_done is not None:
                self.on_done()
            return
        if ended:
            self._queue.put(None)  # once more, after the last frame has been drawn
        self.window.root.after(POLL_MS, self._poll)

    def latencies(self, drawn: bool = True) -> np.ndarray:
        """Seconds from each frame's sound being heard to its being posed (or drawn)."""
        t0 = self.chain.t0
        if t0 is None:
            return np.zeros(0)
        at = self.drawn if drawn else self.posed
        return np.array([a - (t0 + f.time) for f, a in zip(self.frames, at, strict=True)
                         if a is not None])

    def report(self) -> dict:
        """The latency figures (ms; see the module docstring)."""
        out: dict = {"frames": len(self.frames),
                     "frames_closed": sum(f.values.get("bilabial_occlusion", 0.0) >= 95.0
                                          for f in self.frames)}
        for kind, drawn in (("posed", False), ("drawn", True)):
            lat = self.latencies(drawn)
            if lat.size:
                out[f"latency_{kind}_ms_median"] = round(1000 * float(np.median(lat)), 1)
                out[f"latency_{kind}_ms_p95"] = round(1000 * float(np.percentile(lat, 95)), 1)
                out[f"latency_{kind}_ms_max"] = round(1000 * float(lat.max()), 1)
        out["set_latency_ms"] = round(1000 * self.chain.latency, 1)
        stats = getattr(self.window, "frame_stats", None)
        if stats is not None:  # where the window's frame time goes (medians, ms)
            st = stats()
            for key in ("fps", "period_ms", "tick_ms", "upload_ms", "draw_ms", "blit_ms",
                        "swap_ms", "sliders_ms", "load_average"):
                if isinstance(st.get(key), (int, float)):
                    out[f"view_{key}"] = st[key]
        return out


def closure_latency(lips: WindowLips, reference, tolerance: float = 0.040) -> dict:
    """For each acoustic /p b m/ closure of ``reference`` (an Utterance of the same sound whose
    phones are known): the first drawn frame within ``tolerance`` of it showing the lips closed
    (>= 95 %), and its delay after the closure's onset was heard."""
    from olga.speech import align

    t0 = lips.chain.t0
    marks = align.acoustic_landmarks(reference.samples, reference.sample_rate,
                                     reference.segments, ("p", "b", "m"))
    delays, reached = [], 0
    for m in marks:
        for f, d in zip(lips.frames, lips.drawn, strict=True):
            if (d is not None and m.onset - tolerance <= f.time <= m.release + tolerance
                    and f.values.get("bilabial_occlusion", 0.0) >= 95.0):
                reached += 1
                delays.append(d - (t0 + max(f.time, m.onset)))
                break
    return {"closures": len(marks), "closures_reached": reached,
            "closure_latency_ms_median": round(1000 * float(np.median(delays)), 1)
            if delays else None,
            "closure_latency_ms_max": round(1000 * float(np.max(delays)), 1) if delays else None}


def screenshot(root, path) -> None:
    """The window as it is on the X screen, saved as PNG (atomically)."""
    from olga.app.grab import save_window_png

    save_window_png(root, path)


# -- the command ---------------------------------------------------------------------------

def configure(parser) -> None:
    from olga.speech import listen_cli

    listen_cli.configure(parser)
    parser.add_argument("--window", action="store_true",
                        help="drive the main window's lips (with the default character) "
                             "instead of printing the frames")
    parser.add_argument("--screenshot", metavar="PNG",
                        help="with --window: at the end, save the window showing the frame "
                             "where the lips were most closed")
    parser.add_argument("--report", metavar="JSON",
                        help="with --window: write the latency figures as JSON")
    parser.add_argument("--stay", action="store_true",
                        help="with --window: keep the window open when the sound has ended")


def main(args) -> int:
    from olga.speech import listen, listen_cli

    if not args.window:
        for opt in ("screenshot", "report", "stay"):
            if getattr(args, opt):
                raise OlgaError(f"--{opt} goes with --window")
        return listen_cli.main(args)
    import json

    from olga import paths
    from olga.app import window as appwindow

    if not args.file:
        listen.MicrophoneSource(duration_s=args.duration)  # no microphone: say so now
    chain = listen.ChildChain(args.file, latency_s=args.latency, realtime=not args.fast,
                              duration_s=args.duration)
    state: dict = {}

    def setup(window) -> None:
        def finished() -> None:
            report = driver.report()
            if driver.error:
                window.interp.write("stderr", f"olga listen: {driver.error}\n")
                report["error"] = driver.error
            state["report"] = report
            if args.screenshot and driver.frames:
                shoot()
            else:
                close()

        def close() -> None:
            if args.report:
                from olga.fileio import atomic_write

                atomic_write(args.report, json.dumps(state["report"], indent=1).encode())
            if not args.stay:
                window.root.after(200, window.quit)

        def shoot() -> None:
            """The window showing the frame of the sound where the lips were most closed
            (shown again, once the sound has ended, so the picture is that frame's)."""
            k = int(np.argmax([f.values.get("bilabial_occlusion", 0.0) for f in driver.frames]))
            frame = driver.frames[k]
            window.session.pose({n: v for n, v in frame.values.items() if n in driver._known})
            start = driver._frames_drawn()

            def grab(tries: int = 0) -> None:
                if driver._frames_drawn() < start + 2 and tries < 200:
                    window.root.after(20, lambda: grab(tries + 1))
                    return
                screenshot(window.root, args.screenshot)
                state["report"]["screenshot_sound_time_s"] = round(frame.time, 3)
                state["report"]["screenshot_bilabial_occlusion"] = round(
                    frame.values.get("bilabial_occlusion", 0.0), 1)
                close()

            grab()

        driver = WindowLips(window, chain, on_done=finished)
        # start once the window shows its first frame
        window.root.after(300, driver.start)

    status = appwindow.run(paths.default_character(), setup=setup)
    report = state.get("report")
    if report is None:
        return status or 1
    print(" ".join(f"{k}={v}" for k, v in report.items()))
    return 1 if "error" in report else status
