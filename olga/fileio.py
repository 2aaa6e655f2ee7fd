"""Writing files so that nothing is ever left half-written.

:func:`atomic_write` is the one way Olga writes a file: a temporary file in the same folder,
written, flushed and fsync'ed, then renamed over the target (and the folder fsync'ed).  A crash or
a kill at any moment leaves either the old file or the new one, never a mixture.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from olga.errors import OlgaError


def atomic_write(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path.  The new file gets the usual
    permissions (0666 less the umask), not the 0600 of a temporary file."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise OlgaError(f"cannot write {path}: folder {folder} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    try:  # make the rename itself durable
        dfd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass
    return path
