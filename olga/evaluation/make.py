"""``olga avtest make``: synthesize, degrade and render the stimulus set into a folder.

Layout of the folder::

    manifest.json         settings + one row per stimulus (olga.evaluation.stimuli.Stimulus)
    manifest.csv          the same rows as CSV (file, consonant, vowel, condition, snr, seed, ...)
    audio/*.wav           per token: the noisy audio at the SNR, and the clean scaled speech
    video/*.mp4           per stimulus: H.264 + AAC (olga.video), frame k at k / fps
    orders/subject_NN.csv a random presentation order per subject (reproducible from the seed)

The manifest is written last: a folder without one is not a finished set.
"""

from __future__ import annotations

import csv
import io
import json
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from olga import wav
from olga.errors import OlgaError
from olga.evaluation import stimuli as S


def synthesize_token(consonant: str, vowel: str, rate: int = S.DEFAULT_RATE, voice: str = "en",
                     model: str = "rules"):
    """``(utterance, tracks)`` of one VCV token, checked to contain exactly the consonant."""
    from olga import speech

    text = S.token_text(consonant, vowel)
    utt = speech.synthesize(text, voice=voice, rate=rate)
    phones = [s.phoneme for s in utt.segments if not s.is_pause]
    v = S.VOWELS[vowel]
    if phones != [v, consonant, v]:
        raise OlgaError(f"eSpeak read the phoneme input {text} as {' '.join(phones) or 'nothing'}"
                        f", not {v} {consonant} {v}: the TTS backend must accept [[ ]] phoneme "
                        "input (espeak_Synth flag espeakPHONEMES)")
    return utt, speech.tracks(utt, model=model)


def order_csv(rows, order) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["trial", "index", "file", "condition"])
    for trial, i in enumerate(order, 1):
        w.writerow([trial, i, rows[i].file, rows[i].condition])
    return buf.getvalue()


