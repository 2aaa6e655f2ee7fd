"""``olga doctor [--json]``: what a bug report needs, each part checked, with a fix for each problem.

Every part that loads a native library (EGL, GLX, eSpeak NG, PortAudio, PyAV) is probed in its own
Python subprocess with a timeout, all at once: a broken driver can hang or crash the probe, never
the doctor.  The exit status is 1 when a part the main job needs (``olga say -o x.mp4``: Python,
the packages, EGL offscreen rendering, eSpeak NG, the H.264/AAC encoders, Tcl) is missing, else 0;
the other parts (GLX for the window, audio devices, node and the glTF validator, extras) are
reported with their fix but do not fail.
"""

from __future__ import annotations

import importlib
import json
import os
import platform
import shutil
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from packaging.requirements import Requirement

#: seconds a probe may take before it is reported as hung
TIMEOUT = 45.0
MESA = "apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri"


@dataclass
class Part:
    name: str
    status: str  # "ok", "warn" (reported, does not fail), "fail" (the main job cannot run)
    detail: str
    fix: str = ""
    info: dict = field(default_factory=dict)


def configure(parser) -> None:
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.add_argument("--timeout", type=float, default=TIMEOUT, metavar="SECONDS",
                        help="time each probe may take (default %(default)s)")


# ------------------------------------------------------------------------------------ probes
# Each probe is a small program printing one JSON object on its last line.

EGL_PROBE = r"""
import json
from olga.render.offscreen import EGLContext, _shared_display
egl, display = _shared_display()
context = EGLContext()
from OpenGL import GL
info = {k.lower(): GL.glGetString(getattr(GL, "GL_" + k)).decode() for k in ("VENDOR", "RENDERER", "VERSION")}
info["egl_version"] = (egl.eglQueryString(display, 0x3054) or b"").decode()
info["egl_vendor"] = (egl.eglQueryString(display, 0x3053) or b"").decode()
print(json.dumps(info))
"""

# eglGetDisplay(EGL_DEFAULT_DISPLAY) as most EGL programs call it: honours EGL_PLATFORM
EGL_DEFAULT_PROBE = r"""
import ctypes, ctypes.util, json
lib = ctypes.CDLL(ctypes.util.find_library("EGL") or "libEGL.so.1")
lib.eglGetDisplay.restype = ctypes.c_void_p
lib.eglGetDisplay.argtypes = [ctypes.c_void_p]
lib.eglInitialize.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
d = lib.eglGetDisplay(None)
print(json.dumps({"display": bool(d), "initialised": bool(d and lib.eglInitialize(d, None, None))}))
"""

GLX_PROBE = r"""
import json, time, tkinter
from pyopengltk import OpenGLFrame
from OpenGL import GL
class Probe(OpenGLFrame):
    info = None
    def initgl(self):
        self.info = {k.lower(): GL.glGetString(getattr(GL, "GL_" + k)).decode() for k in ("VENDOR", "RENDERER", "VERSION")}
    def redraw(self):
        pass
root = tkinter.Tk()
frame = Probe(root, width=32, height=32)
frame.pack()
end = time.monotonic() + 20
while frame.info is None and time.monotonic() < end:
    root.update()
    time.sleep(0.01)
info = frame.info
root.destroy()
if info is None:
    raise SystemExit("no GLX context was made within 20 s")
print(json.dumps(info))
"""

ESPEAK_PROBE = r"""
import ctypes, json, os
import espeakng_loader
from olga.speech import espeak
data = espeak.data_path()
lib = ctypes.CDLL(str(espeakng_loader.get_library_path()))
lib.espeak_Info.restype = ctypes.c_char_p
lib.espeak_Info.argtypes = [ctypes.c_void_p]
version = lib.espeak_Info(None).decode()
voices = [v.language for v in espeak.backend().voices()]
print(json.dumps({"version": version, "data": data, "voices": voices}))
"""

