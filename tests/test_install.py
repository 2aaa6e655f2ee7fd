"""Installs: the lock covers pyproject.toml, and the wheel is the whole product.

The wheel test builds sdist and wheel from this checkout, installs the wheel into a new venv
(versions from requirements.lock) and runs the main job from a temporary folder outside the
checkout: ``olga check`` on the shipped characters, ``olga say ... -o x.mp4``, the shipped
example, ``olga doctor`` and (with a display) the main window.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from olga import paths

ROOT = Path(__file__).resolve().parent.parent
LOCK = ROOT / "requirements.lock"


def lockcheck():
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        import lockcheck
    finally:
        sys.path.pop(0)
    return lockcheck


def pyproject() -> dict:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_the_lock_covers_every_dependency_and_extra():
    """Every dependency and every extra has one pin per supported Python, inside its range."""
    lc = lockcheck()
    assert lc.check(LOCK, ROOT / "pyproject.toml") == []
    extras = pyproject()["project"]["optional-dependencies"]
    assert "dev" in extras
    pinned = {name for name, _, _ in lc.pins(LOCK)}
    for name in ("numpy", "pyopengl", "av", "pytest", "uv", "build"):
        assert name in pinned


def test_the_lock_checker_names_what_is_missing(tmp_path):
    lc = lockcheck()
    text = (ROOT / "pyproject.toml").read_text()
    changed = text.replace('"numpy>=1.24",', '"numpy>=1.24",\n    "not-a-locked-package>=1",', 1)
    assert changed != text
    (tmp_path / "pyproject.toml").write_text(changed)
    problems = lc.check(LOCK, tmp_path / "pyproject.toml")
    assert problems and all("not-a-locked-package" in p for p in problems)
    run = subprocess.run([sys.executable, str(ROOT / "tools/lockcheck.py"), str(LOCK),
                          str(tmp_path / "pyproject.toml")], capture_output=True, text=True)
    assert run.returncode == 1 and "make lock" in run.stderr


def test_every_pin_has_hashes():
    """pip --require-hashes installs the lock: each pinned release lists its files' hashes."""
    blocks = LOCK.read_text().split("\n")
    pins = [i for i, line in enumerate(blocks) if "==" in line and not line.startswith(("#", " "))]
    assert len(pins) > 10
    for i in pins:
        assert blocks[i + 1].strip().startswith("--hash=sha256:"), blocks[i]


def test_data_folders_are_found_in_the_checkout():
    table = pyproject()["tool"]["olga"]["data"]
    assert {"characters", "tcl"} <= set(table)
    for folder, patterns in table.items():
        assert paths.data(folder) == ROOT / folder
        for pattern in patterns:
            assert list((ROOT / folder).glob(pattern)), f"{folder}/{pattern} matches nothing"
    assert paths.CHARACTERS == ROOT / "characters" and paths.TCL == ROOT / "tcl"
    assert "showcase" in paths.examples()
    with pytest.raises(ValueError):
        paths.data("../etc")


def run(args, cwd, env=None, timeout=180):
    r = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"{args}: exit {r.returncode}\n{r.stdout}\n{r.stderr}"
    return r


def tracked_package_data() -> list[str]:
    """The files of the packages that are not Python source (tables, shaders, ...)."""
    out = subprocess.run(["git", "ls-files", "olga", "editor"], cwd=ROOT, capture_output=True,
                         text=True)
    if out.returncode != 0:
        pytest.skip("not a git checkout")
    return [f for f in out.stdout.split() if not f.endswith(".py") and (ROOT / f).is_file()]


