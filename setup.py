"""The build step that puts the data folders into the wheel (everything else is in pyproject.toml).

``[tool.olga.data]`` in pyproject.toml maps each top-level data folder of the checkout to the
glob patterns of its files that belong to the product.  ``build_py`` copies those files into the
wheel as ``olga/_data/<folder>/...`` (where ``olga.paths.data`` finds them), and ``egg_info`` adds
them to the source list (what ``sdist`` packs) so that a wheel built from the sdist has them too.  An editable
install copies nothing: ``olga.paths`` then reads the checkout's folders directly.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.command.egg_info import egg_info

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

HERE = Path(__file__).resolve().parent


def data_files() -> list[str]:
    """The shipped data files, as paths relative to the checkout (``characters/olga.glb``)."""
    with open(HERE / "pyproject.toml", "rb") as f:
        table = tomllib.load(f).get("tool", {}).get("olga", {}).get("data", {})
    files: set[str] = set()
    for folder, patterns in table.items():
        base = HERE / folder
        if not base.is_dir():
            raise SystemExit(f"pyproject.toml [tool.olga.data]: no folder {folder}/ in {HERE}")
        for pattern in patterns:
            found = [p for p in base.glob(pattern) if p.is_file() and "__pycache__" not in p.parts]
            if not found:
                raise SystemExit(f"pyproject.toml [tool.olga.data]: {folder}/{pattern} matches no file")
            files.update(p.relative_to(HERE).as_posix() for p in found)
    return sorted(files)


class BuildPyWithData(build_py):
    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return
        for rel in data_files():
            target = Path(self.build_lib) / "olga" / "_data" / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(HERE / rel, target)

    def get_outputs(self, include_bytecode=True):
        outputs = list(super().get_outputs(include_bytecode))
        if not getattr(self, "editable_mode", False):
            outputs += [str(Path(self.build_lib) / "olga" / "_data" / rel) for rel in data_files()]
        return outputs


class EggInfoWithData(egg_info):
    """The data files join the source list (SOURCES.txt), which is what the sdist packs."""

    def find_sources(self):
        super().find_sources()
        for rel in data_files():
            self.filelist.append(rel)


setup(cmdclass={"build_py": BuildPyWithData, "egg_info": EggInfoWithData})
