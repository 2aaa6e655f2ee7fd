"""A text to speak read from a file or standard input (``olga say --text-file FILE``, ``-`` for
standard input; the ``text_file`` of an ``olga batch`` job).

The text is UTF-8, with or without a byte-order mark.  A text too long for the path that will
say it (``streaming.MAX_STREAM_TEXT`` characters streamed, ``ssml.MAX_TEXT`` whole) is refused
before it is read where the file's size shows it (a UTF-8 character is at most 4 bytes), and
standard input is never read beyond that many bytes, so a 10 GB file costs nothing.  Every error
is an :class:`OlgaError` naming the file: missing, a directory, unreadable, not UTF-8 (with the
byte offset), empty, too long.
"""

from __future__ import annotations

import os
import stat
import sys
from typing import BinaryIO

from olga.errors import OlgaError

BOM = b"\xef\xbb\xbf"
#: bytes of UTF-8 a character takes at most
MAX_BYTES_PER_CHAR = 4


def describe(name: str) -> str:
    """How an error names the source: ``--text-file book.txt`` or ``--text-file - (standard
    input)``."""
    return "--text-file - (standard input)" if name == "-" else f"--text-file {name}"


def read(name: str, max_chars: int, stdin: BinaryIO | None = None, label: str | None = None,
         hint: str | None = None) -> str:
    """The text of the file ``name`` (``-``: ``stdin``, by default the process's standard
    input), at most ``max_chars`` characters; ``label`` names it in errors (default
    :func:`describe`); ``hint`` ends the too-many-characters error (default: that the streamed
    path takes more, where it does)."""
    where = describe(name) if label is None else label
    limit = max_chars * MAX_BYTES_PER_CHAR + len(BOM)
    if name == "-":
        stream = getattr(sys.stdin, "buffer", None) if stdin is None else stdin
        if stream is None:
            raise OlgaError(f"{where}: there is no standard input to read")
        data = _read_bounded(stream, limit, where, max_chars)
    else:
        path = os.path.expanduser(name)
        try:
            st = os.stat(path)
        except FileNotFoundError:
            raise OlgaError(f"{where}: no such file") from None
        except OSError as exc:
            raise OlgaError(f"{where}: cannot read it ({exc.strerror or exc})") from None
        if stat.S_ISDIR(st.st_mode):
            raise OlgaError(f"{where}: is a directory, not a text file")
        if stat.S_ISREG(st.st_mode) and st.st_size > limit:
            raise OlgaError(f"{where}: the file has {st.st_size} bytes, more than the "
                            f"{max_chars} characters that are spoken at most "
                            f"({limit} bytes of UTF-8)")
        try:
            with open(path, "rb") as file:
                data = _read_bounded(file, limit, where, max_chars)
        except OSError as exc:
            raise OlgaError(f"{where}: cannot read it ({exc.strerror or exc})") from None
    start = len(BOM) if data.startswith(BOM) else 0
    try:
        text = data[start:].decode("utf-8")
    except UnicodeDecodeError as exc:
        raise OlgaError(f"{where}: not valid UTF-8 (byte 0x{data[start + exc.start]:02x} at "
                        f"byte offset {start + exc.start}: {exc.reason})") from None
    del data
    if len(text) > max_chars:
        if hint is None:
            hint = (" (the streamed path, the default, takes more)"
                    if max_chars < _stream_limit() else "")
        raise OlgaError(f"{where}: the text has {len(text)} characters; at most {max_chars} "
                        f"are spoken{hint}")
    if not text.strip():
        raise OlgaError(f"nothing to say: the text is empty ({where})")
    return text


def _stream_limit() -> int:
    from olga.speech.streaming import MAX_STREAM_TEXT

    return MAX_STREAM_TEXT


def _read_bounded(stream: BinaryIO, limit: int, where: str, max_chars: int) -> bytes:
    """At most ``limit`` bytes of ``stream``; more is refused without reading it all."""
    chunks: list[bytes] = []
    size = 0
    while True:
        chunk = stream.read(min(1 << 20, limit + 1 - size))
        if not chunk:
            break
        chunks.append(chunk)
        size += len(chunk)
        if size > limit:
            raise OlgaError(f"{where}: more than {limit} bytes, more than the {max_chars} "
                            "characters that are spoken at most")
    return b"".join(chunks)
