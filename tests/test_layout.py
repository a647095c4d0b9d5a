"""The package layout, checked with ``ast`` over ``src/exgrasp`` (issue 10).

* no module imports a ``_private`` name from another module (``from m import _x``,
  or ``m._x`` on a module bound by an import);
* no import cycle, counting every import wherever it stands (function-level
  imports included);
* data flows one way: a module imports only from its own layer or the layers
  below it (:data:`LAYERS`);
* tests mirror the tree: every module ``exgrasp/a/b.py`` has its own
  ``tests/a/test_b.py``.
"""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "exgrasp"

# Rank of each top-level part of the package: an import may go to the same rank or lower.
LAYERS = {
    "": 0,  # exgrasp/__init__.py: __version__ and a lazy facade (importlib), no static imports
    "errors": 0, "tol": 0,
    "core": 1,
    "mesh": 2, "planar": 2,
    "formats": 3,
    "regions": 4,
    "pictures": 5, "sim": 5, "hands": 5,
    "apps": 6,
    "cli": 7, "io": 7,
}


@dataclass(frozen=True)
class Import:
    """One import statement's effect: ``target`` module, the names taken from it."""

    source: str
    target: str
    names: tuple[str, ...]
    line: int


def module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def all_modules(root: Path = PACKAGE) -> dict[str, Path]:
    return {module_name(p): p for p in sorted(root.rglob("*.py"))}


def _absolute(current: str, is_package: bool, level: int, module: str | None) -> str:
    base = current.split(".")
    if not is_package:
        base = base[:-1]
    if level > 1:
        base = base[: len(base) - (level - 1)]
    return ".".join(base + ([module] if module else []))


