"""Exports of an utterance: WAV audio, timing JSON, and a speech scientist's plot (PNG).

All files are written atomically: a temporary file in the same folder, flushed and fsync'ed,
then renamed over the target.

JSON layout (times in seconds, tracks at the rate they were computed, 100 Hz or finer)::

    {"sample_rate": 22050,
     "phonemes": [{"phoneme": "p", "start": 0.101, "end": 0.134}, ...],
     "tracks": {"bilabial_occlusion": {"times": [...], "values": [...]}, ...}}
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from olga.fileio import atomic_write
from olga.speech.tts import Utterance


def write_wav(utterance: Utterance, path) -> Path:
    """16-bit mono PCM WAV of the utterance's samples as they are (``olga.wav``, atomic)."""
    from olga import wav

    return wav.write_wav(path, utterance.samples, utterance.sample_rate)


def timing(utterance: Utterance, tracks: dict) -> dict:
    """The JSON document (see the module docstring) as a dict."""
    return {
        "sample_rate": int(utterance.sample_rate),
        "phonemes": [
            {"phoneme": s.phoneme, "start": round(s.start, 6), "end": round(s.end, 6)}
            for s in utterance.segments
        ],
        "tracks": {
            name: {"times": np.round(tr.times, 6).tolist(), "values": np.round(tr.values, 3).tolist()}
            for name, tr in tracks.items()
        },
    }


def write_json(utterance: Utterance, tracks: dict, path) -> Path:
    return atomic_write(path, json.dumps(timing(utterance, tracks)).encode("utf-8"))


def _items(values: list) -> str:
    """``json.dumps(values)`` without its brackets: the items of a JSON array."""
    return json.dumps(values)[1:-1]


class JsonStream:
    """The timing JSON (the module docstring's layout, byte for byte what :func:`write_json`
    writes for the joined parts) written part by part: ``add(part)`` for each
    :class:`olga.speech.streaming.Part` in order, then ``close()``; ``abort()`` leaves nothing.

    The phonemes go straight into the file; the tracks (each a ``times`` and a ``values``
    array, so one after another in the document) go into unnamed temporary files beside it
    (removed by the system whatever happens) and are copied in at the end.  The document
    appears under its name only when it is complete (``olga.fileio.AtomicOutput``).  Memory:
    one part."""

    def __init__(self, path):
        import tempfile

        from olga.fileio import AtomicOutput

        self._out = AtomicOutput(Path(path), suffix=".json")
        self._file = open(self._out.tmp, "w", encoding="utf-8")  # noqa: SIM115
        self._folder = self._out.folder
        self._tmp = tempfile
        self._times = None
        self._values: dict = {}
        self._first_phoneme = True
        self._first_sample = True
        self.parts = 0

    def _spill(self):
        return self._tmp.TemporaryFile("w+", encoding="utf-8", dir=self._folder)

    def add(self, part) -> None:
        from olga.speech.rules import PARAMETERS

        f = self._file
        if self.parts == 0:
            f.write(f'{{"sample_rate": {int(part.sample_rate)}, "phonemes": [')
            self._times = self._spill()
            self._values = {name: self._spill() for name in PARAMETERS}
        self.parts += 1
        rows = [{"phoneme": s.phoneme, "start": round(s.start, 6), "end": round(s.end, 6)}
                for s in part.segments()]
        if rows:
            f.write(("" if self._first_phoneme else ", ") + _items(rows))
            self._first_phoneme = False
        times = part.own_times()
        if times.size:
            sep = "" if self._first_sample else ", "
            self._times.write(sep + _items(np.round(times, 6).tolist()))
            values = part.own_values()
            for j, name in enumerate(self._values):
                self._values[name].write(sep + _items(np.round(values[:, j], 3).tolist()))
            self._first_sample = False

    def close(self) -> Path:
        import shutil

        from olga.errors import OlgaError

        try:
            if self.parts == 0:
                raise OlgaError(f"{self._out.path}: nothing was said, no timing to write")
            f = self._file
            f.write('], "tracks": {')
            for i, (name, spill) in enumerate(self._values.items()):
                f.write(("" if i == 0 else ", ") + json.dumps(name) + ': {"times": [')
                self._times.seek(0)
                shutil.copyfileobj(self._times, f)
                f.write('], "values": [')
                spill.seek(0)
                shutil.copyfileobj(spill, f)
                f.write("]}")
            f.write("}}")
            f.close()
        except BaseException:
            self.abort()
            raise
        self._drop_spills()
        return self._out.commit()

    def _drop_spills(self) -> None:
        for spill in [self._times, *self._values.values()]:
            if spill is not None:
                spill.close()

    def abort(self) -> None:
        try:
            self._file.close()
            self._drop_spills()
        finally:
            self._out.discard()


# -- plot ---------------------------------------------------------------------------------------

