"""Train the labial-vs-not frame classifier of olga/speech/backends/labial_model.py.

    python tools/train_labial.py [--out olga/speech/tables/labial_model.json]

Training material, all with known phones:
- eSpeak NG speech of TRAIN_TEXTS in nine English voices at two rates (phoneme truth from the
  synthesizer's events);
- Piper speech of the same texts (its own alignments), when olga[piper] is installed;
- the five LibriVox recordings of tests/data/speech, aligned with their transcripts.
The texts of ``olga bench speech``'s held-out figures (``bench_sources.HELDOUT_TEXTS``), the
cards recordings and goforward.raw are not used here, nor the development texts of
tools/labial_dev.py (threshold, shortest closure and rules are chosen on those); the check
below refuses an overlap.

Labels per 10 ms frame: 1 inside the acoustic closure of a /p b m/ (olga.speech.align's
landmarks: the silence, voice bar or murmur on the waveform); left out (weight 0) near the
closure's edges and over the rest of the labial segment; 0 everywhere else (pauses included).
The model: one hidden layer of 16 tanh units on standardised features, cross-entropy with the
classes weighted to balance and L2 on the weights, fitted with L-BFGS (scipy; seed 0; about
two minutes).  A linear (logistic) model of the same features was tried first: at the same
share of closure frames found it had 10-25x the false positives on frames of utterances left
out of its fit.  eSpeak NG and Piper do not say a text quite the same twice, so two runs give
slightly different weights.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from olga.speech import bench_sources  # noqa: E402
from olga.speech.backends import labial_model as lm  # noqa: E402

#: the bench's /p/ sentences (olga.speech.bench_sources.PIPER_TEXTS) and more
TRAIN_TEXTS = bench_sources.PIPER_TEXTS + (
    "Good morning, my name is Olga. I am a cartoon robot, and I can tell you almost everything "
    "about microwave ovens.",
    "Put the food in the middle of the plate, cover it, and choose a power level that suits "
    "the dish. Metal pans must never go inside, because they make sparks.",
    "Bob grabbed a tub of butter and a bag of beans; the cab was humming above the mob.",
    "Tom and Tim made some jam. The numb thumb of the lamb. Ben, Dan and Meg nodded.",
    "Debbie dug a deep ditch; Gabby gave a good gift. Rob ate a ripe tomato and a bun.",
    "Sam's mum hummed a tune at the summit, a gentle song from the amber hills of home.",
    "Never mind the noon gong, Nina; the men and women went down to the tent by the dam.",
    "Abby, Eddie and Aggie sat by the tub, the tug and the tide, dabbing, daubing, digging.",
)
VOICES = ("en-us", "en", "en-us+f3", "en+m3", "en-gb-x-rp", "en-us+m5", "en-029",
          "en-gb-scotland", "en+f4")
RATES = (150, 195)


def labels(u) -> tuple[np.ndarray, np.ndarray]:
    """``(y (n,), w (n,))`` per frame of ``u``'s 16 kHz audio: target and weight."""
    from olga.speech import align
    from olga.speech.backends import recorded

    x16 = recorded.resample(u.samples, u.sample_rate, lm.SR)
    n = lm.band_levels(x16).shape[0]
    t = lm.frame_times(n)
    y = np.zeros(n)
    w = np.ones(n)
    for seg in u.segments:
        if seg.phoneme in ("p", "b", "m"):
            w[(t >= seg.start - 0.02) & (t <= seg.end + 0.02)] = 0.0
    for mark in align.acoustic_landmarks(u.samples, u.sample_rate, u.segments,
                                         ("p", "b", "m")):
        a, b = mark.onset + 0.01, mark.release - 0.01
        if b <= a:
            a = b = (mark.onset + mark.release) / 2
        inside = (t >= a - 0.005) & (t <= b + 0.005)
        y[inside] = 1.0
        w[inside] = 1.0
    return y, w


def material() -> list:
    from olga.speech import tts
    from olga.speech.backends import recorded

    sys.path.insert(0, str(ROOT / "tools"))
    from labial_dev import DEV_TEXTS

    overlap = set(TRAIN_TEXTS) & set(bench_sources.HELDOUT_TEXTS + DEV_TEXTS)
    if overlap:
        raise SystemExit(f"training texts overlap the held-out or dev ones: {overlap}")
    utts = []
    for voice in VOICES:
        for rate in RATES:
            utts += [tts.synthesize(text, voice=voice, rate=rate) for text in TRAIN_TEXTS]
    if bench_sources.piper_available():
        utts += [tts.synthesize(text, voice="piper") for text in TRAIN_TEXTS]
    for f in sorted(bench_sources.DATA.glob("librivox-*.wav")):
        utts.append(recorded.align(f, f.with_suffix(".txt").read_text().strip()))
    return utts


