"""The one WAV writer (olga.wav): its scale, its clipping, int16 as it is, bad input refused."""

from __future__ import annotations

import wave

import numpy as np
import pytest

from olga import wav
from olga.errors import OlgaError


def _frames(path) -> np.ndarray:
    with wave.open(str(path), "rb") as w:
        assert (w.getnchannels(), w.getsampwidth()) == (1, 2)
        return np.frombuffer(w.readframes(w.getnframes()), "<i2")


def test_floats_are_scaled_by_32768_rounded_and_clipped(tmp_path):
    x = np.array([0.0, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5, 1 / 32768, 0.7 / 32768, -0.2 / 32768,
                  32767.4 / 32768, -32768.6 / 32768])
    path = wav.write_wav(tmp_path / "a.wav", x, 22050)
    assert _frames(path).tolist() == [0, 16384, -16384, 32767, -32768, 32767, -32768, 1, 1, 0,
                                      32767, -32768]


def test_int16_is_written_as_it_is_and_survives_float_and_back(tmp_path):
    rng = np.random.default_rng(3)
    pcm = rng.integers(-32768, 32768, 5000).astype(np.int16)
    pcm[:2] = (-32768, 32767)
    assert _frames(wav.write_wav(tmp_path / "i.wav", pcm, 16000)).tobytes() == pcm.tobytes()
    back = wav.write_wav(tmp_path / "f.wav", wav.to_float(pcm), 16000)  # e.g. through a mix
    assert _frames(back).tobytes() == pcm.tobytes()
    samples, rate = wav.read_wav(back)
    assert rate == 16000 and samples.dtype == np.int16 and np.array_equal(samples, pcm)


def test_the_exporters_write_the_same_bytes_for_the_same_sound(tmp_path):
    """A take's WAV (floats from the soundtrack) and the utterance's WAV (int16) agree."""
    from olga.export import take
    from olga.speech import export, tts
    from olga.video import Soundtrack

    u = tts.synthesize("a papa")
    sound = take.SpeechRecord()
    sound.add_utterance(u, 0.0)
    assert isinstance(sound, Soundtrack)
    mixed = sound.mix(u.duration)
    direct = export.write_wav(u, tmp_path / "u.wav")
    through = wav.write_wav(tmp_path / "t.wav", mixed, u.sample_rate)
    assert direct.read_bytes() == through.read_bytes()


@pytest.mark.parametrize("bad, message", [
    (np.array([0.0, np.nan]), "NaN"),
    (np.array([np.inf]), "NaN or infinity"),
    (np.array(["a"]), "numbers"),
    (np.zeros((2, 3)), "mono"),
])
def test_bad_samples_are_refused_and_nothing_is_written(tmp_path, bad, message):
    with pytest.raises(OlgaError, match=message):
        wav.write_wav(tmp_path / "x.wav", bad, 22050)
    assert list(tmp_path.iterdir()) == []


def test_bad_rates_and_files_are_refused(tmp_path):
    with pytest.raises(OlgaError, match="sample rate"):
        wav.write_wav(tmp_path / "x.wav", np.zeros(4), 0)
    junk = tmp_path / "junk.wav"
    junk.write_bytes(b"not a wav at all")
    with pytest.raises(OlgaError, match="not a WAV"):
        wav.read_wav(junk)
    stereo = tmp_path / "s.wav"
    with wave.open(str(stereo), "wb") as w:
        w.setnchannels(2)
        w.setsampwidth(2)
        w.setframerate(8000)
        w.writeframes(b"\0\0\0\0")
    with pytest.raises(OlgaError, match="16-bit mono"):
        wav.read_wav(stereo)
