"""``olga bench speech`` figures of the speech sources beyond eSpeak NG (docs/speech.md,
"Speech sources"): Piper, alignment of real recordings, phone decoding (audio alone).

Keys (None where the extra is not installed):

- ``piper_*``: voice load time; synthesis real-time factor (wall clock, and CPU time of this
  process, which the shared machine's load does not inflate); first frame of a stream (the
  first sentence synthesised and its tracks computed); the share of /p b m f v/ that close
  (>= 95 % inside the segment); the /p/ closure onset (after a vowel) and release (before a
  vowel) against the waveform: count, share within 15 ms, largest error;
- ``align_*``: the recordings of tests/data/speech aligned with their transcripts: seconds of
  audio, alignment real-time factor (wall, CPU; the decoder loaded once, ``align_load_s``), the
  share of word edges within 50 ms of the published alignment and the largest error, the
  same against the hand-checked word edges (``*_handchecked``: ``NAME.words.TextGrid``), the
  share of /p b m f v/ that close; ``align_tts_*`` (:func:`tts_takes`): TTS takes aligned again
  from their audio against the TTS's own word times, word-initial stops after a pause apart,
  and how many wrong (shuffled) transcripts are refused;
- ``phones_*``: audio alone (phone decoding with the second pass of
  :mod:`olga.speech.backends.labial_model`) against references whose phones are known (the aligned
  recordings, Piper and eSpeak speech): share of 10 ms frames whose mouth shape matches the
  reference's, per kind of reference, the share of /p b m/ closures reached within 40 ms, and
  the frames shown closed with no /p b m/ or pause of the reference within 40 ms (the cost);
  ``phones_first_pass_*`` the same without the second pass; ``phones_heldout_*`` (and
  ``phones_heldout_first_pass_*``) the same on material nothing was tuned or trained on:
  ``HELDOUT_TEXTS`` said by eSpeak NG and Piper, goforward.raw and CMU's cards recordings;
- ``listen_*``: the live chain (:func:`live`); ``listen_window_*`` the same driving a real
  main window (:func:`window_listen`, where there is a display).
"""

from __future__ import annotations

import time

import numpy as np

from olga import paths

#: 34 /p/ in varied contexts (after and before vowels, in clusters, word-initial and -final)
PIPER_TEXTS = (
    "A papa, a baba, a mama. Happy puppy, stop it.",
    "The upper apple is a pipe. Keep the map up, Pam.",
    "Ample lamps, simple hoops, a tip, a cup of pepper, spin the top, apart, deep pool.",
    "Peter picked a peck of pickled peppers; a pair of pink pigs sleep in the park.",
    "Please pass the paper, pay the porter, and open the pale purple parcel.",
    "Five vivid violets survived the fever of February, if a fine view appears.",
)
PHONE_TEXT = "A papa, a baba, a mama. Maybe the baby bought a lamp and a map."
#: audio alone, held out: texts no threshold or model of the phone decoding was chosen or
#: trained on (tools/train_labial.py refuses them), said by eSpeak NG and Piper
HELDOUT_TEXTS = (
    "Bring me a bottle of warm milk from the cupboard, but keep the lamp lit.",
    "My brother bought a bumpy blue bike; maybe we will ride it by the pond.",
    "Combine the apples and plums, then pour the mixture into a big bowl.",
    "Imagine a moment of calm: bubbles pop, a small boat drifts, birds hum.",
)
#: the real recordings of the tests (a checkout only: the figures are left out elsewhere)
DATA = paths.ROOT / "tests" / "data" / "speech"


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def piper() -> dict:
    from olga.speech import measure, tts
    from olga.speech.backends import piper as pmod
    from olga.speech.models import get_model

    try:
        pmod._import()
        pmod.voice_path(pmod.BUNDLED)
    except Exception:  # noqa: BLE001 - no extra: no figures
        return {}
    backend = tts.get_backend("piper")
    _, load_s, _ = _timed(lambda: backend.load())  # type: ignore[attr-defined]  # Piper's
    rules = get_model("rules")
    utts, wall, cpu = [], 0.0, 0.0
    for text in PIPER_TEXTS:
        u, w, c = _timed(lambda text=text: tts.synthesize(text, voice="piper"))
        utts.append(u)
        wall, cpu = wall + w, cpu + c
    audio = sum(u.duration for u in utts)
    hit = total = 0
    on: list[float] = []
    off: list[float] = []
    for u in utts:
        tr = rules.tracks(u)
        h, t = measure.closures(u, tr)
        hit, total = hit + h, total + t
        a, b = measure.p_sync_errors(u, tr)
        on, off = on + a, off + b

    def first(unit="sentence"):
        gen = tts.stream(PIPER_TEXTS[0] + " " + PIPER_TEXTS[1], voice="piper", unit=unit)
        part = next(gen)
        rules.tracks(part)
        gen.close()

    firsts = [_timed(first)[1] for _ in range(3)]
    firsts_clause = [_timed(lambda: first("clause"))[1] for _ in range(3)]
    errs = np.abs(np.array(on + off)) if on + off else np.zeros(0)
    return {
        "piper_load_s": round(load_s, 2),
        "piper_audio_s": round(audio, 2),
        "piper_realtime_factor": round(audio / wall, 2),
        "piper_realtime_factor_cpu": round(audio / max(cpu, 1e-9), 2),
        "piper_first_frame_ms": round(1000 * float(np.median(firsts)), 1),
        "piper_first_frame_clause_ms": round(1000 * float(np.median(firsts_clause)), 1),
        "piper_closures": round(hit / total, 4) if total else None,
        "piper_closures_n": total,
        "piper_p_onsets_n": len(on),
        "piper_p_releases_n": len(off),
        "piper_p_within_15ms": round(float(np.mean(errs <= 0.015)), 4) if errs.size else None,
        "piper_p_max_error_ms": round(1000 * float(errs.max()), 1) if errs.size else None,
    }


