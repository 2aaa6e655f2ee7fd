"""``olga avtest run``: present the stimuli to a subject and record the answers.

:class:`Study` is the widget-free part (what the next trial is, what an answer writes), so it is
tested without a display; :func:`run_window` is a thin Tk window over it: it plays each
stimulus (picture on the audio clock of ``olga.speech.audio.Player``) and offers the 17
consonant buttons, enabled once the stimulus has played.

Responses go to ``DIR/responses_SUBJECT.csv``.  After **each** answer the whole file is
rewritten atomically (temporary file, fsync, rename), so a crash or a power cut loses nothing
that was answered; running again with the same subject resumes after the last answer.
"""

from __future__ import annotations

import csv
import functools
import io
import re
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING

from olga import wav
from olga.errors import OlgaError
from olga.evaluation import stimuli as S

if TYPE_CHECKING:
    import tkinter as tk

    from PIL import ImageTk

RESPONSE_FIELDS = ["subject", "trial", "index", "file", "consonant", "vowel", "condition", "snr",
                   "response", "correct", "rt_s", "time"]
SUBJECT_RE = re.compile(r"^[A-Za-z0-9_-]{1,64}$")


class Study:
    """One subject's run through a stimulus set in ``folder``."""

    def __init__(self, folder, subject: str):
        if not SUBJECT_RE.match(subject or ""):
            raise OlgaError(f"subject id {subject!r}: use 1-64 letters, digits, '_' or '-'")
        self.folder = Path(folder)
        self.subject = subject
        self.settings, self.rows = S.load_manifest(self.folder)
        self.order = self._order()
        self.path = self.folder / f"responses_{subject}.csv"
        self.responses: list[dict] = self._read_responses()

    def _order(self) -> list[int]:
        from olga.evaluation.make import order_csv
        from olga.fileio import atomic_write

        path = self.folder / "orders" / f"{self.subject}.csv"
        by_file = {r.file: i for i, r in enumerate(self.rows)}
        if path.exists():
            with path.open(newline="", encoding="utf-8") as f:
                try:
                    order = [by_file[r["file"]] for r in csv.DictReader(f)]
                except KeyError as exc:
                    raise OlgaError(f"{path}: names a stimulus {exc} that is not in the "
                                    "manifest") from None
            if sorted(order) != list(range(len(self.rows))):
                raise OlgaError(f"{path}: does not list every stimulus exactly once")
            return order
        order = S.presentation_order(self.rows, self.subject, int(self.settings.get("seed", 0)))
        path.parent.mkdir(exist_ok=True)
        atomic_write(path, order_csv(self.rows, order).encode())
        return order

    def _read_responses(self) -> list[dict]:
        if not self.path.exists():
            return []
        with self.path.open(newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
        for n, r in enumerate(rows, 1):
            if int(r["trial"]) != n or self.rows[self.order[n - 1]].file != r["file"]:
                raise OlgaError(f"{self.path}: row {n} does not follow this subject's order; "
                                "it belongs to another set or subject")
        return rows

    # ------------------------------------------------------------------ trials

    @property
    def total(self) -> int:
        return len(self.order)

    @property
    def done(self) -> int:
        return len(self.responses)

    @property
    def finished(self) -> bool:
        return self.done >= self.total

    def current(self) -> tuple[int, S.Stimulus] | None:
        """``(trial number from 1, stimulus)`` of the next trial, or None when finished."""
        if self.finished:
            return None
        return self.done + 1, self.rows[self.order[self.done]]

    def answer(self, response: str, rt: float | None = None) -> dict:
        """Record ``response`` (a consonant mnemonic) for the current trial and save."""
        cur = self.current()
        if cur is None:
            raise OlgaError("the study is finished: no trial to answer")
        if response not in S.CONSONANTS:
            raise OlgaError(f"response {response!r}: expected one of {' '.join(S.CONSONANTS)}")
        trial, stim = cur
        row = {
            "subject": self.subject, "trial": trial, "index": self.order[trial - 1],
            "file": stim.file, "consonant": stim.consonant, "vowel": stim.vowel,
            "condition": stim.condition, "snr": "" if stim.snr is None else f"{stim.snr:g}",
            "response": response, "correct": int(response == stim.consonant),
            "rt_s": "" if rt is None else f"{rt:.3f}",
            "time": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        }
        self.responses.append({k: str(v) for k, v in row.items()})
        try:
            self.save()
        except BaseException:
            self.responses.pop()
            raise
        return row

    def save(self) -> None:
        from olga.fileio import atomic_write

        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=RESPONSE_FIELDS, lineterminator="\n")
        w.writeheader()
        w.writerows(self.responses)
        atomic_write(self.path, buf.getvalue().encode("utf-8"))


# ---------------------------------------------------------------------------- media


def load_media(path: Path):
    """``(frames [(h, w, 3) uint8], fps, samples (k,) int16, sample_rate)`` of a stimulus MP4."""
    import av
    import numpy as np

    with av.open(str(path)) as c:
        vs = c.streams.video[0]
        fps = float(vs.average_rate or 25)
        frames = [f.to_ndarray(format="rgb24") for f in c.decode(video=0)]
    samples, sr = np.zeros(0, np.int16), 22050
    with av.open(str(path)) as c:
        if c.streams.audio:
            sr = c.streams.audio[0].codec_context.sample_rate
            chunks = [f.to_ndarray().reshape(-1) for f in c.decode(audio=0)]
            x = np.concatenate(chunks) if chunks else np.zeros(0, np.float32)
            n = int(round(len(frames) / fps * sr))
            samples = wav.to_int16(x[:n])  # the toolkit's one float -> int16 scale
    return frames, fps, samples, sr


