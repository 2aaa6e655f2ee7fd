"""Where a transcript stops fitting its recording: the figures ``recorded.WORD_MISFIT`` and
``recorded.MEAN_MISFIT`` were chosen on.

    python tools/align_check_dev.py [--shuffles N] [--cache DIR]

Correct transcripts: the recordings of tests/data/speech (LibriVox, goforward.raw, cards) and
TTS takes (``TEXTS`` said by eSpeak NG ``en``, ``en-us``, ``en+f3``, ``en-us+m3`` at 130, 175
and 250 words per minute and by Piper, and tools/labial_dev.py's development texts by the
voices there).  Wrong ones: each transcript reversed and shuffled ``--shuffles`` times (seeded;
a shuffle that gives the same word sequence is skipped).  Every one is aligned with the check
off (``recorded.align(..., check=False)``); PocketSphinx finds no path through most wrong ones
(a clear error already), and the rest are scored by ``info["word_fit"]``.  Prints, for a grid
of the two thresholds, the correct transcripts refused (must be none) and the wrong ones that
aligned and would be caught.
"""

from __future__ import annotations

import argparse
import pickle
import random
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

VOICES = tuple((v, r) for v in ("en", "en-us", "en+f3", "en-us+m3") for r in (130, 175, 250))


def takes(cache: Path | None) -> list[tuple[str, np.ndarray, int, str]]:
    """``[(name, samples, sample_rate, transcript)]`` of the correct material."""
    from olga.speech import bench_sources, tts
    from olga.speech.backends import recorded
    from tools.labial_dev import DEV_TEXTS
    from tools.labial_dev import VOICES as DEV_VOICES

    path = cache / "align_check_dev.pickle" if cache else None
    if path is not None and path.exists():
        return pickle.loads(path.read_bytes())
    out = []
    data = bench_sources.DATA
    for f in sorted(data.glob("librivox-*.wav")) + sorted(data.glob("cards-*.wav")):
        out.append((f.name, *recorded.read(f), f.with_suffix(".txt").read_text().strip()))
    out.append(("goforward.raw", *recorded.read(data / "goforward.raw"), "go forward ten meters"))
    texts = ("Bob bought a lamp. A papa, a baba, a mama.", bench_sources.PHONE_TEXT,
             *bench_sources.HELDOUT_TEXTS, *bench_sources.PIPER_TEXTS)
    voices = list(VOICES)
    if bench_sources.piper_available():
        voices.append(("piper", 175))
    for text in texts:
        for voice, rate in voices:
            u = tts.synthesize(text, voice=voice, rate=rate)
            out.append((f"{voice}@{rate}", u.samples, u.sample_rate, text))
    for text in DEV_TEXTS:
        for voice, rate in DEV_VOICES:
            if voice == "piper" and not bench_sources.piper_available():
                continue
            u = tts.synthesize(text, voice=voice, rate=rate)
            out.append((f"dev {voice}@{rate}", u.samples, u.sample_rate, text))
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(pickle.dumps(out))
    return out


def scores(x: np.ndarray, sr: int, words: list[str]) -> list[float] | None:
    """Each word's fit (``info["word_fit"]``), or None where no alignment was found."""
    from olga.errors import OlgaError
    from olga.speech.backends import recorded

    try:
        return list(recorded.align((x, sr), " ".join(words), check=False).info["word_fit"])
    except OlgaError:
        return None


def main() -> int:
    from olga.speech.backends import sphinx

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--shuffles", type=int, default=4)
    ap.add_argument("--cache", type=Path)
    ap.add_argument("--scores", type=Path, help="keep (or read) the scores in this file")
    args = ap.parse_args()
    if args.scores is not None and args.scores.exists():
        good, wrong, lost = pickle.loads(args.scores.read_bytes())
        return report(good, wrong, lost)
    rng = random.Random(13)
    good: list[tuple[str, list[float]]] = []
    wrong: list[tuple[str, list[float]]] = []
    lost = 0
    for name, x, sr, text in takes(args.cache):
        words = sphinx.words_of(text)
        s = scores(x, sr, words)
        if s is None:
            print(f"correct transcript not aligned: {name}: {text}")
            continue
        good.append((f"{name}: {text[:40]}", s))
        variants = [words[::-1]]
        for _ in range(args.shuffles):
            w = list(words)
            rng.shuffle(w)
            variants.append(w)
        for w in variants:
            if w == words:
                continue
            s = scores(x, sr, w)
            if s is None:
                lost += 1
            else:
                wrong.append((f"{name}: {' '.join(w)[:40]}", s))
    if args.scores is not None:
        args.scores.write_bytes(pickle.dumps((good, wrong, lost)))
    return report(good, wrong, lost)


def report(good: list, wrong: list, lost: int) -> int:
    from olga.speech.backends import recorded

    print(f"{len(good)} correct transcripts aligned; wrong ones: {lost} not aligned (an error "
          f"already), {len(wrong)} aligned")
    worst = sorted(good, key=lambda g: min(g[1]))[:5]
    print("correct, lowest word fit:", [(n, round(min(s), 1)) for n, s in worst])
    print("correct, lowest mean:", [(n, round(float(np.mean(s)), 1))
                                     for n, s in sorted(good, key=lambda g: np.mean(g[1]))[:5]])

    def third(s: list[float]) -> float:
        return float(np.mean(sorted(s)[:max(1, len(s) // 3)]))

    print("correct, lowest worst third:", [(n, round(third(s), 1))
                                            for n, s in sorted(good, key=lambda g: third(g[1]))[:5]])

    def refused(s: list[float], word: float, mean: float, worst: float) -> bool:
        return min(s) < word or float(np.mean(s)) < mean or third(s) < worst

    print(" word  mean third  correct refused  wrong caught")
    chosen = (recorded.WORD_MISFIT, recorded.MEAN_MISFIT, recorded.THIRD_MISFIT)
    for word in (-80.0, -90.0, -1e9):
        for mean in (-25.0, -30.0, -35.0, -1e9):
            for worst in (-45.0, -50.0, -55.0, -60.0, -1e9):
                fp = sum(refused(s, word, mean, worst) for _, s in good)
                tp = sum(refused(s, word, mean, worst) for _, s in wrong)
                mark = " <- chosen" if (word, mean, worst) == chosen else ""
                print(f"{max(word, -999):5.0f} {max(mean, -999):5.0f} {max(worst, -999):5.0f}  "
                      f"{fp:3d} of {len(good)}  {tp:4d} of {len(wrong)}{mark}")
    missed = [(n, round(min(s), 1), round(float(np.mean(s)), 1)) for n, s in wrong
              if not refused(s, *chosen)]
    print("wrong transcripts the chosen thresholds let through:", missed[:20])
    return 0


if __name__ == "__main__":
    sys.exit(main())
