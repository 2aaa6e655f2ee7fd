"""Command-line options several ``olga`` commands share, defined once so that they read and
behave the same everywhere (``--character FILE``, ``--headless``).  Resolving ``--character``
is ``olga.headless.character_path``; opening the window or not, ``olga.app.runner.window_or_none``."""

from __future__ import annotations

import argparse

CHARACTER_HELP = "character file (default: Olga)"


def add_character(parser: argparse.ArgumentParser, help: str | None = CHARACTER_HELP) -> None:
    """``--character FILE`` (``args.character``, None when not given)."""
    parser.add_argument("--character", metavar="FILE", default=None, help=help)


def add_headless(parser: argparse.ArgumentParser, help: str) -> None:
    """``--headless`` (``args.headless``): never open a window; ``help`` says what runs instead."""
    parser.add_argument("--headless", action="store_true", help=help)