def make_set(out, *, consonants=S.CONSONANTS, vowels=tuple(S.VOWELS),
             conditions=S.DEFAULT_CONDITIONS, repetitions: int = 1, snr: float = S.DEFAULT_SNR,
             seed: int = S.DEFAULT_SEED, subjects: int = 18, fps: float = 25.0, width: int = 480,
             height: int = 360, rate: int = S.DEFAULT_RATE, voice: str = "en",
             model: str = "rules", characters: dict | None = None, video: bool = True,
             log=print) -> dict:
    """Build the set in ``out`` (made if missing).  Returns the manifest document.

    ``video=False`` writes the audio and the manifest only (for checking levels quickly).
    """
    from olga.fileio import atomic_write

    out = Path(out).expanduser()
    if out.exists() and not out.is_dir():
        raise OlgaError(f"{out}: exists and is not a folder")
    if (out / "manifest.json").exists():
        raise OlgaError(f"{out}: already holds a stimulus set (manifest.json); choose a new folder"
                        " so that responses never refer to changed stimuli")
    characters = S.default_characters() if characters is None else characters
    rows, skipped = S.plan(consonants, vowels, conditions, repetitions, snr, seed, characters)
    for s in skipped:
        log(f"skipping condition {s}")
    for sub in ("audio", "video", "orders"):
        (out / sub).mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()

    # 1. tokens: speech, noise, audio files
    tokens: dict[tuple, dict] = {}
    for r in rows:
        key = (r.consonant, r.vowel, r.repetition)
        if key in tokens:
            continue
        utt, tracks = synthesize_token(r.consonant, r.vowel, rate, voice, model)
        d = S.degrade(utt.float_samples(), utt.sample_rate, snr, r.seed)
        mix16, clean16 = wav.to_int16(d["mix"]), wav.to_int16(d["clean"])
        measured = S.measured_snr(mix16 / 32768.0, clean16 / 32768.0, utt.sample_rate)
        tokens[key] = dict(utt=utt, tracks=tracks, mix=mix16, clean=clean16, snr=measured,
                           sr=utt.sample_rate, duration=len(mix16) / utt.sample_rate)
    for r in rows:
        tok = tokens[(r.consonant, r.vowel, r.repetition)]
        r.duration = tok["duration"]
        r.speech_start = S.LEAD_IN
        r.speech_end = S.LEAD_IN + tok["utt"].duration
        if r.wav:
            r.measured_snr = round(tok["snr"], 4)
            written = tok.setdefault("written", set())
            if r.wav not in written:  # once per token (an interrupted make is overwritten)
                wav.write_wav(out / r.wav, tok["mix"], tok["sr"])
                wav.write_wav(out / r.clean, tok["clean"], tok["sr"])
                written.add(r.wav)
    log(f"{len(tokens)} tokens synthesized, noise at {snr:g} dB SNR "
        f"(measured {min(t['snr'] for t in tokens.values()):.3f} .. "
        f"{max(t['snr'] for t in tokens.values()):.3f} dB)")

    # 2. videos
    frames = 0
    if video:
        frames = _render_all(out, rows, tokens, characters, fps, width, height, log)
    # 3. orders and manifest
    for n in range(1, subjects + 1):
        subject = f"subject_{n:02d}"
        atomic_write(out / "orders" / f"{subject}.csv",
                     order_csv(rows, S.presentation_order(rows, subject, seed)).encode())
    doc = {
        "settings": {
            "snr_db": snr, "snr_definition": "active speech level (ITU-T P.56 method B) minus "
            "RMS level of the noise over the whole stimulus",
            "speech_level_dbfs": S.SPEECH_LEVEL, "noise": "Gaussian white, seed per token",
            "seed": seed, "lead_in_s": S.LEAD_IN, "lead_out_s": S.LEAD_OUT,
            "consonants": list(consonants), "vowels": {v: S.VOWELS[v] for v in vowels},
            "conditions": {c: S.CONDITIONS[c][0] + (" + audio" if S.CONDITIONS[c][1] else
                                                     ", silent") for c in
                           dict.fromkeys(r.condition for r in rows)},
            "skipped": skipped, "repetitions": repetitions, "fps": fps,
            "size": [width, height], "voice": voice, "rate_wpm": rate, "model": model,
            "characters": {k: (str(Path(v).name) if v else None) for k, v in characters.items()},
            "video": bool(video), "audio_only_picture": "black frame",
            "visual_only_audio": "silent AAC track",
        },
        "stimuli": [asdict(r) for r in rows],
    }
    atomic_write(out / "manifest.csv", S.manifest_csv(rows).encode())
    atomic_write(out / "manifest.json", json.dumps(doc, indent=1).encode())
    elapsed = time.perf_counter() - t_start
    log(f"{len(rows)} stimuli in {out} ({frames} frames rendered, {elapsed:.1f} s); "
        f"presentation orders for {subjects} subjects in {out / 'orders'}")
    return doc


def _render_all(out: Path, rows, tokens, characters, fps, width, height, log) -> int:
    from olga import charfile, video
    from olga.render.camera import Camera
    from olga.speech.speaker import put_on_stage

    loaded, cameras = {}, {}
    black = np.zeros((height, width, 3), np.uint8)
    frames = 0
    total = len(rows)
    bar = video.Progress(total, "stimuli", unit="videos") if video.want_progress(None, 10 * total) else None
    for i, r in enumerate(rows, 1):
        tok = tokens[(r.consonant, r.vowel, r.repetition)]
        face, audible = S.CONDITIONS[r.condition]
        sound = video.Soundtrack()
        if audible:
            sound.add(tok["mix"], tok["sr"], 0.0)
        else:
            sound.add(np.zeros(len(tok["mix"]), np.int16), tok["sr"], 0.0)
        target = out / r.file
        if face == "black":
            info = video.render_still(target, black, tok["duration"], soundtrack=sound, fps=fps,
                                      progress=False)
        else:
            path = characters[face]
            if face not in loaded:
                loaded[face] = charfile.load(path)
            session = video.manual_session(loaded[face], fps)
            if face not in cameras:
                cameras[face] = Camera.preset("face", loaded[face], session.tick(0.0),
                                              width / height)
            put_on_stage(session, tok["utt"], tok["tracks"], S.LEAD_IN)  # sound: `sound`
            info = video.render_session(session, target, soundtrack=sound,
                                        duration=tok["duration"], fps=fps, width=width,
                                        height=height, camera=cameras[face], progress=False)
        frames += info.frames
        if bar is not None:
            bar.update(i)
    if bar is not None:
        bar.close()
    return frames