_COLOURS = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
            (140, 86, 75), (227, 119, 194)]


def _font(size):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        return ImageFont.load_default()


def _nice_step(span: float, target: int = 10) -> float:
    raw = span / max(target, 1)
    mag = 10 ** np.floor(np.log10(raw))
    for m in (1, 2, 5, 10):
        if m * mag >= raw:
            return float(m * mag)
    return float(10 * mag)


@dataclass(frozen=True)
class PlotLayout:
    """Where things go in the plot of an utterance of ``duration`` seconds: pixel rows of the
    title, waveform, phoneme strip, one row per parameter and the time axis; the time axis runs
    from ``x0`` (t = 0) to ``x1`` (t = duration).  Pure arithmetic: the window's timeline panel
    maps clicks and its playhead with the same object that placed the drawing."""

    width: int
    height: int
    duration: float
    n_rows: int
    top: int = 40
    wave_h: int = 150
    lab_h: int = 34
    row_h: int = 90
    axis_h: int = 40
    left: int = 190
    right: int = 20

    @classmethod
    def fit(cls, width: int, height: int | None, n_rows: int, duration: float) -> PlotLayout:
        """The layout for ``width`` x ``height`` pixels; ``height`` None: the natural height
        (150 px of waveform, 90 px per parameter).  A lower image shrinks the bands in
        proportion (the phoneme strip to no less than 20 px)."""
        n = max(int(n_rows), 1)
        duration = max(float(duration), 1e-3)
        natural = cls(int(width), 0, duration, n)
        if height is None:
            return cls(int(width), natural._natural_height(), duration, n)
        height = int(height)
        scale = (height - natural.top - natural.axis_h) / (natural.wave_h + natural.lab_h
                                                           + natural.row_h * n)
        if scale >= 0.75:
            top, axis_h = natural.top, natural.axis_h
        else:
            top, axis_h = 26, 34
        band = max(height - top - axis_h, 3 * n + 40)
        scale = band / (natural.wave_h + natural.lab_h + natural.row_h * n)
        lab_h = max(20, round(natural.lab_h * scale))
        wave_h = max(16, round(natural.wave_h * scale))
        row_h = max(3, (band - wave_h - lab_h) // n)
        return cls(int(width), height, duration, n, top, wave_h, lab_h, row_h, axis_h)

    def _natural_height(self) -> int:
        return self.top + self.wave_h + self.lab_h + self.row_h * self.n_rows + self.axis_h

    @property
    def x0(self) -> int:
        return self.left

    @property
    def x1(self) -> int:
        return self.width - self.right

    @property
    def y_labels(self) -> int:
        """Top of the phoneme strip (the waveform is above it, from ``top``)."""
        return self.top + self.wave_h

    def row_top(self, r: int) -> int:
        return self.y_labels + self.lab_h + r * self.row_h

    @property
    def bottom(self) -> int:
        """Bottom of the last parameter row (the time axis is below)."""
        return self.row_top(self.n_rows)

    def x(self, t):
        """Pixel column of time(s) ``t`` (seconds; scalar or array)."""
        return self.x0 + np.asarray(t, dtype=np.float64) / self.duration * (self.x1 - self.x0)

    def t(self, x):
        """Time (seconds) of pixel column(s) ``x``, clipped to ``[0, duration]``."""
        frac = (np.asarray(x, dtype=np.float64) - self.x0) / max(self.x1 - self.x0, 1)
        return np.clip(frac, 0.0, 1.0) * self.duration


def plot_names(tracks: dict) -> list[str]:
    """The parameter rows of a plot, in order: the standard seven first, then any others."""
    from olga.speech.rules import PARAMETERS

    return [p for p in PARAMETERS if p in tracks] + [p for p in tracks if p not in PARAMETERS]


def plot_layout(utterance: Utterance, tracks: dict, width: int = 1600,
                height: int | None = None) -> PlotLayout:
    """The :class:`PlotLayout` of :func:`plot_image` with the same arguments."""
    return PlotLayout.fit(width, height, len(plot_names(tracks)), utterance.duration)


def plot_image(utterance: Utterance, tracks: dict, width: int = 1600, height: int | None = None,
               title: str | None = None):
    """A PIL image: waveform, phoneme labels on a time axis, the parameter curves below.

    ``width`` x ``height`` pixels (``height`` None: as high as the rows need, 90 px each); the
    layout is :func:`plot_layout`'s."""
    from PIL import Image, ImageDraw

    from olga.speech.rules import UNITS

    names = plot_names(tracks)
    lay = plot_layout(utterance, tracks, width, height)
    width, height, top = lay.width, lay.height, lay.top
    wave_h, lab_h, row_h = lay.wave_h, lay.lab_h, lay.row_h
    img = Image.new("RGB", (width, height), "white")
    d = ImageDraw.Draw(img)
    compact = row_h < 44
    f_small, f_mid = _font(12 if compact else 13), _font(15)
    dur = lay.duration
    x0, x1 = lay.x0, lay.x1
    pw = x1 - x0
    X = lay.x

    d.text((x0, 10 if top >= 40 else 5), title or f"{utterance.text[:120]!s}  ({utterance.voice}, "
           f"{utterance.sample_rate} Hz, {dur:.2f} s)", fill="black", font=f_mid)
    # time grid
    step = _nice_step(dur, max(2, min(12, pw // 90)))
    ticks = np.arange(0, dur + 1e-9, step)
    y_bottom = lay.bottom
    for t in ticks:
        x = float(X(t))
        d.line([(x, top), (x, y_bottom)], fill=(230, 230, 230))
        d.text((x - 12, y_bottom + 6), f"{t:.2f}", fill="black", font=f_small)
    d.text((x0 + pw // 2 - 30, y_bottom + (22 if lay.axis_h >= 40 else 18)), "time (s)",
           fill="black", font=f_small)
    # waveform: min/max per pixel column
    wave = utterance.float_samples()
    if wave.size:
        cols = np.minimum((np.arange(wave.size) / wave.size * pw).astype(int), pw - 1)
        lo = np.full(pw, np.inf)
        hi = np.full(pw, -np.inf)
        np.minimum.at(lo, cols, wave)
        np.maximum.at(hi, cols, wave)
        ok = np.isfinite(lo)
        lo[~ok] = hi[~ok] = 0.0
        scale = (wave_h / 2 - 4) / max(float(np.abs(wave).max()), 1e-6)
        r_top = np.floor(wave_h / 2 - hi * scale).astype(int)
        r_bot = np.ceil(wave_h / 2 - lo * scale).astype(int)
        rows = np.arange(wave_h)[:, None]
        ink = (rows >= r_top[None, :]) & (rows <= r_bot[None, :])
        patch = np.where(ink[..., None], np.uint8(60), np.uint8(255)).repeat(3, axis=2)
        img.paste(Image.fromarray(patch.astype(np.uint8), "RGB"), (x0, top))
    d.rectangle([x0, top, x1, top + wave_h], outline="black")
    d.text((10, top + wave_h / 2 - 8), "waveform", fill="black", font=f_mid)
    # phoneme labels and boundaries
    y_lab = lay.y_labels
    d.rectangle([x0, y_lab, x1, y_lab + lab_h], outline="black")
    d.text((10, y_lab + (lab_h - 17) / 2), "phonemes", fill="black", font=f_mid)
    for s in utterance.segments:
        xa, xb = float(X(s.start)), float(X(s.end))
        for y0, y1 in ((top, y_lab + lab_h), (y_lab + lab_h, y_bottom)):
            d.line([(xa, y0), (xa, y1)], fill=(200, 200, 255) if y0 != top else (150, 150, 220))
        if not s.is_pause:
            label = s.phoneme
            tw = d.textlength(label, font=f_small)
            d.text(((xa + xb - tw) / 2, y_lab + (lab_h - 16) / 2), label, fill=(0, 0, 160),
                   font=f_small)
    # parameter curves
    y_text = max(2.0, min(10.0, (row_h - 32) / 2))
    gap = 18 if row_h >= 50 else 14
    for r, name in enumerate(names):
        tr = tracks[name]
        ya = lay.row_top(r)
        yb = ya + row_h
        d.rectangle([x0, ya, x1, yb], outline="black")
        unit = UNITS.get(name, "")
        d.text((10, ya + y_text), name.replace("_", " "), fill="black", font=f_small)
        vmax = 100.0 if unit == "%" else max(10.0, float(np.ceil(np.max(tr.values))))
        d.text((10, ya + y_text + gap), f"0-{vmax:g} {unit}", fill=(90, 90, 90), font=f_small)
        ts = np.linspace(0, dur, pw)
        v = np.clip(tr.at(ts) / vmax, 0.0, 1.0)
        pad = 4 if row_h >= 30 else 1
        pts = list(zip((x0 + np.arange(pw)).tolist(), (yb - pad - v * (row_h - 2 * pad)).tolist(),
                       strict=True))
        d.line(pts, fill=_COLOURS[r % len(_COLOURS)], width=2)
        if name.endswith("occlusion"):
            y95 = yb - pad - 0.95 * (row_h - 2 * pad)
            for xs in range(x0, x1, 12):
                d.line([(xs, y95), (min(xs + 5, x1), y95)], fill=(200, 80, 80))
    return img


def plot(utterance: Utterance, tracks: dict, path, width: int = 1600,
         height: int | None = None) -> Path:
    """Write the plot (:func:`plot_image`) as PNG (atomically)."""
    img = plot_image(utterance, tracks, width=width, height=height)
    buf = io.BytesIO()
    img.save(buf, format="PNG")
    return atomic_write(path, buf.getvalue())
