"""``olga say "TEXT" [-o FILE] [--plot out.png] ...`` (or ``olga say --text-file FILE``, ``-``
for standard input: a text longer than one argument may be; ``olga.speech.textfile``)

``-o FILE`` goes to the exporter of its suffix (``olga.export``; docs/export.md):

- ``-o out.wav``: the speech audio (16-bit mono PCM);
- ``-o out.json``: the timing (``sample_rate``, ``phonemes``, ``tracks``; olga.speech.export);
- ``-o out.mp4``: offscreen video with the speech audio, through ``olga.video.export_mp4``;
- ``-o out.glb``: the character with the speech as a morph-target animation (and ``out.wav``);
- ``-o out.arkit.json``, ``-o out.visemes.json``: ARKit blendshape or Oculus viseme weights;
- ``--plot out.png``: waveform, phoneme labels and the parameter curves;
- ``-o take.TextGrid``: words and phones as a Praat TextGrid;
- ``-o take.rhubarb.tsv``, ``-o take.rhubarb.json``: Rhubarb Lip Sync mouth cues (A-H, X);
- ``-o`` may be given several times (``-o a.wav -o a.json -o a.mp4``): every file comes from the
  one synthesis, so the timing JSON matches that WAV and the video's sound to the sample (eSpeak
  NG's timing differs by a few ms between syntheses).  Two outputs of the same file (also a
  glb's ``.wav`` beside it, or the ``--plot``) are refused before anything is synthesised;
- with neither, the text is spoken through the speakers (silently, on a real-time clock, where
  there is no audio device) and the phonemes are printed.

The speech comes from a TTS voice (``--voice en``, ``--voice piper:en_US-joe-medium``) or from
a recording: ``--audio take.wav --text "..."`` (aligned with its transcript),
``--audio take.wav --textgrid take.TextGrid`` (a hand alignment), ``--audio take.wav`` alone
(its phones decoded); ``olga.speech.sources``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

from olga.errors import OlgaError

if TYPE_CHECKING:
    from olga.export.base import Exporter, Speech
    from olga.speech.audio import Player


def configure(parser) -> None:
    parser.add_argument("text", nargs="?", default=None,
                        help="what to say (SSML with --ssml); with --audio, its transcript")
    parser.add_argument("--text-file", metavar="FILE", default=None,
                        help="read the text (or --audio's transcript) from FILE instead, UTF-8; "
                             "- reads standard input (for texts longer than one argument "
                             "may be)")
    parser.add_argument("-o", "--output", metavar="FILE", action="append", default=[],
                        help="write out.wav (audio), out.json (timing), out.mp4 (video), "
                             "out.glb (animated glTF), out.arkit.json, out.visemes.json, "
                             "out.TextGrid, out.rhubarb.tsv or out.rhubarb.json; repeat for "
                             "several files from the one synthesis")
    parser.add_argument("--audio", metavar="FILE",
                        help="a recording to animate (any format and rate): with --text, "
                             "aligned with it; with --textgrid, timed by it; alone, its phones "
                             "are decoded")
    parser.add_argument("--text", dest="transcript", metavar="TEXT",
                        help="the transcript of --audio")
    parser.add_argument("--textgrid", metavar="FILE",
                        help="a Praat TextGrid with the phones of --audio")
    parser.add_argument("--no-fit-check", dest="fit_check", action="store_false",
                        help="align --audio with --text even where its words do not seem to "
                             "be what the recording says (refused otherwise)")
    parser.add_argument("--plot", metavar="PNG", help="draw waveform, phonemes and parameter curves")
    parser.add_argument("--voice", default="en",
                        help="eSpeak NG voice / language (default en), or BACKEND:VOICE, e.g. "
                             "piper:en_US-joe-medium or piper:/path/voice.onnx")
    parser.add_argument("--model", default="rules", help="co-articulation model: rules | cohen-massaro")
    parser.add_argument("--smoothing", type=float, default=None,
                        help="co-articulation control 0.25-4: scales the time constants of jaw, "
                             "lip shape and tongue (default 1, rules.json); closures keep theirs")
    parser.add_argument("--rate", type=int, default=175, help="words per minute, 80-450 (default 175)")
    parser.add_argument("--pitch", type=int, default=50, help="base pitch 0-100 (default 50)")
    parser.add_argument("--ssml", action="store_true", help="the text is SSML (marks, breaks)")
    parser.add_argument("--track-rate", type=float, default=200.0,
                        help="track sample rate in Hz for JSON (default 200)")
    parser.add_argument("--fps", type=float, default=None,
                        help="frames per second (mp4: 30, glb and the .json weights: 25)")
    parser.add_argument("--width", type=int, default=640, help="video width in pixels (mp4)")
    parser.add_argument("--height", type=int, default=480, help="video height in pixels (mp4)")
    parser.add_argument("--character", help="character file for mp4 and glb (default: Olga)")
    parser.add_argument("--no-stream", dest="stream", action="store_false",
                        help="synthesise the text as one utterance before writing anything "
                             "(the default streams it sentence by sentence: bounded memory, "
                             "first sound at once)")
    parser.add_argument("-q", "--quiet", action="store_true",
                        help="no progress bar and no 'wrote' lines")
    parser.add_argument("--progress", action="store_true", default=None,
                        help="show the progress bar even when stderr is not a terminal")


#: (argument, lowest, highest) of the numeric options, checked before anything is spoken
LIMITS = (("rate", 80, 450), ("pitch", 0, 100), ("smoothing", 0.25, 4.0),
          ("track_rate", 1.0, 2000.0), ("fps", 1.0, 240.0), ("width", 16, 8192),
          ("height", 16, 8192))


def check_args(args) -> None:
    """Refuse bad arguments before anything is spoken or written: numbers out of range (NaN
    and infinities too), text that cannot be spoken (``olga.speech.ssml``; a text said sentence
    by sentence, the default, up to ``streaming.MAX_STREAM_TEXT`` characters), outputs that
    cannot be written or have no exporter, a plot that is not a .png, a character file that
    is not there."""
    import math

    from olga import export as exporters
    from olga.errors import OlgaError
    from olga.fileio import check_output
    from olga.speech.ssml import SpeechInputError, check_text

    for name, lo, hi in LIMITS:
        value = getattr(args, name, None)
        if value is not None and not (math.isfinite(value) and lo <= value <= hi):
            raise OlgaError(f"--{name.replace('_', '-')} {value:g} is outside {lo:g}..{hi:g}")
    source = load_text_file(args)
    if args.text is not None:
        try:
            if args.audio is None and getattr(args, "stream", False):
                from olga.speech.streaming import check_text as check_streamed

                check_streamed(args.text, args.ssml)  # said sentence by sentence: its own limit
            else:
                check_text(args.text, args.ssml)
        except SpeechInputError as exc:
            if source is None:
                raise
            raise SpeechInputError(f"{source}: {exc}") from None
    transcript = getattr(args, "transcript", None)
    if transcript is not None:
        check_text(transcript, args.ssml)
    if not getattr(args, "fit_check", True) and (
            args.audio is None or getattr(args, "textgrid", None) is not None
            or (transcript is None and args.text is None)):
        raise OlgaError("--no-fit-check is for a recording's transcript: give --audio FILE "
                        "with --text (or --text-file)")
    if args.ssml and args.audio is None and args.text is not None:
        from olga.speech import tts

        tts.check_reads_ssml(args.voice)
    outputs = args.output if isinstance(args.output, list) else [args.output] if args.output else []
    for out in outputs:
        exporters.for_path(out)
        check_output(out)
    if args.plot:
        check_output(args.plot, (".png",))
    if args.character:
        path = Path(args.character)
        if not path.is_file():
            raise OlgaError(f"--character {path}: no such file")


def load_text_file(args) -> str | None:
    """``--text-file FILE`` (or ``-``, standard input) read into ``args.text`` (once: then
    ``args.text_file`` is None), within the limit of the path that will say it: refused if
    TEXT or ``--text`` is given too (``olga.speech.textfile`` has the checks).  Returns how
    errors name the file (None: no file was read)."""
    from olga.speech import ssml, streaming, textfile

    name = getattr(args, "text_file", None)
    if name is None:
        return None
    if args.text is not None:
        raise OlgaError("give the text once: as TEXT or with --text-file FILE, not both")
    if getattr(args, "transcript", None) is not None:
        raise OlgaError("give the transcript once: with --text or with --text-file, not both")
    if args.audio is not None and getattr(args, "textgrid", None) is not None:
        raise OlgaError("--text-file gives the transcript of --audio; with --textgrid the "
                        "TextGrid times the recording: give one of them")
    streamed = args.audio is None and getattr(args, "stream", False)
    limit = streaming.MAX_STREAM_TEXT if streamed else ssml.MAX_TEXT
    args.text = textfile.read(name, limit)
    args.text_file = None
    return textfile.describe(name)


def plan_outputs(outputs, plot=None, inputs: dict | None = None) -> list[tuple[Path, Exporter]]:
    """``(path, exporter)`` of each ``-o``, checked before anything is synthesised: a known
    suffix each, no file written twice (two ``-o`` of one file, a glb's ``.wav`` companion,
    the ``--plot``), and none over a file the command reads (``inputs``: ``{option: path}``,
    e.g. ``{"--audio": "take.wav"}``: ``olga say --audio take.wav -o take.wav`` wrote over the
    recording it was reading)."""
    import os

    from olga import export as exporters

    plan: list[tuple[Path, Exporter]] = []
    claimed: dict[str, str] = {}  # normalised absolute path -> the option that writes it
    read = {os.path.normcase(os.path.realpath(p)): option
            for option, p in (inputs or {}).items() if p is not None and str(p) != "-"}

    def claim(path: Path, by: str) -> None:
        key = os.path.normcase(os.path.abspath(path))
        source = read.get(os.path.normcase(os.path.realpath(path)))
        if source is not None:
            raise OlgaError(f"{path} is read ({source}): {by} would write over it (give the "
                            f"output another name)")
        if key in claimed:
            first = claimed[key]
            what = "twice" if first == by else f"by both {first} and {by}"
            raise OlgaError(f"{path} would be written {what}: give each output its own file name")
        claimed[key] = by

    for name in outputs:
        path = Path(name)
        exporter = exporters.for_path(path)
        claim(path, f"-o {name}")
        for extra in getattr(exporter, "companions", lambda _p: [])(path):
            claim(extra, f"-o {name} (its {extra.suffix} beside it)")
        plan.append((path, exporter))
    if plot:
        claim(Path(plot), f"--plot {plot}")
    return plan


def main(args) -> int:
    from olga import export as exporters
    from olga.speech import export
    from olga.speech.models import get_model

    check_args(args)
    outputs = args.output if isinstance(args.output, list) else [args.output] if args.output else []
    plan = plan_outputs(outputs, args.plot, {"--audio": args.audio, "--textgrid": args.textgrid,
                                             "--text-file": getattr(args, "text_file", None),
                                             "--character": args.character})
    model = get_model(args.model)
    from olga.speech import sources

    text = args.text
    if args.audio is not None and args.transcript is not None:
        if text is not None:
            raise OlgaError("give the transcript once: as TEXT or with --text")
        text = args.transcript
    elif args.transcript is not None:
        raise OlgaError("--text is the transcript of a recording: give --audio FILE too")
    if args.audio is None and getattr(args, "stream", False):
        return _streamed(args, text, plan)
    utterance = sources.utterance(text, audio=args.audio, textgrid=args.textgrid,
                                  voice=args.voice, rate=args.rate, pitch=args.pitch,
                                  ssml=args.ssml, fit_check=args.fit_check)
    text = utterance.text if text is None else text
    kw = {} if args.smoothing is None else {"smoothing": args.smoothing}
    tracks = model.tracks(utterance, rate=args.track_rate, **kw)
    request = exporters.Speech(
        text, utterance, tracks, character=args.character, fps=args.fps,
        width=args.width, height=args.height, voice=args.voice, rate=args.rate,
        pitch=args.pitch, model=args.model, ssml=args.ssml, smoothing=args.smoothing)
    for out, exporter in plan:  # every file from the one utterance
        detail = exporter.speech(request, out)
        print(f"wrote {out} ({utterance.duration:.2f} s, {len(utterance.segments)} phonemes)")
        if detail:
            print(detail)
    if args.plot:
        export.plot(utterance, tracks, args.plot)
        print(f"wrote {args.plot}")
    if not plan and not args.plot:
        from olga.speech.audio import Player

        player = Player()
        player.start(utterance)
        print(" ".join(s.phoneme for s in utterance.segments if not s.is_pause))
        while not player.done:
            time.sleep(0.02)
        player.stop()
    return 0


def _streamed(args, text: str, plan: list[tuple[Path, Exporter]]) -> int:
    """``olga say`` of a text, sentence by sentence (``olga.export.stream``): the outputs are
    written as the sentences come, or, without outputs, played as they come."""
    import signal
    import threading

    from olga import export as exporters

    if text is None:
        raise OlgaError("nothing to say: give a TEXT, --text-file FILE (or --audio FILE)")
    quiet = getattr(args, "quiet", False)
    request = exporters.Speech(
        text, None, {}, character=args.character, fps=args.fps, width=args.width,
        height=args.height, voice=args.voice, rate=args.rate, pitch=args.pitch,
        model=args.model, ssml=args.ssml, smoothing=args.smoothing, track_rate=args.track_rate)
    if not plan and not args.plot:
        return _play_streamed(request)
    from olga.export import stream

    # Ctrl-C and SIGTERM end the run after the sentence being made (not inside eSpeak's
    # callback, which would swallow the exception): every output is aborted, nothing is left
    # half-written
    cancel = threading.Event()
    previous = {}
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, lambda signum, frame: cancel.set())
    try:
        result = stream.say(request, plan, plot=args.plot,
                            progress=False if quiet else getattr(args, "progress", None),
                            cancel=cancel)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if not quiet:
        for out in [str(p) for p, _ in plan] + ([args.plot] if args.plot else []):
            print(f"wrote {out} ({result['duration']:.2f} s, {result['phonemes']} phonemes, "
                  f"{result['sentences']} sentences)")
            detail = result["details"].get(str(out))
            if detail:
                print(detail)
    return 0


def _play_streamed(request: Speech, player: Player | None = None) -> int:
    """Play the text through the speakers as its sentences are synthesised (each fetched
    shortly before the sound before it runs out) and print its phonemes.  The same sentences
    and sound as ``olga say TEXT -o x.wav``; no tracks are computed (nothing shows them), so
    the first sound waits only for the first sentence's synthesis.  ``player``: an
    ``olga.speech.audio.Player`` (a new one by default)."""
    from olga.speech import audio, sentences, streaming

    ssml = request.ssml or request.text.lstrip().startswith("<speak")
    streaming.check_text(request.text, ssml)
    if not request.text.strip():
        raise OlgaError("nothing to say: the text is empty")
    cut = sentences.iter_split(request.text, ssml=ssml)  # as it is read: no pass over the whole
    said = streaming.utterances(cut, request.voice, request.rate, request.pitch, ssml)
    player = audio.Player() if player is None else player
    queued = 0.0
    try:
        for utterance in said:
            if queued == 0.0:
                player.start(utterance)
            else:
                while (player.time() or 0.0) < queued - 2.0:
                    time.sleep(0.02)
                player.enqueue(utterance)
            queued += utterance.duration
            print(" ".join(s.phoneme for s in utterance.segments if not s.is_pause),
                  flush=True)
        if queued == 0.0:
            raise OlgaError("nothing to say: the text gave no sound")
        while not player.done:
            time.sleep(0.02)
    finally:
        player.stop()
    return 0
