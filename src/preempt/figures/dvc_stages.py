"""dvc.yaml's figure stages, computed from the registry (decisions 0003 and 0041).

One stage per figure, named after it, from `preempt.figures.registry`: the command, the
figure's inputs (exactly the files it reads), its params, its outputs (`.dot` too for
Graphviz figures), and as code dependency the package `src/preempt` (CODE), one folder
that holds the figures package and everything it imports. A drawing costs seconds, so
the few extra redraws are cheaper than per-file import closures in every stage (0041).
DVC's `foreach` repeats one template with scalars only, and figures differ in how many
inputs and params they have, so the stages are written out. `preempt figure_stages`
writes them between two marker lines of dvc.yaml; a test fails when they differ.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from preempt.figures.registry import FIGURES, OUT_DIR, STYLE_PARAMS, Figure

#: every figure stage's code dependency: the package, so it covers any import (0041)
CODE = ("src/preempt",)
BEGIN = (
    "  # ---- figure stages: generated from preempt.figures.registry by "
    "`preempt figure_stages` ----"
)
END = "  # ---- end of the generated figure stages ----"
WIDTH = 96
#: characters that end or start something else in a YAML flow sequence
_FLOW_SPECIAL = set("{}[],:#&*!|>'\"%@`")


def stage(name: str, figure: Figure, formats: tuple[str, ...]) -> dict[str, Any]:
    """The dvc.yaml stage of one figure (a mapping as `yaml.safe_load` reads it back)."""
    words = ["preempt", "figure", name, "--out", f"{OUT_DIR}/{name}", "--params", "params.yaml"]
    for key, path in figure.inputs.items():
        words += ["--input", f"{key}={path}"]
    return {
        "cmd": " ".join(words),
        "deps": [*figure.inputs.values(), *CODE],
        "params": [STYLE_PARAMS, *figure.params],
        "outs": [
            {f"{OUT_DIR}/{name}.{suffix}": {"cache": False}} for suffix in figure.suffixes(formats)
        ],
    }


def figure_stages(formats: tuple[str, ...]) -> dict[str, dict[str, Any]]:
    """Every figure's stage, in registry order, writing the formats `formats`."""
    return {name: stage(name, figure, formats) for name, figure in FIGURES.items()}


def _fold(first: str, pieces: list[str]) -> list[str]:
    """`first` and `pieces`, one space apart, over lines of at most WIDTH characters; a
    continuation line starts under the key's value."""
    lines, line = [], first
    for piece in pieces:
        if line != first and len(line) + 1 + len(piece) > WIDTH:
            lines.append(line)
            line = "     "
        line += " " + piece
    return [*lines, line]


def _wrapped(cmd: str) -> list[str]:
    """`cmd: ...` folded over lines between options, as dvc.yaml writes long commands."""
    units: list[str] = []
    for word in cmd.split(" "):
        if units and units[-1].startswith("--") and " " not in units[-1]:
            units[-1] += " " + word  # an option and its value stay on one line
        else:
            units.append(word)
    return _fold("    cmd:", units)


def _flow(key: str, values: list[str]) -> list[str]:
    """`key: [a, b, ...]` folded over lines (an item YAML would misread is quoted)."""
    items = [f'"{v}"' if _FLOW_SPECIAL & set(v) else v for v in values]
    pieces = [f"{item}," for item in items[:-1]] + [f"{items[-1]}]"]
    return _fold(f"    {key}:", ["[" + pieces[0], *pieces[1:]])


def render(stages: Mapping[str, Mapping[str, Any]]) -> str:
    """The stages as dvc.yaml text (two-space indent, every list in flow style, no blank
    line between them: 26 stages of one shape)."""
    lines = [BEGIN]
    for name, st in stages.items():
        outs = [f"{{{next(iter(out))}: {{cache: false}}}}" for out in st["outs"]]
        pieces = [f"{o}," for o in outs[:-1]] + [f"{outs[-1]}]"]
        lines += [f"  {name}:", *_wrapped(st["cmd"])]
        lines += [*_flow("deps", st["deps"]), *_flow("params", st["params"])]
        lines += _fold("    outs:", ["[" + pieces[0], *pieces[1:]])
    return "\n".join([*lines, "", END]) + "\n"


def splice(dvc_text: str, block: str) -> str:
    """dvc.yaml's text with the lines from BEGIN to END replaced by `block`."""
    lines = dvc_text.splitlines(keepends=True)
    stripped = [line.rstrip("\n") for line in lines]
    if BEGIN not in stripped or END not in stripped:
        raise ValueError(f"no figure-stage marker lines {BEGIN!r} ... {END!r}")
    first, last = stripped.index(BEGIN), stripped.index(END)
    return "".join(lines[:first]) + block + "".join(lines[last + 1 :])
