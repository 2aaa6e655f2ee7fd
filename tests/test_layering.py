"""The import rules of docs/architecture.md ("which module may import which"), checked on the
source: every ``import`` statement of every module at any depth (lazy imports inside functions
count), except those under ``if TYPE_CHECKING:`` (annotations only)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: the entry points that may open the GUI (nothing in the core imports them): the command,
#: the greeting demo, `olga serve` (the main window) and the applications of olga/demos/
ENTRY_POINTS = {"olga.cli", "olga.demo", "olga.server.cli"}
APPLICATIONS = "olga.demos"


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for sub in node.body:
                skip.update(id(n) for n in ast.walk(sub))
    return skip


def imports_of(path: Path, root: Path = ROOT) -> list[tuple[int, str]]:
    """``(line, module)`` of every import in the file; ``from a import b`` gives ``a`` and
    ``a.b`` (b may be a module); relative imports are made absolute."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    skip = _type_checking_nodes(tree)
    name = module_name(path, root)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                pkg = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(pkg + ([base] if base else []))
            out.append((node.lineno, base))
            out += [(node.lineno, f"{base}.{a.name}") for a in node.names]
    return out


def under(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def violations(package: str, forbidden, *, exempt=lambda name: False, root: Path = ROOT):
    """``file:line: module imports X`` for every import of a ``forbidden`` module (or one under
    it) by a module of ``package`` (a dotted name: a package or one module)."""
    base = root.joinpath(*package.split("."))
    files = sorted(base.rglob("*.py")) if base.is_dir() else [base.with_suffix(".py")]
    bad = []
    for path in files:
        name = module_name(path, root)
        if exempt(name):
            continue
        for line, imported in imports_of(path, root):
            if any(under(imported, f) for f in forbidden):
                bad.append(f"{path.relative_to(root)}:{line}: {name} imports {imported}")
    return bad


GL = ["OpenGL", "pyopengltk"]
TK = ["tkinter", "_tkinter", "pyopengltk"]
MEDIA = ["av", "sounddevice"]
#: the data core: character data and its pure maths (docs/architecture.md, layer 1)
DATA_CORE = ["olga.blas", "olga.errors", "olga.fileio", "olga.maths", "olga.wav", "olga.paths", "olga.deform",
             "olga.geometry", "olga.character", "olga.build", "olga.charfile", "olga.subdivide"]
#: everything above the data core
ABOVE_DATA = ["olga.anim", "olga.session", "olga.speech", "olga.render", "olga.video",
              "olga.export", "olga.batch", "olga.evaluation", "olga.tclbridge", "olga.context", "olga.commands",
              "olga.toolkit", "olga.headless", "olga.tools", "olga.app", "olga.cli", "olga.demo",
              "editor"]


def test_the_core_never_imports_the_gui_or_the_editor():
    assert violations("olga", ["olga.app", "editor"],
                      exempt=lambda n: under(n, "olga.app") or n in ENTRY_POINTS
                      or under(n, APPLICATIONS)) == []


@pytest.mark.parametrize("module", DATA_CORE)
def test_the_data_core_imports_no_gl_tk_speech_or_anything_above_it(module):
    assert violations(module, GL + TK + MEDIA + ABOVE_DATA) == []


@pytest.mark.parametrize("package", ["olga.anim", "olga.session"])
def test_animation_and_the_session_import_no_gl_tk_speech_render_or_video(package):
    forbidden = GL + TK + MEDIA + ["olga.speech", "olga.render", "olga.video", "olga.export",
                                   "olga.commands", "olga.toolkit", "olga.headless", "olga.app"]
    assert violations(package, forbidden) == []


def test_speech_imports_no_gl_tk_rendering_or_video():
    assert violations("olga.speech", GL + TK + ["olga.render", "olga.video", "olga.app"]) == []


def test_only_the_render_package_imports_opengl():
    assert violations("olga", GL, exempt=lambda n: under(n, "olga.render")) == []
    assert violations("editor", GL) == []


def test_tk_is_imported_only_by_the_gui_the_interpreter_and_the_views():
    # the interpreter, and the headless loops that run its events (olga.headless, the server's)
    allowed = {"olga.tclbridge.interp", "olga.headless", "olga.server.host", "olga.render.tkview",
               "olga.render.bench", "olga.evaluation.present"}
    assert violations("olga", TK, exempt=lambda n: under(n, "olga.app") or under(n, APPLICATIONS)
                      or n in ENTRY_POINTS or n in allowed) == []


def test_video_imports_no_tk_and_no_gl_of_its_own():
    assert violations("olga.video", TK + GL) == []


def test_batches_import_no_tk_no_gl_and_no_gui():
    assert violations("olga.batch", TK + GL + ["olga.app", "editor"]) == []


def test_the_checker_sees_lazy_relative_and_from_imports(tmp_path):
    pkg = tmp_path / "olga" / "speech"
    pkg.mkdir(parents=True)
    (tmp_path / "olga" / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    from ..app import window\n")
    (pkg / "b.py").write_text("import olga.app.timeline\n")
    (pkg / "c.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                              "    from olga.app import window\n")
    found = violations("olga", ["olga.app"], root=tmp_path)
    assert found == ["olga/speech/a.py:2: olga.speech.a imports olga.app",
                     "olga/speech/a.py:2: olga.speech.a imports olga.app.window",
                     "olga/speech/b.py:1: olga.speech.b imports olga.app.timeline"]
