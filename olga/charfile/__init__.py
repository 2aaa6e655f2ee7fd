"""The one-file character format: glTF 2.0 binary (.glb) with Olga's data in ``extras.olga``.

Any glTF viewer shows the character at rest: one mesh, one primitive per part (its material:
colour, double-sidedness), positions in millimetres under a root node scaled by 0.001.  The
parameterisation (parameters, deformators, joints, landmarks) is the versioned object
``extras.olga`` of the glTF root; influence lists are accessors into the same binary chunk.
docs/character-format.md is the reference.

Save is atomic (temporary file in the same folder, flush, fsync, rename).  Load never crashes
and never half-loads: every problem is one :class:`CharacterFileError` naming the file, the
place in it and what was expected.
"""

from __future__ import annotations

from pathlib import Path

from olga.character import Character
from olga.charfile.gltf import (
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_INT_DIGITS,
    MAX_JSON_BYTES,
    GltfBuffer,
    glb_bytes,
    json_depth,
    parse_glb,
    parse_json,
)
from olga.charfile.reader import (
    MAX_ANGLE,
    MAX_COORD,
    MAX_FACTOR,
    MAX_NAME,
    MAX_TEXT,
    MAX_VALUE,
    MIN_AXIS,
)
from olga.charfile.schema import DEFORMATOR_READERS, from_gltf
from olga.charfile.writer import FORMAT, VERSION, add_mesh, gltf_document, mesh_gltf, to_gltf
from olga.errors import CharacterFileError, OlgaError
from olga.fileio import atomic_write

__all__ = [
    "FORMAT", "VERSION", "load", "save", "to_bytes", "from_gltf", "to_gltf", "mesh_gltf",
    "gltf_document", "add_mesh", "GltfBuffer", "glb_bytes", "parse_glb", "parse_json",
    "json_depth", "DEFORMATOR_READERS", "CharacterFileError", "MAX_FILE_BYTES",
    "MAX_JSON_BYTES", "MAX_DEPTH", "MAX_INT_DIGITS", "MAX_COORD", "MAX_VALUE", "MAX_FACTOR",
    "MAX_ANGLE", "MAX_NAME", "MAX_TEXT", "MIN_AXIS",
]


def load(path) -> Character:
    """Load a character from a .glb file.  Raises :class:`CharacterFileError` for anything
    that is not a complete, valid Olga character."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise CharacterFileError(path, "", f"{size} bytes: larger than any character file "
                                               f"this Olga reads ({MAX_FILE_BYTES} bytes)")
        data = path.read_bytes()
    except OSError as exc:
        raise CharacterFileError(path, "", f"cannot read: {exc.strerror or exc}") from None
    doc, blob = parse_glb(path, data)
    return from_gltf(path, doc, blob)


def save(character: Character, path) -> None:
    """Save ``character`` to ``path`` (.glb), atomically."""
    path = Path(path)
    if path.suffix.lower() != ".glb":
        raise CharacterFileError(path, "", "a character file is glTF binary: use the .glb suffix")
    try:
        atomic_write(path, to_bytes(character))
    except (OSError, OlgaError) as exc:
        reason = getattr(exc, "strerror", None) or exc
        raise CharacterFileError(path, "", f"cannot write: {reason}") from None


def to_bytes(character: Character) -> bytes:
    return glb_bytes(*to_gltf(character))