AUDIO_PROBE = r"""
import json
import sounddevice as sd
devices = sd.query_devices()
out = [d["name"] for d in devices if d["max_output_channels"] > 0]
try:
    default = sd.query_devices(kind="output")["name"]
except Exception:
    default = None
print(json.dumps({"portaudio": sd.get_portaudio_version()[1], "outputs": out, "default": default}))
"""

AV_PROBE = r"""
import json
import av
found = {}
for name in ("libx264", "h264", "aac"):
    try:
        av.codec.Codec(name, "w")
        found[name] = True
    except Exception:
        found[name] = False
print(json.dumps({"av": av.__version__, "ffmpeg": ".".join(map(str, av.library_versions.get("libavcodec", ()))), "encoders": found}))
"""

TK_PROBE = r"""
import json, os, tkinter
tcl = tkinter.Tcl()
info = {"tcl": tcl.eval("info patchlevel"), "tk": str(tkinter.TkVersion), "window": None}
if os.environ.get("DISPLAY"):
    try:
        root = tkinter.Tk()
        info["window"] = root.eval("info patchlevel")
        root.destroy()
    except tkinter.TclError as exc:
        info["window_error"] = str(exc)
print(json.dumps(info))
"""


class Probe:
    """A probe program started in a subprocess; :meth:`result` waits for its JSON."""

    def __init__(self, code: str, env: dict | None = None):
        self.started = time.monotonic()
        self.proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL,
                                     env=env)

    def result(self, timeout: float) -> tuple[dict | None, str]:
        """``(the JSON object, "")`` or ``(None, what went wrong)``."""
        left = max(0.1, timeout - (time.monotonic() - self.started))
        try:
            out, err = self.proc.communicate(timeout=left)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.communicate()
            return None, f"hung: no answer within {timeout:g} s"
        if self.proc.returncode != 0:
            lines = [ln for ln in (err or "").strip().splitlines() if ln.strip()]
            last = lines[-1] if lines else ""
            for prefix in ("olga.errors.", "OlgaError: ", "MissingDependency: "):
                last = last.replace(prefix, "", 1) if last.startswith(prefix) else last
            if self.proc.returncode < 0:
                return None, f"crashed (signal {-self.proc.returncode}) {last}".strip()
            return None, last or f"exit status {self.proc.returncode}"
        try:
            return json.loads(out.strip().splitlines()[-1]), ""
        except (ValueError, IndexError):
            return None, f"unreadable answer: {out.strip()[-200:]!r}"


# ------------------------------------------------------------------------------------ checks


def python_part() -> Part:
    v = sys.version_info
    venv = sys.prefix if sys.prefix != sys.base_prefix else "(no venv)"
    detail = f"{platform.python_version()} {platform.python_implementation()} at {sys.executable}; venv {venv}; {platform.platform()}"
    if v < (3, 10):
        return Part("Python", "fail", detail, "Olga needs Python 3.10 or newer")
    return Part("Python", "ok", detail)


def _requirements():
    from importlib import metadata

    try:
        dist = metadata.distribution("olga")
    except metadata.PackageNotFoundError:
        return None, []
    return dist, list(dist.requires or [])


def _parse(req: str) -> Requirement | None:
    """``req`` parsed by packaging, else by pip's copy of packaging (a venv may have pip and not
    packaging); None with neither."""
    for name in ("packaging.requirements", "pip._vendor.packaging.requirements"):
        try:
            module = importlib.import_module(name)
        except ImportError:
            continue
        return module.Requirement(req)
    return None


def _installed(name: str) -> str | None:
    from importlib import metadata

    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def olga_part() -> Part:
    from olga import paths

    dist, _ = _requirements()
    version = dist.version if dist else "(not installed: run from a checkout)"
    kind = "an installed wheel" if paths.installed() else f"a checkout ({paths.ROOT})"
    missing = [n for n in ("characters", "tcl") if not paths.data(n).is_dir()]
    detail = f"{version}, from {kind}; characters in {paths.CHARACTERS}"
    if missing:
        return Part("olga", "fail", detail + f"; missing data: {', '.join(missing)}",
                    "reinstall: pip install --force-reinstall olga (or make setup in a checkout)")
    if not paths.default_character().exists():
        return Part("olga", "fail", detail + f"; no {paths.default_character().name}",
                    "reinstall: pip install --force-reinstall olga (or make setup in a checkout)")
    return Part("olga", "ok", detail)


