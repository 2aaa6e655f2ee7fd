"""``olga avtest make|run|score``: the audio-visual intelligibility test (VCV in noise).

- ``olga avtest make --out DIR [--snr 3] [--seed N] [--subjects 18] ...``: build the set;
- ``olga avtest run --dir DIR --subject ID``: present it to one subject, saving every answer;
- ``olga avtest score DIR/responses*.csv [--json]``: % correct per condition, visual gain,
  confusion matrices, viseme-group accuracy.

See docs/evaluation.md.
"""

from __future__ import annotations

import argparse
import sys

from olga.errors import OlgaError


def _list(text: str) -> list[str]:
    return [w for w in text.replace(",", " ").split() if w]


def configure(parser: argparse.ArgumentParser) -> None:
    from olga.evaluation import stimuli as S

    sub = parser.add_subparsers(dest="action", metavar="ACTION")
    mk = sub.add_parser("make", help="build the stimulus set (audio, videos, manifest, orders)")
    mk.add_argument("--out", required=True, metavar="DIR", help="folder to create")
    mk.add_argument("--snr", type=float, default=S.DEFAULT_SNR,
                    help="signal-to-noise ratio in dB, active speech level (default %(default)s)")
    mk.add_argument("--seed", type=int, default=S.DEFAULT_SEED,
                    help="noise and order seed (default %(default)s)")
    mk.add_argument("--subjects", type=int, default=18,
                    help="presentation orders to write (default %(default)s, as in the study)")
    mk.add_argument("--consonants", type=_list, default=list(S.CONSONANTS),
                    help="eSpeak mnemonics, e.g. 'p b m' (default: all 17)")
    mk.add_argument("--vowels", type=_list, default=list(S.VOWELS),
                    help="vowel contexts among a i u (default: all)")
    mk.add_argument("--conditions", type=_list, default=list(S.DEFAULT_CONDITIONS),
                    help=f"among {' '.join(S.CONDITIONS)} (default: all that can be made)")
    mk.add_argument("--repetitions", type=int, default=1, help="tokens per stimulus (default 1)")
    mk.add_argument("--fps", type=float, default=25.0, help="video frame rate (default 25)")
    mk.add_argument("--width", type=int, default=480, help="video width (default 480)")
    mk.add_argument("--height", type=int, default=360, help="video height (default 360)")
    mk.add_argument("--rate", type=int, default=S.DEFAULT_RATE,
                    help="speaking rate, words per minute (default %(default)s)")
    mk.add_argument("--voice", default="en", help="eSpeak voice (default en)")
    mk.add_argument("--model", default="rules", help="co-articulation model (default rules)")
    mk.add_argument("--no-video", action="store_true", help="audio and manifest only")

    rn = sub.add_parser("run", help="present the set to a subject and record the answers")
    rn.add_argument("--dir", required=True, metavar="DIR", help="a folder made by avtest make")
    rn.add_argument("--subject", required=True, metavar="ID", help="subject id (letters, digits)")
    rn.add_argument("--no-audio", action="store_true",
                    help="run even without an audio output device (silently)")

    sc = sub.add_parser("score", help="score responses files")
    sc.add_argument("files", nargs="+", metavar="RESPONSES.csv")
    sc.add_argument("--json", action="store_true", help="print the figures as JSON")
    sc.add_argument("--no-confusions", action="store_true", help="leave out the matrices")


def main(args) -> int:
    action = getattr(args, "action", None)
    if action == "make":
        from olga.render import offscreen

        offscreen.prepare_platform()
        from olga.evaluation.make import make_set

        for name in ("fps", "width", "height"):
            if getattr(args, name) <= 0:
                raise OlgaError(f"--{name} must be positive")
        make_set(args.out, consonants=args.consonants, vowels=args.vowels,
                 conditions=args.conditions, repetitions=args.repetitions, snr=args.snr,
                 seed=args.seed, subjects=args.subjects, fps=args.fps, width=args.width,
                 height=args.height, rate=args.rate, voice=args.voice, model=args.model,
                 video=not args.no_video)
        return 0
    if action == "run":
        from olga.evaluation.present import Study, run_window

        study = Study(args.dir, args.subject)
        print(f"subject {study.subject}: {study.done} of {study.total} trials answered; "
              f"responses go to {study.path}")
        return run_window(study, silent=args.no_audio)
    if action == "score":
        from olga.evaluation import scoring

        result = scoring.score(scoring.read_responses(args.files))
        if args.json:
            print(scoring.to_json(result))
        else:
            sys.stdout.write(scoring.report(result, confusions=not args.no_confusions))
        return 0
    raise OlgaError("say what to do: olga avtest make | run | score (see olga avtest -h)")
