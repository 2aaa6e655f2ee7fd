"""The server's token: random, written 0600 into the user's runtime folder at start.

The folder is ``$XDG_RUNTIME_DIR/olga`` when ``XDG_RUNTIME_DIR`` names a folder of this user
that nobody else can enter, else ``/tmp/olga-<uid>`` (made 0700; refused if it is a link, is
someone else's or others can enter it).  The file is ``server-<port>.token``: one line, 43
URL-safe characters (256 random bits), never beginning with ``-`` so that it can follow
``--token`` on a command line (argparse takes a leading ``-`` for an option).  Clients on the same machine read it from there
(:func:`read`); a client elsewhere is given it by the user.
"""

from __future__ import annotations

import os
import secrets
import stat
from pathlib import Path

from olga.errors import OlgaError


class TokenError(OlgaError):
    """The runtime folder or the token file cannot be used safely."""


def _private_dir(path: Path, make: bool) -> Path:
    if make:
        try:
            path.mkdir(mode=0o700, exist_ok=True)
        except OSError as exc:
            raise TokenError(f"cannot make the runtime folder {path}: {exc.strerror}") from None
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        raise TokenError(f"no runtime folder {path}: is the server running?") from None
    if stat.S_ISLNK(st.st_mode) or not stat.S_ISDIR(st.st_mode):
        raise TokenError(f"{path} is not a folder (a link?): refusing to keep the token there")
    if st.st_uid != os.getuid():
        raise TokenError(f"{path} belongs to another user (uid {st.st_uid}): refusing to use it")
    if st.st_mode & 0o077:
        if not make:
            raise TokenError(f"{path} can be entered by other users (mode "
                             f"{stat.S_IMODE(st.st_mode):o}): refusing to use it")
        os.chmod(path, 0o700)
    return path


def runtime_dir(make: bool = False) -> Path:
    """The private folder for the token (see the module docstring)."""
    xdg = os.environ.get("XDG_RUNTIME_DIR")
    if xdg:
        base = Path(xdg)
        try:
            st = os.stat(base)
            usable = (stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid()
                      and not st.st_mode & 0o077)
        except OSError:
            usable = False
        if usable:
            return _private_dir(base / "olga", make)
    return _private_dir(Path("/tmp") / f"olga-{os.getuid()}", make)


def token_path(port: int) -> Path:
    return runtime_dir(make=False) / f"server-{int(port)}.token"


def new() -> str:
    """A new random token (256 bits, URL-safe text, not beginning with ``-``)."""
    while True:
        token = secrets.token_urlsafe(32)
        if not token.startswith("-"):
            return token


def create(port: int, token: str | None = None) -> tuple[str, Path]:
    """Write a token (default: a new one) for the server on ``port``, 0600 and atomically;
    returns it and the file's path."""
    from olga.fileio import atomic_write

    token = token or new()
    path = runtime_dir(make=True) / f"server-{int(port)}.token"
    atomic_write(path, (token + "\n").encode("ascii"), mode=0o600)
    return token, path


def read(port: int) -> str:
    """The token of the server on ``port`` of this machine (an error naming the file if it
    cannot be read or is readable by others)."""
    path = token_path(port)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        raise TokenError(f"no token file {path}: is `olga serve --port {port}` running?") from None
    if not stat.S_ISREG(st.st_mode) or st.st_uid != os.getuid() or st.st_mode & 0o077:
        raise TokenError(f"{path}: not a private file of this user (mode "
                         f"{stat.S_IMODE(st.st_mode):o}); refusing it")
    text = path.read_text(encoding="ascii", errors="replace").strip()
    if not text:
        raise TokenError(f"{path} is empty")
    return text


def remove(path: Path, token: str) -> None:
    """Remove the token file at the end, if it still holds this server's token."""
    try:
        if path.read_text(encoding="ascii").strip() == token:
            path.unlink()
    except OSError:
        pass
