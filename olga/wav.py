"""16-bit mono PCM WAV files: the one reader and writer.

Samples are ``(k,) int16`` (written as they are) or floats in [-1, 1], converted with the
scale the whole toolkit uses: ``int16 = round(x * 32768)``, clipped to [-32768, 32767], the
inverse of ``x = int16 / 32768`` (``Utterance.float_samples``, ``olga.video.Soundtrack``).  So
int16 sound that went through float (mixing, the soundtrack) comes back bit for bit; a float
of +1.0 is written as 32767 (the largest sample), anything beyond [-1, 1] is clipped.
Files are written atomically (``olga.fileio``).
"""

from __future__ import annotations

import io
import wave
from pathlib import Path

import numpy as np

from olga.errors import OlgaError
from olga.fileio import atomic_write

#: float sample 1.0 in int16 units (the toolkit's one scale; see the module docstring)
SCALE = 32768.0


def to_int16(samples) -> np.ndarray:
    """``(k,) int16``: int16 input as it is, float input scaled by :data:`SCALE`, rounded
    and clipped.  NaN is refused (it has no sample value)."""
    x = np.asarray(samples)
    if x.dtype == np.int16:
        return x
    if x.dtype.kind not in "fiu":
        raise OlgaError(f"audio samples must be numbers, got dtype {x.dtype}")
    x = x.astype(np.float64)
    if x.size and not np.isfinite(x).all():
        raise OlgaError("audio samples contain NaN or infinity")
    return np.clip(np.round(x * SCALE), -32768, 32767).astype(np.int16)


def to_float(samples) -> np.ndarray:
    """``(k,) float32`` in [-1, 1) of int16 samples (``int16 / 32768``)."""
    return np.asarray(samples, dtype=np.int16).astype(np.float32) / np.float32(SCALE)


def wav_bytes(samples, sample_rate: int) -> bytes:
    """A 16-bit mono PCM WAV file of ``samples (k,)`` (int16, or float in [-1, 1])."""
    x = to_int16(samples)
    if x.ndim != 1:
        raise OlgaError(f"a WAV here is mono: samples must be (k,), got shape {x.shape}")
    rate = int(sample_rate)
    if not 1000 <= rate <= 384_000:
        raise OlgaError(f"WAV sample rate {sample_rate!r}: must be within 1000..384000 Hz")
    buf = io.BytesIO()
    with wave.open(buf, "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(np.ascontiguousarray(x, dtype="<i2").tobytes())
    return buf.getvalue()


def write_wav(path, samples, sample_rate: int) -> Path:
    """Write :func:`wav_bytes` to ``path`` atomically; returns the path."""
    return atomic_write(Path(path), wav_bytes(samples, sample_rate))


def read_wav(path) -> tuple[np.ndarray, int]:
    """``samples (k,) int16`` and the sample rate of a mono 16-bit WAV."""
    try:
        with wave.open(str(path), "rb") as w:
            if w.getsampwidth() != 2 or w.getnchannels() != 1:
                raise OlgaError(f"{path}: expected 16-bit mono WAV, got {w.getnchannels()} "
                                f"channel(s) of {8 * w.getsampwidth()} bits")
            data = w.readframes(w.getnframes())
            return np.frombuffer(data, "<i2").astype(np.int16), w.getframerate()
    except (wave.Error, EOFError) as exc:
        raise OlgaError(f"{path}: not a WAV file ({exc})") from None


class WavStream:
    """A 16-bit mono PCM WAV written as the audio comes: ``add(samples)`` appends, ``close()``
    fixes the header's sizes and renames the file into place (``olga.fileio.AtomicOutput``),
    ``abort()`` removes it.  Memory: the chunk being written.  Also a context manager (close on
    success, abort on an exception)."""

    def __init__(self, path, sample_rate: int):
        from olga.fileio import AtomicOutput

        rate = int(sample_rate)
        if not 1000 <= rate <= 384_000:
            raise OlgaError(f"WAV sample rate {sample_rate!r}: must be within 1000..384000 Hz")
        self.rate = rate
        self.frames = 0
        self._out = AtomicOutput(Path(path), suffix=".wav")
        self._file = open(self._out.tmp, "wb")  # noqa: SIM115 - closed in close/abort
        self._file.write(self._header(0))

    def _header(self, frames: int) -> bytes:
        import struct

        data = 2 * frames
        if data > 0xFFFFFFFF - 36:
            raise OlgaError(f"a WAV file holds at most 4 GiB of samples, got {data} bytes")
        return (b"RIFF" + struct.pack("<I", 36 + data) + b"WAVE"
                + b"fmt " + struct.pack("<IHHIIHH", 16, 1, 1, self.rate, 2 * self.rate, 2, 16)
                + b"data" + struct.pack("<I", data))

    def add(self, samples) -> None:
        x = to_int16(samples)
        if x.ndim != 1:
            raise OlgaError(f"a WAV here is mono: samples must be (k,), got shape {x.shape}")
        self._file.write(np.ascontiguousarray(x, dtype="<i2").tobytes())
        self.frames += int(x.shape[0])

    def close(self) -> Path:
        try:
            self._file.seek(0)
            self._file.write(self._header(self.frames))
            self._file.close()
        except BaseException:
            self.abort()
            raise
        return self._out.commit()

    def abort(self) -> None:
        try:
            self._file.close()
        finally:
            self._out.discard()

    def __enter__(self) -> WavStream:
        return self

    def __exit__(self, kind, value, tb) -> None:
        if kind is None:
            self.close()
        else:
            self.abort()
