"""The package's shape: the library apart from the paper reproductions and the references, no import circle,
imports at the tops of the files, one set of files per registry row, and the registry behind ``flexctl``."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

import flexctl
from flexctl import _core

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "python" / "flexctl"
#: The sides the library must not reach: the references and the reproductions (and the demos' old home).
APART = ("flexctl.reference", "flexctl.papers", "flexctl.demos")


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}
#: Every importable flexctl module: the sources and the compiled core.
IMPORTABLE = set(MODULES) | {"flexctl._core"}


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _targets(module: str, node: ast.Import | ast.ImportFrom) -> list[str]:
    """The flexctl modules an import statement of ``module`` loads (a name imported from a package is the
    submodule when there is one, else the package)."""
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    else:
        if node.level:
            base = module.split(".") if _is_package(module) else module.split(".")[:-1]
            base = base[: len(base) - (node.level - 1)]
            pkg = ".".join(base + ([node.module] if node.module else []))
        else:
            pkg = node.module or ""
        names = [f"{pkg}.{a.name}" if f"{pkg}.{a.name}" in IMPORTABLE else pkg for a in node.names]
    return [n for n in names if n == "flexctl" or n.startswith("flexctl.")]


def _type_checking(node: ast.stmt) -> bool:
    return isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)


def _top_level_imports(tree: ast.Module) -> list[ast.Import | ast.ImportFrom]:
    return [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]


def _all_imports(tree: ast.AST) -> list[ast.Import | ast.ImportFrom]:
    return [n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))]


TREES = {name: ast.parse(path.read_text(encoding="utf-8"), str(path)) for name, path in MODULES.items()}


def _library(name: str) -> bool:
    return name != "flexctl.__main__" and not any(name == a or name.startswith(a + ".") for a in APART)


def test_the_walk_sees_the_package():
    # the walk would pass vacuously on an empty or misread tree
    for name in ("flexctl", "flexctl.shaping", "flexctl.hysteresis", "flexctl.reference", "flexctl.papers.stm",
                 "flexctl.papers.demos", "flexctl.papers.plants.pzt", "flexctl.__main__"):
        assert name in MODULES, name
    assert "flexctl.papers.stm" in _targets("flexctl.papers.demos.stm_scan", ast.parse("from .. import stm").body[0])
    assert _targets("flexctl.papers.plants.pzt", ast.parse("from ...interop import x").body[0]) == ["flexctl.interop"]
    assert _targets("flexctl.reference", ast.parse("from .. import _core").body[0]) == ["flexctl._core"]


def test_the_library_imports_neither_the_references_nor_the_reproductions():
    found = []
    for name, tree in TREES.items():
        if not _library(name):
            continue
        for node in _all_imports(tree):
            for target in _targets(name, node):
                if not _library(target) and target != "flexctl.__main__":
                    found.append(f"{name}:{node.lineno} imports {target}")
    assert found == []


def test_only_the_command_line_reaches_the_reproductions_and_lazily():
    """``python -m flexctl demo`` is the one way in from the library's side, inside its dispatch."""
    top = [t for n in _top_level_imports(TREES["flexctl.__main__"]) for t in _targets("flexctl.__main__", n)]
    assert not [t for t in top if t.startswith("flexctl.papers")]
    lazy = [t for n in _all_imports(TREES["flexctl.__main__"]) for t in _targets("flexctl.__main__", n)]
    assert "flexctl.papers.demos" in lazy


def test_imports_sit_at_the_top_of_every_file():
    late = []
    for name, tree in TREES.items():
        seen_code = False
        for node in tree.body:
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                if seen_code:
                    late.append(f"{name}:{node.lineno}")
            elif isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and not seen_code:
                continue  # the module docstring
            elif not _type_checking(node):
                seen_code = True
    assert late == []


def test_no_import_cycle():
    graph = {name: sorted({t for n in _top_level_imports(tree) for t in _targets(name, n)} - {name})
             for name, tree in TREES.items()}
    assert graph["flexctl.shaping"]  # the graph has edges: shaping gathers the design tools
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    cycles = []

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in graph.get(node, []):
            if state.get(nxt) == 1:
                cycles.append(" -> ".join(path[path.index(nxt):] + [node, nxt]) if nxt in path else f"{node} -> {nxt}")
            elif nxt not in state:
                visit(nxt, path + [node])
        state[node] = 2

    for name in graph:
        if name not in state:
            visit(name, [])
    assert cycles == []


def test_every_registry_row_has_its_files():
    missing = []
    for stem, cls in _core.CONTROLLERS:
        for rel in (f"cpp/include/flexctl/{stem}.hpp", f"python/bindings/{stem}.cpp",
                    f"python/flexctl/reference/{stem}.py", f"cpp/tests/test_{stem}.cpp",
                    f"tests/test_{stem}_core.py", f"tests/test_{stem}_reference.py"):
            if not (ROOT / rel).is_file():
                missing.append(rel)
    assert missing == []


def test_every_registry_row_has_its_reference_class():
    from flexctl import reference

    for stem, cls in _core.CONTROLLERS:
        assert (PACKAGE / "reference" / f"{stem}.py").is_file(), stem
        ref = getattr(reference, cls.__name__)
        assert ref.__name__ == cls.__name__
        assert ref.__module__ == f"flexctl.reference.{stem}"
    assert sorted(reference.__all__) == sorted(cls.__name__ for _, cls in _core.CONTROLLERS)


def test_flexctl_exports_and_documents_every_controller():
    doc = flexctl.__doc__
    for _, cls in _core.CONTROLLERS:
        assert cls.__name__ in flexctl.__all__
        assert getattr(flexctl, cls.__name__) is cls
        assert re.search(rf"``{cls.__name__}``: ", doc), f"{cls.__name__} not described in flexctl's docstring"
    for name in flexctl.__all__:
        assert hasattr(flexctl, name), name
    assert flexctl.Status is _core.Status and flexctl.Result is _core.Result


def test_no_hand_kept_lists_of_names():
    for name, path in MODULES.items():
        text = path.read_text(encoding="utf-8")
        assert "_CORE_NAMES" not in text, name
        assert not re.search(r"^__all__ \+=", text, re.M), name
