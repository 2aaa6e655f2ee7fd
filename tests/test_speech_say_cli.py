"""``olga say`` refuses bad input before it speaks or writes anything (issue 11, item 8)."""

from __future__ import annotations

import os

import corrupt
import pytest

from olga import cli
from olga.speech import ssml, streaming

#: (label, arguments after "say", what the one-line message says)
BAD_SAYS = [
    ("output in /sys", ["hello", "-o", "/sys/x.wav"], "cannot write /sys/x.wav"),
    ("timing in /sys", ["hello", "-o", "/sys/x.json"], "cannot write /sys/x.json"),
    ("plot in /sys", ["hello", "--plot", "/sys/p.png"], "cannot write /sys/p.png"),
    ("output is a folder", ["hello", "-o", "d.wav"], "it is a folder"),
    ("output folder missing", ["hello", "-o", "nodir/x.wav"], "folder nodir does not exist"),
    ("output without exporter", ["hello", "-o", "x.xyz"], "the file must end in"),
    ("output names a folder", ["hello", "-o", "sub/"], "the file must end in"),
    ("plot not .png", ["hello", "--plot", "out/p.txt"], "ending in .png"),
    ("plot .txt here", ["hello", "--plot", "p.txt"], "ending in .png"),
    ("text not UTF-8", ["\udcff\udcfe hello", "-o", "x.wav"], "not valid UTF-8 (byte 0xff"),
    ("text too long whole", ["a" * (ssml.MAX_TEXT + 1), "--no-stream", "-o", "x.wav"],
     "characters; at most 50000 are spoken at once"),
    ("text too long streamed", ["a" * (streaming.MAX_STREAM_TEXT + 1), "-o", "x.wav"],
     "characters; at most 5000000 are spoken in one stream"),
    ("transcript too long", ["--audio", "a.wav", "--text", "a" * (ssml.MAX_TEXT + 1), "-o",
                             "x.json"], "characters; at most 50000 are spoken at once"),
    ("track rate 1e9", ["hello", "-o", "x.json", "--track-rate", "1e9"], "--track-rate 1e+09 is outside 1..2000"),
    ("track rate nan", ["hello", "-o", "x.json", "--track-rate", "nan"], "--track-rate nan is outside 1..2000"),
    ("track rate 0", ["hello", "-o", "x.json", "--track-rate", "0"], "--track-rate 0 is outside 1..2000"),
    ("rate 10000", ["hello", "--rate", "10000", "-o", "x.wav"], "--rate 10000 is outside 80..450"),
    ("pitch -5", ["hello", "--pitch=-5", "-o", "x.wav"], "--pitch -5 is outside 0..100"),
    ("smoothing inf", ["hello", "--smoothing", "inf", "-o", "x.wav"], "--smoothing inf is outside 0.25..4"),
    ("fps nan", ["hello", "--fps", "nan", "-o", "x.mp4"], "--fps nan is outside 1..240"),
    ("width 1e6", ["hello", "--width", "1000000", "-o", "x.mp4"], "--width 1e+06 is outside 16..8192"),
    ("character missing", ["hello", "--character", "none.glb", "-o", "x.glb"], "no such file"),
    ("break of 99999999999 s", ["--ssml", "<speak>a<break time='99999999999s'/>b</speak>", "-o",
                                "x.wav"], "at most 10 s"),
    ("break of 11 s", ["--ssml", "<speak>a<break time='11000ms'/>b</speak>", "-o", "x.wav"],
     "at most 10 s"),
    ("break time garbage", ["--ssml", "<speak>a<break time='soon'/>b</speak>", "-o", "x.wav"],
     "expected a duration"),
    ("break strength garbage", ["--ssml", "<speak>a<break strength='huge'/></speak>", "-o",
                                "x.wav"], "must be one of"),
    ("prosody rate 1e9", ["--ssml", "<speak><prosody rate='1e9%'>a</prosody></speak>", "-o",
                          "x.wav"], "at most 400"),
    ("SSML not XML", ["--ssml", "<speak>a<break", "-o", "x.wav"], "not well-formed XML"),
    ("SSML entities", ["--ssml", '<!DOCTYPE s [<!ENTITY a "aaaa">]><speak>&a;</speak>', "-o",
                       "x.wav"], "entities are not allowed"),
    ("SSML nested 1000 deep", ["--ssml", "<speak>" + "<s>" * 1000 + "a" + "</s>" * 1000 +
                               "</speak>", "-o", "x.wav"], "nested deeper than 32"),
    ("SSML fragment not XML", ["--ssml", "one <mark name='a'> two", "-o", "x.wav"],
     "not well-formed XML"),
]


@pytest.mark.parametrize("label,argv,message", BAD_SAYS, ids=[c[0] for c in BAD_SAYS])
def test_bad_say_is_refused_up_front(tmp_path, monkeypatch, capsys, label, argv, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "d.wav").mkdir()
    (tmp_path / "sub").mkdir()
    code = cli.main(["say", *argv])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("olga say: ") and err.count("\n") == 1 and message in err, err
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.wav", "sub"]  # nothing written


def test_a_character_nested_too_deep_is_one_line(tmp_path, monkeypatch, capsys):
    """The RecursionError of issue 11 through --character: now the loader's message."""
    monkeypatch.chdir(tmp_path)
    doc, blob = corrupt.base_files()
    doc["extras"]["olga"]["metadata"]["deep"] = corrupt._nest(5000)
    (tmp_path / "deep.glb").write_bytes(corrupt.glb(doc, blob))
    code = cli.main(["say", "hi", "--character", "deep.glb", "-o", "x.glb"])
    err = capsys.readouterr().err
    assert code == 2 and "nested 5004 levels deep" in err and "Traceback" not in err
    assert not (tmp_path / "x.glb").exists() and not (tmp_path / "x.wav").exists()


def test_a_break_within_the_limit_is_spoken(tmp_path):
    out = tmp_path / "x.json"
    code = cli.main(["say", "--ssml", "<speak>a<break time='1.5s'/>b</speak>", "-o", str(out)])
    assert code == 0 and out.stat().st_size > 0


@pytest.mark.skipif(os.geteuid() != 0, reason="/sys is read-only only for root in a container")
def test_sys_is_refused_for_root_too(tmp_path, capsys):
    assert cli.main(["say", "hi", "-o", "/sys/x.wav"]) == 2


def test_a_text_over_the_whole_path_limit_is_taken_when_streamed(tmp_path):
    """Sentence by sentence (the default) a text may be 100 times longer than said whole."""
    from olga.batch.jobs import say_namespace
    from olga.errors import OlgaError
    from olga.speech import say_cli

    long = "A papa and a baba. " * (ssml.MAX_TEXT // 19 + 100)
    out = str(tmp_path / "x.wav")
    say_cli.check_args(say_namespace([long, "-o", out]))  # no error: the stream's limit
    with pytest.raises(OlgaError, match="at most 50000 are spoken at once"):
        say_cli.check_args(say_namespace([long, "--no-stream", "-o", out]))
    assert list(tmp_path.iterdir()) == []
