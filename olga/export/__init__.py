"""Exporters: one contract, one registry; the file name's suffix picks the exporter.

``olga say "TEXT" -o FILE`` and ``olga render SCRIPT.tcl -o FILE`` hand what they made to
``for_path(FILE)``: the exporter whose ``suffix`` is the longest one the name ends with
(``out.arkit.json`` is ARKit, ``out.json`` the timing).  The contract is in
:mod:`olga.export.base`; docs/export.md describes every format.

Adding an exporter is adding a file: every module of this package that defines ``EXPORTER``
(an object following the contract) is registered when the registry is first used; exporters
from elsewhere call :func:`register`.  Modules here import their heavy parts lazily, so the
registry is cheap.
"""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

from olga.errors import OlgaError
from olga.export.base import DEFAULT_FPS, Exporter, Script, Speech, TakeExporter

__all__ = ["DEFAULT_FPS", "Exporter", "Script", "Speech", "TakeExporter", "exporters",
           "for_path", "register", "suffixes"]

_registry: dict[str, Exporter] = {}
_discovered = False


def _discover() -> None:
    global _discovered
    if _discovered:
        return
    for info in pkgutil.iter_modules(__path__):
        module = importlib.import_module(f"{__name__}.{info.name}")
        exporter = getattr(module, "EXPORTER", None)
        if exporter is not None:
            _registry.setdefault(exporter.suffix.lower(), exporter)
    _discovered = True


def register(exporter: Exporter) -> None:
    """Add (or replace) the exporter of ``exporter.suffix``."""
    suffix = exporter.suffix.lower()
    if not suffix.startswith(".") or len(suffix) < 2:
        raise OlgaError(f"an exporter's suffix must start with a dot, got {exporter.suffix!r}")
    _discover()
    _registry[suffix] = exporter


def exporters() -> dict[str, Exporter]:
    """suffix -> exporter, sorted by suffix."""
    _discover()
    return dict(sorted(_registry.items()))


def suffixes() -> list[str]:
    return list(exporters())


def for_path(path) -> Exporter:
    """The exporter of ``path``'s name: the longest registered suffix it ends with."""
    name = Path(path).name.lower()
    found = [s for s in exporters() if name.endswith(s) and len(name) > len(s)]
    if not found:
        raise OlgaError(f"{path}: the file must end in {', '.join(suffixes())}")
    return _registry[max(found, key=len)]
