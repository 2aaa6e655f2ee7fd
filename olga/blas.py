"""One BLAS thread: numpy's OpenBLAS would start one per core.

Olga's matrix products are small and memory-bound (``(n, 4) @ (4, 4)`` for a deformator, a few
``(2, 4)`` projections), and OpenBLAS's threads spin between calls: on two cores shared with
llvmpipe's rasteriser and the video encoder they take the machine from the work that needs it.
Measured here (numpy 2.4, a load of 8): one ``(75000, 4) @ (4, 4)`` product took 44 ms wall,
15 ms CPU with the default threads and 1.7 ms, 0.6 ms CPU with one; the 100,000-vertex Olga's
deformation went from 52 to 6 ms CPU a frame.

``import olga`` sets ``OPENBLAS_NUM_THREADS=1`` unless the environment already says otherwise
(so a library loaded later starts with one thread), and when numpy was imported before Olga
(its OpenBLAS already running with its threads) tells the loaded OpenBLAS libraries so through
their ``*_set_num_threads`` functions.  To give BLAS more threads, set ``OPENBLAS_NUM_THREADS``
before starting.
"""

from __future__ import annotations

import os
import sys

VARIABLE = "OPENBLAS_NUM_THREADS"
#: the setter's name in the OpenBLAS builds numpy and scipy wheels ship, and the plain one
SETTERS = ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads",
           "openblas_set_num_threads64_", "openblas_set_num_threads")
GETTERS = ("scipy_openblas_get_num_threads64_", "scipy_openblas_get_num_threads",
           "openblas_get_num_threads64_", "openblas_get_num_threads")


def loaded_openblas() -> list[str]:
    """Paths of the OpenBLAS libraries mapped into this process (Linux; else none)."""
    import re

    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as f:
            maps = f.read()
    except OSError:
        return []
    return sorted(set(re.findall(r"(/\S*openblas\S*\.so[\w.]*)", maps)))


def _call(path: str, names: tuple[str, ...], *args) -> int | None:
    import ctypes

    try:
        lib = ctypes.CDLL(path)
    except OSError:
        return None
    for name in names:
        fn = getattr(lib, name, None)
        if fn is not None:
            fn.restype = ctypes.c_int
            return int(fn(*args))
    return None


def threads() -> dict[str, int]:
    """``{library path: its BLAS threads}`` for the loaded OpenBLAS libraries."""
    found = {}
    for path in loaded_openblas():
        n = _call(path, GETTERS)
        if n is not None:
            found[path] = n
    return found


def limit(n: int = 1) -> list[str]:
    """Tell every loaded OpenBLAS to use ``n`` threads; returns the libraries told."""
    told = []
    for path in loaded_openblas():
        if _call(path, SETTERS, int(n)) is not None:
            told.append(path)
    return told


def one_thread_unless_asked() -> None:
    """What ``import olga`` does (see the module docstring)."""
    if VARIABLE in os.environ:
        return  # the user's choice
    os.environ[VARIABLE] = "1"
    if "numpy" in sys.modules:
        limit(1)
