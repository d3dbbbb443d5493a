"""The layering rules of docs/architecture.md, checked on the source itself.

1. Libraries (every package of `preempt` but `stages`, `report` and `cli`) never import
   `preempt.stages`, `preempt.report` or `preempt.cli`.
2. Imports sit at module top (`cli.py` and the makespan calculator import lazily, so
   `preempt --help` and `preempt makespan preemptive ...` are fast).
3. A DVC stage's code dependencies cover the import closure of its stage module: editing
   any module a stage runs re-runs the stage.

Each check is a function of a source tree, and each is also run on a small synthetic tree
that breaks its rule, so a check that cannot fail would fail here.
"""

from __future__ import annotations

import ast
import re
import shlex
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import pytest
import yaml

from preempt.imports import closure, import_graph, package_modules
from preempt.paths import PROJECT_ROOT

#: packages above the libraries; nothing in a library may import them
TOP_LAYERS = ("preempt.stages", "preempt.report", "preempt.cli")
#: the dispatcher every stage passes through; it holds no stage logic (see cli.py)
DISPATCH = "preempt.cli"
# Modules allowed deferred imports, each for start-up time: the command dispatcher; the Ray
# launcher, which Hydra's plugin scan imports on every start (Ray takes seconds); the
# makespan calculator, which answers at once (SymPy, SciPy, pandas, Hydra where used); and
# `preempt threshold`, which draws (matplotlib) only with --plot.
LAZY_IMPORTERS = {
    DISPATCH,
    "hydra_plugins.preempt_ray_launcher.ray_launcher",
    "preempt.stages.makespan",
    "preempt.stages._makespan_calc",
    "preempt.stages.threshold",
}


def preempt_imports(src: Path) -> dict[str, set[str]]:
    """Module -> the `preempt` modules it imports (the graph the figure stages use too)."""
    return import_graph(package_modules(src))


def layering_violations(src: Path) -> list[str]:
    """`library imports top-layer` for each library module that imports a top layer."""
    bad = []
    for name, deps in preempt_imports(src).items():
        if name.startswith(TOP_LAYERS):
            continue
        top = {d for d in deps if d.startswith(TOP_LAYERS)}
        # `from preempt.stages import a` names both; report the module, not its package
        top -= {d for d in top if any(o.startswith(d + ".") for o in top)}
        bad += [f"{name} imports {d}" for d in sorted(top)]
    return bad


def _top_level_ok(node: ast.stmt) -> bool:
    """Statements whose imports count as module top: bare, or under try / TYPE_CHECKING."""
    return isinstance(node, ast.Import | ast.ImportFrom | ast.Try | ast.If)


def nested_imports(src: Path) -> list[str]:
    """`module:line` for each import that is not at module top (LAZY_IMPORTERS excepted)."""
    bad = []
    for name, path in package_modules(src).items():
        if name in LAZY_IMPORTERS:
            continue
        tree = ast.parse(path.read_text(), filename=str(path))
        top = {id(n) for n in tree.body if isinstance(n, ast.Import | ast.ImportFrom)}
        for block in (n for n in tree.body if isinstance(n, ast.Try | ast.If)):
            top |= {id(n) for n in ast.walk(block) if isinstance(n, ast.Import | ast.ImportFrom)}
        for node in ast.walk(tree):
            if isinstance(node, ast.Import | ast.ImportFrom) and id(node) not in top:
                bad.append(f"{name}:{node.lineno}")
    return bad


def _interpolate(text: str, params: Mapping[str, Any], item: Mapping[str, str]) -> str:
    """DVC's `${a.b}`, `${item}`, `${key}` and `${item.X}` substitution, enough for our
    dvc.yaml."""

    def value(match: re.Match[str]) -> str:
        key = match.group(1)
        if key in item:
            return item[key]
        node: Any = params
        for part in key.split("."):
            node = node[part]
        return str(node)

    return re.sub(r"\$\{([^}]+)\}", value, text)


def expand_stages(dvc_yaml: Path, params: Mapping[str, Any]) -> Iterator[tuple[str, str, list]]:
    """(stage name, command, deps) of every stage, `foreach` expanded."""
    for name, stage in yaml.safe_load(dvc_yaml.read_text())["stages"].items():
        if "foreach" not in stage:
            yield name, stage["cmd"], list(stage.get("deps", []))
            continue
        items = stage["foreach"]
        if isinstance(items, str):
            items = _lookup(params, items.strip("${}"))
        for key, sub in _foreach(items):
            body = stage["do"]
            deps = [_interpolate(str(d), params, sub) for d in body.get("deps", [])]
            yield f"{name}@{key}", _interpolate(body["cmd"], params, sub), deps


def _foreach(items: list | dict) -> Iterator[tuple[str, dict[str, str]]]:
    """(key, substitutions) per item: a list's `${item}`, a dict's `${key}` and `${item.X}`."""
    if isinstance(items, dict):
        for key, fields in items.items():
            yield str(key), {"key": str(key), **{f"item.{k}": str(v) for k, v in fields.items()}}
    else:
        for item in items:
            yield str(item), {"item": str(item), "key": str(item)}


def _lookup(params: Mapping[str, Any], key: str) -> Any:
    node: Any = params
    for part in key.split("."):
        node = node[part]
    return node


