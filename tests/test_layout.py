"""The package's layout: every module imports alone, imports go one way, modules stay small.

The import graph is read from the source with :mod:`ast`: every ``import`` of a
``lagbang`` module, at module level or inside a function, is an edge (a lazy import
that dodges a cycle at import time is a cycle still). Imports under
``if TYPE_CHECKING:`` run no code and are not edges. ``from .pkg import name`` is an
edge to ``pkg.name`` when that is a module, else to ``pkg`` (its ``__init__``).
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "lagbang"
#: Most lines a module may have (STYLE.md: files under ~400 lines).
MAX_LINES = 400
#: Modules allowed more than MAX_LINES, with the reason: each is being changed elsewhere.
LONG_MODULES: dict[str, str] = {}
#: Edges allowed to close a cycle, with the reason.
CYCLE_EXEMPTIONS: dict[tuple[str, str], str] = {}


def module_name(path: Path) -> str:
    """``lagbang.a.b`` of ``lagbang/a/b.py`` (``lagbang.a`` of ``lagbang/a/__init__.py``)."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def _runtime_nodes(tree: ast.Module) -> Iterator[ast.Import | ast.ImportFrom]:
    """Every import statement outside ``if TYPE_CHECKING:`` blocks."""
    stack: list[ast.AST] = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            stack.extend(node.orelse)
            continue
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node
        stack.extend(ast.iter_child_nodes(node))


def imported_modules(name: str) -> set[str]:
    """The ``lagbang`` modules that module ``name`` imports (at run time)."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in _runtime_nodes(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        else:
            base = package.split(".")
            if node.level:
                base = base[: len(base) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            targets = [
                f"{source}.{alias.name}" if f"{source}.{alias.name}" in MODULES else source
                for alias in node.names
            ]
        found.update(t for t in targets if t in MODULES and t != name)
    return found


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as ``[a, b, ..., a]``, or None."""
    state: dict[str, int] = {}  # 1: on the path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state and (found := visit(nxt)) is not None:
                return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)) is not None:
            return found
    return None


def module_graph() -> dict[str, set[str]]:
    """Module -> modules it imports, without the exempted edges and the root ``lagbang``
    (whose ``__init__`` re-exports the public API and imports everything)."""
    graph = {}
    for name in MODULES:
        if name == "lagbang":
            continue
        graph[name] = {
            target
            for target in imported_modules(name)
            if target != "lagbang" and (name, target) not in CYCLE_EXEMPTIONS
        }
    return graph


def part(name: str) -> str:
    """The part of the package a module belongs to: its subpackage, or the module itself
    for a module directly under ``lagbang/``."""
    parts = name.split(".")
    if len(parts) > 2 or MODULES[name].name == "__init__.py":
        return ".".join(parts[:2])
    return name


def test_the_graph_reader_sees_lazy_and_relative_imports() -> None:
    """The reader finds a function-level relative import and a ``from pkg import module``."""
    assert "lagbang.bounded.search" in imported_modules("lagbang.plans.planner")  # in a function
    assert "lagbang.robot.model" in imported_modules("lagbang.robot")  # from .model import
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_the_modules_import_each_other_one_way() -> None:
    cycle = _cycle(module_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_the_subpackages_import_each_other_one_way() -> None:
    parts: dict[str, set[str]] = {}
    for name, targets in module_graph().items():
        parts.setdefault(part(name), set()).update(
            part(t) for t in targets if part(t) != part(name)
        )
    cycle = _cycle(parts)
    assert cycle is None, "import cycle between parts: " + " -> ".join(cycle or [])


def test_every_exemption_is_still_an_edge() -> None:
    for source, target in CYCLE_EXEMPTIONS:
        assert target in imported_modules(source), (source, target)


def test_no_module_is_long() -> None:
    long = {
        name: n
        for name, path in MODULES.items()
        if (n := len(path.read_text().splitlines())) > MAX_LINES and name not in LONG_MODULES
    }
    assert not long, f"modules over {MAX_LINES} lines: {long}"
    short = [
        name for name in LONG_MODULES if len(MODULES[name].read_text().splitlines()) <= MAX_LINES
    ]
    assert not short, f"exempted but no longer long (drop them from LONG_MODULES): {short}"


#: Third-party modules loaded once before the forks (they are not what is tested).
PRELOADED = ("numpy", "scipy.integrate", "scipy.linalg", "scipy.optimize", "pinocchio")

#: Run in a fresh interpreter: no ``lagbang`` module loaded; then each module is
#: imported in a forked child of it, alone, and the failures are printed.
_IMPORT_EACH = """
import importlib, os, sys, traceback
for name in PRELOADED:
    importlib.import_module(name)
assert not any(m.split(".")[0] == "lagbang" for m in sys.modules)
failed = []
for name in sys.argv[1:]:
    read, write = os.pipe()
    child = os.fork()
    if child == 0:
        os.close(read)
        try:
            importlib.import_module(name)
        except BaseException:
            os.write(write, traceback.format_exc().encode())
            os._exit(1)
        os._exit(0)
    os.close(write)
    with os.fdopen(read) as stream:
        error = stream.read()
    if os.waitpid(child, 0)[1]:
        failed.append(name + ": " + (error or "crashed"))
print("\\n".join(failed))
sys.exit(1 if failed else 0)
"""


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")
def test_every_module_imports_alone() -> None:
    """Each module imported first, in a process where no other lagbang module is loaded
    (so no import order hides a cycle or a missing import)."""
    script = f"PRELOADED = {PRELOADED!r}\n" + _IMPORT_EACH
    names = [name for name in MODULES if name != "lagbang.__main__"]
    result = subprocess.run(
        [sys.executable, "-c", script, *names], capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stdout + result.stderr
