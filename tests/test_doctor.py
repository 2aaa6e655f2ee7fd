"""``olga doctor``: every part reported here, and a missing part named with its fix."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from olga.tools import doctor


def olga_doctor(*args, env=None, timeout=240):
    return subprocess.run([sys.executable, "-m", "olga.cli", "doctor", *args], env=env,
                          capture_output=True, text=True, timeout=timeout)


def test_doctor_passes_here_and_reports_every_part():
    r = olga_doctor("--json")
    assert r.returncode == 0, r.stdout + r.stderr
    report = json.loads(r.stdout)
    assert report["ok"] is True
    parts = {p["name"]: p for p in report["parts"]}
    assert set(parts) == {"Python", "olga", "packages", "OpenGL EGL", "EGL_PLATFORM", "OpenGL GLX",
                          "Tcl/Tk", "eSpeak NG", "PyAV", "audio", "node", "disk", "extras"}
    assert not [p for p in parts.values() if p["status"] == "fail"]
    assert parts["OpenGL EGL"]["status"] == "ok"
    assert parts["OpenGL EGL"]["info"]["renderer"]  # the renderer string the context reports
    espeak = parts["eSpeak NG"]
    assert espeak["status"] == "ok" and any(v.startswith("en") for v in espeak["info"]["voices"])
    assert espeak["info"]["version"][0].isdigit()
    assert parts["PyAV"]["info"]["encoders"]["aac"] is True
    assert "numpy" in parts["packages"]["detail"] and "dev" in parts["extras"]["info"]["present"]
    if os.environ.get("DISPLAY"):  # make test runs under Xvfb: the window's GLX context
        assert parts["OpenGL GLX"]["status"] == "ok", parts["OpenGL GLX"]
        assert parts["OpenGL GLX"]["info"]["version"]


def test_doctor_names_missing_espeak_data_and_the_fix(tmp_path):
    env = dict(os.environ, ESPEAK_DATA_PATH=str(tmp_path))  # an empty folder
    r = olga_doctor(env=env)
    assert r.returncode == 1, r.stdout
    line = next(ln for ln in r.stdout.splitlines() if "eSpeak NG" in ln and "FAIL" in ln)
    assert str(tmp_path) in line
    assert "fix: unset ESPEAK_DATA_PATH" in r.stdout
    assert "eSpeak NG" in r.stdout.splitlines()[-1]  # the summary names the failed part


def test_doctor_names_unset_egl_platform_and_the_fix():
    env = {k: v for k, v in os.environ.items() if k != "EGL_PLATFORM"}
    r = olga_doctor(env=env)
    assert r.returncode == 0, r.stdout  # Olga's own renderer still works: a note, not a failure
    line = next(ln for ln in r.stdout.splitlines() if "EGL_PLATFORM" in ln)
    assert line.lstrip().startswith("warn") and "not set" in line
    assert "fix: export EGL_PLATFORM=surfaceless" in r.stdout
    assert "the main job can run" in r.stdout.splitlines()[-1]


def test_a_hung_or_crashing_probe_cannot_take_the_doctor_down():
    hung = doctor.Probe("import time; time.sleep(30)").result(timeout=0.5)
    assert hung[0] is None and "hung" in hung[1]
    crashed = doctor.Probe("import os, signal; os.kill(os.getpid(), signal.SIGSEGV)").result(10)
    assert crashed[0] is None and "crashed (signal 11)" in crashed[1]
    failed = doctor.Probe("raise SystemExit('no GLX context')").result(10)
    assert failed == (None, "no GLX context")
    ok = doctor.Probe("import json; print('noise'); print(json.dumps({'a': 1}))").result(10)
    assert ok == ({"a": 1}, "")
