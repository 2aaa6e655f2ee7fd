"""``olga listen [--file take.wav] [--latency 0.07] [--duration S] [--json]``: lips from sound.

The streaming chain of :mod:`olga.speech.listen`: audio blocks from the microphone (or, with
``--file``, a recording played in real time), decoded into phones as they come, turned into
the articulation tracks and lip frames ``--latency`` seconds behind the sound.  Prints one line
per 50 ms frame (time, jaw, lip closure, rounding as bars) and, at the end, the measured
latency from the sound to its lip frame; ``--json`` prints the frames as JSON lines instead.
Without a microphone (and no ``--file``) it says so and exits with status 2.
"""

from __future__ import annotations

import json


def configure(parser) -> None:
    parser.add_argument("--file", metavar="AUDIO", help="play this recording through the chain "
                        "in real time instead of listening to the microphone")
    from olga.speech.listen import DEFAULT_LATENCY_S

    parser.add_argument("--latency", type=float, default=DEFAULT_LATENCY_S,
                        help="seconds the lips run behind the sound (decoder and smoothing "
                             f"look-ahead; default {DEFAULT_LATENCY_S})")
    parser.add_argument("--duration", type=float, default=None,
                        help="stop after this many seconds (microphone)")
    parser.add_argument("--fast", action="store_true",
                        help="with --file: do not wait for real time (same arrival times)")
    parser.add_argument("--json", action="store_true", help="frames as JSON lines")


def _bar(v: float, full: float) -> str:
    n = max(0, min(10, int(round(10 * v / full))))
    return "#" * n + "." * (10 - n)


def main(args) -> int:
    from olga.speech import listen

    source: listen.FileSource | listen.MicrophoneSource
    if args.file:
        source = listen.FileSource(args.file, realtime=not args.fast)
    else:
        source = listen.MicrophoneSource(duration_s=args.duration)
    lips = listen.LiveLips(latency_s=args.latency, fps=100.0)
    lag = []

    def show(f):
        lag.append(f.made - f.time)
        v = f.values
        if args.json:
            print(json.dumps({"t": round(f.time, 3), "made": round(f.made, 4),
                              **{k: round(x, 2) for k, x in v.items()}}))
        elif round(f.time * 100) % 5 == 0:
            print(f"{f.time:7.2f}s  jaw {_bar(v['jaw_rotation'], 10)}  lips "
                  f"{_bar(v['bilabial_occlusion'], 100)}  round {_bar(v['lip_rounding'], 100)}")

    listen.run(source, lips, show)
    if lag and not args.json:
        lag.sort()
        print(f"{len(lag)} lip frames; sound to lip frame: median {1000 * lag[len(lag) // 2]:.0f} "
              f"ms, max {1000 * lag[-1]:.0f} ms (set latency {1000 * args.latency:.0f} ms)")
    return 0
