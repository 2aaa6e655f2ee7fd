"""Where the project's data lives, in a checkout and in an installed wheel.

The data folders stay at the top of the checkout (``characters/``, ``tcl/``, ``docs/``, ...).
``pyproject.toml``'s ``[tool.olga.data]`` table names each folder and the files of it that
belong in the product; the build step in ``setup.py`` copies those files into the wheel as
``olga/_data/<folder>/``.  :func:`data` finds a folder in either place: the wheel's copy when
there is one (an installed package), else the checkout's own folder (a checkout, or an editable
install).  Adding a data folder is one line in ``[tool.olga.data]`` and ``paths.data("name")``
where it is used (docs/install.md).
"""

from __future__ import annotations

from pathlib import Path

#: the ``olga`` package folder
PACKAGE = Path(__file__).resolve().parent
#: the checkout (for an editable install); for an installed wheel, the folder holding ``olga/``
ROOT = PACKAGE.parent
#: where an installed wheel keeps the data folders
SHIPPED = PACKAGE / "_data"


def data(folder: str) -> Path:
    """The data folder ``folder`` (a key of ``[tool.olga.data]``): the installed copy when the
    package was installed from a wheel, else the checkout's folder.  The path may not exist
    (a folder not shipped, or a checkout without it); callers report the missing file."""
    if not folder or "/" in folder or "\\" in folder or folder in (".", ".."):
        raise ValueError(f"a data folder is one name, got {folder!r}")
    shipped = SHIPPED / folder
    if shipped.is_dir():
        return shipped
    return ROOT / folder


def installed() -> bool:
    """True when the data comes from an installed wheel rather than a checkout."""
    return SHIPPED.is_dir()


CHARACTERS = data("characters")
TCL = data("tcl")
DOCS = data("docs")
EXAMPLES = TCL / "examples"


def default_character() -> Path:
    """The character loaded when none is named: Olga, or the small test head before she exists."""
    for name in ("olga.glb", "testhead.glb"):
        path = CHARACTERS / name
        if path.exists():
            return path
    return CHARACTERS / "olga.glb"


def examples() -> dict[str, Path]:
    """The shipped example scripts: name (the file name without ``.tcl``) -> path."""
    if not EXAMPLES.is_dir():
        return {}
    return {p.stem: p for p in sorted(EXAMPLES.glob("*.tcl"))}
