"""Jitter of articulation trajectories: how often a curve turns back after a short movement.

Users of peer tools complain about jittery mouths (shapes held under 100 ms).  An objective
figure: the *direction reversals* of a curve, i.e. its alternating local maxima and minima,
counting only movements of at least ``delta`` (units of the parameter: degrees for the jaw,
percent for the rest) so that numerical ripple does not count.  A *short* movement is a
half-cycle (extremum to the next extremum) shorter than ``short`` seconds (80 ms by default):
the curve went somewhere and came back before the eye could read the shape.

``python -m olga.speech.jitter`` prints the table of docs/speech.md ("Jitter") for both models
on a long English and a Swedish text.

Units: seconds; the curves' own units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def extrema(values: np.ndarray, delta: float) -> np.ndarray:
    """Indices of the alternating extrema of ``values (k,)`` whose swing (to the next one) is at
    least ``delta``: the turning points of the curve, first and last sample included."""
    x = np.asarray(values, dtype=np.float64)
    if x.size < 3:
        return np.arange(x.size)
    d = np.sign(np.diff(x))
    nz = np.flatnonzero(d)
    if not nz.size:
        return np.array([0, x.size - 1])
    # turning points: where the sign of the (non-zero) slope changes
    turns = nz[1:][d[nz[1:]] != d[nz[:-1]]]
    idx = np.concatenate([[0], turns, [x.size - 1]])
    # drop swings smaller than delta (a few hundred points: a loop over extrema, not samples)
    keep = [int(idx[0])]
    for i in idx[1:]:
        i = int(i)
        if len(keep) >= 2 and (x[i] - x[keep[-1]]) * (x[keep[-1]] - x[keep[-2]]) >= 0:
            keep[-1] = i  # same direction: the extremum moves on
        elif abs(x[i] - x[keep[-1]]) >= delta:
            keep.append(i)
        elif len(keep) >= 2 and abs(x[i] - x[keep[-2]]) > abs(x[keep[-1]] - x[keep[-2]]):
            keep[-1] = i
    return np.array(keep)


@dataclass(frozen=True)
class Jitter:
    """``movements``: half-cycles of at least ``delta``; ``short``: those shorter than the limit;
    ``per_second``: short ones per second of speech; ``median_s``: median half-cycle."""

    movements: int
    short: int
    per_second: float
    median_s: float

    @property
    def share(self) -> float:
        return self.short / self.movements if self.movements else 0.0


def jitter(times: np.ndarray, values: np.ndarray, delta: float = 2.0,
           short: float = 0.080) -> Jitter:
    """Direction reversals of one curve ``values (k,)`` at ``times (k,)``: see the module
    docstring.  The first and last half-cycles (from and to the edges) are not counted."""
    t = np.asarray(times, dtype=np.float64)
    ext = extrema(values, delta)
    half = np.diff(t[ext])[1:-1]
    n_short = int(np.sum(half < short))
    dur = max(float(t[-1] - t[0]), 1e-9)
    return Jitter(int(half.size), n_short, n_short / dur,
                  float(np.median(half)) if half.size else 0.0)


#: the parameters a viewer reads as mouth shapes, and the swing that counts (their units)
DELTAS = {"jaw_rotation": 0.5, "mouth_width": 3.0, "lip_rounding": 3.0, "lip_protrusion": 3.0,
          "bilabial_occlusion": 5.0, "labiodental_occlusion": 5.0, "tongue_tip_elevation": 5.0}


def report(tracks: dict, short: float = 0.080) -> dict[str, Jitter]:
    """:func:`jitter` of each track of ``tracks`` (``{name: Track}``) listed in DELTAS."""
    return {name: jitter(tr.times, tr.values, DELTAS[name], short)
            for name, tr in tracks.items() if name in DELTAS}


LONG_TEXT = {
    "en": ("Good morning, my name is Olga. I am a cartoon robot, and I can tell you almost "
           "everything about microwave ovens. Put the food in the middle of the plate, cover "
           "it, and choose a power level that suits the dish. Metal pans must never go inside, "
           "because they make sparks. When the bell rings, wait a minute before you open the "
           "door, since the steam is very hot. Would you like to hear about defrosting frozen "
           "bread, or shall we talk about popcorn? Maybe baby lambs prefer warm milk; Bob "
           "bought a bumpy blue umbrella for his mum in Bombay. Five fluffy violets survived "
           "the fever of February."),
    "sv": ("God morgon, jag heter Olga. Jag är en tecknad robot och kan berätta nästan allt om "
           "mikrovågsugnar. Lägg maten mitt på tallriken, täck över den och välj en effekt som "
           "passar rätten. Metallformar får aldrig ställas in, eftersom de ger gnistor. När "
           "klockan ringer, vänta en minut innan du öppnar luckan, för ångan är mycket het."),
}


def main(argv=None) -> int:
    import sys

    from olga.speech import tts
    from olga.speech.models import get_model

    args = list(sys.argv[1:] if argv is None else argv)
    smoothing = float(args[0]) if args else None
    print(f"{'voice':5s} {'model':14s} {'parameter':22s} movements  <80ms  share  /s  median")
    for voice, text in LONG_TEXT.items():
        u = tts.synthesize(text, voice=voice)
        for model in ("rules", "cohen-massaro"):
            m = get_model(model)
            tracks = m.tracks(u, smoothing=smoothing)
            for name, j in report(tracks).items():
                print(f"{voice:5s} {model:14s} {name:22s} {j.movements:9d} {j.short:6d} "
                      f"{j.share * 100:5.1f}% {j.per_second:4.2f} {j.median_s * 1000:5.0f} ms")
    return 0


if __name__ == "__main__":  # python -m olga.speech.jitter [smoothing]
    raise SystemExit(main())