def _takes():
    takes = [(f, f.with_suffix(".txt").read_text().strip())
             for f in sorted(DATA.glob("librivox-*.wav"))]
    if (DATA / "goforward.raw").exists():
        takes.append((DATA / "goforward.raw", "go forward ten meters"))
    return takes


def _heldout_takes():
    """Human recordings no part of the phone decoding was tuned or trained on: CMU's cards
    (another speaker) and goforward.raw."""
    return [(f, f.with_suffix(".txt").read_text().strip())
            for f in sorted(DATA.glob("cards-*.wav"))]


def recordings() -> dict:
    import json

    from olga.speech import measure, tts
    from olga.speech.backends import recorded, sphinx
    from olga.speech.models import get_model

    if not sphinx.available() or not DATA.exists():
        return {}
    takes = _takes()
    _, load_s, _ = _timed(lambda: sphinx.preload("align"))
    rules = get_model("rules")
    utts, wall, cpu, errs, hand = [], 0.0, 0.0, [], []
    hit = total = 0
    for f, text in takes:
        u, w, c = _timed(lambda f=f, text=text: recorded.align(f, text))
        utts.append(u)
        wall, cpu = wall + w, cpu + c
        h, t = measure.closures(u, rules.tracks(u))
        hit, total = hit + h, total + t
        ref = f.with_suffix(".json")
        if ref.exists():
            doc = json.loads(ref.read_text())
            words = [tts.Boundary(k, x["b"], x["b"] + x["d"], x["t"])
                     for k, x in enumerate(x for x in doc["w"] if not x["t"].startswith("<"))]
            errs += measure.word_boundary_errors(u.words, words)
        checked = hand_checked_words(f)
        if checked is not None:
            hand += measure.word_boundary_errors(u.words, checked)
    audio = sum(u.duration for u in utts)
    e = np.array(errs)
    out = {
        "align_recordings": len(utts),
        "align_audio_s": round(audio, 2),
        "align_load_s": round(load_s, 2),
        "align_realtime_factor": round(audio / wall, 2),
        "align_realtime_factor_cpu": round(audio / max(cpu, 1e-9), 2),
        "align_word_edges_n": int(e.size),
        "align_word_within_50ms": round(float(np.mean(e <= 0.050)), 4) if e.size else None,
        "align_word_median_error_ms": round(1000 * float(np.median(e)), 1) if e.size else None,
        "align_word_max_error_ms": round(1000 * float(e.max()), 1) if e.size else None,
        "align_word_handchecked_edges_n": len(hand),
        "align_word_within_50ms_handchecked": round(float(np.mean(np.array(hand) <= 0.050)), 4)
        if hand else None,
        "align_word_median_error_ms_handchecked": round(1000 * float(np.median(hand)), 1)
        if hand else None,
        "align_word_max_error_ms_handchecked": round(1000 * float(np.max(hand)), 1)
        if hand else None,
        "align_closures": round(hit / total, 4) if total else None,
        "align_closures_n": total,
    }
    # audio alone, against references whose phones are known
    refs = {"recordings": utts[:5]}
    refs["espeak"] = [tts.synthesize(PHONE_TEXT, voice="en-us")]
    if piper_available():
        refs["piper"] = [tts.synthesize(PHONE_TEXT, voice="piper")]
    for second, pre in ((True, "phones"), (False, "phones_first_pass")):
        out.update(_phones(refs, rules, second, pre))
    # held out: texts, voices' sentences and recordings not used for choosing or training
    held = {"recordings": utts[5:] + [recorded.align(f, text) for f, text in _heldout_takes()],
            "espeak": [tts.synthesize(t, voice="en-us") for t in HELDOUT_TEXTS]}
    if piper_available():
        held["piper"] = [tts.synthesize(t, voice="piper") for t in HELDOUT_TEXTS]
    for second, pre in ((True, "phones_heldout"), (False, "phones_heldout_first_pass")):
        out.update(_phones(held, rules, second, pre))
    return out