def packages_part() -> tuple[Part, Part]:
    """The required packages (and their versions), and the extras present or how to get them."""
    dist, reqs = _requirements()
    if dist is None:
        return (Part("packages", "warn", "olga is not installed, so its requirements are unknown",
                     "make setup (a checkout) or pip install olga"),
                Part("extras", "warn", "unknown (olga is not installed)"))
    env = {"extra": ""}
    have: list[str] = []
    bad: list[str] = []
    extras: dict[str, list[tuple[str, str | None]]] = {}
    for text in reqs:
        req = _parse(text)
        if req is None:
            continue
        if req.marker is not None:
            marker = str(req.marker)
            if "extra ==" in marker:
                extra = marker.split("extra ==")[-1].strip().strip("'\"")
                if req.marker.evaluate({"extra": extra}):
                    extras.setdefault(extra, []).append((req.name, _installed(req.name)))
                continue
            if not req.marker.evaluate(env):
                continue
        version = _installed(req.name)
        if version is None:
            bad.append(f"{req.name} missing")
        elif req.specifier and not req.specifier.contains(version, prereleases=True):
            bad.append(f"{req.name} {version} (needs {req.specifier})")
        else:
            have.append(f"{req.name} {version}")
    detail = ", ".join(have) or "none"
    if bad:
        fix = ("make setup (installs requirements.lock)" if (dist and _is_checkout())
               else "pip install --force-reinstall olga")
        packages = Part("packages", "fail", f"{'; '.join(bad)}; fine: {detail}", fix)
    else:
        packages = Part("packages", "ok", detail)
    present, absent = [], []
    for extra, items in sorted(extras.items()):
        if all(v is not None for _, v in items):
            present.append(extra)
        else:
            absent.append(f"{extra} (missing {', '.join(n for n, v in items if v is None)})")
    detail = f"present: {', '.join(present) or 'none'}"
    if absent:
        hint = " ".join(f"'olga[{a.split()[0]}]'" for a in absent)
        return packages, Part("extras", "warn", detail + f"; absent: {'; '.join(absent)}",
                              f"pip install {hint}" + ("  (a checkout: make setup installs every extra)"
                                                        if _is_checkout() else ""),
                              {"present": present})
    return packages, Part("extras", "ok", detail, info={"present": present})


def _is_checkout() -> bool:
    from olga import paths

    return (paths.ROOT / "pyproject.toml").exists() and not paths.installed()


def egl_parts(probe: Probe, default: Probe, timeout: float) -> list[Part]:
    got, why = probe.result(timeout)
    parts = []
    if got is None:
        parts.append(Part("OpenGL EGL", "fail", f"no offscreen context: {why}",
                          f"{MESA}; check with EGL_LOG_LEVEL=debug olga doctor"))
    else:
        parts.append(Part("OpenGL EGL", "ok",
                          f"{got['vendor']}, {got['renderer']}, OpenGL {got['version']} "
                          f"(EGL {got['egl_version']} {got['egl_vendor']}; offscreen video, olga render)",
                          info=got))
    value = os.environ.get("EGL_PLATFORM")
    dflt, _ = default.result(timeout)
    reaches = bool(dflt and dflt.get("initialised"))
    if not value:
        parts.append(Part(
            "EGL_PLATFORM", "warn",
            "not set: Olga's renderer picks Mesa's surfaceless platform itself, but EGL programs "
            "calling eglGetDisplay(EGL_DEFAULT_DISPLAY) "
            + ("reach a display here" if reaches else "find no display here (no X server)"),
            "export EGL_PLATFORM=surfaceless  (as make test does; add it to your shell profile)"))
    elif value != "surfaceless":
        parts.append(Part("EGL_PLATFORM", "ok" if reaches else "warn",
                          f"{value}" + ("" if reaches else ": eglGetDisplay finds no display"),
                          "" if reaches else "export EGL_PLATFORM=surfaceless"))
    else:
        parts.append(Part("EGL_PLATFORM", "ok", value))
    return parts


