"""Audio playback through PortAudio (``sounddevice``), and the clock the face follows.

The animation clock *is* the audio stream's clock: the stream callback records, for every
buffer, how many frames of the utterance precede it and the DAC time at which it will sound;
``player.time()`` is that frame count / sample rate plus the stream time elapsed since the
buffer's DAC time.  Picture and sound therefore cannot drift apart, whatever the buffer sizes.

Without an audio device (no PortAudio library, e.g. ``apt-get install libportaudio2`` missing,
or no output device) the player warns **once** per process and runs a silent real-time clock
(``time.perf_counter``): the face still speaks.

Interface: ``player.start(utterance)``; ``player.enqueue(utterance)`` (streaming: appended to
what is playing, the clock runs on); ``player.time()`` (seconds since the start of the
utterance, or None when nothing plays); ``player.stop()``; ``player.done``.
"""

from __future__ import annotations

import math
import threading
import time
import warnings

import numpy as np

from olga.speech.tts import Utterance


class AudioWarning(UserWarning):
    """Audio output is unavailable; playback is silent."""


_warned = False
_warn_lock = threading.Lock()


def _warn_once(reason: str) -> None:
    global _warned
    with _warn_lock:
        if _warned:
            return
        _warned = True
    warnings.warn(f"no audio output ({reason}); speech plays silently on a real-time clock",
                  AudioWarning, stacklevel=3)


def _open_stream(sample_rate: int, callback, device=None):
    """A started ``sounddevice.OutputStream`` or raises ``RuntimeError`` with the reason."""
    try:
        import sounddevice as sd
    except OSError as exc:  # PortAudio shared library missing
        raise RuntimeError(f"{exc}: install it with 'apt-get install libportaudio2'") from exc
    except ImportError as exc:
        raise RuntimeError("python package sounddevice is not installed") from exc
    try:
        stream = sd.OutputStream(samplerate=sample_rate, channels=1, dtype="int16",
                                 callback=callback, device=device)
        stream.start()
    except Exception as exc:  # sounddevice.PortAudioError and friends: no usable device
        raise RuntimeError(f"cannot open an audio output stream: {exc}") from exc
    return stream


class Player:
    """Plays Utterances; its ``time()`` is the animation clock.

    ``open_stream(sample_rate, callback)`` is injectable for tests; by default PortAudio.
    """

    def __init__(self, device=None, open_stream=None):
        self._device = device
        self._open = open_stream or (lambda sr, cb: _open_stream(sr, cb, device))
        self._lock = threading.Lock()
        self._stream = None
        self._silent = False
        self._buf = np.zeros(0, np.int16)
        self._sr = 0
        self._pos = 0  # frames handed to the device
        self._anchor: tuple[int, float] | None = None  # (frames before buffer, its DAC time)
        self._t0 = None  # perf_counter at start (silent clock)
        self._active = False

    # -- control -------------------------------------------------------------------------------
    def start(self, utterance: Utterance) -> None:
        """Stop whatever plays and play ``utterance`` from its start."""
        self.stop()
        with self._lock:
            self._buf = np.ascontiguousarray(utterance.samples, dtype=np.int16)
            self._sr = int(utterance.sample_rate)
            self._pos = 0
            self._anchor = None
            self._active = True
            self._silent = False
        try:
            stream = self._open(self._sr, self._callback)
        except RuntimeError as exc:
            _warn_once(str(exc))
            stream = None
        with self._lock:
            self._stream = stream
            self._silent = stream is None
            self._t0 = time.perf_counter()

    def enqueue(self, utterance: Utterance) -> None:
        """Append ``utterance`` to what plays (or start it if nothing does)."""
        if not self._active:
            self.start(utterance)
            return
        if int(utterance.sample_rate) != self._sr:
            raise ValueError(f"cannot queue {utterance.sample_rate} Hz audio after {self._sr} Hz")
        with self._lock:
            self._buf = np.concatenate([self._buf, utterance.samples.astype(np.int16)])

    def stop(self) -> None:
        with self._lock:
            stream, self._stream = self._stream, None
            self._active = False
        if stream is not None:
            try:
                stream.stop()
                stream.close()
            except Exception:  # noqa: BLE001 - a dying device must not stop the face
                pass

    # -- clock ---------------------------------------------------------------------------------
    @property
    def duration(self) -> float:
        return self._buf.size / self._sr if self._sr else 0.0

    @property
    def silent(self) -> bool:
        return self._silent

    def time(self) -> float | None:
        """Seconds since the start of the utterance (clamped to its duration), or None."""
        with self._lock:
            if not self._active:
                return None
            if self._silent or self._stream is None:
                t = time.perf_counter() - self._t0
            elif self._anchor is None:
                t = 0.0
            else:
                frames, dac = self._anchor
                t = frames / self._sr + max(0.0, float(self._stream.time) - dac)
            return min(max(t, 0.0), self.duration)

    @property
    def done(self) -> bool:
        t = self.time()
        return t is None or t >= self.duration

    # -- PortAudio callback ----------------------------------------------------------------------
    def _callback(self, outdata, frames, time_info, status) -> None:
        with self._lock:
            n = max(0, min(frames, self._buf.size - self._pos))
            outdata[:n, 0] = self._buf[self._pos:self._pos + n]
            outdata[n:] = 0
            self._anchor = (self._pos, float(time_info.outputBufferDacTime))
            self._pos += n


class AudioClock:
    """A session clock (``now() -> float``) that follows the sound card while speech plays.

    Between utterances it runs on ``base`` (a wall clock); ``follow(player, t0)`` makes
    ``now() = t0 + player.time()`` for as long as the player plays, so everything on the
    animation time line (the face, gestures, scheduled scripts) runs on the audio stream's
    clock; when the sound ends (or ``release()``), it continues from there on ``base``.  It
    never goes backwards: it waits while the first buffer is still on its way to the DAC.
    """

    def __init__(self, base=None):
        if base is None:
            from olga.anim.clock import RealClock

            base = RealClock()
        self.base = base
        self._offset = 0.0
        self._player: Player | None = None
        self._t0 = 0.0
        self._last = -math.inf

    def __getattr__(self, name):
        # pause(), resume(), speed ... of the wall clock underneath
        if name == "base":
            raise AttributeError(name)
        return getattr(self.base, name)

    @property
    def following(self) -> bool:
        return self._player is not None

    def time_at(self, perf: float) -> float:
        """The time at ``perf`` (``time.perf_counter()``): ``now()`` moved on as the wall clock
        underneath moves (its speed, its pause)."""
        return self.now() + (self.base.time_at(perf) - self.base.now())

    def follow(self, player: Player, t0: float) -> None:
        self._player, self._t0 = player, float(t0)

    def release(self) -> None:
        t = self.now()
        self._player = None
        self._offset = t - self.base.now()

    def now(self) -> float:
        p = self._player
        a = p.time() if p is not None else None
        if p is not None and a is not None:
            t = self._t0 + a
            if a >= p.duration:  # the sound has ended: continue on the wall clock
                self._player = None
                self._offset = t - self.base.now()
        else:
            if p is not None:  # stopped from outside
                self._player = None
                self._offset = max(self._last, 0.0) - self.base.now()
            t = self.base.now() + self._offset
        t = max(t, self._last)
        self._last = t
        return t
