#!/usr/bin/env bash
# Install the system packages Olga's tests and demo need, if any is missing.
# Debian packages: a virtual X server for the window tests, Mesa's EGL/GL for offscreen
# rendering, PortAudio for playback, and Node.js for the Khronos glTF validator.
set -euo pipefail
need=()
command -v Xvfb >/dev/null || need+=(xvfb)
command -v xvfb-run >/dev/null || need+=(xvfb)
command -v xauth >/dev/null || need+=(xauth)
command -v xdotool >/dev/null || need+=(xdotool)
command -v xwd >/dev/null || need+=(x11-apps)
command -v node >/dev/null || need+=(nodejs)
command -v npm >/dev/null || need+=(npm)
# (grep without -q: with pipefail, grep -q closing the pipe early would fail ldconfig with SIGPIPE)
have_lib() { ldconfig -p 2>/dev/null | grep -F "$1" >/dev/null; }
have_lib libEGL_mesa.so.0 || need+=(libegl-mesa0)
have_lib libEGL.so.1 || need+=(libegl1)
have_lib libGL.so.1 || need+=(libgl1)
[ -e /usr/lib/x86_64-linux-gnu/dri/swrast_dri.so ] || [ -e /usr/lib/aarch64-linux-gnu/dri/swrast_dri.so ] || need+=(libgl1-mesa-dri)
have_lib libportaudio.so.2 || need+=(libportaudio2)
have_lib libtk8.6.so || need+=(libtk8.6)
# the Python the venv is made from needs venv/ensurepip and tkinter (Debian splits them off)
if ! python3 -c "import ensurepip, venv" 2>/dev/null; then need+=(python3-venv); fi
if ! python3 -c "import tkinter" 2>/dev/null; then need+=(python3-tk); fi
if [ ${#need[@]} -eq 0 ]; then
  exit 0
fi
echo "setup-system: installing ${need[*]}"
SUDO=""
if [ "$(id -u)" != 0 ]; then
  if command -v sudo >/dev/null; then SUDO=sudo; else
    echo "setup-system: please install as root: apt-get install ${need[*]}" >&2; exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