def imports_of(name: str, path: Path, modules: dict[str, Path]) -> tuple[list[Import], ast.Module]:
    """Every exgrasp import in the module, wherever it stands (top level or in a function)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    is_package = path.name == "__init__.py"
    found: list[Import] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            target = (_absolute(name, is_package, node.level, node.module) if node.level
                      else node.module or "")
            if target != "exgrasp" and not target.startswith("exgrasp."):
                continue
            plain = []
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                if sub in modules:  # ``from package import module``
                    found.append(Import(name, sub, (), node.lineno))
                else:
                    plain.append(alias.name)
            if plain:
                found.append(Import(name, target, tuple(plain), node.lineno))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == "exgrasp" or alias.name.startswith("exgrasp."):
                    found.append(Import(name, alias.name, (), node.lineno))
    return found, tree


def _bound_modules(tree: ast.Module, name: str, is_package: bool, modules: dict[str, Path]) -> set[str]:
    """Local names bound to exgrasp modules (``import exgrasp.x as m``, ``from . import x``)."""
    bound = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("exgrasp"):
                    bound.add(alias.asname or alias.name.split(".")[0])
        elif isinstance(node, ast.ImportFrom):
            target = (_absolute(name, is_package, node.level, node.module) if node.level
                      else node.module or "")
            for alias in node.names:
                if f"{target}.{alias.name}" in modules:
                    bound.add(alias.asname or alias.name)
    return bound


def private_imports(root: Path = PACKAGE) -> list[str]:
    """``file:line: name`` for every private name one module takes from another."""
    modules = all_modules(root)
    bad = []
    for name, path in modules.items():
        found, tree = imports_of(name, path, modules)
        rel = path.relative_to(SRC)
        for imp in found:
            for n in imp.names:
                if n.startswith("_") and not (n.startswith("__") and n.endswith("__")):
                    bad.append(f"{rel}:{imp.line}: from {imp.target} import {n}")
        bound = _bound_modules(tree, name, path.name == "__init__.py", modules)
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in bound and node.attr.startswith("_")
                    and not (node.attr.startswith("__") and node.attr.endswith("__"))):
                bad.append(f"{rel}:{node.lineno}: {node.value.id}.{node.attr}")
    return bad


def import_graph(root: Path = PACKAGE) -> dict[str, set[str]]:
    modules = all_modules(root)
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for name, path in modules.items():
        for imp in imports_of(name, path, modules)[0]:
            target = imp.target
            while target not in modules and "." in target:  # ``import exgrasp.x.y`` of a missing y
                target = target.rsplit(".", 1)[0]
            if target != name:
                graph[name].add(target)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def layer_of(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def layer_violations(graph: dict[str, set[str]]) -> list[str]:
    bad = []
    for source, targets in sorted(graph.items()):
        for target in sorted(targets):
            s, t = layer_of(source), layer_of(target)
            if s not in LAYERS or t not in LAYERS:
                bad.append(f"{source} -> {target}: add {s if s not in LAYERS else t!r} to LAYERS")
            elif LAYERS[t] > LAYERS[s]:
                bad.append(f"{source} (layer {s}, rank {LAYERS[s]}) imports {target} "
                           f"(layer {t}, rank {LAYERS[t]})")
    return bad


# --------------------------------------------------------------------------- the checks on src/


def test_no_private_name_imported_across_modules() -> None:
    assert private_imports() == []


def test_no_import_cycle_including_function_level_imports() -> None:
    assert cycles(import_graph()) == []


def test_layers_import_only_downwards() -> None:
    assert layer_violations(import_graph()) == []


def test_core_imports_nothing_but_errors_and_tol() -> None:
    graph = import_graph()
    core = {m: sorted(t for t in ts if layer_of(t) not in ("core", "errors", "tol"))
            for m, ts in graph.items() if layer_of(m) == "core"}
    assert core and all(v == [] for v in core.values()), core


# --------------------------------------------------------------------- the checkers catch what they should


def _package(tmp_path: Path, files: dict[str, str]) -> Path:
    root = tmp_path / "exgrasp"
    for rel, text in {"__init__.py": "", **files}.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        if not (p.parent / "__init__.py").exists():
            (p.parent / "__init__.py").write_text("")
        p.write_text(text)
    return root


@pytest.fixture
def fake_src(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setattr(sys.modules[__name__], "SRC", tmp_path)
    return tmp_path


def test_private_checker_catches_from_import_and_attribute(fake_src: Path) -> None:
    root = _package(fake_src, {
        "core/a.py": "_x = 1\ny = 2\n",
        "core/b.py": "from .a import _x, y\n",
        "core/c.py": "def f():\n    from . import a\n    return a._x\n",
        "core/d.py": "import exgrasp.core.a as m\nm._x\n",
        "core/e.py": "from exgrasp import __version__\nfrom .a import y\n",
    })
    bad = private_imports(root)
    assert any("core/b.py:1: from exgrasp.core.a import _x" in b for b in bad)
    assert any("core/c.py:3: a._x" in b for b in bad)
    assert any("core/d.py:2: m._x" in b for b in bad)
    assert not any("core/e.py" in b for b in bad)
    assert len(bad) == 3


def test_cycle_checker_sees_function_level_imports(fake_src: Path) -> None:
    root = _package(fake_src, {
        "formats/a.py": "from ..planar import b\n",
        "planar/b.py": "def f():\n    from ..formats.a import g\n",
        "planar/c.py": "from .b import f\n",
    })
    graph = import_graph(root)
    assert cycles(graph) == [["exgrasp.formats.a", "exgrasp.planar.b"]]
    assert layer_violations(graph) == [
        "exgrasp.planar.b (layer planar, rank 2) imports exgrasp.formats.a (layer formats, rank 3)"]


def test_layer_checker_names_unknown_packages(fake_src: Path) -> None:
    root = _package(fake_src, {"gadgets/a.py": "from ..core import b\n", "core/b.py": ""})
    assert layer_violations(import_graph(root)) == [
        "exgrasp.gadgets.a -> exgrasp.core.b: add 'gadgets' to LAYERS"]


# --------------------------------------------------------------------------- tests mirror the tree

TESTS = Path(__file__).resolve().parent


def expected_test_file(module: str, tests: Path = TESTS) -> Path:
    """``exgrasp.a.b`` -> ``tests/a/test_b.py``; ``exgrasp.errors`` -> ``tests/test_errors.py``."""
    parts = module.split(".")[1:]
    return tests.joinpath(*parts[:-1], f"test_{parts[-1]}.py")


def modules_without_test_file(root: Path = PACKAGE, tests: Path = TESTS) -> list[str]:
    """Modules (``__init__`` and ``__main__`` aside) with no ``tests/<subpackage>/test_<module>.py``."""
    out = []
    for name, path in all_modules(root).items():
        if path.stem in ("__init__", "__main__"):
            continue
        if not expected_test_file(name, tests).is_file():
            out.append(f"{name}: no {expected_test_file(name, tests).relative_to(tests.parent)}")
    return out


def test_every_module_has_its_own_test_file() -> None:
    assert modules_without_test_file() == []


def test_test_file_checker_names_the_missing_file(fake_src: Path) -> None:
    root = _package(fake_src, {"core/hull.py": "", "tol.py": ""})
    tests = fake_src / "tests"
    (tests / "core").mkdir(parents=True)
    (tests / "core" / "test_hull.py").write_text("")
    assert modules_without_test_file(root, tests) == ["exgrasp.tol: no tests/test_tol.py"]
