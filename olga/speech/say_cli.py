"""``olga say "TEXT" [-o out.wav|out.json|out.mp4] [--plot out.png] ...``

- ``-o out.wav``: the speech audio (16-bit mono PCM);
- ``-o out.json``: the timing (``sample_rate``, ``phonemes``, ``tracks``; olga.speech.export);
- ``-o out.mp4``: offscreen video with the speech audio, through ``olga.video.export_mp4``;
- ``--plot out.png``: waveform, phoneme labels and the parameter curves;
- with neither, the text is spoken through the speakers (silently, on a real-time clock, where
  there is no audio device) and the phonemes are printed.
"""

from __future__ import annotations

import importlib
import importlib.util
import time
from pathlib import Path

from olga.errors import OlgaError

SUFFIXES = (".wav", ".json", ".mp4")


def configure(parser) -> None:
    parser.add_argument("text", help="what to say (SSML with --ssml)")
    parser.add_argument("-o", "--output", metavar="FILE",
                        help="write out.wav (audio), out.json (timing) or out.mp4 (video)")
    parser.add_argument("--plot", metavar="PNG", help="draw waveform, phonemes and parameter curves")
    parser.add_argument("--voice", default="en", help="eSpeak NG voice / language (default en)")
    parser.add_argument("--model", default="rules", help="co-articulation model: rules | cohen-massaro")
    parser.add_argument("--rate", type=int, default=175, help="words per minute, 80-450 (default 175)")
    parser.add_argument("--pitch", type=int, default=50, help="base pitch 0-100 (default 50)")
    parser.add_argument("--ssml", action="store_true", help="the text is SSML (marks, breaks)")
    parser.add_argument("--track-rate", type=float, default=200.0,
                        help="track sample rate in Hz for JSON (default 200)")
    parser.add_argument("--fps", type=float, default=30.0, help="video frames per second (mp4)")
    parser.add_argument("--width", type=int, default=640, help="video width in pixels (mp4)")
    parser.add_argument("--height", type=int, default=480, help="video height in pixels (mp4)")
    parser.add_argument("--character", help="character file for the video (default: Olga)")


def _export_mp4(utterance, tracks, path: Path, args) -> None:
    if importlib.util.find_spec("olga.video") is None:
        raise OlgaError("mp4 export needs olga.video")
    video = importlib.import_module("olga.video")
    video.export_mp4(text=args.text, path=path, utterance=utterance, tracks=tracks, fps=args.fps,
                     width=args.width, height=args.height, character=args.character,
                     voice=args.voice, rate=args.rate, pitch=args.pitch, model=args.model,
                     ssml=args.ssml)


def main(args) -> int:
    from olga.speech import export, tts
    from olga.speech.models import get_model

    out = Path(args.output) if args.output else None
    if out is not None and out.suffix.lower() not in SUFFIXES:
        raise OlgaError(f"-o {args.output}: the file must end in {', '.join(SUFFIXES)}")
    model = get_model(args.model)
    utterance = tts.synthesize(args.text, voice=args.voice, rate=args.rate, pitch=args.pitch,
                               ssml=args.ssml)
    tracks = model.tracks(utterance, rate=args.track_rate)
    if out is not None:
        kind = out.suffix.lower()
        if kind == ".wav":
            export.write_wav(utterance, out)
        elif kind == ".json":
            export.write_json(utterance, tracks, out)
        else:
            _export_mp4(utterance, tracks, out, args)
        print(f"wrote {out} ({utterance.duration:.2f} s, {len(utterance.segments)} phonemes)")
    if args.plot:
        export.plot(utterance, tracks, args.plot)
        print(f"wrote {args.plot}")
    if out is None and not args.plot:
        from olga.speech.audio import Player

        player = Player()
        player.start(utterance)
        print(" ".join(s.phoneme for s in utterance.segments if not s.is_pause))
        while not player.done:
            time.sleep(0.02)
        player.stop()
    return 0
