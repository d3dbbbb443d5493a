"""The static import graph of the `preempt` package, read from its source (no import runs).

Why: a stage's code dependencies are the modules it imports, directly or not, so the
architecture test checks every stage's deps in dvc.yaml against this graph, and the
layering rules on it. `from a import b` counts as importing `a` and, where it is a
module, `a.b`; relative imports are resolved; a module reached also brings in the
`__init__` of each package above it (Python runs them first).
"""

from __future__ import annotations

import ast
from collections.abc import Iterable, Mapping
from pathlib import Path


def package_modules(src: Path) -> dict[str, Path]:
    """Every module under `src` (the folder holding `preempt/`), by dotted name."""
    found = {}
    for path in sorted(src.rglob("*.py")):
        parts = list(path.relative_to(src).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        found[".".join(parts)] = path
    return found


def _imported(tree: ast.Module, name: str, is_package: bool) -> Iterable[str]:
    """Modules an import statement names; `from a import b` names a and a.b."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = name.split(".") if is_package else name.split(".")[:-1]
            parts = base[: len(base) - node.level + 1] if node.level else []
            module = ".".join([*parts, node.module] if node.module else parts)
            yield module
            yield from (f"{module}.{alias.name}" for alias in node.names)


def import_graph(modules: Mapping[str, Path]) -> dict[str, set[str]]:
    """Module -> the modules of `modules` it imports (statically, anywhere in its body)."""
    graph = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(), filename=str(path))
        found = set(_imported(tree, name, path.name == "__init__.py"))
        graph[name] = {m for m in found if m in modules and m != name}
    return graph


def closure(graph: Mapping[str, set[str]], start: Iterable[str]) -> set[str]:
    """`start`, every module they reach and the packages above each."""
    seen: set[str] = set()
    todo = list(start)
    while todo:
        name = todo.pop()
        if name in seen or name not in graph:
            continue
        seen.add(name)
        parts = name.split(".")
        todo += [".".join(parts[:i]) for i in range(1, len(parts))]
        todo += graph[name]
    return seen