def glx_part(probe: Probe | None, timeout: float) -> Part:
    if probe is None:
        return Part("OpenGL GLX", "warn", "not probed: no DISPLAY (the main window needs an X "
                    "display; video and olga render do not)",
                    "run under an X session, or xvfb-run -a olga ...")
    got, why = probe.result(timeout)
    if got is None:
        return Part("OpenGL GLX", "warn", f"no window context on {os.environ.get('DISPLAY')}: {why} "
                    "(the main window falls back to offscreen images)",
                    "apt-get install libgl1 libglx-mesa0 libgl1-mesa-dri")
    return Part("OpenGL GLX", "ok", f"{got['vendor']}, {got['renderer']}, OpenGL {got['version']} "
                f"(main window on {os.environ.get('DISPLAY')})", info=got)


def tk_part(probe: Probe, timeout: float) -> Part:
    got, why = probe.result(timeout)
    if got is None:
        return Part("Tcl/Tk", "fail", f"tkinter does not load: {why}",
                    "apt-get install python3-tk libtk8.6 (or a Python built with Tk)")
    detail = f"Tcl {got['tcl']}, Tk {got['tk']}"
    if got.get("window_error"):
        return Part("Tcl/Tk", "warn", detail + f"; no window: {got['window_error']}",
                    "check DISPLAY and xauth (xvfb-run -a olga ...)", got)
    if got.get("window"):
        detail += f"; a window opens on {os.environ.get('DISPLAY')}"
    return Part("Tcl/Tk", "ok", detail, info=got)


def espeak_part(probe: Probe, timeout: float) -> Part:
    got, why = probe.result(timeout)
    data_env = os.environ.get("ESPEAK_DATA_PATH")
    if got is None:
        where = f"ESPEAK_DATA_PATH={data_env}" if data_env else "espeakng-loader's data"
        fix = (f"unset ESPEAK_DATA_PATH, or point it to a folder holding espeak-ng-data "
               f"(now {data_env})" if data_env else
               "pip install --force-reinstall espeakng-loader")
        return Part("eSpeak NG", "fail", f"does not speak ({where}): {why}", fix)
    voices = got["voices"]
    if not any(v.startswith("en") for v in voices):
        return Part("eSpeak NG", "fail", f"{got['version']}: no English voice in {got['data']}",
                    "pip install --force-reinstall espeakng-loader", got)
    sample = ", ".join(voices[:12]) + (", ..." if len(voices) > 12 else "")
    return Part("eSpeak NG", "ok", f"{got['version']}, {len(voices)} voices ({sample}); data {got['data']}",
                info=got)


def audio_part(probe: Probe, timeout: float) -> Part:
    got, why = probe.result(timeout)
    if got is None:
        return Part("audio", "warn", f"PortAudio does not load: {why} (speech plays silently)",
                    "apt-get install libportaudio2")
    if not got["outputs"]:
        return Part("audio", "warn", f"{got['portaudio']}; no output device (speech plays "
                    "silently, on a real-time clock; files are unaffected)",
                    "connect a sound device (or: apt-get install pulseaudio alsa-utils)", got)
    return Part("audio", "ok", f"{got['portaudio']}; outputs: {', '.join(got['outputs'][:4])}"
                f"; default {got['default']}", info=got)


def av_part(probe: Probe, timeout: float) -> Part:
    got, why = probe.result(timeout)
    if got is None:
        return Part("PyAV", "fail", f"does not load: {why}", "pip install --force-reinstall av")
    enc = got["encoders"]
    detail = (f"av {got['av']} (libavcodec {got['ffmpeg']}); encoders: "
              + ", ".join(f"{k} {'yes' if v else 'no'}" for k, v in enc.items()))
    if not (enc.get("libx264") or enc.get("h264")) or not enc.get("aac"):
        return Part("PyAV", "fail", detail + " (mp4 needs H.264 and AAC)",
                    "pip install --force-reinstall av (the PyPI wheels bundle libx264 and aac)", got)
    return Part("PyAV", "ok", detail, info=got)


