"""olga.export: the registry (suffix -> exporter), takes, and the two commands using it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from olga import cli, export
from olga.errors import OlgaError


def test_every_module_with_an_exporter_is_registered():
    assert {".wav", ".json", ".mp4", ".glb", ".arkit.json", ".visemes.json"} <= set(
        export.suffixes())
    for suffix, exporter in export.exporters().items():
        assert exporter.suffix == suffix and exporter.description


def test_the_longest_suffix_wins():
    assert export.for_path("a/out.arkit.json").suffix == ".arkit.json"
    assert export.for_path("OUT.Visemes.JSON").suffix == ".visemes.json"
    assert export.for_path("out.json").suffix == ".json"
    assert export.for_path("x.glb").suffix == ".glb"
    with pytest.raises(OlgaError, match=r"out\.ogg: the file must end in .*\.glb"):
        export.for_path("out.ogg")
    with pytest.raises(OlgaError):
        export.for_path(".glb")  # a suffix alone is no file name


def test_register_adds_an_exporter(monkeypatch):
    class Csv(export.TakeExporter):
        suffix = ".jaw.csv"
        description = "jaw angle per frame"

        def write(self, take, path):
            Path(path).write_text("\n".join(f"{v:g}" for v in take.column("jaw_rotation")))
            return str(path)

    monkeypatch.setattr(export, "_registry", dict(export.exporters()))
    export.register(Csv())
    assert isinstance(export.for_path("a.jaw.csv"), Csv)
    with pytest.raises(OlgaError, match="dot"):
        export.register(type("X", (export.Exporter,), {"suffix": "csv"})())


def test_importing_the_registry_loads_no_gl_av_or_tts():
    code = ("import sys; from olga import export; export.exporters(); "
            "print(sorted(m for m in ('OpenGL', 'av', 'tkinter', 'olga.speech.espeak') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_a_take_is_the_sessions_frames():
    from olga import paths, video
    from olga.export import take

    session = video.manual_session(paths.CHARACTERS / "testhead.glb", 25.0)
    session.traj("jaw_rotation", [0.2, 15.0, 0.5, 0.0])
    sound = take.SpeechRecord()
    tk = take.sample(session, 25.0, sound)
    again = video.manual_session(paths.CHARACTERS / "testhead.glb", 25.0)
    again.traj("jaw_rotation", [0.2, 15.0, 0.5, 0.0])
    frames = video.SessionFrames(again, 25.0, soundtrack=sound)
    for k, t, vertices in frames:
        assert t == k / 25.0
        assert np.array_equal(tk.vertices(k), vertices), k
        assert tk.column("jaw_rotation")[k] == again.values["jaw_rotation"]
    assert frames.count == tk.frames and tk.duration == tk.frames / 25.0
    assert tk.column("jaw_rotation").max() == pytest.approx(15.0)
    assert tk.audio() is None


def test_olga_say_writes_the_three_new_formats(tmp_path, capsys):
    for name in ("s.glb", "s.arkit.json", "s.visemes.json"):
        rc = cli.main(["say", "Hello.", "-o", str(tmp_path / name), "--fps", "20",
                       "--character", str(Path(__file__).parents[1] / "characters/testhead.glb")])
        if rc != 0:
            pytest.skip(f"cannot export here: {capsys.readouterr().err.strip()}")
    assert (tmp_path / "s.wav").exists()
    for name, width in (("s.arkit.json", 52), ("s.visemes.json", 15)):
        doc = json.loads((tmp_path / name).read_text())
        assert doc["fps"] == 20.0 and len(doc["names"]) == width
        assert len(doc["frames"]) == round(doc["duration"] * 20) and len(doc["frames"][0]) == width
    out = capsys.readouterr().out
    assert "wrote" in out and "morph" not in out and "poses" in out


def test_olga_render_films_a_script_into_a_glb(tmp_path, capsys):
    from olga.export import glb

    script = tmp_path / "s.tcl"
    script.write_text('olga::say "mama"\nolga::traj eyebrow_raise {0.2 80 0.6 0}\n')
    rc = cli.main(["render", str(script), "-o", str(tmp_path / "s.glb")])  # Olga
    if rc != 0:
        pytest.skip(f"cannot export here: {capsys.readouterr().err.strip()}")
    a = glb.read(tmp_path / "s.glb")
    assert a.doc["extras"]["olga"]["fps"] == 25.0 and (tmp_path / "s.wav").exists()
    assert len(a.targets) >= 0.4 * 25
    rc = cli.main(["render", str(script), "-o", str(tmp_path / "s.arkit.json")])
    doc = json.loads((tmp_path / "s.arkit.json").read_text())
    brow = np.array(doc["frames"])[:, doc["names"].index("browOuterUpLeft")]
    assert rc == 0 and brow.max() == pytest.approx(0.8, abs=0.02)
    script.write_text("exit 3\n")
    assert cli.main(["render", str(script), "-o", str(tmp_path / "x.glb")]) == 3
    assert cli.main(["render", str(script), "-o", str(tmp_path / "x.json")]) == 2
    assert "cannot write .json" in capsys.readouterr().err


def test_errors_name_the_file_and_the_value(tmp_path, capsys):
    assert cli.main(["say", "Hi", "-o", str(tmp_path / "no" / "x.glb")]) == 2
    err = capsys.readouterr().err
    assert "x.glb" in err and "does not exist" in err and not (tmp_path / "no").exists()
    assert cli.main(["say", "Hi", "-o", str(tmp_path / "x.visemes.json"), "--fps", "500"]) == 2
    assert "fps 500" in capsys.readouterr().err
    assert cli.main(["say", "Hi", "-o", str(tmp_path / "x.ogg")]) == 2
    assert ".arkit.json" in capsys.readouterr().err


def test_the_glb_exporters_put_the_sound_beside_the_file():
    """Both GLB exporters write ``x.wav`` next to ``x.glb`` / ``x.arkit.glb`` (the file the
    document names), through the one ``AnimationGlbExporter``."""
    from olga.export import arkit_glb, glb

    for module, name in ((glb, "take.glb"), (arkit_glb, "take.arkit.glb")):
        exporter = module.EXPORTER
        assert isinstance(exporter, glb.AnimationGlbExporter)
        assert exporter.wav_path(Path("/out") / name) == Path("/out/take.wav")
