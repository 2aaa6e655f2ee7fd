"""The toolkit's Tcl commands (olga.commands) and the two runners (olga run, olga render)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from tclhelp import headless_interp, run_frames

from olga import commands, paths
from olga.anim.clock import ManualClock
from olga.session import Session


@pytest.fixture(scope="module")
def loaded():
    s = Session(clock=ManualClock(fps=50))
    s.load(paths.default_character())
    return s


@pytest.fixture
def tcl(loaded):
    """A fresh session (the module's character) and interpreter; puts output in ``tcl.out``."""
    return headless_interp(loaded.character, fps=50, path=loaded.path)


def test_character_info_and_save(tcl, tmp_path):
    words = tcl.tk.splitlist(tcl.eval("olga::character info"))
    info = dict(zip(words[::2], words[1::2], strict=True))
    assert info["name"] == tcl.session.character.name
    assert "jaw_rotation" in tcl.tk.splitlist(info["parameters"])
    out = tmp_path / "copy.glb"
    assert tcl.eval(f"olga::character save {out}") == str(out)
    assert tcl.eval(f"olga::character load {out}") == tcl.session.character.name
    r = tcl.evaluate(f"olga::character load {tmp_path / 'missing.glb'}")
    assert r.code == 1 and "missing.glb" in r.result


def test_params_lists_units_ranges_values(tcl):
    tcl.eval("olga::param jaw_rotation 7.5")
    rows = tcl.eval("olga::params -group speech")
    tcl.eval("foreach p [olga::params -group speech] "
             "{if {[dict get $p name] eq {jaw_rotation}} {set jaw $p}}")
    assert tcl.eval("dict get $jaw unit") == "deg"
    assert float(tcl.eval("dict get $jaw value")) == 7.5
    p = tcl.session.character.param("jaw_rotation")
    assert float(tcl.eval("dict get $jaw max")) == p.max
    assert "eyelid_closure" not in rows
    assert tcl.evaluate("olga::params -group hands").result.startswith('bad group "hands"')


def test_param_get_set_and_errors(tcl):
    assert float(tcl.eval("olga::param jaw_rotation")) == 0.0
    assert float(tcl.eval("olga::param jaw_rotation 10")) == 10.0
    r = tcl.evaluate("olga::param jaw_rotation 400")
    assert r.code == 1 and "outside its range" in r.result and "jaw_rotation" in r.result
    r = tcl.evaluate("olga::param jaw 1")
    assert "no parameter 'jaw'" in r.result and "jaw_rotation" in r.result
    assert tcl.evaluate("olga::param").result == 'wrong # args: should be "olga::param name ?value?"'


def test_pose(tcl):
    tcl.eval("olga::pose {jaw_rotation 5 eyelid_closure 50}")
    pose = tcl.eval("olga::pose")
    assert "jaw_rotation 5.0" in pose and "eyelid_closure 50.0" in pose
    assert tcl.evaluate("olga::pose {jaw_rotation}").code == 1
    assert tcl.evaluate("olga::pose {jaw_rotation 5 mouth_width 900}").code == 1
    assert float(tcl.eval("olga::param mouth_width")) == 0.0
    tcl.eval("olga::reset")
    assert float(tcl.eval("olga::param jaw_rotation")) == 0.0


def test_traj_plays_on_the_animation_clock(tcl):
    ident = tcl.eval("olga::traj jaw_rotation {0.5 20 1.0 10} -interp smooth")
    assert int(ident) > 0
    assert tcl.eval("olga::busy") == "1"
    run_frames(tcl, 0.5)
    assert float(tcl.eval("olga::param jaw_rotation")) == pytest.approx(20, abs=0.01)
    run_frames(tcl, 0.6)
    assert float(tcl.eval("olga::param jaw_rotation")) == pytest.approx(10)
    assert tcl.eval("olga::busy") == "0"
    r = tcl.evaluate("olga::traj jaw_rotation {0 1 2}")
    assert r.code == 1 and "odd number" in r.result


def test_traj_cancel_and_add_mode(tcl):
    tcl.eval("olga::traj jaw_rotation {1 20}")
    run_frames(tcl, 0.5)
    assert tcl.eval("olga::traj -cancel jaw_rotation") == "1"
    held = float(tcl.eval("olga::param jaw_rotation"))
    run_frames(tcl, 1.0)
    assert float(tcl.eval("olga::param jaw_rotation")) == pytest.approx(held)
    tcl.eval("olga::param mouth_width 20")
    tcl.eval("olga::traj mouth_width {0.2 30} -mode add -layer expression")
    run_frames(tcl, 0.3)
    assert float(tcl.eval("olga::param mouth_width")) == pytest.approx(50)
    assert "priority 20.0" in tcl.eval("olga::layer expression")
    assert "bilabial_occlusion" in tcl.eval("olga::layer speech")


def test_at_and_time(tcl):
    tcl.eval("set ::fired {}")
    tcl.eval("olga::at 0.2 {lappend ::fired [olga::time]}")
    gone = tcl.eval("olga::at 0.3 {lappend ::fired never}")
    assert tcl.eval(f"olga::at -cancel {gone}") == "1"
    tcl.eval("olga::at 0.1 {error boom}")
    run_frames(tcl, 0.5)
    assert [float(x) for x in tcl.tk.splitlist(tcl.eval("set ::fired"))] == [pytest.approx(0.2)]
    assert any("boom" in line for line in tcl.out)  # reported with errorInfo, not swallowed
    assert float(tcl.eval("olga::time")) == pytest.approx(0.5)


def test_camera(tcl):
    face = tcl.eval("olga::camera preset face")
    assert "distance" in face
    d0 = float(tcl.eval("dict get [olga::camera get] distance"))
    tcl.eval("olga::camera zoom 2")
    assert float(tcl.eval("dict get [olga::camera get] distance")) == pytest.approx(d0 / 2)
    tcl.eval("olga::camera orbit 30 10")
    assert float(tcl.eval("dict get [olga::camera get] yaw")) == pytest.approx(30)
    tcl.eval("olga::camera set -yaw 0 -pitch 0 -target {0 10 0}")
    assert tcl.eval("dict get [olga::camera get] target") == "0.0 10.0 0.0"
    tcl.eval("olga::camera pan 0 1")
    assert float(tcl.eval("lindex [dict get [olga::camera get] target] 1")) > 10
    assert tcl.evaluate("olga::camera preset hand").result == 'bad preset "hand": must be face or body'
    assert tcl.evaluate("olga::camera set -target {1 2}").code == 1


def test_tcl_package_helpers(tcl):
    tcl.eval("olga::showparams jaw*")
    assert any("jaw_rotation" in line and "deg" in line for line in tcl.out)
    p = tcl.session.character.param("jaw_rotation")
    assert [float(x) for x in tcl.eval("olga::range jaw_rotation").split()] == [p.min, p.max]
    tcl.eval("olga::moveto eyelid_closure 100 -duration 0.2")
    run_frames(tcl, 0.25)
    assert float(tcl.eval("olga::param eyelid_closure")) == pytest.approx(100)
    tcl.eval("olga::sequence {0.1 {olga::param jaw_rotation 4} 0.2 {olga::param jaw_rotation 8}}")
    run_frames(tcl, 0.15)
    assert float(tcl.eval("olga::param jaw_rotation")) == 4
    r = tcl.evaluate("olga::moveto jaw_rotation 3 -speed 2")
    assert r.result == 'bad option "-speed": must be -duration, -interp, or -layer'


@pytest.mark.gl
def test_render_writes_png(tcl, tmp_path, gl):
    from PIL import Image

    out = tmp_path / "face.png"
    tcl.eval("olga::camera preset face")
    assert tcl.eval(f"olga::render -o {out} -width 160 -height 120") == str(out)
    image = np.asarray(Image.open(out))
    assert image.shape == (120, 160, 3)
    background = image[:, 1:2].astype(int)  # the background is a vertical gradient
    character = np.abs(image.astype(int) - background).sum(axis=2) > 12
    assert character[40:80, 55:105].mean() > 0.6, "no character in the middle of the face view"
    assert not character[:5, -5:].any()
    assert tcl.evaluate(f"olga::render -o {tmp_path / 'x.jpg'}").code == 1
    commands.release_offscreen()


# ---------------------------------------------------------------------------- the runners


def olga(*args, env=None, timeout=60):
    e = dict(os.environ)
    e.pop("DISPLAY", None)
    e.update(env or {})
    return subprocess.run([sys.executable, "-m", "olga.cli", *args], capture_output=True,
                          text=True, env=e, timeout=timeout)


def test_olga_run_headless(tmp_path):
    script = tmp_path / "s.tcl"
    script.write_text(
        'puts "args: $argv"\n'
        "olga::traj jaw_rotation {0.3 20}\n"
        'olga::at 0.5 {puts "jaw [olga::param jaw_rotation] at [olga::time]"}\n')
    p = olga("run", str(script), "a", "b c", "--fps", "50")
    assert p.returncode == 0, p.stderr
    assert p.stdout == "args: a {b c}\njaw 20.0 at 0.5\n"


def test_olga_run_exit_and_errors(tmp_path):
    script = tmp_path / "s.tcl"
    script.write_text("puts one\nolga::at 1 {puts never}\nexit 5\nputs two\n")
    p = olga("run", str(script))
    assert (p.returncode, p.stdout) == (5, "one\n")
    script.write_text("proc f {} {olga::param nope 1}\nf\n")
    p = olga("run", str(script))
    assert p.returncode == 1
    assert "no parameter 'nope'" in p.stderr and '(procedure "f" line 1)' in p.stderr
    p = olga("run")
    assert p.returncode == 2 and "no display" in p.stderr
    script.write_text("olga::at 0.1 {error boom}\nafter 50 {error bang}\n"
                      "olga::at 0.2 {puts still-running}\n")
    p = olga("run", str(script), "--fps", "50")
    assert p.returncode == 1 and p.stdout == "still-running\n"
    assert "error in scheduled script: boom" in p.stderr and "background error: bang" in p.stderr


def test_olga_run_real_time_waits_for_the_animation(tmp_path):
    import time

    script = tmp_path / "s.tcl"
    script.write_text("olga::traj jaw_rotation {0.4 10}\nafter 100 {puts tcl-after}\n")
    start = time.monotonic()
    p = olga("run", str(script))
    assert p.returncode == 0 and p.stdout == "tcl-after\n"
    assert time.monotonic() - start >= 0.4


@pytest.mark.gl
def test_olga_render(tmp_path, gl):  # gl: skipped where EGL cannot make a context
    from PIL import Image

    script = tmp_path / "s.tcl"
    script.write_text("olga::traj jaw_rotation {0.5 20}\nolga::camera preset face\n")
    out = tmp_path / "out.png"
    p = olga("render", str(script), "-o", str(out), "--width", "200", "--height", "150")
    assert p.returncode == 0, p.stderr
    open_mouth = np.asarray(Image.open(out))
    assert open_mouth.shape == (150, 200, 3)
    p = olga("render", "-o", str(tmp_path / "rest.png"), "--width", "200", "--height", "150",
             "--time", "0")
    assert p.returncode == 0, p.stderr
    script.write_text("olga::camera preset face\n")
    p = olga("render", str(script), "-o", str(tmp_path / "rest.png"), "--width", "200",
             "--height", "150")
    rest = np.asarray(Image.open(tmp_path / "rest.png"))
    changed = np.abs(open_mouth.astype(int) - rest.astype(int)).sum(axis=2) > 30
    assert 0.001 < changed.mean() < 0.2  # the mouth moved, the rest did not
    ys, xs = np.nonzero(changed)
    assert ys.mean() > 150 * 0.5  # in the lower half of the face
    p = olga("render", "-o", str(tmp_path / "x.jpg"))
    assert p.returncode == 2 and "PNG" in p.stderr
