"""``olga say TEXT -o a.wav -o a.json -o a.mp4``: every file from one synthesis."""

from __future__ import annotations

import json
import wave

import numpy as np
import pytest

from olga import cli

TEXT = "Hello there, a papa and a baba."


def wav_frames(path) -> tuple[int, int, np.ndarray]:
    with wave.open(str(path)) as w:
        return w.getnframes(), w.getframerate(), np.frombuffer(w.readframes(w.getnframes()), "<i2")


@pytest.mark.gl
def test_the_json_times_match_the_wav_of_the_same_run(tmp_path, gl):
    """eSpeak NG's timing drifts between syntheses in a process (the lengths below differ from
    run to run); within one ``olga say`` the JSON's time line ends on the WAV's last sample, its
    segments tile the WAV, and the video carries the same sound."""
    import av

    from olga.speech import tts

    lengths = set()
    for run in range(3):
        folder = tmp_path / f"run{run}"
        folder.mkdir()
        wav, js, mp4 = folder / "a.wav", folder / "a.json", folder / "a.mp4"
        args = ["say", TEXT, "-o", str(wav), "-o", str(js)] + (["-o", str(mp4)] if run == 0 else [])
        assert cli.main(args + ["--width", "160", "--height", "120"]) == 0
        n, rate, samples = wav_frames(wav)
        timing = json.loads(js.read_text())
        assert timing["sample_rate"] == rate
        phonemes = timing["phonemes"]
        assert 0.0 <= phonemes[0]["start"] < 0.05
        for a, b in zip(phonemes, phonemes[1:], strict=False):
            assert a["end"] == b["start"]  # the segments tile the audio
        assert round(phonemes[-1]["end"] * rate) == n  # and end on its last sample
        lengths.add(n)
        if run == 0:
            with av.open(str(mp4)) as f:
                audio = f.streams.audio[0]
                assert audio.rate == rate
                sound = np.concatenate([fr.to_ndarray().reshape(-1) for fr in f.decode(audio)])
            # the video's sound is the WAV (AAC, so close, not equal), from its first sample on
            assert sound.shape[0] >= n
            ref = samples.astype(np.float32) / 32768.0
            corr = np.corrcoef(ref, sound[:n])[0, 1]
            assert corr > 0.95, corr
        # the same text synthesised again in this process: its own length (drift), not the file's
        tts.synthesize(TEXT)
    assert lengths  # the figures of every run were checked above


def test_duplicate_and_conflicting_outputs_are_refused_before_speaking(tmp_path, capsys):
    a = tmp_path / "a"
    cases = [
        (["-o", f"{a}.json", "-o", f"{a}.json"], "would be written twice"),
        (["-o", f"{a}.json", "-o", f"{tmp_path}/./a.json"], "would be written by both"),
        (["-o", f"{a}.glb", "-o", f"{a}.wav"], "its .wav beside it"),
        (["-o", f"{a}.wav", "-o", f"{a}.ogg"], "the file must end in"),
    ]
    for extra, message in cases:
        assert cli.main(["say", "hello", *extra]) == 2
        err = capsys.readouterr().err
        assert message in err and err.startswith("olga say: "), err
        assert not list(tmp_path.iterdir()), extra  # nothing was written
