"""``olga bench speech [--json]``: synthesis, rules and the path to the first moving frame.

For a 100-word English text:

- ``tts_s``: eSpeak synthesis of the whole text (seconds), and its real-time factor;
- ``rules_s``: the rule model on the whole utterance, and its real-time factor (target:
  at least 1000x faster than real time; the acoustic landmarks of an utterance are cached,
  so this is a re-evaluation); ``rules_new_s``: the same for a new utterance (the landmark
  finder on its waveform included); ``cohen_massaro_s`` for comparison;
- ``first_frame_ms``: from the request to the first moving frame when speaking sentence by
  sentence: the first sentence synthesised, its tracks computed, and one evaluation of the
  default character at the first frame's values (if a character is available) — target
  under 50 ms;
- ``audio_s``: the duration of the speech.

Each figure is the median of several runs (the first, which loads eSpeak, is not counted).
With ``sources`` (the default) the figures of :mod:`olga.speech.bench_sources` follow (Piper,
alignment of real recordings, audio alone; keys ``piper_*``, ``align_*``, ``phones_*``).
"""

from __future__ import annotations

import statistics
import time
from dataclasses import replace

TEXT = (
    "Good morning, my name is Olga. I am a cartoon robot, and I can tell you almost everything "
    "about microwave ovens. Put the food in the middle of the plate, cover it, and choose a "
    "power level that suits the dish. Metal pans must never go inside, because they make "
    "sparks. When the bell rings, wait a minute before you open the door, since the steam is "
    "very hot. Would you like to hear about defrosting frozen bread, or shall we talk about "
    "popcorn? Just ask me, and I will explain it slowly. Thank you for listening to me today."
)


SENTENCE_20 = ("Good morning, my name is Olga, and I can tell you almost everything about "
               "microwave ovens and how to use them.")


def _say_ms(character) -> float | None:
    """``olga::say`` of a 20-word sentence up to the first frame drawn (a session tick that
    deforms the character), on a manual clock (the compute path; no audio device needed)."""
    if character is None:
        return None
    try:
        from olga import toolkit
        from olga.anim.clock import ManualClock
        from olga.session import Session

        session = Session(character, clock=ManualClock(fps=100))
        interp = toolkit.make_interp(session, package=False)
    except Exception:  # noqa: BLE001 - no Tcl here: the figure is left out
        return None

    def once():
        interp.call("olga::say", SENTENCE_20, "-interrupt")
        session.clock.advance(0.02)
        session.tick()

    once()
    return _median_s(once, 10) * 1000.0


def _median_s(fn, n: int) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _character():
    try:
        from olga import charfile, paths

        return charfile.load(paths.default_character())
    except Exception:  # noqa: BLE001 - the bench runs without a character too
        return None


def run(as_json: bool = False, sources: bool = True) -> dict:
    from olga.speech import tts
    from olga.speech.models import get_model

    words = len(TEXT.split())
    rules = get_model("rules")
    cm = get_model("cohen-massaro")
    utt = tts.synthesize(TEXT)  # loads eSpeak
    tts_s = _median_s(lambda: tts.synthesize(TEXT), 5)
    rules.tracks(utt)
    rules_s = _median_s(lambda: rules.tracks(utt), 20)
    rules_new_s = _median_s(lambda: rules.tracks(replace(utt, samples=utt.samples.copy())), 10)
    cm_s = _median_s(lambda: cm.tracks(utt), 10)
    character = _character()

    def first_frame():
        gen = tts.stream(TEXT)
        first = next(gen)
        tracks = rules.tracks(first)
        t = 1.0 / 30.0
        if character is not None:
            values = {p.name: p.clamp(tracks[p.name].at(t)) for p in character.parameters
                      if p.name in tracks}
            character.evaluate(values)
        gen.close()
        return first

    first = first_frame()
    first_s = _median_s(first_frame, 10)
    say_ms = _say_ms(character)
    audio_s = utt.duration
    result = {
        "words": words,
        "audio_s": round(audio_s, 4),
        "tts_s": round(tts_s, 5),
        "tts_realtime_factor": round(audio_s / tts_s, 1),
        "rules_s": round(rules_s, 6),
        "rules_realtime_factor": round(audio_s / rules_s, 1),
        "rules_new_s": round(rules_new_s, 6),
        "rules_new_realtime_factor": round(audio_s / rules_new_s, 1),
        "cohen_massaro_s": round(cm_s, 6),
        "cohen_massaro_realtime_factor": round(audio_s / cm_s, 1),
        "first_sentence_audio_s": round(first.duration, 4),
        "first_frame_ms": round(first_s * 1000.0, 3),
        "say_20_words_first_frame_ms": None if say_ms is None else round(say_ms, 3),
        "character": getattr(character, "name", None),
        "targets": {"rules_realtime_factor_min": 1000, "first_frame_ms_max": 50},
    }
    if sources:  # Piper, recordings, audio alone (olga.speech.bench_sources)
        import os

        from olga.speech import bench_sources

        result["load_average_start"] = [round(x, 2) for x in os.getloadavg()]
        result.update(bench_sources.run())
        result["load_average_end"] = [round(x, 2) for x in os.getloadavg()]
        result["targets"].update({"piper_closures_min": 0.95, "piper_p_within_15ms_min": 1.0,
                                  "align_realtime_factor_min": 10,
                                  "align_word_within_50ms_min": 1.0, "align_closures_min": 0.95,
                                  "phones_closure_hits_min": 0.85,
                                  "listen_window_latency_drawn_ms_median_max": 150})
    if not as_json:
        print(f"speech: {words} words, {audio_s:.2f} s of audio")
        print(f"  synthesis (eSpeak NG)   {tts_s * 1000:9.2f} ms   {result['tts_realtime_factor']:8.0f}x real time")
        print(f"  rules                   {rules_s * 1000:9.3f} ms   {result['rules_realtime_factor']:8.0f}x real time"
              "   (target >= 1000x)")
        print(f"  rules, new utterance    {rules_new_s * 1000:9.3f} ms   "
              f"{result['rules_new_realtime_factor']:8.0f}x real time   (landmarks included)")
        print(f"  cohen-massaro           {cm_s * 1000:9.3f} ms   {result['cohen_massaro_realtime_factor']:8.0f}x real time")
        who = f"+ one evaluation of {character.name}" if character is not None else "(no character)"
        print(f"  first moving frame      {first_s * 1000:9.2f} ms   first sentence {first.duration:.2f} s "
              f"{who}   (target < 50 ms)")
        if say_ms is not None:
            print(f"  olga::say, 20 words     {say_ms:9.2f} ms   to the first frame drawn"
                  "   (target <= 50 ms)")
        for key, value in result.items():
            if key.startswith(("piper_", "align_", "phones_", "listen_")):
                print(f"  {key:34s} {value}")
    return result