def _phones(refs: dict, rules, second_pass: bool, pre: str) -> dict:
    """Audio alone against references whose phones are known (keys ``pre_*``)."""
    from olga.speech import measure
    from olga.speech.backends import recorded

    out: dict = {}
    hit = total = false = lenient = frames = 0
    wall = audio = 0.0
    for kind, us in refs.items():
        agree = []
        for ref in us:
            dec, w, _ = _timed(lambda ref=ref: recorded.recognize(
                (ref.samples, ref.sample_rate), second_pass=second_pass))
            wall, audio = wall + w, audio + ref.duration
            agree.append(measure.class_agreement(ref, dec))
            tracks = rules.tracks(dec)
            h, t = measure.closure_hits(ref, tracks)
            f, n = measure.false_closures(ref, tracks)
            f_old, _ = measure.false_closures(ref, tracks, pauses_allowed=True)
            hit, total, false, frames = hit + h, total + t, false + f, frames + n
            lenient += f_old
            out[f"{pre}_closure_hits_{kind}"] = out.get(f"{pre}_closure_hits_{kind}", 0) + h
            out[f"{pre}_closures_{kind}"] = out.get(f"{pre}_closures_{kind}", 0) + t
        out[f"{pre}_frame_agreement_{kind}"] = round(float(np.mean(agree)), 4)
    out[f"{pre}_closure_hits"] = round(hit / total, 4) if total else None
    out[f"{pre}_closures_n"] = total
    # frames shown closed with no /p b m/ of the reference within 40 ms; _lenient: the measure
    # before 24 Dec, which let lips close within 40 ms of a pause of the reference too
    out[f"{pre}_false_closed_frames"] = false
    out[f"{pre}_false_closed_share"] = round(false / frames, 4) if frames else None
    out[f"{pre}_false_closed_frames_lenient"] = lenient
    out[f"{pre}_false_closed_share_lenient"] = round(lenient / frames, 4) if frames else None
    out[f"{pre}_realtime_factor"] = round(audio / wall, 2)
    return out


def hand_checked_words(recording):
    """The hand-checked word edges of a test recording (``NAME.words.TextGrid`` beside it,
    tests/data/speech/README.md says how they were checked), None where there are none."""
    from olga.speech import tts

    path = recording.with_name(recording.stem + ".words.TextGrid")
    if not path.exists():
        return None
    from praatio import textgrid as ptg

    tier = ptg.openTextgrid(str(path), includeEmptyIntervals=False).getTier("words")
    return [tts.Boundary(k, e.start, e.end, e.label) for k, e in enumerate(tier.entries)]


def piper_available() -> bool:
    try:
        from olga.speech.backends import piper as pmod

        pmod._import()
        pmod.voice_path(pmod.BUNDLED)
        return True
    except Exception:  # noqa: BLE001
        return False


def live() -> dict:
    """``listen_*``: the streaming chain (olga.speech.listen) on Piper speech (eSpeak's where
    Piper is missing) at the default latency: closures reached, sound-to-lip-frame latency
    (wall clock on this machine, and the CPU-bound figure: set latency + a block + the CPU time
    of a block), CPU time per 20 ms block."""
    from olga.speech import listen, tts
    from olga.speech.backends import sphinx

    if not sphinx.available():
        return {}
    ref = tts.synthesize(PHONE_TEXT, voice="piper" if piper_available() else "en-us")
    r = listen.measure_latency(ref)
    out = window_listen(ref)
    return {**out, "listen_closures_reached": r["reached"], "listen_closures_n": r["closures"],
            "listen_latency_ms": r["latency_ms_median"],
            "listen_latency_ms_max": r["latency_ms_max"],
            "listen_latency_ms_cpu_bound": r["latency_ms_cpu_bound"],
            "listen_block_cpu_ms": r["block_cpu_ms_median"],
            "listen_set_latency_ms": r["set_latency_ms"]}


