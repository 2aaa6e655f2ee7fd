"""``olga say --text-file FILE`` (``-``: standard input) and a batch job's ``text_file``: the
text read as UTF-8 (a BOM dropped), every bad file a clear error naming it, texts longer than
one command-line argument can be.  Real eSpeak NG, real files, ``python -m olga.cli`` runs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import wave
from pathlib import Path

import pytest
from writehelp import wait_until_writing

TEXT = "Bob bought a lamp. A papa, a baba, a mama."


def olga(*args, stdin: bytes | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "olga.cli", *args], input=stdin,
                          capture_output=True, timeout=timeout)


def phonemes(path: Path) -> list[str]:
    return [p["phoneme"] for p in json.loads(path.read_text())["phonemes"]]


def wav_seconds(path: Path) -> float:
    with wave.open(str(path), "rb") as w:
        return w.getnframes() / w.getframerate()


def refused(done: subprocess.CompletedProcess) -> str:
    err = done.stderr.decode()
    assert done.returncode == 2, err
    assert "Traceback" not in err and done.stdout == b""
    return err


@pytest.fixture(scope="module")
def said(tmp_path_factory) -> list[str]:
    """The phonemes of TEXT given as the TEXT argument."""
    out = tmp_path_factory.mktemp("arg") / "a.json"
    done = olga("say", TEXT, "-o", str(out), "-q")
    assert done.returncode == 0, done.stderr
    return phonemes(out)


def test_a_text_file_says_what_the_argument_says(tmp_path, said):
    src = tmp_path / "t.txt"
    src.write_text(TEXT, encoding="utf-8")
    done = olga("say", "--text-file", str(src), "-o", str(tmp_path / "a.json"),
                "-o", str(tmp_path / "a.wav"))
    assert done.returncode == 0, done.stderr
    assert phonemes(tmp_path / "a.json") == said
    assert b"2 sentences" in done.stdout and wav_seconds(tmp_path / "a.wav") > 1.0


@pytest.mark.parametrize("stream", [True, False])
def test_standard_input_and_a_bom(tmp_path, said, stream):
    extra = [] if stream else ["--no-stream"]
    done = olga("say", "--text-file", "-", "-o", str(tmp_path / "in.json"), *extra,
                stdin=TEXT.encode())
    assert done.returncode == 0, done.stderr
    assert phonemes(tmp_path / "in.json") == said
    bom = tmp_path / "bom.txt"
    bom.write_bytes(b"\xef\xbb\xbf" + TEXT.encode())
    done = olga("say", "--text-file", str(bom), "-o", str(tmp_path / "bom.json"), *extra)
    assert done.returncode == 0, done.stderr
    assert phonemes(tmp_path / "bom.json") == said


def test_an_ssml_file(tmp_path):
    src = tmp_path / "s.ssml"
    src.write_text('<speak>A papa <mark name="m"/><break time="500ms"/> a mama.</speak>')
    done = olga("say", "--ssml", "--text-file", str(src), "-o", str(tmp_path / "s.json"))
    assert done.returncode == 0, done.stderr
    pauses = [p["end"] - p["start"] for p in json.loads((tmp_path / "s.json").read_text())
              ["phonemes"] if p["phoneme"].startswith("_")]
    assert max(pauses) >= 0.45  # the break
    src.write_text("<speak>A papa <break")
    err = refused(olga("say", "--ssml", "--text-file", str(src), "-o", str(tmp_path / "x.wav")))
    assert f"--text-file {src}: SSML line 1" in err


def test_bad_files_are_refused_naming_them(tmp_path):
    out = str(tmp_path / "x.wav")
    bad = tmp_path / "bad.txt"
    bad.write_bytes("Voilà un papa.".encode() + b" \xff\xfe mama.")
    err = refused(olga("say", "--text-file", str(bad), "-o", out))
    assert f"--text-file {bad}: not valid UTF-8 (byte 0xff at byte offset 16" in err
    bom_bad = tmp_path / "bombad.txt"
    bom_bad.write_bytes(b"\xef\xbb\xbfA papa \xc3")
    err = refused(olga("say", "--text-file", str(bom_bad), "-o", out))
    assert "at byte offset 10" in err
    err = refused(olga("say", "--text-file", "-", "-o", out, stdin=b"A \x80 papa."))
    assert "--text-file - (standard input): not valid UTF-8 (byte 0x80 at byte offset 2" in err
    err = refused(olga("say", "--text-file", str(tmp_path / "nope.txt"), "-o", out))
    assert f"--text-file {tmp_path / 'nope.txt'}: no such file" in err
    err = refused(olga("say", "--text-file", str(tmp_path), "-o", out))
    assert f"--text-file {tmp_path}: is a directory" in err
    empty = tmp_path / "empty.txt"
    empty.write_text(" \n\n ")
    err = refused(olga("say", "--text-file", str(empty), "-o", out))
    assert "nothing to say: the text is empty" in err and str(empty) in err
    if os.geteuid() != 0:  # root reads anything
        locked = tmp_path / "locked.txt"
        locked.write_text(TEXT)
        locked.chmod(0)
        err = refused(olga("say", "--text-file", str(locked), "-o", out))
        assert f"--text-file {locked}: cannot read it" in err
    assert not (tmp_path / "x.wav").exists()


def test_text_once_and_the_limits_up_front(tmp_path):
    src = tmp_path / "t.txt"
    src.write_text(TEXT)
    out = str(tmp_path / "x.wav")
    err = refused(olga("say", "Hello.", "--text-file", str(src), "-o", out))
    assert "as TEXT or with --text-file FILE, not both" in err
    err = refused(olga("say", "-o", out))
    assert "give a TEXT, --text-file FILE" in err
    long = tmp_path / "long.txt"
    long.write_text("A papa. " * 7000)  # 56 000 characters: over --no-stream's 50 000
    err = refused(olga("say", "--no-stream", "--text-file", str(long), "-o", out))
    assert "the text has 56000 characters; at most 50000" in err
    huge = tmp_path / "huge.txt"  # sparse: 10 GB refused from its size, never read
    with open(huge, "wb") as f:
        f.truncate(10 * 1024 ** 3)
    start = time.monotonic()
    err = refused(olga("say", "--text-file", str(huge), "-o", out))
    assert f"the file has {10 * 1024 ** 3} bytes" in err and "5000000 characters" in err
    assert time.monotonic() - start < 20
    err = refused(olga("say", "--text-file", "-", "-o", out, stdin=b"a" * 20_000_004))
    assert "standard input): more than 20000003 bytes" in err
    assert not (tmp_path / "x.wav").exists()


def test_a_text_longer_than_one_argument_goes_through_the_file(tmp_path):
    text = "A papa. " + " " * 200_000 + "\n\nA mama.\n"  # 200 kB, two sentences
    with pytest.raises(OSError):  # what the file is for: Linux takes at most 128 kB an argument
        olga("say", text, "-o", str(tmp_path / "arg.wav"))
    src = tmp_path / "long.txt"
    src.write_text(text)
    done = olga("say", "--text-file", str(src), "-o", str(tmp_path / "a.wav"), timeout=60)
    assert done.returncode == 0, done.stderr
    assert b"2 sentences" in done.stdout and 1.0 < wav_seconds(tmp_path / "a.wav") < 3.0


def test_a_long_book_from_standard_input_streams_and_stops_cleanly(tmp_path):
    book = " ".join(f"Sentence number {i} says a papa and a mama." for i in range(4000))
    assert len(book.encode()) > 128 * 1024
    proc = subprocess.Popen([sys.executable, "-m", "olga.cli", "say", "--text-file", "-",
                             "-o", str(tmp_path / "book.wav"), "-q"],
                            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    assert proc.stdin is not None
    proc.stdin.write(book.encode())
    proc.stdin.close()
    wait_until_writing(proc, tmp_path, "book.wav", "olga say --text-file -")
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) != 0
    assert proc.stderr is not None and b"Traceback" not in proc.stderr.read()
    assert os.listdir(tmp_path) == []


def test_a_transcript_from_a_file(tmp_path):
    take = tmp_path / "take.wav"
    transcript = "A papa. A mama."
    assert olga("say", transcript, "-o", str(take), "-q").returncode == 0
    src = tmp_path / "t.txt"
    src.write_text(transcript)
    done = olga("say", "--audio", str(take), "--text-file", str(src), "-o",
                str(tmp_path / "r.json"))
    assert done.returncode == 0, done.stderr
    same = olga("say", "--audio", str(take), "--text", transcript, "-o",
                str(tmp_path / "t.json"))
    assert same.returncode == 0, same.stderr
    assert phonemes(tmp_path / "r.json") == phonemes(tmp_path / "t.json")
    err = refused(olga("say", "--audio", str(take), "--text-file", str(src), "--text", "x",
                       "-o", str(tmp_path / "r2.json")))
    assert "with --text or with --text-file, not both" in err


def test_help_lists_it():
    done = olga("say", "--help")
    assert done.returncode == 0 and b"--text-file FILE" in done.stdout


def test_a_batch_job_reads_its_text_file(tmp_path, said):
    (tmp_path / "out").mkdir()
    (tmp_path / "t.txt").write_text(TEXT)
    (tmp_path / "bad.txt").write_bytes(b"A \xff papa.")
    jobs = tmp_path / "jobs.jsonl"
    lines = [{"id": "b", "text_file": "nope.txt", "outputs": ["out/b.wav"]},
             {"id": "c", "text_file": "bad.txt", "outputs": ["out/c.wav"]},
             {"id": "d", "text_file": "t.txt", "text": "x", "outputs": ["out/d.wav"]}]
    jobs.write_text("\n".join(json.dumps(x) for x in lines) + "\n")
    err = refused(olga("batch", str(jobs)))
    assert f"jobs.jsonl:1: text_file: {tmp_path / 'nope.txt'}: no such file" in err
    assert f"jobs.jsonl:2: text_file: {tmp_path / 'bad.txt'}: not valid UTF-8" in err
    assert "jobs.jsonl:3: text_file: give the text once" in err
    jobs.write_text(json.dumps({"id": "a", "text_file": "t.txt", "outputs": ["out/a.json"]})
                    + "\n")
    done = olga("batch", str(jobs))
    assert done.returncode == 0, done.stderr
    assert phonemes(tmp_path / "out" / "a.json") == said
