"""Waiting for a CLI subprocess to be part-way through writing an output (tests that stop it
there and check that nothing half-written is left)."""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

import pytest


def wait_until_writing(proc: subprocess.Popen, folder: Path, name: str, what: str,
                       size: int = 200_000, timeout: float = 60.0) -> None:
    """Return once ``proc``'s temporary file for output ``name`` in ``folder`` (olga.fileio's
    ``.NAME.*``) holds more than ``size`` bytes; kill it and fail the test (naming ``what``)
    if that does not happen within ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        temps = [p for p in os.listdir(folder) if p.startswith(f".{name}.")]
        if temps and os.path.getsize(folder / temps[0]) > size:
            return
        time.sleep(0.05)
    proc.kill()
    pytest.fail(f"{what} never started writing")
