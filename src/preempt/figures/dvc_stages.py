"""dvc.yaml's figure stages, computed from the registry (decision 0003).

DVC's `foreach` repeats one template, but the figures differ in how many inputs and
params they have and in their outputs (`.dot` for Graphviz figures), so their stages
are written out, one per figure, from `preempt.figures.registry`: the command, the
inputs, the params, the outputs, and as code dependencies the static import closure of
`preempt.stages.figure` and of the figure's drawing module (every `preempt` module they
import, directly or not, with the packages' `__init__.py`). `preempt figure_stages`
writes them between two marker lines of dvc.yaml; a test fails when they differ.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from preempt.figures.registry import FIGURES, OUT_DIR, STYLE_PARAMS, Figure
from preempt.imports import closure, import_graph, package_modules

#: the dispatcher in front of every command: it holds no figure code (see preempt.cli)
DISPATCH = "preempt.cli"

#: the module every figure stage runs (`preempt figure NAME`)
STAGE_MODULE = "preempt.stages.figure"
BEGIN = (
    "  # ---- figure stages: generated from preempt.figures.registry by "
    "`preempt figure_stages` ----"
)
END = "  # ---- end of the generated figure stages ----"
WIDTH = 96


def stage(name: str, figure: Figure, code: list[str], formats: tuple[str, ...]) -> dict[str, Any]:
    """The dvc.yaml stage of one figure (a mapping as `yaml.safe_load` reads it back)."""
    words = ["preempt", "figure", name, "--out", f"{OUT_DIR}/{name}", "--params", "params.yaml"]
    for key, path in figure.inputs.items():
        words += ["--input", f"{key}={path}"]
    return {
        "cmd": " ".join(words),
        "deps": [*figure.inputs.values(), *code],
        "params": [STYLE_PARAMS, *figure.params],
        "outs": [
            {f"{OUT_DIR}/{name}.{suffix}": {"cache": False}} for suffix in figure.suffixes(formats)
        ],
    }


def figure_stages(root: Path, formats: tuple[str, ...]) -> dict[str, dict[str, Any]]:
    """Every figure's stage, in registry order; `root` holds `src/preempt`."""
    modules = package_modules(root / "src")
    graph = import_graph(modules)
    stages = {}
    for name, figure in FIGURES.items():
        reached = closure(graph, [STAGE_MODULE, figure.module_name]) - {DISPATCH}
        code = sorted(modules[m].relative_to(root).as_posix() for m in reached)
        stages[name] = stage(name, figure, code, formats)
    return stages


def _wrapped(cmd: str) -> list[str]:
    """`cmd: ...` folded over lines between options, as dvc.yaml writes long commands."""
    units: list[str] = []
    for word in cmd.split(" "):
        if units and units[-1].startswith("--") and " " not in units[-1]:
            units[-1] += " " + word  # an option and its value stay on one line
        else:
            units.append(word)
    lines, line = [], "    cmd:"
    for unit in units:
        if len(line) + 1 + len(unit) > WIDTH and line != "    cmd:":
            lines.append(line)
            line = "     "
        line += " " + unit
    return [*lines, line]


def render(stages: Mapping[str, Mapping[str, Any]]) -> str:
    """The stages as dvc.yaml text (two-space indent, one dependency per line)."""
    lines = [BEGIN]
    for name, st in stages.items():
        lines += ["", f"  {name}:", *_wrapped(st["cmd"]), "    deps:"]
        lines += [f"      - {d}" for d in st["deps"]]
        lines += ["    params:", *(f"      - {p}" for p in st["params"]), "    outs:"]
        for out in st["outs"]:
            lines += [f"      - {next(iter(out))}:", "          cache: false"]
    return "\n".join([*lines, "", END]) + "\n"


def splice(dvc_text: str, block: str) -> str:
    """dvc.yaml's text with the lines from BEGIN to END replaced by `block`."""
    lines = dvc_text.splitlines(keepends=True)
    stripped = [line.rstrip("\n") for line in lines]
    if BEGIN not in stripped or END not in stripped:
        raise ValueError(f"no figure-stage marker lines {BEGIN!r} ... {END!r}")
    first, last = stripped.index(BEGIN), stripped.index(END)
    return "".join(lines[:first]) + block + "".join(lines[last + 1 :])
