"""Live lips from sound: audio blocks in -> incremental phone decoding -> tracks -> lip frames.

The chain (``olga listen``; docs/speech.md, "Live"):

1. a **source** yields audio blocks (``int16`` mono, 16 kHz, ``block_s`` long) with the time
   each block is complete: :class:`MicrophoneSource` (PortAudio through ``sounddevice``) or
   :class:`FileSource` (a recording played in real time, or as fast as possible with the block
   arrival times it would have had);
2. :class:`LiveLips` feeds each block to a PocketSphinx phone decoder (one utterance, decoded
   incrementally), takes its partial phone segmentation, turns the last ``window_s`` of audio
   and phones into an Utterance and runs the co-articulation model on it;
3. it emits the lip frames (``fps``) up to ``latency_s`` behind the newest sound: a frame at
   sound time ``t`` is produced when the block holding ``t + latency_s`` has been decoded.
   ``latency_s`` is the look-ahead the decoder and the (zero-phase) smoothing need; each frame
   records when it was made (``made``: block arrival + the measured compute time).

:func:`measure_latency` runs a recording with known closures through the chain and reports,
per acoustic /p b m/ closure, the time from the sound to the first lip frame that shows it.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from olga.errors import MissingDependency, OlgaError

SAMPLE_RATE = 16000
DEFAULT_BLOCK_S = 0.02
#: the decoder's and the smoothing's look-ahead: 70 ms reaches the same /p b m/ closures as
#: 80 ms (61 of 82 on Piper and eSpeak speech of five sentences), 60 ms two fewer
DEFAULT_LATENCY_S = 0.07


@dataclass(frozen=True)
class Block:
    samples: np.ndarray  # (k,) int16 at SAMPLE_RATE
    start: float  # sound time of the first sample, s
    arrival: float  # when the block is complete (on the source's clock), s


@dataclass(frozen=True)
class Frame:
    time: float  # sound time it shows, s
    values: dict  # {param: value}
    made: float  # when it was made (source clock), s


class FileSource:
    """A recording as blocks.  ``realtime``: each block is handed over when it would have been
    heard (a file played in real time); else at once, with the same arrival times."""

    def __init__(self, audio, block_s: float = DEFAULT_BLOCK_S, realtime: bool = True):
        from olga.speech.backends import recorded

        if isinstance(audio, tuple):
            samples, sr = audio
        else:
            samples, sr = recorded.read(audio)
        self.samples = recorded.resample(np.asarray(samples, np.int16), int(sr), SAMPLE_RATE)
        self.block = max(1, int(round(block_s * SAMPLE_RATE)))
        self.realtime = realtime
        #: ``time.perf_counter()`` when the first sample was heard (set by :meth:`blocks`)
        self.t0: float | None = None

    def blocks(self) -> Iterator[Block]:
        t0 = self.t0 = time.perf_counter()
        for k in range(0, self.samples.size, self.block):
            chunk = self.samples[k:k + self.block]
            arrival = (k + chunk.size) / SAMPLE_RATE
            if self.realtime:
                wait = t0 + arrival - time.perf_counter()
                if wait > 0:
                    time.sleep(wait)
            yield Block(chunk, k / SAMPLE_RATE, arrival)


class MicrophoneSource:
    """The default audio input (PortAudio), 16 kHz mono blocks, until ``duration_s``."""

    realtime = True

    def __init__(self, block_s: float = DEFAULT_BLOCK_S, duration_s: float | None = None):
        try:
            import sounddevice as sd
        except (ImportError, OSError) as exc:
            raise MissingDependency("audio input (PortAudio)", "pip install sounddevice; "
                                    "apt-get install libportaudio2") from exc
        try:
            devices = sd.query_devices()
            inputs = [d for d in devices if d.get("max_input_channels", 0) > 0]
        except Exception as exc:  # noqa: BLE001 - PortAudio's errors are plain Exceptions
            raise OlgaError(f"no audio input: PortAudio cannot list devices ({exc})") from exc
        if not inputs:
            raise OlgaError("no audio input device (microphone) on this machine: olga listen "
                            "needs one; to try the chain, play a recording through it with "
                            "olga listen --file take.wav")
        self.sd = sd
        self.block = max(1, int(round(block_s * SAMPLE_RATE)))
        self.duration = duration_s
        self.t0: float | None = None

    def blocks(self) -> Iterator[Block]:
        import queue

        q: queue.Queue = queue.Queue()

        def callback(indata, frames, t, status):  # PortAudio's thread
            q.put(np.array(indata[:, 0], np.int16))

        n = 0
        self.t0 = time.perf_counter()
        with self.sd.InputStream(samplerate=SAMPLE_RATE, channels=1, dtype="int16",
                                 blocksize=self.block, callback=callback):
            while self.duration is None or n / SAMPLE_RATE < self.duration:
                chunk = q.get()
                # complete when its last sample was heard (the stream's own count)
                yield Block(chunk, n / SAMPLE_RATE, (n + chunk.size) / SAMPLE_RATE)
                n += chunk.size


class LiveLips:
    """Incremental decoding and lip frames (see the module docstring)."""

    def __init__(self, latency_s: float = DEFAULT_LATENCY_S, fps: float = 100.0,
                 window_s: float = 1.5, model: str = "rules"):
        from olga.speech.backends import sphinx
        from olga.speech.models import get_model

        if not 0.0 <= latency_s <= 2.0:
            raise OlgaError(f"latency must be 0-2 s, got {latency_s!r}")
        if not 1.0 <= fps <= 1000.0:
            raise OlgaError(f"fps must be 1-1000, got {fps!r}")
        self.latency = float(latency_s)
        self.fps = float(fps)
        self.window = float(window_s)
        self.model = get_model(model)
        self.decoder = sphinx.decoder("phones", SAMPLE_RATE)
        self.decoder.start_utt()
        self.audio = np.zeros(0, np.int16)
        self.next_frame = 0
        self.compute_s: list[float] = []  # wall clock per block
        self.compute_cpu_s: list[float] = []  # CPU time of this process per block

    def close(self) -> None:
        try:
            self.decoder.end_utt()
        except RuntimeError:
            pass

    def _utterance(self, now: float):
        """The last ``window`` s of audio with the decoder's phones so far, as an Utterance
        (times from the window's start ``w0``)."""
        from olga.speech.backends import recorded, sphinx

        w0 = max(0.0, now - self.window)
        a = int(w0 * SAMPLE_RATE)
        items: list[tuple[str | None, list]] = []
        run: list = []
        for s in self.decoder.seg() or []:
            t0, t1 = s.start_frame * sphinx.FRAME_S, (s.end_frame + 1) * sphinx.FRAME_S
            if t1 <= w0:
                continue
            t0, t1 = max(t0, w0) - w0, t1 - w0
            if s.word in ("SIL", "<sil>", "<s>", "</s>") or s.word.startswith(("+", "[")):
                if run:
                    items.append(("phones", run))
                    run = []
                items.append((None, [("SIL", t0, t1)]))
            else:
                run.append((s.word, t0, t1))
        if run:
            items.append(("phones", run))
        u = recorded._utterance(self.audio[a:], SAMPLE_RATE, items, "",
                                {"alignment": "sphinx", "rate": 175, "backend": "live"})
        return u, w0

    def feed(self, block: Block, compute: bool = True) -> list[Frame]:
        """Decode one block; the frames now due (sound time <= newest sound - latency).
        ``compute`` False: decode only (the chain is behind the sound: the frames due are made
        by the next call that computes, all from one evaluation of the tracks)."""
        c0, p0 = time.perf_counter(), time.process_time()
        x = np.ascontiguousarray(block.samples, np.int16)
        if x.size:
            self.decoder.process_raw(x.tobytes(), False, False)
        self.audio = np.concatenate([self.audio, x])
        now = self.audio.size / SAMPLE_RATE
        last = int(np.floor((now - self.latency) * self.fps + 1e-9))
        frames: list[Frame] = []
        if compute and last >= self.next_frame:
            u, w0 = self._utterance(now)
            times = np.arange(self.next_frame, last + 1) / self.fps
            tracks = self.model.tracks(u)
            values = {name: tr.at(times - w0) for name, tr in tracks.items()}
            spent = time.perf_counter() - c0
            made = block.arrival + spent
            frames = [Frame(float(t), {n: float(v[i]) for n, v in values.items()}, made)
                      for i, t in enumerate(times)]
            self.next_frame = last + 1
        self.compute_s.append(time.perf_counter() - c0)
        self.compute_cpu_s.append(time.process_time() - p0)
        return frames


#: a real-time source's block that comes this much after its sound was complete is decoded
#: without computing frames (the chain catches up; see :meth:`LiveLips.feed`)
BEHIND_S = 0.03
#: ... but frames are made at least every this much sound
MAX_SKIP_S = 0.1


def run(source, lips: LiveLips, on_frame=None) -> list[Frame]:
    """Drive the chain to the end of the source; ``on_frame(frame)`` for each lip frame.
    When a real-time source's blocks come late (the machine is busy), they are decoded without
    making frames until the chain has caught up, so the lips do not fall further behind."""
    out = []
    realtime = getattr(source, "realtime", True)
    computed = -1.0
    compute = True
    try:
        for block in source.blocks():
            t0 = getattr(source, "t0", None)
            late = (realtime and t0 is not None
                    and time.perf_counter() - t0 - block.arrival > BEHIND_S)
            # late or not, a frame every MAX_SKIP_S of sound (the face must not freeze)
            compute = not late or block.arrival - computed >= MAX_SKIP_S
            if compute:
                computed = block.arrival
            for f in lips.feed(block, compute=compute):
                out.append(f)
                if on_frame is not None:
                    on_frame(f)
            last = block
        if not compute:  # the last block was decoded only: its frames now
            for f in lips.feed(Block(np.zeros(0, np.int16), last.start, last.arrival)):
                out.append(f)
                if on_frame is not None:
                    on_frame(f)
    finally:
        lips.close()
    return out


def measure_latency(reference, latency_s: float = DEFAULT_LATENCY_S, realtime: bool = False,
                    tolerance: float = 0.040) -> dict:
    """Sound-to-lips latency over the /p b m/ closures of ``reference`` (an Utterance whose
    phones are known): for each closure the waveform shows (its acoustic onset), the first lip
    frame within ``tolerance`` of the closure that shows it closed (>= 95 %), and the time it
    was made minus the time the onset's sound was complete at the input.  ``realtime`` plays
    the audio at its own pace (else the same arrival times, computed at once)."""
    from olga.speech import align

    src = FileSource((reference.samples, reference.sample_rate), realtime=realtime)
    lips = LiveLips(latency_s=latency_s)
    frames = run(src, lips)
    times = np.array([f.time for f in frames])
    closed = np.array([f.values["bilabial_occlusion"] >= 95.0 for f in frames])
    made = np.array([f.made for f in frames])
    marks = align.acoustic_landmarks(reference.samples, reference.sample_rate,
                                     reference.segments, ("p", "b", "m"))
    lat, hits = [], 0
    for m in marks:
        sel = np.flatnonzero(closed & (times >= m.onset - tolerance)
                             & (times <= m.release + tolerance))
        if sel.size:
            hits += 1
            k = sel[0]
            lat.append(made[k] - times[k])  # the frame made, minus when its sound was
    compute = np.array(lips.compute_s)
    cpu = np.array(lips.compute_cpu_s)
    block = src.block / SAMPLE_RATE
    return {"closures": len(marks), "reached": hits,
            "latency_ms_median": round(1000 * float(np.median(lat)), 1) if lat else None,
            "latency_ms_max": round(1000 * float(np.max(lat)), 1) if lat else None,
            "block_compute_ms_median": round(1000 * float(np.median(compute)), 2),
            "block_compute_ms_max": round(1000 * float(np.max(compute)), 2),
            "block_cpu_ms_median": round(1000 * float(np.median(cpu)), 2),
            # what an unloaded machine gives: the set latency, a block, the CPU time of a block
            "latency_ms_cpu_bound": round(1000 * (latency_s + block + float(np.median(cpu))),
                                          1),
            "set_latency_ms": round(1000 * latency_s, 1)}


class ChildChain:
    """The chain in a child process (``python -m olga.speech.listen``): a window's loop and the
    decoder then do not share one GIL.  :meth:`frames` yields the child's lip frames as they
    come; :attr:`t0` is the ``time.perf_counter()`` (system-wide monotonic) at which the
    child's first sample was heard; an error of the child is raised as :class:`OlgaError`."""

    def __init__(self, file=None, latency_s: float = DEFAULT_LATENCY_S, realtime: bool = True,
                 duration_s: float | None = None):
        if not 0.0 <= latency_s <= 2.0:
            raise OlgaError(f"latency must be 0-2 s, got {latency_s!r}")
        self.file = None if file is None else str(file)
        self.latency = float(latency_s)
        self.realtime = realtime
        self.duration = duration_s
        self.t0: float | None = None

    def frames(self) -> Iterator[Frame]:
        import subprocess
        import sys

        from olga.speech.recording_worker import _receive

        cmd = [sys.executable, "-m", "olga.speech.listen", "--latency", str(self.latency)]
        if self.file is not None:
            cmd += ["--file", self.file]
        if not self.realtime:
            cmd.append("--fast")
        if self.duration is not None:
            cmd += ["--duration", str(self.duration)]
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE)
        assert proc.stdout is not None
        try:
            while True:
                try:
                    msg = _receive(proc.stdout)
                except EOFError:
                    raise OlgaError("the listening process ended without a word") from None
                if msg[0] == "frame":
                    yield Frame(msg[1], msg[2], msg[3])
                elif msg[0] == "t0":
                    self.t0 = msg[1]
                elif msg[0] == "end":
                    if msg[1]:
                        raise OlgaError(msg[1])
                    return
        finally:
            if proc.poll() is None:
                proc.kill()
            proc.wait()


