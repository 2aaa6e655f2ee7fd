"""``olga bench long [--json]``: ``olga say`` of a long text, the whole-text path and the
streamed path side by side in one run, and how soon the first sound comes.

For texts of 20 kB and 100 kB (English prose, the sentences of ``olga bench speech`` and of the
synchrony measurements, repeated), each path runs in a fresh Python process that writes the
WAV and the timing JSON, and reports:

- ``startup_ms``: from the process being started to it being ready for the text: Python,
  ``olga.cli``, the exporters (``olga say`` plans its outputs before it reads the text), eSpeak
  loaded.  Paid once per process, whatever the text;
- ``wall_s``: from the call to both files in place;
- ``peak_mb``: the process's peak resident memory (``VmHWM``), and ``base_mb`` what it held
  before the text was given (imports, eSpeak loaded);
- ``json_mb``, ``wav_mb``: the files' sizes; ``audio_s``: seconds of speech;
- ``first_audio_ms``: **to a file**: ``olga say TEXT -o a.wav -o a.json`` with its progress bar
  (as on a terminal), from the call with the text to the first sentence's audio written into
  the WAV (and its tracks into the JSON).  The whole path: once the whole text is synthesised.
  Streamed: the median of 5 starts (each stopped there, nothing left behind), and
  ``first_audio_cpu_ms`` the process's CPU time for it (which a loaded machine does not
  inflate);
- ``played_first_audio_ms`` (streamed): **played**: ``olga say TEXT`` without outputs, from the
  call to the player holding the first sound (median of 5; ``played_first_audio_cpu_ms``);
- ``live_first_audio_ms`` (streamed): **live**: ``Speaker.say`` of the text on a session with a
  real-time clock, as ``olga::say`` in the window does, up to the player holding the first
  sound (median of 5; ``live_first_audio_cpu_ms``).

The whole-text path is what ``olga say --no-stream`` does, without its 50 000-character limit:
one synthesis, the model on the whole utterance, the JSON document built in memory.
Goals (issue 16): streamed peak <= 300 MB, first audio <= 50 ms (to a file and played, for
100 kB; the live figure is the window's).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

SIZES_KB = (20, 100)
#: the goals of issue 16
GOAL_PEAK_MB = 300.0
GOAL_FIRST_AUDIO_MS = 50.0

_CHILD = r"""
import json, os, sys, time
mode, size, folder, spawned = sys.argv[1], int(sys.argv[2]), sys.argv[3], float(sys.argv[4])

def hwm():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")

import olga.cli  # what the olga command imports
from olga.speech import bench_long, streaming, tts, export, say_cli
from olga.speech.models import get_model
from olga import export as exporters
from olga.export import stream as stream_mod
wav, js = os.path.join(folder, "a.wav"), os.path.join(folder, "a.json")
plan = [(js, exporters.for_path(js)), (wav, exporters.for_path(wav))]  # olga say's checks
tts.synthesize("Warm up.")  # eSpeak loaded in the baseline
list(streaming.stream("Warm up. Twice.")[1])
out = {"mode": mode, "kb": size, "startup_ms": round((time.monotonic() - spawned) * 1000.0, 1)}
text = bench_long.text(size * 1000)
base = hwm()
out.update(chars=len(text), base_mb=round(base, 1))

