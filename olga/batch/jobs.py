"""The job list of ``olga batch``: JSON Lines, read and checked whole before any work starts.

One JSON object per line (blank lines are skipped); docs/batch.md has the format.  Each job is
turned into the argument list of ``olga say`` (:attr:`Job.argv`), so a job does exactly what
that command does: the same options, the same checks, the same exporters.

Every line is checked before anything runs, and every error is reported (not only the first),
each as ``FILE:LINE: FIELD: what is wrong``: bad JSON, NaN and infinities (JSON has none),
duplicate or unknown keys, values of the wrong type or out of range, a missing ``outputs``, an
output no exporter writes or that cannot be written, input files that are not there, one file
written by two jobs (or twice by one), an output that is some job's input, two jobs of one id.

Relative paths in a job are relative to the folder of the jobs file (so a job list and its
inputs can be moved together); ``-`` (standard input) takes them relative to the working folder.
Outputs are absolute in :attr:`Job.argv`, so a worker elsewhere writes the same files.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from olga.errors import OlgaError

#: key -> (JSON type(s) accepted, what to say when it is wrong)
KEYS: dict[str, tuple[tuple[type, ...], str]] = {
    "id": ((str,), "a string"),
    "text": ((str,), "a string"),
    "text_file": ((str,), "a file name (UTF-8 text)"),
    "audio": ((str,), "a file name"),
    "textgrid": ((str,), "a file name"),
    "outputs": ((list,), "a list of file names"),
    "plot": ((str,), "a .png file name"),
    "voice": ((str,), "a voice name such as 'en' or 'piper:en_US-joe-medium'"),
    "character": ((str,), "a character file name"),
    "model": ((str,), "'rules' or 'cohen-massaro'"),
    "ssml": ((bool,), "true or false"),
    "fit_check": ((bool,), "true or false"),
    "rate": ((int,), "a whole number of words per minute"),
    "pitch": ((int,), "a whole number"),
    "smoothing": ((int, float), "a number"),
    "track_rate": ((int, float), "a number of Hz"),
    "fps": ((int, float), "a number of frames per second"),
    "width": ((int,), "a whole number of pixels"),
    "height": ((int,), "a whole number of pixels"),
    "size": ((str, list), "\"WIDTHxHEIGHT\" or [WIDTH, HEIGHT]"),
}

#: job keys that are ``olga say`` options taking a value, as (key, option)
VALUE_OPTIONS = (("voice", "--voice"), ("model", "--model"), ("rate", "--rate"),
                 ("pitch", "--pitch"), ("smoothing", "--smoothing"),
                 ("track_rate", "--track-rate"), ("fps", "--fps"), ("width", "--width"),
                 ("height", "--height"))

#: keys the batch's command line may give for every job that does not set them
DEFAULTABLE = ("voice", "character", "model", "rate", "pitch", "smoothing", "track_rate", "fps",
               "width", "height")

MAX_ERRORS = 50


@dataclass
class Job:
    """One checked job: ``line`` of the jobs file (1-based), ``id`` (given, or ``line N``),
    ``argv`` (the ``olga say`` arguments, absolute paths), ``outputs`` (absolute, every file
    it writes: the ``outputs``, their companions such as a glb's ``.wav``, the ``plot``),
    ``inputs`` (the files it reads) and ``fingerprint`` (what it does and the state of its
    inputs: a job whose fingerprint and outputs are in the manifest is finished)."""

    line: int
    id: str
    argv: list[str]
    outputs: list[str]
    inputs: list[str] = field(default_factory=list)
    fingerprint: str = ""
    spec: dict = field(default_factory=dict)
    #: a rough measure of its work (:func:`estimate_cost`): the longest jobs are handed out first
    cost: float = 0.0

    def task(self) -> dict:
        """What a worker needs (plain data: pickled to worker processes or Dask workers)."""
        return {"line": self.line, "id": self.id, "argv": list(self.argv),
                "outputs": list(self.outputs), "fingerprint": self.fingerprint}


class Problems:
    """The errors found so far, each ``FILE:LINE: FIELD: message``."""

    def __init__(self, source: str):
        self.source = source
        self.items: list[str] = []

    def add(self, line: int, where: str | None, message: str) -> None:
        at = f"{where}: " if where else ""
        self.items.append(f"{self.source}:{line}: {at}{message}")

    def raise_any(self) -> None:
        if not self.items:
            return
        shown = self.items[:MAX_ERRORS]
        more = len(self.items) - len(shown)
        tail = [f"... and {more} more"] if more else []
        n = len(self.items)
        raise OlgaError(f"{self.source}: {n} error{'s' if n != 1 else ''} in the job list; "
                        "nothing was run:\n  " + "\n  ".join(shown + tail))


def _reject_constant(name: str):
    raise ValueError(f"{name} is not a JSON number (give a finite number)")


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict:
    out: dict = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"the key {key!r} is given twice")
        out[key] = value
    return out


def parse_line(text: str) -> Any:
    """The JSON value of one line; NaN, Infinity and duplicate keys refused (ValueError)."""
    return json.loads(text, parse_constant=_reject_constant, object_pairs_hook=_no_duplicates)


def _type_name(value: Any) -> str:
    return {bool: "true/false", int: "a number", float: "a number", str: "a string",
            list: "a list", dict: "an object", type(None): "null"}.get(type(value),
                                                                      type(value).__name__)


def _check_type(key: str, value: Any) -> str | None:
    """Why ``value`` is not right for ``key`` (None: it is)."""
    types, wanted = KEYS[key]
    if isinstance(value, bool) and bool not in types:
        return f"expected {wanted}, got {json.dumps(value)}"
    if isinstance(value, float) and int in types and float not in types:
        if value.is_integer() and math.isfinite(value):
            return None
        return f"expected {wanted}, got {value!r}"
    if not isinstance(value, types):
        shown = json.dumps(value)[:60]
        return f"expected {wanted}, got {_type_name(value)} {shown}"
    if isinstance(value, float) and not math.isfinite(value):
        return f"expected a finite number, got {value!r}"
    if isinstance(value, str) and "\x00" in value:
        return "contains a NUL character"
    return None


def _size(value) -> tuple[int, int]:
    if isinstance(value, str):
        w, sep, h = value.lower().partition("x")
        if not sep or not w.strip().isdigit() or not h.strip().isdigit():
            raise ValueError(f"expected \"WIDTHxHEIGHT\" such as \"640x480\", got {value!r}")
        return int(w), int(h)
    if (len(value) != 2 or any(isinstance(v, bool) or not isinstance(v, int) for v in value)):
        raise ValueError(f"expected [WIDTH, HEIGHT] in whole pixels, got {json.dumps(value)}")
    return int(value[0]), int(value[1])


def _file_state(path: str) -> list:
    try:
        st = os.stat(path)
    except OSError:
        return [path, None]
    return [path, st.st_size, st.st_mtime_ns]


def read(path, defaults: dict | None = None, check_voices: bool = True) -> list[Job]:
    """The jobs of the JSON Lines file ``path`` (``-``: standard input), every line checked
    (see the module docstring); raises one :class:`OlgaError` listing every problem.
    ``defaults``: values of :data:`DEFAULTABLE` keys for the jobs that do not give them."""
    import sys

    if str(path) == "-":
        source, base, text = "<stdin>", Path.cwd(), sys.stdin.read()
    else:
        file = Path(path).expanduser()
        source, base = str(path), file.resolve().parent
        if not file.is_file():
            raise OlgaError(f"{path}: no such jobs file" if not file.exists()
                            else f"{path}: not a file")
        try:
            text = file.read_text(encoding="utf-8")
        except UnicodeDecodeError as exc:
            raise OlgaError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    # a byte-order mark (Windows editors write one) is no part of the first job, as for
    # olga say --text-file
    return parse(text.removeprefix("\ufeff"), source, base, defaults=defaults,
                 check_voices=check_voices)


def parse(text: str, source: str, base: Path, defaults: dict | None = None,
          check_voices: bool = True) -> list[Job]:
    """The jobs of ``text`` (see :func:`read`); paths relative to ``base``."""
    problems = Problems(source)
    defaults = {k: v for k, v in (defaults or {}).items() if v is not None}
    for key in defaults:
        if key not in DEFAULTABLE:
            raise OlgaError(f"--{key.replace('_', '-')} cannot be a default for every job")
    jobs: list[Job] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        if not raw.strip():
            continue
        try:
            value = parse_line(raw)
        except ValueError as exc:  # json.JSONDecodeError too
            problems.add(number, None, f"not valid JSON: {exc}")
            continue
        if not isinstance(value, dict):
            problems.add(number, None, f"a job is a JSON object {{...}}, got {_type_name(value)}")
            continue
        job = _job(number, value, base, defaults, problems)
        if job is not None:
            jobs.append(job)
    if not jobs and not problems.items:
        raise OlgaError(f"{source}: no jobs in the file (one JSON object per line)")
    _check_across(jobs, problems)
    problems.raise_any()
    if check_voices:
        _check_voices(jobs, problems)
        problems.raise_any()
    return jobs


def _resolve(base: Path, name: str) -> Path:
    p = Path(name).expanduser()
    return p if p.is_absolute() else base / p


def _job(number: int, spec: dict, base: Path, defaults: dict, problems: Problems) -> Job | None:
    from olga import export as exporters
    from olga.speech import say_cli

    before = len(problems.items)
    for key, value in spec.items():
        if key not in KEYS:
            near = [k for k in KEYS if k.replace("_", "") == key.replace("_", "").replace("-", "").lower()]
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            problems.add(number, json.dumps(key), f"unknown key{hint}; the keys are "
                         f"{', '.join(sorted(KEYS))}")
            continue
        why = _check_type(key, value)
        if why:
            problems.add(number, key, why)
    if len(problems.items) > before:
        return None
    options = {**defaults, **spec}
    if "size" in options:
        if "width" in spec or "height" in spec:
            problems.add(number, "size", "give either size or width and height, not both")
            return None
        try:
            options["width"], options["height"] = _size(options.pop("size"))
        except ValueError as exc:
            problems.add(number, "size", str(exc))
            return None
    for key in ("rate", "pitch", "width", "height"):
        if isinstance(options.get(key), float):
            options[key] = int(options[key])
    for key, lo, hi in say_cli.LIMITS:
        value = options.get(key)
        if value is not None and not (lo <= value <= hi):
            problems.add(number, key, f"{value!r} is outside {lo:g}..{hi:g}")
    outputs = spec.get("outputs")
    if outputs is None:
        problems.add(number, "outputs", "missing: give the files to write, e.g. "
                     "\"outputs\": [\"out/a.wav\", \"out/a.mp4\"]")
    elif not outputs:
        problems.add(number, "outputs", "empty: give at least one file to write")
    else:
        for i, name in enumerate(outputs):
            if not isinstance(name, str) or not name.strip():
                problems.add(number, f"outputs[{i}]", f"expected a file name, got {json.dumps(name)}")
    text = options.get("text")
    text_file = options.get("text_file")
    audio, textgrid = options.get("audio"), options.get("textgrid")
    if audio is None and textgrid is not None:
        problems.add(number, "textgrid", "a TextGrid times a recording: give \"audio\" too")
    if text is not None and text_file is not None:
        problems.add(number, "text_file", "give the text once: \"text\" or \"text_file\", "
                     "not both")
    elif audio is None and text_file is None and (text is None or not text.strip()):
        problems.add(number, "text", "nothing to say: give a non-empty \"text\", a "
                     "\"text_file\", or \"audio\"")
    if audio is not None and textgrid is not None and (text or text_file is not None):
        problems.add(number, "text_file" if text_file is not None else "text",
                     "give the recording a transcript (\"text\" or \"text_file\") or a "
                     "\"textgrid\", not both")
    if len(problems.items) > before:
        return None

    inputs: list[str] = []
    for key in ("audio", "textgrid", "character", "text_file"):
        if key in options:
            path = _resolve(base, options[key])
            if not path.is_file():
                problems.add(number, key, f"{path}: no such file" if not path.exists()
                             else f"{path}: not a file")
            options[key] = str(path.resolve()) if path.exists() else str(path)
            inputs.append(options[key])
    argv: list[str] = []
    written: list[str] = []
    for i, name in enumerate(outputs or []):
        path = _resolve(base, name)
        try:
            exporter = exporters.for_path(path)
        except OlgaError as exc:
            problems.add(number, f"outputs[{i}]", str(exc))
            continue
        written.append(os.path.abspath(path))
        written += [os.path.abspath(p) for p in exporter.companions(path)]
        argv.append(f"--output={os.path.abspath(path)}")
    if "plot" in options:
        plot = os.path.abspath(_resolve(base, options["plot"]))
        argv.append(f"--plot={plot}")
        written.append(plot)
    if audio is not None:
        argv.append(f"--audio={options['audio']}")
        if textgrid is not None:
            argv.append(f"--textgrid={options['textgrid']}")
        if text is not None:
            argv.append(f"--text={text}")
        if text_file is not None:
            argv.append(f"--text-file={options['text_file']}")
    if "character" in options:
        argv.append(f"--character={options['character']}")
    for key, option in VALUE_OPTIONS:
        if key in options:
            value = options[key]
            argv.append(f"{option}={value!r}" if isinstance(value, float) else f"{option}={value}")
    if options.get("ssml"):
        argv.append("--ssml")
    if options.get("fit_check") is False:
        argv.append("--no-fit-check")
    if audio is None and text_file is not None:
        argv.append(f"--text-file={options['text_file']}")
    elif audio is None:
        argv += ["--", str(text)]
    if len(problems.items) > before:
        return None
    loaded = None
    if text_file is not None:  # read once here, with the checks of olga say --text-file
        from olga.speech import ssml, streaming, textfile

        limit = ssml.MAX_TEXT if audio is not None else streaming.MAX_STREAM_TEXT
        try:
            loaded = textfile.read(options["text_file"], limit, label=options["text_file"])
        except OlgaError as exc:
            problems.add(number, "text_file", str(exc))
            return None

    # the checks of olga say itself, on exactly what the worker will run
    try:
        args = say_namespace(argv)
        if args.ssml and args.audio is None:
            from olga.speech import tts

            try:
                tts.check_reads_ssml(args.voice)
            except OlgaError as exc:
                problems.add(number, "ssml", str(exc))
                return None
        if loaded is not None:
            args.text, args.text_file = loaded, None
        say_cli.check_args(args)
        if any(o.lower().endswith(".mp4") for o in args.output):
            from olga.video import check_size

            check_size(args.width, args.height)
        say_cli.plan_outputs(args.output, args.plot)
        from olga.speech.models import get_model

        get_model(args.model)
    except OlgaError as exc:
        from olga.speech.ssml import SpeechInputError

        if isinstance(exc, SpeechInputError) and loaded is not None:  # the text file's text
            problems.add(number, "text_file", f"{options['text_file']}: {exc}")
        elif isinstance(exc, SpeechInputError) and "text" in options:
            problems.add(number, "text", str(exc))
        else:
            problems.add(number, None, str(exc))
        return None
    if str(spec.get("id", "")).strip() == "" and "id" in spec:
        problems.add(number, "id", "an id must not be empty")
        return None
    job_id = spec.get("id", f"line {number}")
    fingerprint = _fingerprint(argv, inputs, default_character="character" not in options)
    return Job(number, job_id, argv, written, inputs, fingerprint, spec, estimate_cost(args))


#: characters of English text per second of speech at 175 words per minute (eSpeak NG)
CHARS_PER_SECOND = 15.0
#: the work of a second of 320 x 240 video at 25 fps, in seconds of speech of a WAV and a JSON
#: (a batch job's CPU on this machine: ~0.04 s per second of speech without video, ~0.8 s with)
VIDEO_WEIGHT = 20.0


def estimate_cost(args) -> float:
    """A rough measure of the work of ``olga say`` with ``args``: the seconds of speech (the
    text's length at its rate, or a recording's size as 16-bit 16 kHz samples), times the
    weight of its video (frames per second and pixels), if it writes one.  Only to order the
    jobs, longest first, so that the last one a worker has alone at the end is a short one."""
    if args.audio is not None:
        try:
            speech = os.path.getsize(args.audio) / 32000.0
        except OSError:
            speech = 0.0
    else:
        speech = len(args.text or "") / CHARS_PER_SECOND * 175.0 / float(args.rate or 175)
    outputs = [str(o).lower() for o in (args.output or [])]
    weight = 1.0
    if any(o.endswith(".mp4") for o in outputs):
        fps = float(args.fps or 30.0)
        pixels = float(args.width) * float(args.height)
        weight += VIDEO_WEIGHT * fps / 25.0 * pixels / (320.0 * 240.0)
    return speech * weight


def say_namespace(argv: list[str]):
    """The ``olga say`` arguments of ``argv``, parsed by that command's own parser."""
    import argparse

    from olga.speech import say_cli

    parser = argparse.ArgumentParser(prog="olga say", add_help=False, exit_on_error=False)
    say_cli.configure(parser)
    try:
        args, extra = parser.parse_known_args(argv)
    except (argparse.ArgumentError, SystemExit) as exc:
        raise OlgaError(f"olga say would refuse these options: {exc}") from None
    if extra:
        raise OlgaError(f"olga say does not know {' '.join(extra)}")
    return args


def _fingerprint(argv: list[str], inputs: list[str], default_character: bool) -> str:
    """What the job does and the state (size, time of modification) of the files it reads:
    the default character included, since a job without one uses it."""
    from olga import paths

    if default_character:
        try:
            inputs = [*inputs, str(paths.default_character())]
        except OlgaError:
            pass
    record = {"argv": argv, "inputs": [_file_state(p) for p in inputs]}
    return hashlib.sha256(json.dumps(record, sort_keys=True).encode()).hexdigest()[:32]


def _check_across(jobs: list[Job], problems: Problems) -> None:
    """One file written by one job only; no output that a job reads; ids unique."""
    key = os.path.normcase
    writer: dict[str, Job] = {}
    ids: dict[str, Job] = {}
    for job in jobs:
        if job.id in ids:
            problems.add(job.line, "id", f"{job.id!r} is also the id of line {ids[job.id].line}")
        ids.setdefault(job.id, job)
        for out in job.outputs:
            first = writer.get(key(out))
            if first is not None and first is not job:
                problems.add(job.line, "outputs", f"{out} is also written by line {first.line}"
                             f" ({first.id}): give each job its own files")
            writer.setdefault(key(out), job)
    for job in jobs:
        for name in job.inputs:
            first = writer.get(key(name))
            if first is not None:
                problems.add(job.line, None, f"{name} is read by this job and written by line "
                             f"{first.line} ({first.id})")


def _check_voices(jobs: list[Job], problems: Problems) -> None:
    """Each distinct TTS voice (with its rate and pitch) is tried once: an unknown voice is an
    error of its first line, before anything runs."""
    from olga.speech import tts

    seen: dict[tuple, str | None] = {}
    for job in jobs:
        if "audio" in job.spec:
            continue
        args = say_namespace(job.argv)
        key = (args.voice, args.rate, args.pitch)
        if key not in seen:
            try:
                tts.check(args.voice, args.rate, args.pitch)
                seen[key] = None
            except OlgaError as exc:
                seen[key] = str(exc)
                problems.add(job.line, "voice", str(exc))