def fit(X: np.ndarray, y: np.ndarray, w: np.ndarray, hidden: int, l2: float,
        iterations: int = 400, seed: int = 0) -> dict:
    """A network with one hidden tanh layer on standardised ``X (n, d)``: weighted,
    class-balanced cross-entropy with L2 on the weights, by L-BFGS (scipy).  Returns the
    arrays of :class:`olga.speech.backends.labial_model.Model`."""
    from scipy.optimize import minimize

    n, d = X.shape
    h = hidden
    pos, neg = w * (y > 0.5), w * (y <= 0.5)
    sw = pos / max(pos.sum(), 1.0) + neg / max(neg.sum(), 1.0)
    sw = sw / sw.sum()
    rng = np.random.default_rng(seed)
    theta0 = np.concatenate([rng.normal(0, 1 / np.sqrt(d), d * h), np.zeros(h),
                             rng.normal(0, 1 / np.sqrt(h), h), [0.0]])

    def unpack(th):
        return (th[:d * h].reshape(d, h), th[d * h:d * h + h], th[d * h + h:d * h + 2 * h],
                th[-1])

    def loss(th):
        w1, b1, w2, b2 = unpack(th)
        hid = np.tanh(X @ w1 + b1)
        z = hid @ w2 + b2
        f = np.logaddexp(0.0, z) - y * z
        gz = sw * (1.0 / (1.0 + np.exp(-z)) - y)
        value = float(sw @ f) + 0.5 * l2 * (float((w1 ** 2).sum()) + float(w2 @ w2))
        gh = np.outer(gz, w2) * (1.0 - hid ** 2)
        grad = np.concatenate([(X.T @ gh + l2 * w1).ravel(), gh.sum(axis=0),
                               hid.T @ gz + l2 * w2, [gz.sum()]])
        return value, grad

    r = minimize(loss, theta0, jac=True, method="L-BFGS-B", options={"maxiter": iterations})
    w1, b1, w2, b2 = unpack(r.x)
    return {"w1": w1, "b1": b1, "w2": w2, "b2": float(b2)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(lm.TABLE))
    ap.add_argument("--hidden", type=int, default=16)
    ap.add_argument("--l2", type=float, default=1e-4)
    ap.add_argument("--threshold", type=float, default=0.9)
    ap.add_argument("--shortest", type=float, default=0.01,
                    help="the shortest closure (s) (chosen on tools/labial_dev.py)")
    args = ap.parse_args(argv)
    from olga.speech.backends import recorded

    Xs, ys, ws = [], [], []
    utts = material()
    for u in utts:
        x16 = recorded.resample(u.samples, u.sample_rate, lm.SR)
        y, w = labels(u)
        Xs.append(lm.features(x16))
        ys.append(y)
        ws.append(w)
    X, y, w = np.concatenate(Xs), np.concatenate(ys), np.concatenate(ws)
    mean = X[w > 0].mean(axis=0)
    scale = X[w > 0].std(axis=0) + 1e-3
    net = fit((X[w > 0] - mean) / scale, y[w > 0], w[w > 0], args.hidden, args.l2)

    def r(a, k=5):
        return np.round(np.asarray(a, float), k).tolist()

    doc = {"about": "labial-vs-not frame classifier (olga/speech/backends/labial_model.py), "
                    "written by tools/train_labial.py",
           "utterances": len(utts), "frames": int(w.sum()), "closure_frames": int(y.sum()),
           "hidden": args.hidden, "l2": args.l2, "threshold": args.threshold,
           "shortest_s": args.shortest, "longest_s": 0.25, "mean": r(mean, 4), "scale": r(scale, 4),
           "w1": r(net["w1"]), "b1": r(net["b1"]), "w2": r(net["w2"]), "b2": round(net["b2"], 5)}
    from olga.fileio import atomic_write

    text = "{\n" + ",\n".join(f"{json.dumps(k)}: {json.dumps(v)}" for k, v in doc.items()) + "\n}\n"
    atomic_write(args.out, text.encode())
    print(f"{len(utts)} utterances, {int(w.sum())} frames ({int(y.sum())} closed) -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