def median(xs):
    return round(sorted(xs)[len(xs) // 2], 1)

class First(Exception):
    pass

class Probe:
    # the last output of the plan: its first part comes once the WAV and the JSON have theirs
    def __init__(self, stop):
        self.stop, self.at = stop, None
    def stream(self, request, path):
        return self
    def add(self, part):
        if self.at is None:
            self.at = (time.perf_counter(), time.process_time())
        if self.stop:
            raise First()
    def close(self):
        return None
    def abort(self):
        pass

t0 = time.perf_counter()
if mode == "whole":
    from olga.speech import espeak
    u = espeak.backend().synthesize(text)
    out["first_audio_ms"] = round((time.perf_counter() - t0) * 1000.0, 1)
    tracks = get_model("rules").tracks(u)
    export.write_json(u, tracks, js)
    export.write_wav(u, wav)
    out["audio_s"] = round(u.duration, 2)
else:
    request = exporters.Speech(text, None, {})
    probe = Probe(stop=False)
    result = stream_mod.say(request, plan + [("probe", probe)], progress=True)
    out["audio_s"] = round(result["duration"], 2)
out["wall_s"] = round(time.perf_counter() - t0, 2)
out["peak_mb"] = round(hwm(), 1)
out["json_mb"] = round(os.path.getsize(js) / 1e6, 2)
out["wav_mb"] = round(os.path.getsize(wav) / 1e6, 2)
if mode == "stream":
    import warnings
    from olga.speech.audio import Player
    from olga.session import Session
    from olga.speech.speaker import Request, Speaker, TextSource
    warnings.simplefilter("ignore")  # no audio device here: the player runs silent
    walls, cpus = [], []
    for _ in range(5):  # to a file, stopped once the first sentence is written
        probe = Probe(stop=True)
        t1, c1 = time.perf_counter(), time.process_time()
        try:
            stream_mod.say(request, plan + [("probe", probe)], progress=True)
        except First:
            pass
        walls.append((probe.at[0] - t1) * 1000.0)
        cpus.append((probe.at[1] - c1) * 1000.0)
    assert sorted(os.listdir(folder)) == ["a.json", "a.wav"]  # stopped: nothing left
    out["first_audio_ms"], out["first_audio_cpu_ms"] = median(walls), median(cpus)

    class FirstSound(Player):
        # the player olga say plays through, stopped once it holds the first sound
        def start(self, utterance):
            super().start(utterance)
            self.at = (time.perf_counter(), time.process_time())
            raise First()

    walls, cpus = [], []
    for _ in range(5):
        player = FirstSound()
        t1, c1 = time.perf_counter(), time.process_time()
        try:
            say_cli._play_streamed(request, player=player)
        except First:
            pass
        walls.append((player.at[0] - t1) * 1000.0)
        cpus.append((player.at[1] - c1) * 1000.0)
    out["played_first_audio_ms"], out["played_first_audio_cpu_ms"] = median(walls), median(cpus)

    session = Session()
    speaker = Speaker.of(session)
    speaker.say(Request(TextSource("Warm up. The player opens.")))  # PortAudio loaded
    walls, cpus = [], []
    for _ in range(5):
        t1, c1 = time.perf_counter(), time.process_time()
        speaker.say(Request(TextSource(text)), interrupt=True)
        walls.append((time.perf_counter() - t1) * 1000.0)
        cpus.append((time.process_time() - c1) * 1000.0)
        assert speaker.player is not None and speaker.player.duration > 0
    speaker.stop()
    out["live_first_audio_ms"], out["live_first_audio_cpu_ms"] = median(walls), median(cpus)
print(json.dumps(out))
"""

_PARAGRAPHS = [
    "Good morning, my name is Olga. I am a cartoon robot, and I can tell you almost everything "
    "about microwave ovens. Put the food in the middle of the plate, cover it, and choose a "
    "power level that suits the dish. Metal pans must never go inside, because they make "
    "sparks. When the bell rings, wait a minute before you open the door, since the steam is "
    "very hot. Would you like to hear about defrosting frozen bread, or shall we talk about "
    "popcorn? Just ask me, and I will explain it slowly. Thank you for listening to me today.",
    "Please bring me the map of Bombay. Bob bought a lamp, maybe a bumpy umbrella for his mum. "
    "Happy people eat apples by the sea. Some impossible combination, jump up, come back. The "
    "baby bought a lamb, maybe. Every visitor gave Phil a cup of coffee and a muffin. Five "
    "fluffy violets survived the fever of February, a cup of coffee.",
    "Dr. Smith arrived at 3 p.m. on the 4th of July, e.g. in time for the talk. It cost about "
    "$12.50, i.e. less than last year. The speaker, Prof. J. R. Jones, said that the results "
    "were, on the whole, better than expected; nobody had thought that the new method would "
    "work so well on such a large set of recordings without any tuning at all.",
]


def text(n_chars: int) -> str:
    """About ``n_chars`` characters of English prose in paragraphs (whole sentences)."""
    parts, size, i = [], 0, 0
    while size < n_chars:
        p = _PARAGRAPHS[i % len(_PARAGRAPHS)]
        parts.append(p)
        size += len(p) + 2
        i += 1
    return "\n\n".join(parts)


def measure(mode: str, kb: int) -> dict:
    """One path on one text size, in a fresh process (see the module docstring)."""
    with tempfile.TemporaryDirectory() as folder:
        args = [sys.executable, "-c", _CHILD, mode, str(kb), folder, repr(time.monotonic())]
        done = subprocess.run(args, capture_output=True, text=True, env=dict(os.environ))
        if done.returncode != 0:
            return {"mode": mode, "kb": kb, "error": done.stderr.strip().splitlines()[-1:]}
        return json.loads(done.stdout.strip().splitlines()[-1])


def run(as_json: bool = False, sizes=SIZES_KB) -> dict:
    load = os.getloadavg()
    rows = []
    for kb in sizes:
        for mode in ("whole", "stream"):
            row = measure(mode, kb)
            rows.append(row)
            if not as_json:
                _print(row)
    result: dict = {"rows": rows, "load_before": [round(x, 2) for x in load],
                    "load_after": [round(x, 2) for x in os.getloadavg()]}
    for kb in sizes:
        w = next((r for r in rows if r["kb"] == kb and r["mode"] == "whole"), {})
        s = next((r for r in rows if r["kb"] == kb and r["mode"] == "stream"), {})
        if "peak_mb" in w and "peak_mb" in s:
            result[f"{kb}kB_peak_ratio"] = round(w["peak_mb"] / s["peak_mb"], 2)
            result[f"{kb}kB_wall_ratio"] = round(s["wall_s"] / w["wall_s"], 2)
    big = next((r for r in rows if r["kb"] == max(sizes) and r["mode"] == "stream"), {})
    if "peak_mb" in big:
        result["goals"] = {
            "peak_mb": {"value": big["peak_mb"], "goal": GOAL_PEAK_MB,
                        "met": big["peak_mb"] <= GOAL_PEAK_MB},
            "first_audio_ms": {"value": big["first_audio_ms"], "goal": GOAL_FIRST_AUDIO_MS,
                               "met": big["first_audio_ms"] <= GOAL_FIRST_AUDIO_MS},
            "played_first_audio_ms": {"value": big["played_first_audio_ms"],
                                      "goal": GOAL_FIRST_AUDIO_MS,
                                      "met": big["played_first_audio_ms"] <= GOAL_FIRST_AUDIO_MS}}
    if not as_json:
        print(f"load average {result['load_before']} before, {result['load_after']} after")
        for name, g in result.get("goals", {}).items():
            print(f"goal {name} (streamed, {max(sizes)} kB): {g['value']} <= {g['goal']:g}: "
                  f"{'met' if g['met'] else 'NOT met'}")
    return result


def _print(row: dict) -> None:
    if "error" in row:
        print(f"{row['kb']:>4} kB {row['mode']:<6} failed: {row['error']}")
        return
    print(f"{row['kb']:>4} kB {row['mode']:<6} {row['audio_s']:8.1f} s of speech  wall "
          f"{row['wall_s']:7.1f} s  peak {row['peak_mb']:7.1f} MB (base {row['base_mb']:.0f})  "
          f"JSON {row['json_mb']:6.1f} MB  WAV {row['wav_mb']:6.1f} MB", flush=True)
    if row["mode"] == "whole":
        print(f"        first audio to a file {row['first_audio_ms']:.1f} ms (the whole text "
              f"synthesised); start-up before the text {row['startup_ms']:.0f} ms", flush=True)
        return
    print(f"        first audio to a file {row['first_audio_ms']:.1f} ms (CPU "
          f"{row['first_audio_cpu_ms']:.1f}; olga say TEXT -o a.wav -o a.json, bar on), "
          f"played {row['played_first_audio_ms']:.1f} ms (CPU "
          f"{row['played_first_audio_cpu_ms']:.1f}; olga say TEXT), live "
          f"{row['live_first_audio_ms']:.1f} ms (CPU {row['live_first_audio_cpu_ms']:.1f}; "
          f"olga::say in the window); each from the text given, after a start-up of "
          f"{row['startup_ms']:.0f} ms", flush=True)


if __name__ == "__main__":  # pragma: no cover
    print(json.dumps(run(as_json="--json" in sys.argv), indent=2))
