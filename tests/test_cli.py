"""The ``olga`` command's error policy: messages, exit status, tracebacks only with --debug."""

import subprocess
import sys
import types

import pytest

from olga import cli
from olga.errors import OlgaError


def run(*argv, env=None):
    return subprocess.run([sys.executable, "-m", "olga.cli", *argv], capture_output=True,
                          text=True, timeout=120, env=env)


def test_a_bad_file_is_one_line_and_exit_status_2(tmp_path):
    bad = tmp_path / "bad.glb"
    bad.write_bytes(b"garbage")
    r = run("check", str(bad))
    assert r.returncode == 2
    assert r.stderr == f"olga check: {bad}: truncated: 7 bytes, not even a GLB header\n"


def test_debug_adds_the_traceback(tmp_path):
    bad = tmp_path / "bad.glb"
    bad.write_bytes(b"garbage")
    for argv in (("--debug", "check", str(bad)), ("check", "--debug", str(bad))):
        r = run(*argv)
        assert r.returncode == 2
        assert "Traceback (most recent call last)" in r.stderr
        assert r.stderr.rstrip().endswith("truncated: 7 bytes, not even a GLB header")


def _fake(monkeypatch, raise_what):
    module = types.ModuleType("olga_fake_sub")
    module.configure = lambda parser: None

    def main(args):
        raise raise_what

    module.main = main
    monkeypatch.setitem(sys.modules, "olga_fake_sub", module)
    monkeypatch.setitem(cli.SUBCOMMANDS, "fake", ("olga_fake_sub", "a subcommand with a bug"))


@pytest.mark.parametrize("debug", [False, True])
def test_a_bug_is_one_line_and_a_hint_without_debug(monkeypatch, capsys, debug):
    _fake(monkeypatch, TypeError("unsupported operand"))
    code = cli.main(["--debug", "fake"] if debug else ["fake"])
    err = capsys.readouterr().err
    assert code == 1
    assert "olga fake: internal error: TypeError: unsupported operand" in err
    assert ("Traceback" in err) is debug
    assert ("run it again with --debug" in err) is not debug


def test_os_errors_are_the_users_not_bugs(monkeypatch, capsys):
    _fake(monkeypatch, PermissionError(13, "Permission denied", "/sys/x.wav"))
    assert cli.main(["fake"]) == 2
    assert capsys.readouterr().err == "olga fake: Permission denied: /sys/x.wav\n"


def test_olga_errors_keep_their_message(monkeypatch, capsys):
    _fake(monkeypatch, OlgaError("no voice named 'xx'"))
    assert cli.main(["fake"]) == 2
    assert capsys.readouterr().err == "olga fake: no voice named 'xx'\n"


def test_the_commands_share_one_character_and_headless_option():
    """``--character`` and ``--headless`` come from ``olga.cliargs`` and read the same in
    ``olga run``, ``olga serve``, the editor and the microwave demo."""
    import argparse

    from editor import cli as editor_cli
    from olga.app import runner
    from olga.demos.microwave import app
    from olga.server import cli as server_cli

    for configure, with_character in ((runner.configure, True), (server_cli.configure, True),
                                      (app.configure, True), (editor_cli.configure, False)):
        parser = argparse.ArgumentParser()
        configure(parser)
        words = ["--headless"] + (["--character", "c.glb"] if with_character else [])
        words += ["x.glb"] if configure is editor_cli.configure else []
        args = parser.parse_args(words)
        assert args.headless is True
        assert not with_character or args.character == "c.glb"


def test_no_window_without_a_display_or_when_headless(monkeypatch):
    """``window_or_none`` opens nothing (None: the caller runs headless) when asked not to or
    when there is no display to open it on."""
    from olga.app.runner import window_or_none

    assert window_or_none("olga run", None, headless=True) is None
    monkeypatch.delenv("DISPLAY", raising=False)
    assert window_or_none("olga run", None, required=True) is None


def test_bench_character_goes_with_the_benches_that_draw_one(capsys):
    from olga.cli import main
    from olga.paths import CHARACTERS

    assert main(["bench", "deform", "--character", str(CHARACTERS / "testhead.glb")]) == 2
    err = capsys.readouterr().err
    assert "deform measures its own mesh: --character goes with export, render, scale" in err
    assert main(["bench", "render", "--character", "/nonexistent/x.glb"]) == 2
    assert "/nonexistent/x.glb" in capsys.readouterr().err


@pytest.mark.parametrize("debug", [False, True])
def test_a_warning_is_one_line_without_the_source(monkeypatch, capsys, debug):
    """A warning while a command runs (no audio device: speech plays silently) is one line,
    ``olga NAME: warning: MESSAGE``, not Python's file:line and source line (kept with
    --debug); the default printer is back after the command."""
    import warnings

    from olga.speech.audio import AudioWarning

    module = types.ModuleType("olga_fake_warn")
    module.configure = lambda parser: None

    def main(args):
        warnings.warn(f"no audio output (debug={debug})\n  silent", AudioWarning, stacklevel=1)
        return 0

    module.main = main
    monkeypatch.setitem(sys.modules, "olga_fake_warn", module)
    monkeypatch.setitem(cli.SUBCOMMANDS, "warns", ("olga_fake_warn", "a subcommand that warns"))
    before = warnings.showwarning
    with pytest.warns(AudioWarning) if debug else warnings.catch_warnings():
        warnings.simplefilter("always")
        assert cli.main(["--debug", "warns"] if debug else ["warns"]) == 0
    err = capsys.readouterr().err
    if debug:  # Python's own printer (here pytest's, which records it)
        assert "olga warns: warning:" not in err
    else:
        assert err == f"olga warns: warning: no audio output (debug={debug}) silent\n"
    assert warnings.showwarning is before