def stage_module(cmd: str, commands: Mapping[str, str]) -> str | None:
    """The module behind `preempt COMMAND ...`, or None for another program."""
    words = shlex.split(cmd)
    if len(words) < 2 or words[0] != "preempt":
        return None
    return commands.get(words[1])


def missing_deps(root: Path, commands: Mapping[str, str], params: Mapping[str, Any]) -> list[str]:
    """`stage: file` for each module a stage imports that its deps do not cover."""
    src = root / "src"
    graph = preempt_imports(src)
    files = package_modules(src)
    bad = []
    for stage, cmd, deps in expand_stages(root / "dvc.yaml", params):
        module = stage_module(cmd, commands)
        if module is None:
            continue
        paths = [str(d).rstrip("/") for d in deps]
        for name in sorted(closure(graph, [module]) - {DISPATCH}):
            rel = files[name].relative_to(root).as_posix()
            if not any(rel == d or rel.startswith(d + "/") for d in paths):
                bad.append(f"{stage}: {rel}")
    return bad


# ---- the rules on the project ------------------------------------------------------


def _project_commands() -> dict[str, str]:
    from preempt.cli import COMMANDS

    return {name: f"preempt.stages.{name}" for name in COMMANDS}


def test_libraries_never_import_stages_report_or_cli() -> None:
    assert layering_violations(PROJECT_ROOT / "src") == []


def test_imports_are_at_module_top() -> None:
    assert nested_imports(PROJECT_ROOT / "src") == []


def test_every_stage_depends_on_the_code_it_runs() -> None:
    params = yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())
    assert missing_deps(PROJECT_ROOT, _project_commands(), params) == []


def test_every_stage_runs_its_own_module() -> None:
    """Stage name = module name = command: `preempt NAME` runs preempt.stages.NAME."""
    params = yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())
    commands = _project_commands()
    for stage, cmd, _deps in expand_stages(PROJECT_ROOT / "dvc.yaml", params):
        words = shlex.split(cmd)
        base = stage.split("@")[0]
        if words[1:3] == ["figure", stage]:  # a figure's stage is named after it (decision 0003)
            base = "figure"
        assert words[:2] == ["preempt", base], f"{stage}: runs {' '.join(words[:2])}"
        assert commands[base] == f"preempt.stages.{base}", stage


# ---- the checks on trees that break them -------------------------------------------


def _tree(root: Path, files: Mapping[str, str]) -> Path:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


BROKEN = {
    "src/preempt/__init__.py": "",
    "src/preempt/cli.py": "def main():\n    import preempt.stages.a\n",
    "src/preempt/lib/__init__.py": "",
    "src/preempt/lib/core.py": "X = 1\n",
    "src/preempt/lib/helper.py": "from preempt.lib import core\n",
    "src/preempt/lib/bad.py": "def f():\n    from ..stages import a\n    return a\n",
    "src/preempt/stages/__init__.py": "",
    "src/preempt/stages/a.py": "from preempt.lib import helper\n",
    "dvc.yaml": "stages:\n  a:\n    cmd: preempt a --out ${paths.out}\n"
    "    deps: [src/preempt/stages/a.py, src/preempt/lib/core.py]\n",
}


def test_the_layering_check_fails_on_a_library_importing_a_stage(tmp_path: Path) -> None:
    src = _tree(tmp_path, BROKEN) / "src"
    assert layering_violations(src) == ["preempt.lib.bad imports preempt.stages.a"]


def test_the_top_import_check_fails_on_a_function_level_import(tmp_path: Path) -> None:
    src = _tree(tmp_path, BROKEN) / "src"
    assert nested_imports(src) == ["preempt.lib.bad:2"]


def test_the_dependency_check_fails_on_a_missed_module(tmp_path: Path) -> None:
    root = _tree(tmp_path, BROKEN)
    missing = missing_deps(root, {"a": "preempt.stages.a"}, {"paths": {"out": "x"}})
    assert missing == [
        "a: src/preempt/__init__.py",
        "a: src/preempt/lib/__init__.py",
        "a: src/preempt/lib/helper.py",
        "a: src/preempt/stages/__init__.py",
    ]


@pytest.mark.parametrize("dep", ["src/preempt", "src/preempt/"])
def test_a_folder_dependency_covers_its_modules(tmp_path: Path, dep: str) -> None:
    files = dict(BROKEN)
    files["dvc.yaml"] = f"stages:\n  a:\n    cmd: preempt a\n    deps: [{dep}]\n"
    root = _tree(tmp_path, files)
    assert missing_deps(root, {"a": "preempt.stages.a"}, {}) == []


def _test_module_imports(root: Path) -> list[str]:
    """`file: module` for each import of one test module by another (`tests.` or a
    `test_*` module): what the suite shares lives in tests/builders.py."""
    found = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for name in names:
                if (
                    name == "tests"
                    or name.startswith("tests.")
                    or name.split(".")[-1].startswith("test_")
                ):
                    found.append(f"{path.relative_to(root)}: {name}")
    return found


def test_test_modules_never_import_each_other() -> None:
    """`pytest` as installed (no project root on sys.path) cannot import `tests.x`, and a
    fixture shared through another test module runs that module's tests' imports too."""
    assert _test_module_imports(PROJECT_ROOT / "tests") == []


def test_the_test_import_check_fails_on_one(tmp_path: Path) -> None:
    (tmp_path / "test_a.py").write_text("from tests.report.test_b import helper\n")
    assert _test_module_imports(tmp_path) == ["test_a.py: tests.report.test_b"]