def audio_available() -> str | None:
    """None if an audio output device exists, else the reason why not."""
    try:
        import sounddevice as sd
    except (OSError, ImportError) as exc:
        return f"no PortAudio / sounddevice ({exc}); install libportaudio2"
    try:
        sd.query_devices(kind="output")
    except Exception as exc:  # noqa: BLE001 - PortAudioError, ValueError: no device
        return f"no audio output device ({exc})"
    return None


# ---------------------------------------------------------------------------- the window


@dataclass
class _Showing:
    """The trial on screen in :func:`run_window` (its Tk callbacks share it)."""

    frames: list = field(default_factory=list)  # [(h, w, 3) uint8]
    fps: float = 25.0
    t0: float = 0.0  # time.perf_counter() when it started
    t_end: float | None = None  # when its last frame was shown: the reaction time starts
    photo: ImageTk.PhotoImage | None = None  # on screen (Tk shows it while Python holds it)


def run_window(study: Study, *, silent: bool = False, pause: float = 0.6, hook=None) -> int:
    """Present the remaining trials of ``study`` in a Tk window.  Returns an exit status.

    ``hook(root, buttons)``, if given, is called once the window is built (tests drive the
    window through it: ``buttons`` maps each consonant to its ``tk.Button``)."""
    import os
    import tkinter as tk

    from PIL import Image, ImageTk

    from olga.speech.audio import Player
    from olga.speech.tts import Utterance

    if not os.environ.get("DISPLAY"):
        raise OlgaError("olga avtest run needs a display (DISPLAY is not set)")
    if study.finished:
        print(f"{study.path}: all {study.total} trials are answered already")
        return 0
    reason = audio_available()
    if reason and not silent:
        raise OlgaError(f"{reason}: the audio conditions cannot be heard; run with --no-audio to "
                        "present them anyway (only the visual condition is then meaningful)")
    if reason:
        print(f"olga avtest run: {reason}; playing silently", file=sys.stderr)

    try:
        root = tk.Tk()
    except tk.TclError as exc:
        raise OlgaError(f"cannot open a window: {exc}") from None
    root.title(f"Olga listening test: {study.subject}")
    status = tk.StringVar()
    tk.Label(root, textvariable=status, font=("Helvetica", 12)).pack(pady=4)
    picture = tk.Label(root, bg="black")
    picture.pack(padx=8, pady=4)
    if reason:
        tk.Label(root, text=f"no sound: {reason}", fg="red").pack()
    tk.Label(root, text="Which consonant did you hear (and see)?",
             font=("Helvetica", 12)).pack(pady=(6, 2))
    grid = tk.Frame(root)
    grid.pack(padx=8, pady=8)
    player = Player()
    showing = _Showing()
    buttons: dict[str, tk.Button] = {}

    def enable(on: bool) -> None:
        for b in buttons.values():
            b.configure(state=tk.NORMAL if on else tk.DISABLED)

    def show(frame) -> None:
        photo = showing.photo = ImageTk.PhotoImage(Image.fromarray(frame))
        picture.configure(image=photo)

    def start_trial() -> None:
        cur = study.current()
        if cur is None:
            status.set(f"Finished: {study.total} answers saved in {study.path.name}. Thank you!")
            enable(False)
            root.after(2500, root.destroy)
            return
        trial, stim = cur
        status.set(f"trial {trial} of {study.total}")
        enable(False)
        frames, fps, samples, sr = load_media(study.folder / stim.file)
        showing.frames, showing.fps = frames, fps
        show(frames[0])
        if len(samples) and not reason:
            player.start(Utterance(samples, sr, ()))
        showing.t0 = time.perf_counter()
        tick()

    def now() -> float:
        t = player.time() if not reason else None
        return t if t is not None else time.perf_counter() - showing.t0

    def tick() -> None:
        frames, fps = showing.frames, showing.fps
        k = int(now() * fps)
        if k >= len(frames):
            show(frames[-1])
            player.stop()
            showing.t_end = time.perf_counter()
            enable(True)
            return
        show(frames[k])
        root.after(max(1, int(1000 / fps / 2)), tick)

    def answer(consonant: str) -> None:
        enable(False)
        end = showing.t_end if showing.t_end is not None else time.perf_counter()
        rt = time.perf_counter() - end
        study.answer(consonant, rt)
        root.after(int(pause * 1000), start_trial)

    for i, c in enumerate(S.CONSONANTS):
        label, word = S.LABELS[c]
        b = tk.Button(grid, text=f"{label}\n({word})", width=7, height=2,
                      command=functools.partial(answer, c), state=tk.DISABLED)
        b.grid(row=i // 9, column=i % 9, padx=3, pady=3)
        buttons[c] = b
    root.protocol("WM_DELETE_WINDOW", root.destroy)
    if hook is not None:
        hook(root, buttons)
    root.after(500, start_trial)
    root.mainloop()
    player.stop()
    print(f"{study.done} of {study.total} trials answered; responses in {study.path}")
    return 0
