"""Check that requirements.lock covers pyproject.toml, or show what moved between two locks.

    python tools/lockcheck.py requirements.lock pyproject.toml
        every dependency and every extra of pyproject.toml has exactly one pin in the lock for
        each supported Python (3.10 ... 3.14 on Linux), inside the range pyproject.toml allows;
        else it names the package and says to run `make lock`.  Exit 1 on a problem.
    python tools/lockcheck.py --diff OLD NEW
        the pins that differ for the running Python, "name: old -> new".

Runs with nothing but the standard library and pip (a fresh venv), so `make setup` can call it
before anything is installed.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

try:
    from packaging.markers import Marker
    from packaging.requirements import Requirement
    from packaging.specifiers import SpecifierSet
    from packaging.utils import canonicalize_name
    from packaging.version import Version
except ImportError:  # a fresh venv: pip's own copy
    from pip._vendor.packaging.markers import Marker
    from pip._vendor.packaging.requirements import Requirement
    from pip._vendor.packaging.specifiers import SpecifierSet
    from pip._vendor.packaging.utils import canonicalize_name
    from pip._vendor.packaging.version import Version

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    try:
        import tomli as tomllib
    except ImportError:
        from pip._vendor import tomli as tomllib

PYTHONS = ["3.10", "3.11", "3.12", "3.13", "3.14"]
PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)(?:\[[^\]]*\])?==([^\s;\\]+)\s*(?:;\s*([^\\]+?))?\s*\\?\s*$")


def pins(path: Path) -> list[tuple[str, str, str | None]]:
    """``(name, version, marker or None)`` of each ``name==version`` line."""
    out = []
    for line in path.read_text().splitlines():
        m = PIN.match(line.strip())
        if m:
            out.append((canonicalize_name(m.group(1)), m.group(2), m.group(3)))
    return out


def environment(python: str) -> dict[str, str]:
    return {"python_version": python, "python_full_version": f"{python}.0",
            "implementation_name": "cpython", "platform_python_implementation": "CPython",
            "sys_platform": "linux", "platform_system": "Linux", "os_name": "posix",
            "platform_machine": "x86_64", "extra": ""}


def requirements(pyproject: Path) -> list[tuple[str, Requirement]]:
    """``(where, requirement)`` of the dependencies and every extra."""
    project = tomllib.loads(pyproject.read_text())["project"]
    out = [("dependencies", Requirement(r)) for r in project.get("dependencies", [])]
    for extra, reqs in project.get("optional-dependencies", {}).items():
        out += [(f"extra '{extra}'", Requirement(r)) for r in reqs]
    return out


def check(lock: Path, pyproject: Path) -> list[str]:
    locked = pins(lock)
    name = canonicalize_name(tomllib.loads(pyproject.read_text())["project"]["name"])
    problems = []
    for python in PYTHONS:
        env = environment(python)
        for where, req in requirements(pyproject):
            rname = canonicalize_name(req.name)
            if rname == name:  # olga[dev] style self-references
                continue
            if req.marker is not None and not req.marker.evaluate(env):
                continue
            found = [v for n, v, m in locked if n == rname and (m is None or Marker(m).evaluate(env))]
            if len(found) != 1:
                problems.append(f"{req.name} ({where}, Python {python}): "
                                f"{'no pin' if not found else f'{len(found)} pins'} in {lock.name}")
            elif not SpecifierSet(str(req.specifier)).contains(Version(found[0]), prereleases=True):
                problems.append(f"{req.name} ({where}, Python {python}): {lock.name} pins "
                                f"{found[0]}, outside {req.specifier}")
    return sorted(set(problems))


def diff(old: Path, new: Path) -> list[str]:
    """The pins that differ for the running Python (a universal lock's other Pythons' pins are
    left out, so a lock compares with a plain requirements file)."""
    def versions(path):
        got: dict[str, set[str]] = {}
        for n, v, m in pins(path):
            if m is None or Marker(m).evaluate():
                got.setdefault(n, set()).add(v)
        return {n: ", ".join(sorted(vs, key=Version)) for n, vs in got.items()}

    a, b = versions(old), versions(new)
    lines = []
    for n in sorted(set(a) | set(b)):
        if a.get(n) != b.get(n):
            lines.append(f"{n}: {a.get(n, '(none)')} -> {b.get(n, '(none)')}")
    return lines


def main(argv: list[str]) -> int:
    if argv[:1] == ["--diff"] and len(argv) == 3:
        lines = diff(Path(argv[1]), Path(argv[2]))
        here = ".".join(map(str, sys.version_info[:2]))
        print("\n".join(lines) if lines else f"no version differs (Python {here})")
        return 0
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    lock, pyproject = Path(argv[0]), Path(argv[1])
    if not lock.exists():
        print(f"lockcheck: no {lock}; run `make lock`", file=sys.stderr)
        return 1
    problems = check(lock, pyproject)
    for p in problems:
        print(f"lockcheck: {p}", file=sys.stderr)
    if problems:
        print(f"lockcheck: {lock} does not match {pyproject}: run `make lock` and commit both",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
