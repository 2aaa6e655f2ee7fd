"""What every build script shares: a builder with the standard metadata, and the command line
that builds a character and saves it."""

from __future__ import annotations

import argparse
from pathlib import Path

from olga.build import CharacterBuilder


def new_builder(name: str, description: str) -> CharacterBuilder:
    """A builder for character ``name`` with the metadata every built character carries."""
    b = CharacterBuilder(name)
    b.metadata = {"description": description, "units": "millimetres",
                  "parameters": "docs/parameters.md"}
    return b


def build_main(build, output: Path, doc: str, argv=None) -> int:
    """The command line of a build script: ``build()`` the character and save it to ``-o``
    (default ``output``); ``doc`` is the script's docstring (its first line is the help)."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("-o", "--output", default=str(output))
    args = parser.parse_args(argv)
    c = build()
    c.save(args.output)
    print(f"wrote {args.output}: {c.n_vertices} vertices, {len(c.triangles)} triangles, "
          f"{len(c.parameters)} parameters")
    return 0
