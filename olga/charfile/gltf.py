"""The glTF 2.0 binary container and its buffer: what a character file, an animation file and an
ARKit avatar share.

``GltfBuffer`` accumulates the binary chunk (buffer 0), its buffer views and accessors;
``glb_bytes(doc, blob)`` is the GLB container; ``parse_glb(path, data)`` splits one into its JSON
document and binary chunk, checking the container and the JSON (size, nesting, number literals)
before anything reads it.  Errors are :class:`CharacterFileError` (file, place, what was
expected).
"""

from __future__ import annotations

import json
import re
import struct
from typing import Any

import numpy as np

from olga.errors import CharacterFileError

MAGIC = 0x46546C67  # b"glTF"
JSON_CHUNK = 0x4E4F534A
BIN_CHUNK = 0x004E4942
FLOAT, UINT = 5126, 5125
#: accessor type -> components
COMPONENTS = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}
#: glTF component type -> numpy dtype
DTYPES: dict[int, type[np.generic]] = {FLOAT: np.float32, UINT: np.uint32, 5123: np.uint16,
                                       5121: np.uint8}
CTYPES = {np.dtype(t): c for c, t in DTYPES.items()}
#: buffer view targets: vertex attributes, indices
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963

#: the largest file read (bytes)
MAX_FILE_BYTES = 1 << 30
#: the largest JSON chunk (bytes)
MAX_JSON_BYTES = 64 << 20
#: the deepest nesting of JSON arrays and objects
MAX_DEPTH = 64
#: integer literals with more digits are read as (inexact) numbers, refused where an integer
#: is expected
MAX_INT_DIGITS = 18


class GltfBuffer:
    """Accumulates the binary chunk, its buffer views and accessors (glTF buffer 0).

    ``add(array, kind)`` stores ``array`` (float32, uint32, uint16 or uint8; any other dtype is
    stored as uint32) in a buffer view of its own, padded to 4 bytes, and returns the index of
    an accessor of type ``kind`` ("SCALAR", "VEC3", "VEC4") over it; ``view(array)`` stores it
    and returns the buffer view's index alone (for sparse accessors).
    """

    def __init__(self):
        self.chunks: list[bytes] = []
        self.size = 0
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def view(self, array: np.ndarray, target: int | None = None) -> int:
        data = np.ascontiguousarray(array).tobytes()
        view = {"buffer": 0, "byteOffset": self.size, "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.views.append(view)
        pad = (-len(data)) % 4
        self.chunks.append(data + b"\0" * pad)
        self.size += len(data) + pad
        return len(self.views) - 1

    def add(self, array: np.ndarray, kind: str, target: int | None = None, minmax=False) -> int:
        array = np.ascontiguousarray(array)
        ctype = CTYPES.get(array.dtype, UINT)
        if ctype == UINT:
            array = array.astype(np.uint32, copy=False)
        acc: dict[str, Any] = {
            "bufferView": self.view(array, target),
            "componentType": ctype,
            "count": int(array.shape[0]) if kind != "SCALAR" else int(array.size),
            "type": kind,
        }
        if minmax:
            flat = array.reshape(acc["count"], -1)
            acc["min"] = [float(x) for x in flat.min(axis=0)]
            acc["max"] = [float(x) for x in flat.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def blob(self) -> bytes:
        return b"".join(self.chunks)


def glb_bytes(doc: dict, blob: bytes) -> bytes:
    """The GLB container (header, JSON chunk, binary chunk) of a glTF document and its binary
    chunk."""
    text = json.dumps(doc, separators=(",", ":"), allow_nan=False).encode()
    text += b" " * ((-len(text)) % 4)
    total = 12 + 8 + len(text) + 8 + len(blob)
    return b"".join(
        [
            struct.pack("<III", MAGIC, 2, total),
            struct.pack("<II", len(text), JSON_CHUNK),
            text,
            struct.pack("<II", len(blob), BIN_CHUNK),
            blob,
        ]
    )


def _parse_int(s: str):
    """JSON integer literals: too long ones become floats (possibly inf), refused with their
    place wherever an integer or a bounded number is expected, instead of Python's int()
    limit of 4,300 digits or an OverflowError later."""
    return int(s) if len(s) - (s[0] == "-") <= MAX_INT_DIGITS else float(s)


_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"', re.DOTALL)


def json_depth(text: bytes) -> int:
    """The deepest nesting of arrays and objects in JSON ``text`` (strings skipped)."""
    b = np.frombuffer(_STRING.sub(b'""', text), dtype=np.uint8)
    if not b.size:
        return 0
    step = ((b == 0x5B) | (b == 0x7B)).astype(np.int32) - ((b == 0x5D) | (b == 0x7D))
    return int(np.cumsum(step).max())


def parse_json(path, text: bytes):
    """The JSON chunk, with limits on size and nesting; NaN and Infinity literals (which
    Python's json accepts) are read as floats and refused later with their place."""
    if len(text) > MAX_JSON_BYTES:
        raise CharacterFileError(path, "JSON chunk", f"{len(text)} bytes (at most {MAX_JSON_BYTES})")
    depth = json_depth(text)
    if depth > MAX_DEPTH:
        raise CharacterFileError(path, "JSON chunk", f"nested {depth} levels deep (at most {MAX_DEPTH})")
    try:
        return json.loads(text.decode("utf-8"), parse_int=_parse_int, parse_constant=float)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CharacterFileError(path, "JSON chunk", f"not valid JSON: {exc}") from None
    except RecursionError:
        raise CharacterFileError(path, "JSON chunk", "nested too deep") from None


def parse_glb(path, data: bytes) -> tuple[dict, bytes]:
    """Split a GLB file into its JSON document and binary chunk, checking the container."""
    if len(data) < 12:
        raise CharacterFileError(path, "", f"truncated: {len(data)} bytes, not even a GLB header")
    magic, version, length = struct.unpack_from("<III", data, 0)
    if magic != MAGIC:
        raise CharacterFileError(path, "", "not a glTF binary (.glb) file (bad magic number)")
    if version != 2:
        raise CharacterFileError(path, "", f"GLB container version {version}, expected 2")
    if length != len(data):
        raise CharacterFileError(
            path, "", f"truncated or padded: header says {length} bytes, file has {len(data)}"
        )
    pos, chunks = 12, list[tuple[int, bytes]]()
    while pos < len(data):
        if pos + 8 > len(data):
            raise CharacterFileError(path, f"chunk {len(chunks)}", "truncated chunk header")
        clen, ctype = struct.unpack_from("<II", data, pos)
        if pos + 8 + clen > len(data):
            raise CharacterFileError(path, f"chunk {len(chunks)}",
                                     f"chunk of {clen} bytes runs past the end of the file")
        chunks.append((ctype, data[pos + 8 : pos + 8 + clen]))
        pos += 8 + clen
    if not chunks or chunks[0][0] != JSON_CHUNK:
        raise CharacterFileError(path, "chunk 0", "the first chunk must be JSON")
    doc = parse_json(path, chunks[0][1])
    if not isinstance(doc, dict):
        raise CharacterFileError(path, "JSON chunk", "the document must be a JSON object")
    blob = chunks[1][1] if len(chunks) > 1 and chunks[1][0] == BIN_CHUNK else b""
    return doc, blob

