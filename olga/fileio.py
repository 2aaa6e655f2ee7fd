"""Writing files so that nothing is ever left half-written.

Every file Olga writes goes through a temporary file in the same folder, which is flushed,
fsync'ed and then renamed over the target (and the folder fsync'ed).  A crash or a kill at any
moment leaves either the old file or the new one, never a mixture.

- :func:`check_output` to refuse an unwritable output before any work is done;
- :func:`atomic_write` for data in memory, :func:`write_png` for images;
- :class:`AtomicOutput` for writers that stream into a file of their own (the video encoder):
  they write to ``out.tmp``, then ``out.commit()``; on failure ``out.discard()``.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from olga.errors import OlgaError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


class AtomicOutput:
    """A temporary file next to ``path`` that becomes ``path`` on :meth:`commit`.

    The new file gets the usual permissions (0666 less the umask), not the 0600 of a
    temporary file, unless ``mode`` says otherwise (``0o600`` for a secret: it is never
    readable by others, not even for a moment).  Also a context manager: commit on success,
    discard on an exception.
    """

    def __init__(self, path, suffix: str = ".tmp", mode: int | None = None):
        self.path = Path(path)
        self.mode = mode
        folder = self.path.parent if str(self.path.parent) else Path(".")
        if not folder.is_dir():
            raise OlgaError(f"cannot write {self.path}: folder {folder} does not exist")
        self.folder = folder
        fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=suffix, dir=folder)
        os.close(fd)
        self.tmp = tmp
        self.done = False

    def commit(self) -> Path:
        """Make the temporary file durable and rename it over the target; if that fails, the
        temporary file is removed and the target left as it was."""
        try:
            fd = os.open(self.tmp, os.O_RDONLY)
            try:
                os.fchmod(fd, self.mode if self.mode is not None else 0o666 & ~_umask())
                os.fsync(fd)
            finally:
                os.close(fd)
            os.replace(self.tmp, self.path)
        except BaseException:
            self.discard()
            raise
        self.done = True
        try:  # make the rename itself durable
            dfd = os.open(self.folder, os.O_RDONLY)
            try:
                os.fsync(dfd)
            finally:
                os.close(dfd)
        except OSError:
            pass
        return self.path

    def discard(self) -> None:
        """Remove the temporary file (the target is left as it was)."""
        if not self.done:
            try:
                os.unlink(self.tmp)
            except OSError:
                pass
            self.done = True

    def __enter__(self) -> AtomicOutput:
        return self

    def __exit__(self, kind, value, tb) -> None:
        if kind is None:
            self.commit()
        else:
            self.discard()


def check_output(path, suffixes: tuple[str, ...] = ()) -> Path:
    """Refuse, before any work is done, an output file that cannot be written: a wrong suffix
    (``suffixes``, lower case with the dot), a folder that does not exist or cannot be written
    to, a path that is a folder.  Returns the path.  (The write itself is still atomic, so a
    failure later leaves nothing half-written.)"""
    path = Path(path)
    text = str(path)
    if not text or text.endswith(("/", os.sep)) or path.name in ("", ".", ".."):
        raise OlgaError(f"cannot write {text!r}: that is a folder, not a file name")
    if suffixes and not any(path.name.lower().endswith(s) for s in suffixes):
        raise OlgaError(f"cannot write {path}: expected a name ending in "
                        f"{' or '.join(suffixes)}")
    if path.is_dir():
        raise OlgaError(f"cannot write {path}: it is a folder")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        what = "is not a folder" if folder.exists() else "does not exist"
        raise OlgaError(f"cannot write {path}: folder {folder} {what}")
    try:  # the real test: a temporary file where the atomic write will put its own
        fd, probe = tempfile.mkstemp(prefix=f".{path.name[:100]}.", suffix=".probe", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OlgaError(f"cannot write {path}: {exc.strerror or exc} (folder {folder})") from None
    if path.exists() and not os.access(path, os.W_OK):
        raise OlgaError(f"cannot write {path}: the file is read-only")
    return path


def atomic_write(path, data: bytes, mode: int | None = None) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path.  ``mode``: the file's
    permissions (default 0666 less the umask)."""
    with AtomicOutput(path, mode=mode) as out:
        with open(out.tmp, "wb") as f:
            f.write(data)
    return out.path


def write_png(path, image) -> Path:
    """Write ``image`` (a PIL image, or an ``(h, w, 3|4) uint8`` array, top row first) as a PNG
    file, atomically; returns the path."""
    import io

    from PIL import Image

    if not isinstance(image, Image.Image):
        import numpy as np

        image = Image.fromarray(np.ascontiguousarray(image))
    buf = io.BytesIO()
    image.save(buf, format="PNG")
    return atomic_write(path, buf.getvalue())
