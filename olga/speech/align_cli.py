"""``olga align take.wav "TRANSCRIPT" [-o take.json|take.TextGrid|take.rhubarb.tsv|...]``

Forced alignment of a recording with its transcript (PocketSphinx 5, ``olga[pocketsphinx]``;
``olga.speech.backends.recorded.align``): words -> phones -> the articulation tracks.  ``-o``
goes to the exporter of its suffix, as for ``olga say``; without it the words and phones are
printed with their times.  ``--time`` prints how long the alignment took per second of audio.
"""

from __future__ import annotations

import time
from pathlib import Path


def configure(parser) -> None:
    parser.add_argument("audio", help="the recording (WAV, FLAC, MP3, ...; any rate, any channels)")
    parser.add_argument("text", help="its transcript")
    parser.add_argument("-o", "--output", metavar="FILE",
                        help="take.json (timing + tracks), take.TextGrid, take.rhubarb.tsv, "
                             "take.rhubarb.json, take.mp4, ...")
    parser.add_argument("--model", default="rules", help="co-articulation model: rules | cohen-massaro")
    parser.add_argument("--track-rate", type=float, default=200.0,
                        help="track sample rate in Hz for JSON (default 200)")
    parser.add_argument("--character", help="character file for mp4 and glb (default: Olga)")
    parser.add_argument("--fps", type=float, default=None, help="frames per second (mp4, glb)")
    parser.add_argument("--no-fit-check", dest="fit_check", action="store_false",
                        help="align even where the transcript's words do not seem to be what "
                             "the recording says (refused otherwise)")


def main(args) -> int:
    from olga import export as exporters
    from olga.fileio import check_output
    from olga.speech.backends import recorded
    from olga.speech.models import get_model
    from olga.speech.say_cli import plan_outputs

    out = Path(args.output) if args.output else None
    exporter = exporters.for_path(out) if out is not None else None
    if out is not None:  # before the alignment: a name, a folder, the recording itself
        plan_outputs([out], None, {"the recording": args.audio, "--character": args.character})
        check_output(out)
    model = get_model(args.model)
    t0 = time.perf_counter()
    u = recorded.align(args.audio, args.text, check=args.fit_check)
    took = time.perf_counter() - t0
    tracks = model.tracks(u, rate=args.track_rate)
    if exporter is not None and out is not None:
        request = exporters.Speech(args.text, u, tracks, character=args.character, fps=args.fps,
                                   model=args.model)
        detail = exporter.speech(request, out)
        print(f"wrote {out} ({u.duration:.2f} s, {len(u.words)} words, "
              f"{len(u.segments)} phones; aligned in {took:.2f} s)")
        if detail:
            print(detail)
        return 0
    for w in u.words:
        phones = " ".join(s.phoneme for s in u.segments if s.word == w.index)
        print(f"{w.start:8.3f} {w.end:8.3f}  {w.text:16s} {phones}")
    print(f"{u.duration:.2f} s of audio aligned in {took:.2f} s "
          f"({u.duration / max(took, 1e-9):.1f}x real time)")
    return 0
