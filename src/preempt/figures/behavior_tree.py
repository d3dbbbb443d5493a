"""Fig. 4C: the Preemptive Behavior Tree, drawn from the py_trees tree the simulator runs.

The DOT text comes from `preempt.bt.render.twist_insert_dot`, i.e. from a build of
`preempt.bt.tree.build_tree` (py_trees' own painter, the paper's pink always-succeed
decorators), so the figure is the tree that runs, not a drawing of it.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from preempt.bt.render import twist_insert_dot
from preempt.figures.style import Style, write_graphviz


def make(out_stem: str | Path, style: Style, policy: str = "preemptive") -> dict[str, Path]:
    """Write `<stem>.dot` and the style's formats (Graphviz `dot` renders them)."""
    if policy not in ("preemptive", "reactive"):
        raise ValueError(f"policy {policy!r}: expected preemptive or reactive")
    dot_text = twist_insert_dot(policy)  # type: ignore[arg-type]
    return write_graphviz(dot_text, out_stem, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig4c_behavior_tree` (no inputs: the tree `preempt.bt.tree` builds)."""
    del name, inputs, params
    return make(out, style)
