"""The phoneme inventory: eSpeak NG mnemonics -> visual classes and phonetic features.

Data: ``olga/speech/tables/phonemes.tsv`` (one row per mnemonic; see its header and
``docs/speech.md``).  Lookup strips stress marks (``' , = %``) and cuts the mnemonic at ``/``
(variant suffix).  A mnemonic not in the table never fails: it falls back on the longest listed
prefix (``t.`` -> ``t``, ``E-`` -> ``E``), else on a generic ``vowel`` or ``consonant`` class
chosen from its first character, with **one** :class:`PhonemeWarning` per mnemonic per process.
"""

from __future__ import annotations

import threading
import warnings
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

TABLES = Path(__file__).resolve().parent / "tables"
STRESS = "'\",=%"
#: first characters of eSpeak vowel mnemonics (Kirshenbaum-style)
VOWEL_START = set("aeiouy@0123456789AEIOUVYW{&")


class PhonemeWarning(UserWarning):
    """A mnemonic that the inventory does not list (handled by a fallback)."""


@dataclass(frozen=True)
class Phoneme:
    """``classes``: one target class, or several for a diphthong (sub-targets in order)."""

    name: str
    classes: tuple[str, ...]
    kind: str  # vowel | consonant | pause | modifier
    features: dict
    listed: bool = True  # False when found by a fallback

    @property
    def is_diphthong(self) -> bool:
        return len(self.classes) > 1


def _read_tsv(path: Path) -> list[list[str]]:
    rows = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.strip() and not line.startswith("#"):
            rows.append(line.split("\t"))
    return rows


@lru_cache(maxsize=1)
def inventory() -> dict[str, Phoneme]:
    path = TABLES / "phonemes.tsv"
    out = {}
    names = ["place", "manner", "voiced", "height", "backness", "rounded", "lang", "example"]
    for row in _read_tsv(path):
        if len(row) < 3:
            continue
        name, cls, kind, *rest = row
        feats = {k: v for k, v in zip(names, rest, strict=False)
                 if v != "-" and k not in ("lang", "example")}
        out[name] = Phoneme(name, tuple(cls.split("+")), kind, feats)
    return out


def clean(mnemonic: str) -> str:
    """Strip stress marks and cut the ``/`` variant suffix: ``"'A:/2"`` -> ``"A:"``."""
    name = mnemonic.strip().lstrip(STRESS).replace("'", "").replace(",", "")
    return name.split("/", 1)[0] or "_"


_warned: set[str] = set()
_warned_lock = threading.Lock()


def _warn_once(name: str, message: str) -> None:
    with _warned_lock:
        if name in _warned:
            return
        _warned.add(name)
    warnings.warn(message, PhonemeWarning, stacklevel=3)


@lru_cache(maxsize=4096)
def _lookup(name: str) -> Phoneme:
    inv = inventory()
    if name in inv:
        return inv[name]
    if name.startswith("_"):
        return Phoneme(name, ("pause",), "pause", {}, listed=False)
    for cut in range(len(name) - 1, 0, -1):
        if name[:cut] in inv:
            base = inv[name[:cut]]
            _warn_once(name, f"eSpeak phoneme {name!r} is not in the inventory: using {base.name!r} "
                             f"(class {'+'.join(base.classes)})")
            return Phoneme(name, base.classes, base.kind, dict(base.features, like=base.name),
                           listed=False)
    kind = "vowel" if name[0] in VOWEL_START else "consonant"
    _warn_once(name, f"eSpeak phoneme {name!r} is not in the inventory: using the generic "
                     f"{kind} class")
    return Phoneme(name, (kind,), kind, {}, listed=False)


@lru_cache(maxsize=8192)
def lookup(mnemonic: str) -> Phoneme:
    """The inventory entry for an eSpeak mnemonic (with stress marks or ``/`` variant)."""
    return _lookup(clean(mnemonic))
