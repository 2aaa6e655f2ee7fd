"""What the editor refuses, and how it says so: :class:`EditorError` and the argument checks
the parts share (names, indices, lengths in mm, falloff profiles)."""

from __future__ import annotations

import math

import numpy as np

from editor import meshops
from olga.errors import OlgaError


class EditorError(OlgaError):
    """An editor action that cannot be done; the message says why and what to do."""


def check_name(name: str, what: str) -> str:
    """``name`` stripped, refused when empty or when it has spaces or Tcl's special characters."""
    name = str(name).strip()
    if not name or any(c.isspace() for c in name) or any(c in name for c in "{}[]$\"\\"):
        raise EditorError(f"{what} name {name!r}: use letters, digits, _ and - (no spaces)")
    return name


def check_index(i, n: int, what: str) -> int:
    """``i`` as an index into ``n`` things (negative counts from the end)."""
    i = int(i)
    if i < 0:
        i += n
    if not 0 <= i < n:
        raise EditorError(f"{what}: index {i} out of range (0 .. {n - 1})")
    return i


def positive(x, what: str) -> float:
    """``x`` as a positive finite number of mm."""
    x = float(x)
    if not (math.isfinite(x) and x > 0):
        raise EditorError(f"{what} must be a positive number of mm, got {x:g}")
    return x


def falloff(t, kind: str) -> np.ndarray:
    """:func:`editor.meshops.falloff`, an unknown profile an :class:`EditorError`."""
    try:
        return meshops.falloff(t, kind)
    except ValueError as exc:
        raise EditorError(str(exc)) from None