def window_listen(ref) -> dict:
    """``listen_window_*``: ``olga listen --window --file`` on ``ref``'s audio (played as if
    live) in a real main window, where there is a display: the latency from the sound to the
    lip frame posed on the face and drawn by the view (median, 95th percentile, largest, ms),
    frames, frames with the lips closed."""
    import json
    import os
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    from olga.speech import export

    if not os.environ.get("DISPLAY"):
        return {}
    with tempfile.TemporaryDirectory() as tmp:
        wav, rep = Path(tmp) / "take.wav", Path(tmp) / "report.json"
        export.write_wav(ref, wav)
        code = "import sys; from olga import cli; sys.exit(cli.main(sys.argv[1:]))"
        r = subprocess.run([sys.executable, "-c", code, "listen", "--window", "--file",
                            str(wav), "--report", str(rep)], capture_output=True, timeout=300)
        if r.returncode != 0 or not rep.exists():
            return {"listen_window_error": r.stderr.decode(errors="replace")[-300:]}
        report = json.loads(rep.read_text())
    return {f"listen_window_{k}": v for k, v in report.items()}


#: TTS takes aligned again from their audio alone (``align_tts_*``): word-initial stops after
#: pauses ("calm: bubbles", "up, Pam", "lamp. A papa"), said by eSpeak NG and Piper
ALIGN_TTS_TEXTS = ("Bob bought a lamp. A papa, a baba, a mama.", HELDOUT_TEXTS[3], PIPER_TEXTS[1])
ALIGN_TTS_VOICES = (("en", 130), ("en", 175), ("en", 250), ("en-us", 175), ("en+f3", 175),
                    ("piper", 175))


def _post_pause_stops(u) -> list[int]:
    """Indices of the words of a TTS Utterance that start with a stop after a pause (of at least
    30 ms; eSpeak puts a few ms of "_" inside a word before its stop)."""
    segs = u.segments
    out = []
    for w in u.words:
        i = next((k for k, s in enumerate(segs) if s.word == w.index and not s.is_pause), None)
        if i is None or segs[i].phoneme not in ("p", "b", "t", "d", "k", "g"):
            continue
        j = i - 1
        while j >= 0 and segs[j].is_pause and segs[j].duration < 0.030:
            j -= 1
        if j >= 0 and segs[j].is_pause:
            out.append(w.index)
    return out


def tts_takes() -> dict:
    """``align_tts_*``: ALIGN_TTS_TEXTS said by ALIGN_TTS_VOICES and aligned again from the audio
    with the transcript: word edges against the TTS's own word times (all, and the starts of
    the words that begin with a stop after a pause), correct transcripts refused (must be 0),
    and the share of wrong ones (each transcript reversed and shuffled twice, seeded) refused."""
    import random

    from olga.errors import OlgaError
    from olga.speech import measure, tts
    from olga.speech.backends import recorded, sphinx

    if not sphinx.available():
        return {}
    rng = random.Random(13)
    errs: list[float] = []
    stop_errs: list[float] = []
    takes = refused = mismatched = wrong = wrong_refused = 0
    for text in ALIGN_TTS_TEXTS:
        for voice, rate in ALIGN_TTS_VOICES:
            if voice == "piper" and not piper_available():
                continue
            u = tts.synthesize(text, voice=voice, rate=rate)
            takes += 1
            try:
                a = recorded.align((u.samples, u.sample_rate), text)
            except OlgaError:
                refused += 1
                continue
            if len(a.words) != len(u.words):  # Piper joins some words ("from the")
                mismatched += 1
            else:
                errs += measure.word_boundary_errors(a.words, u.words)
                stop_errs += [abs(a.words[k].start - u.words[k].start)
                              for k in _post_pause_stops(u)]
            words = sphinx.words_of(text)
            variants = [words[::-1]] + [rng.sample(words, len(words)) for _ in range(2)]
            for w in variants:
                if w == words:
                    continue
                wrong += 1
                try:
                    recorded.align((u.samples, u.sample_rate), " ".join(w))
                except OlgaError:
                    wrong_refused += 1
    e, st = np.array(errs), np.array(stop_errs)
    return {
        "align_tts_takes": takes,
        "align_tts_refused": refused,
        "align_tts_word_count_differs": mismatched,
        "align_tts_word_edges_n": int(e.size),
        "align_tts_word_within_50ms": round(float(np.mean(e <= 0.050)), 4) if e.size else None,
        "align_tts_word_median_error_ms": round(1000 * float(np.median(e)), 1) if e.size else None,
        "align_tts_post_pause_stops_n": int(st.size),
        "align_tts_post_pause_stop_within_50ms": round(float(np.mean(st <= 0.050)), 4)
        if st.size else None,
        "align_tts_post_pause_stop_max_error_ms": round(1000 * float(st.max()), 1)
        if st.size else None,
        "align_wrong_transcripts_n": wrong,
        "align_wrong_transcripts_refused": round(wrong_refused / wrong, 4) if wrong else None,
    }


def run() -> dict:
    out = {}
    out.update(piper())
    out.update(recordings())
    out.update(tts_takes())
    out.update(live())
    return out
