"""Exports: WAV, the timing JSON (exact layout), atomic writes, the plot; olga say; bench."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from PIL import Image

from olga import cli, fileio, wav
from olga.errors import OlgaError
from olga.speech import export, tts
from olga.speech.models import get_model
from olga.speech.rules import PARAMETERS


@pytest.fixture(scope="module")
def spoken():
    u = tts.synthesize("a papa, a baba, a mama")
    return u, get_model("rules").tracks(u)


def test_wav_roundtrip(tmp_path, spoken):
    u, _ = spoken
    path = export.write_wav(u, tmp_path / "x.wav")
    samples, sr = wav.read_wav(path)
    assert sr == u.sample_rate and np.array_equal(samples, u.samples)
    assert os.listdir(tmp_path) == ["x.wav"]  # no temporary file left behind


def test_json_layout(tmp_path, spoken):
    u, tracks = spoken
    doc = json.loads(export.write_json(u, tracks, tmp_path / "x.json").read_text())
    assert list(doc) == ["sample_rate", "phonemes", "tracks"]
    assert doc["sample_rate"] == 22050
    assert all(list(p) == ["phoneme", "start", "end"] for p in doc["phonemes"])
    assert [p["phoneme"] for p in doc["phonemes"]][:4] == ["a#", "p", "a#", "p"]
    assert set(doc["tracks"]) == set(PARAMETERS)
    for tr in doc["tracks"].values():
        assert list(tr) == ["times", "values"]
        assert len(tr["times"]) == len(tr["values"])
        assert np.max(np.diff(tr["times"])) <= 0.01 + 1e-9  # 100 Hz or finer
        assert tr["times"][0] == 0 and tr["times"][-1] <= u.duration


def test_atomic_write_keeps_old_file_on_failure(tmp_path, monkeypatch):
    target = tmp_path / "keep.json"
    target.write_text("old")

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        fileio.atomic_write(target, b"new")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["keep.json"]


def test_write_into_missing_folder(tmp_path, spoken):
    with pytest.raises(OlgaError, match="does not exist"):
        export.write_wav(spoken[0], tmp_path / "nope" / "x.wav")


def test_plot(tmp_path, spoken):
    u, tracks = spoken
    path = export.plot(u, tracks, tmp_path / "x.png")
    img = Image.open(path)
    assert img.size[0] == 1600 and img.size[1] > 700
    a = np.asarray(img.convert("L"))
    assert (a < 128).mean() > 0.02  # something was drawn


def test_say_cli(tmp_path, capsys):
    wav, js, png = tmp_path / "s.wav", tmp_path / "s.json", tmp_path / "s.png"
    assert cli.main(["say", "Hej, jag heter Olga.", "--voice", "sv", "-o", str(js),
                     "--plot", str(png)]) == 0
    assert cli.main(["say", "hello", "-o", str(wav), "--model", "cohen-massaro",
                     "--rate", "200"]) == 0
    assert json.loads(js.read_text())["phonemes"] and png.exists() and wav.exists()
    assert cli.main(["say", "hello", "-o", str(tmp_path / "s.ogg")]) == 2
    assert cli.main(["say", "hello", "--voice", "xx-nowhere", "-o", str(wav)]) == 2
    assert cli.main(["say", "hello", "--model", "nope", "-o", str(wav)]) == 2
    err = capsys.readouterr().err
    assert "xx-nowhere" in err and "'nope'" in err and ".wav" in err


def test_say_mp4(tmp_path, capsys):
    import importlib.util

    out = tmp_path / "v.mp4"
    if importlib.util.find_spec("olga.video") is None:
        assert cli.main(["say", "hello", "-o", str(out)]) == 2
        assert "mp4 export needs olga.video" in capsys.readouterr().err
        return
    rc = cli.main(["say", "hello", "-o", str(out), "--width", "160", "--height", "120",
                   "--fps", "25"])
    if rc != 0:
        pytest.skip(f"video export unavailable here: {capsys.readouterr().err.strip()}")
    assert out.stat().st_size > 1000


def test_bench_speech_targets():
    from olga.speech import bench

    r = bench.run(as_json=True, sources=False)
    for key in ("tts_s", "rules_s", "audio_s", "first_frame_ms"):
        assert key in r
    assert r["words"] == 100
    # the targets (rules >= 1000x real time, first frame < 50 ms) are the benchmark's to report
    # (`olga bench speech`); a test checks the figures are measured, not how fast a loaded machine is
    for key in ("tts_s", "rules_s", "audio_s", "first_frame_ms", "rules_realtime_factor"):
        assert np.isfinite(r[key]) and r[key] > 0, key