def node_part() -> Part:
    from olga import paths

    node = shutil.which("node")
    if node is None:
        return Part("node", "warn", "not found (only the glTF validator checks need it)",
                    "apt-get install nodejs npm")
    try:
        version = subprocess.run([node, "--version"], capture_output=True, text=True,
                                 timeout=10).stdout.strip()
    except (OSError, subprocess.TimeoutExpired) as exc:
        return Part("node", "warn", f"{node} does not run: {exc}", "apt-get install --reinstall nodejs")
    package = paths.ROOT / ".tools/gltf/node_modules/gltf-validator/package.json"
    if package.exists():
        validator = json.loads(package.read_text()).get("version", "?")
        return Part("node", "ok", f"node {version}; glTF validator {validator} ({package.parent})")
    return Part("node", "warn", f"node {version}; no glTF validator in {package.parent.parent}",
                "make setup (a checkout; npm install gltf-validator into .tools/gltf)")


def disk_part() -> Part:
    import tempfile

    places = {"here": Path.cwd(), "temp": Path(tempfile.gettempdir())}
    free = {k: shutil.disk_usage(p).free / 2**30 for k, p in places.items() if p.exists()}
    detail = ", ".join(f"{k} ({places[k]}) {v:.1f} GiB free" for k, v in free.items())
    low = [k for k, v in free.items() if v < 1.0]
    if low:
        return Part("disk", "warn", detail, "free some space: videos and the build need ~1 GiB")
    return Part("disk", "ok", detail)


# ------------------------------------------------------------------------------------ main


def diagnose(timeout: float = TIMEOUT) -> list[Part]:
    env = dict(os.environ)
    probes = {
        "egl": Probe(EGL_PROBE, env),
        "egl_default": Probe(EGL_DEFAULT_PROBE, env),
        "espeak": Probe(ESPEAK_PROBE, env),
        "av": Probe(AV_PROBE, env),
        "tk": Probe(TK_PROBE, env),
        "audio": Probe(AUDIO_PROBE, env),
    }
    glx = Probe(GLX_PROBE, env) if os.environ.get("DISPLAY") else None
    parts = [python_part(), olga_part(), *packages_part()]
    parts += egl_parts(probes["egl"], probes["egl_default"], timeout)
    parts.append(glx_part(glx, timeout))
    parts.append(tk_part(probes["tk"], timeout))
    parts.append(espeak_part(probes["espeak"], timeout))
    parts.append(av_part(probes["av"], timeout))
    parts.append(audio_part(probes["audio"], timeout))
    parts.append(node_part())
    parts.append(disk_part())
    # the extras line last: it is the longest and the least urgent
    parts.append(parts.pop(3))
    return parts


def main(args) -> int:
    parts = diagnose(args.timeout)
    failed = [p for p in parts if p.status == "fail"]
    if args.json:
        print(json.dumps({"ok": not failed, "parts": [asdict(p) for p in parts]}, indent=2))
        return 1 if failed else 0
    print("olga doctor: paste all of this into a bug report")
    mark = {"ok": "ok  ", "warn": "warn", "fail": "FAIL"}
    for p in parts:
        print(f"  {mark[p.status]}  {p.name:<13} {p.detail}")
        if p.fix and p.status != "ok":
            print(f"        {'':<13} fix: {p.fix}")
    if failed:
        print(f"\n{len(failed)} part(s) the main job needs do not work: "
              + ", ".join(p.name for p in failed) + " (see the fix lines above)")
        return 1
    warned = [p.name for p in parts if p.status == "warn"]
    print("\nthe main job can run" + (f" (notes: {', '.join(warned)})" if warned else ""))
    return 0
