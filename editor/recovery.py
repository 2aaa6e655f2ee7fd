"""Where the editor's recovery and temporary files are, whose they are, which are left over.

One recovery file per editor instance: ``FILE.<instance>.olga-recovery`` next to the file
(``~/.cache/olga/recovery/`` where that folder cannot be written), ``<instance>`` being the
process id, its start time and a session number (:func:`new_instance`).  A recovery file whose
editor still runs (:func:`instance_alive`) is not a crash's leftover; temporary files of writes
(``.FILE.XXXXXXXX.<instance>.olga-tmp``) are removed only when their editor is gone.  What is
written into them, and when, is :mod:`editor.files`.
"""

from __future__ import annotations

import hashlib
import itertools
import os
import time
from dataclasses import dataclass
from pathlib import Path

RECOVERY_SUFFIX = ".olga-recovery"
TMP_SUFFIX = ".olga-tmp"

_sessions = itertools.count(1)
#: instances of this process whose editor session is open (not replaced by olga::edit::open)
LIVE: set[str] = set()


# ---------------------------------------------------------------------------- instances


def _start_ticks(pid: int) -> str | None:
    """The start time of process ``pid`` (clock ticks since boot, Linux), or None."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()[19]


def new_instance() -> str:
    """A name for a new editor instance: ``PID-START-N``, unique on this machine."""
    pid = os.getpid()
    token = f"{pid}-{_start_ticks(pid) or int(time.time())}-{next(_sessions)}"
    LIVE.add(token)
    return token


def is_instance(token: str) -> bool:
    """Whether ``token`` is the name of an editor instance (``PID-START-N``)."""
    parts = token.split("-")
    return len(parts) == 3 and all(x.isdigit() for x in parts)


def instance_alive(token: str) -> bool:
    """Whether the editor instance ``token`` still runs (its process, and in this process its
    session)."""
    if not is_instance(token):
        return False
    parts = token.split("-")
    pid = int(parts[0])
    if pid == os.getpid():
        return token in LIVE
    return _start_ticks(pid) == parts[1]



# ---------------------------------------------------------------------------- finding files


def recovery_path(path, instance: str | None = None) -> Path:
    """Where the recovery file of editor ``instance`` on ``path`` lives: next to it (without an
    instance: the name editors before per-instance files used)."""
    path = Path(path).expanduser().absolute()
    middle = f".{instance}" if instance else ""
    return path.with_name(f"{path.name}{middle}{RECOVERY_SUFFIX}")


def _cache_dir() -> Path:
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "olga" / "recovery"


def _cache_stem(path) -> str:
    path = Path(path).expanduser().absolute()
    key = hashlib.sha1(str(path).encode()).hexdigest()[:16]
    return f"{path.name}.{key}"


def cache_recovery_path(path, instance: str | None = None) -> Path:
    """The fallback place of the recovery file: ``~/.cache/olga/recovery/``."""
    middle = f".{instance}" if instance else ""
    return _cache_dir() / f"{_cache_stem(path)}{middle}{RECOVERY_SUFFIX}"


@dataclass
class Leftover:
    """A recovery file found for a path: where, which editor instance wrote it (None: an
    editor before per-instance files), whether that editor still runs, when it was written."""

    path: Path
    instance: str | None
    alive: bool
    mtime: float


def recovery_files(path) -> list[Leftover]:
    """Every recovery file for ``path`` (next to it and in the cache), newest first."""
    path = Path(path).expanduser().absolute()
    found = []
    for folder, stem in ((path.parent, path.name), (_cache_dir(), _cache_stem(path))):
        try:
            names = [p for p in folder.glob(f"{_glob_escape(stem)}*{RECOVERY_SUFFIX}")]
        except OSError:
            continue
        for p in names:
            middle = p.name[len(stem):-len(RECOVERY_SUFFIX)]
            if middle and not middle.startswith("."):
                continue  # another file whose name starts like this one
            instance = middle[1:] or None
            if instance is not None and not is_instance(instance):
                continue  # the recovery file of another file (``t.glb.bak``)
            try:
                mtime = p.stat().st_mtime
            except OSError:
                continue
            alive = instance is not None and instance_alive(instance)
            found.append(Leftover(p, instance, alive, mtime))
    return sorted(found, key=lambda r: -r.mtime)


def _glob_escape(name: str) -> str:
    return "".join(f"[{c}]" if c in "*?[]" else c for c in name)


def recovery_for(path) -> Path | None:
    """The newest recovery file a crashed (or killed) editor left for ``path``, or None
    (recovery files of editors that still run are not leftovers)."""
    for r in recovery_files(path):
        if not r.alive:
            return r.path
    return None


def discard_recovery_for(path) -> list[Path]:
    """Remove the recovery files crashed editors left for ``path`` (the user declined to
    restore them); returns those removed.  Those of running editors stay."""
    removed = []
    for r in recovery_files(path):
        if not r.alive:
            _unlink(r.path)
            removed.append(r.path)
    return removed


def clean_stale_temporaries(path) -> list[Path]:
    """Remove the temporary files editors killed during a write left next to ``path`` (and
    next to its recovery files): only the editor's own (named with its instance), only those
    whose editor no longer runs.  Returns those removed."""
    path = Path(path).expanduser().absolute()
    removed = []
    for folder, stem in ((path.parent, path.name), (_cache_dir(), _cache_stem(path))):
        try:
            names = list(folder.glob(f".{_glob_escape(stem)}*{TMP_SUFFIX}"))
        except OSError:
            continue
        for p in names:
            instance = p.name[:-len(TMP_SUFFIX)].rsplit(".", 1)[-1]
            if is_instance(instance) and not instance_alive(instance):
                _unlink(p)
                removed.append(p)
    return removed


def _unlink(path: Path) -> None:
    try:
        path.unlink()
    except OSError:
        pass

