"""Where the project's data lives (the package is installed in editable mode)."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CHARACTERS = ROOT / "characters"
TCL = ROOT / "tcl"
DOCS = ROOT / "docs"


def default_character() -> Path:
    """The character loaded when none is named: Olga, or the small test head before she exists."""
    for name in ("olga.glb", "testhead.glb"):
        path = CHARACTERS / name
        if path.exists():
            return path
    return CHARACTERS / "olga.glb"
