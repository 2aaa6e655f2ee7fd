"""The development set of the audio-alone second pass: the figures choices are made on.

    python tools/labial_dev.py [--model PATH] [--misses] [--cache DIR]

``olga bench speech``'s held-out figures (``phones_heldout_*``) are kept for the end: a model,
a threshold or a rule is chosen on this set instead, which is neither training material
(tools/train_labial.py refuses its texts) nor held out.  DEV_TEXTS are said by eSpeak NG
(``en-us`` at 175 and 150 words per minute, ``en-gb-x-rp``) and Piper.  Prints the /p b m/
closures reached within 40 ms, the frames closed in error and the viseme-class frame match
(the bench's measures, ``olga.speech.measure``; the frames closed in error also by the
lenient measure before 24 Dec, which allowed lips closed near a pause), per kind; ``--misses`` lists each closure not
reached with its neighbours and what the decoder heard there.  ``--cache`` keeps the
synthesised speech (eSpeak NG and Piper do not say a text quite the same twice in a process),
so two models are compared on the same audio.
"""

from __future__ import annotations

import argparse
import pickle
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

#: neither trained on nor held out: /p b m/ after pauses, between vowels, in clusters, after
#: nasals, word-final and before fricatives
DEV_TEXTS = (
    "Before breakfast, Paul probably blew a soap film by the empty table.",
    "Emma remembers the number; Tim may move the lumber at noon.",
    "People rob a bank, but Bill prefers to play the piano and sleep.",
    "Autumn mist covers the hump of the humble barn; a robin sings and Tom bows.",
    "Open the cabin, Pablo. The rabbit jumped, dropped a pebble and ran up the ramp.",
    "Bears grab crabs and jobs; a wasp spins in space, limps and stops.",
)
VOICES = (("en-us", 175), ("en-us", 150), ("en-gb-x-rp", 175), ("piper", 175))


def references(cache: Path | None) -> dict:
    from olga.speech import bench_sources, tts

    path = cache / "labial_dev.pickle" if cache else None
    if path is not None and path.exists():
        return pickle.loads(path.read_bytes())
    refs: dict = {}
    # the earlier tuning set (bench_sources: phones_*): PHONE_TEXT and the LibriVox
    # recordings (training material too), for a second look
    from olga.speech.backends import recorded

    refs["tuning-espeak"] = [tts.synthesize(bench_sources.PHONE_TEXT, voice="en-us")]
    if bench_sources.piper_available():
        refs["tuning-piper"] = [tts.synthesize(bench_sources.PHONE_TEXT, voice="piper")]
    refs["tuning-recordings"] = [recorded.align(f, f.with_suffix(".txt").read_text().strip())
                                 for f in sorted(bench_sources.DATA.glob("librivox-*.wav"))]
    for voice, rate in VOICES:
        if voice == "piper" and not bench_sources.piper_available():
            continue
        refs[f"{voice}@{rate}"] = [tts.synthesize(t, voice=voice, rate=rate) for t in DEV_TEXTS]
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(pickle.dumps(refs))
    return refs


def misses(ref, dec, tracks) -> list[str]:
    from olga.speech.backends import labial_model, recorded

    x16 = recorded.resample(ref.samples, ref.sample_rate, 16000)
    prob = labial_model.probability(x16)
    ft = labial_model.frame_times(prob.size)
    found = labial_model.closures(x16)
    t = tracks["bilabial_occlusion"]
    out = []
    segs = ref.segments
    for i, seg in enumerate(segs):
        if seg.phoneme not in ("p", "b", "m"):
            continue
        ts = np.arange(seg.start - 0.04, seg.end + 0.04 + 1e-9, 0.005)
        if float(np.max(t.at(ts))) >= 95.0:
            continue
        ctx = " ".join(s.phoneme for s in segs[max(0, i - 2):i + 3])
        heard = " ".join(f"{d.phoneme}" for d in dec.segments
                         if d.start < seg.end + 0.04 and d.end > seg.start - 0.04)
        near = (ft > seg.start - 0.04) & (ft < seg.end + 0.04)
        runs = [f"{a:.2f}-{b:.2f}" for a, b, _ in found if a < seg.end + 0.04 and b > seg.start - 0.04]
        out.append(f"{seg.phoneme} {seg.start:6.2f} [{ctx}] word {seg.word!r:>5}: heard {heard}"
                   f"; p max {prob[near].max() if near.any() else 0:.2f} runs {runs}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", help="a labial_model.json (default: the table in use)")
    ap.add_argument("--misses", action="store_true")
    ap.add_argument("--cache", type=Path)
    ap.add_argument("--threshold", type=float, help="instead of the model's")
    ap.add_argument("--shortest", type=float, help="instead of the model's (s)")
    args = ap.parse_args(argv)
    from olga.speech import measure
    from olga.speech.backends import labial_model, recorded
    from olga.speech.models import get_model

    if args.model or args.threshold is not None or args.shortest is not None:
        import json
        import tempfile

        doc = json.loads(Path(args.model or labial_model.TABLE).read_text())
        doc["threshold"] = args.threshold if args.threshold is not None else doc["threshold"]
        doc["shortest_s"] = args.shortest if args.shortest is not None else doc["shortest_s"]
        table = Path(tempfile.mkdtemp()) / "labial_model.json"
        table.write_text(json.dumps(doc))
        labial_model.TABLE = table
        labial_model.model.cache_clear()
    rules = get_model("rules")
    refs = references(args.cache)
    sums = {"dev": [0, 0, 0, 0, 0], "tuning": [0, 0, 0, 0, 0]}
    for kind, us in refs.items():
        which = sums["tuning" if kind.startswith("tuning") else "dev"]
        h_k = t_k = 0
        agree = []
        for ref in us:
            dec = recorded.recognize((ref.samples, ref.sample_rate))
            tracks = rules.tracks(dec)
            h, t = measure.closure_hits(ref, tracks)
            f, n = measure.false_closures(ref, tracks)
            f_old, _ = measure.false_closures(ref, tracks, pauses_allowed=True)
            agree.append(measure.class_agreement(ref, dec))
            h_k, t_k = h_k + h, t_k + t
            for k, v in enumerate((h, t, f, n, f_old)):
                which[k] += v
            if args.misses:
                for line in misses(ref, dec, tracks):
                    print(f"  {kind}: {line}")
        print(f"{kind:16s} closures {h_k}/{t_k}  frames matching {np.mean(agree):.3f}")
    for name, (hit, total, false, frames, lenient) in sums.items():
        print(f"{name}: closures {hit}/{total} ({hit / total:.1%}), closed in error "
              f"{false}/{frames} ({false / frames:.2%}; with pauses allowed, the measure "
              f"before 24 Dec: {lenient} ({lenient / frames:.2%}))")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