@pytest.mark.slow
def test_the_wheel_is_the_whole_product(tmp_path):
    """Built, installed into a new venv and run from outside the checkout, the wheel does the
    main job with the shipped data (the installed copy, not the checkout's)."""
    uv = shutil.which("uv", path=str(Path(sys.executable).parent)) or shutil.which("uv")
    if uv is None:
        pytest.skip("uv is not installed (it is in the dev extra: make setup)")
    dist = tmp_path / "dist"
    run([sys.executable, "-m", "build", "--no-isolation", "--outdir", str(dist), str(ROOT)],
        cwd=tmp_path, timeout=300)
    wheel = next(dist.glob("olga-*.whl"))
    assert next(dist.glob("olga-*.tar.gz"))
    names = set(zipfile.ZipFile(wheel).namelist())
    for folder, patterns in pyproject()["tool"]["olga"]["data"].items():
        for pattern in patterns:
            for path in (ROOT / folder).glob(pattern):
                rel = path.relative_to(ROOT).as_posix()
                assert f"olga/_data/{rel}" in names, f"{rel} is not in the wheel"
    assert not any(n.startswith(("characters/", "tcl/", "docs/")) for n in names)
    for rel in tracked_package_data():
        assert rel in names, f"{rel} is not in the wheel: add it to [tool.setuptools.package-data]"

    venv = tmp_path / "venv"
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH")}
    run([uv, "venv", "-q", "--python", sys.executable, str(venv)], cwd=tmp_path, env=env)
    env["VIRTUAL_ENV"] = str(venv)
    run([uv, "pip", "install", "-q", str(wheel), "-c", str(LOCK)], cwd=tmp_path, env=env,
        timeout=600)
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env['PATH']}"
    work = tmp_path / "work"
    work.mkdir()
    olga = str(venv / "bin" / "olga")

    where = run([str(venv / "bin" / "python"), "-c",
                 "import olga, olga.paths as p; print(olga.__file__); print(p.CHARACTERS)"],
                cwd=work, env=env).stdout.split()
    assert where[0].startswith(str(venv)) and where[1].startswith(str(venv)), where

    checked = run([olga, "check"], cwd=work, env=env).stdout
    for name in ("olga", "human", "testhead"):
        assert f"valid Olga character '{name}'" in checked
    assert str(ROOT) not in checked

    headless = {k: v for k, v in env.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    run([olga, "say", "hello", "-o", "x.mp4"], cwd=work, env=headless)
    import av

    with av.open(str(work / "x.mp4")) as f:
        kinds = {s.type for s in f.streams}
        assert {"video", "audio"} <= kinds
        assert f.duration and f.duration > 0

    listed = run([olga, "run", "--example"], cwd=work, env=env).stdout
    assert "showcase" in listed
    run([olga, "run", "--example", "showcase", "--headless", "--fps", "25"], cwd=work, env=env)

    doctor = subprocess.run([olga, "doctor"], cwd=work, env=env, capture_output=True, text=True,
                            timeout=240)
    assert doctor.returncode == 0, doctor.stdout + doctor.stderr
    assert "from an installed wheel" in doctor.stdout and str(venv) in doctor.stdout

    if os.environ.get("DISPLAY"):
        script = work / "window.tcl"
        script.write_text("after 1500 {set f [open stats.json w]; "
                          "puts $f [olga::stats]; close $f; exit 0}\n")
        run([olga, "run", str(script)], cwd=work, env=env)
        words = (work / "stats.json").read_text().split()
        stats = dict(zip(words[::2], words[1::2], strict=False))
        assert stats.get("view") == "opengl", stats
        assert int(stats["frames"]) >= 1, stats


def test_a_hanging_test_fails_instead_of_holding_the_run(tmp_path):
    """pytest-timeout is installed from the lock and configured in pyproject.toml: a test
    that never returns fails with a timeout and the run goes on."""
    import subprocess
    import sys

    from olga.paths import ROOT

    text = (ROOT / "pyproject.toml").read_text()
    assert "\ntimeout = 600" in text
    (tmp_path / "test_hang.py").write_text(
        "import time\n\ndef test_hangs():\n    time.sleep(60)\n\ndef test_after():\n    pass\n")
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          "-o", "timeout=2", str(tmp_path / "test_hang.py")],
                         capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert run.returncode == 1, run.stdout + run.stderr
    assert "Timeout" in run.stdout and "1 failed, 1 passed" in run.stdout, run.stdout