def _child(argv: list[str]) -> int:
    """``python -m olga.speech.listen [--file F] [--latency S] [--fast] [--duration S]``: the
    chain, its frames pickled on stdout (see :class:`ChildChain`)."""
    import argparse
    import sys

    from olga.speech.recording_worker import _send

    p = argparse.ArgumentParser(prog="python -m olga.speech.listen")
    p.add_argument("--file")
    p.add_argument("--latency", type=float, default=DEFAULT_LATENCY_S)
    p.add_argument("--fast", action="store_true")
    p.add_argument("--duration", type=float)
    a = p.parse_args(argv)
    out = sys.stdout.buffer
    sys.stdout = sys.stderr
    error = None
    try:
        source: FileSource | MicrophoneSource
        if a.file:
            source = FileSource(a.file, realtime=not a.fast)
        else:
            source = MicrophoneSource(duration_s=a.duration)
        lips = LiveLips(latency_s=a.latency)
        started = False

        def on_frame(f: Frame) -> None:
            nonlocal started
            if not started:
                _send(out, ("t0", source.t0))
                started = True
            _send(out, ("frame", f.time, f.values, f.made))  # (run as __main__: no Frame class)

        run(source, lips, on_frame)
    except OlgaError as exc:
        error = str(exc)
    except Exception as exc:  # noqa: BLE001 - the parent reports it, never a traceback
        error = f"{type(exc).__name__}: {exc}"
    _send(out, ("end", error))
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(_child(sys.argv[1:]))
