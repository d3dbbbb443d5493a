"""Draw the Preemptive Behavior Tree (for the figure `fig4c_behavior_tree`).

`tree_nodes` describes every node of a build in plain words (its kind, e.g. Sequence or
Expression, and what it does, read from the node itself: the loop's N, the timeout, the
expression's source), which the figure lays out and draws. `dot_source` gives Graphviz
DOT text from py_trees' own painter (`py_trees.display.dot_tree`), which needs no
Graphviz binary; `render_tree` writes the .dot file and, when Graphviz's `dot` is on
PATH, a .png (and .svg) next to it, all written atomically. The tree is drawn from a
build on the fake robot, since drawing needs no robot.
"""

from __future__ import annotations

import enum
import logging
import shutil
from dataclasses import dataclass
from pathlib import Path

import py_trees
import pydot

from preempt.bt.behaviours import (
    AtZ,
    Classification,
    Loop,
    Recording,
    RobotAction,
    RobotClockTimeout,
)
from preempt.bt.expression import Expression
from preempt.bt.fake import FakeRobot, ScriptedClassifier
from preempt.bt.tree import Policy, TwistInsertParams, build_tree
from preempt.io import atomic_path, write_text

__all__ = [
    "NodeKind",
    "TreeNode",
    "dot_source",
    "have_dot",
    "render_tree",
    "tree_nodes",
    "twist_insert_dot",
]

log = logging.getLogger(__name__)


class NodeKind(enum.StrEnum):
    """What a node of the tree is, in the words of the figure's legend."""

    PARALLEL = "parallel"
    SEQUENCE = "sequence"
    DECORATOR = "decorator"
    ALWAYS_SUCCEED = "always succeed"
    ACTION = "action"
    CONDITION = "condition"
    EXPRESSION = "expression"
    PROCESS = "process"


@dataclass(frozen=True)
class TreeNode:
    """One node: its py_trees name, kind, plain-language label and parent's name."""

    name: str
    kind: NodeKind
    label: str
    parent: str | None
    expression: str = ""  # an Expression's "target =\nsource" (`$key`: a blackboard key)


def _describe(node: py_trees.behaviour.Behaviour, policy: Policy) -> tuple[NodeKind, str]:
    """(kind, plain label) of one node, from the node's own settings."""
    if isinstance(node, Expression):
        return NodeKind.EXPRESSION, node.name
    if isinstance(node, Classification):
        act = "'Neg' stops the tree" if policy == "preemptive" else "only logs its decision"
        return NodeKind.PROCESS, f"Classify F/T every tick\n({act})"
    if isinstance(node, Recording):
        return NodeKind.PROCESS, "Record F/T and\nclassifier output"
    if isinstance(node, RobotClockTimeout):
        return NodeKind.DECORATOR, f"Fail after {node.duration:g} s\n(robot time)"
    if isinstance(node, Loop):
        return NodeKind.DECORATOR, f"Repeat until success,\nat most {node.n} times"
    if isinstance(node, py_trees.decorators.FailureIsSuccess):
        return NodeKind.ALWAYS_SUCCEED, "Always\nsucceed"
    if isinstance(node, AtZ):
        return NodeKind.CONDITION, f"Seated?\n(height within {node.tolerance * 1e3:g} mm)"
    if isinstance(node, RobotAction):
        return NodeKind.ACTION, node.name
    if isinstance(node, py_trees.composites.Parallel):
        return NodeKind.PARALLEL, f"Twist insert, {policy} policy\n(ends with the insertion)"
    if isinstance(node, py_trees.composites.Sequence):
        return NodeKind.SEQUENCE, node.name
    raise TypeError(f"no description for {type(node).__name__} node {node.name!r}")


def tree_nodes(
    policy: Policy = "preemptive", params: TwistInsertParams | None = None
) -> list[TreeNode]:
    """Every node of the Fig. 4C tree, parents before children, children in tick order."""
    tree = build_tree(FakeRobot(), ScriptedClassifier(), params, policy)
    try:
        out: list[TreeNode] = []
        stack: list[tuple[py_trees.behaviour.Behaviour, str | None]] = [(tree.root, None)]
        while stack:
            node, parent = stack.pop()
            kind, label = _describe(node, policy)
            source = (
                f"{node.target} =\n{node.expression.source}" if isinstance(node, Expression) else ""
            )
            out.append(TreeNode(node.name, kind, label, parent, source))
            stack.extend((child, node.name) for child in reversed(node.children))
        return out
    finally:
        tree.close()


def have_dot() -> bool:
    """Whether Graphviz's `dot` executable is available (needed for PNG/SVG only)."""
    return shutil.which("dot") is not None


def _graph(root: py_trees.behaviour.Behaviour) -> pydot.Dot:
    """py_trees' painting, with the paper's pink "always succeed" decorators and without
    the memory glyph (Ⓜ), which common fonts lack."""
    graph = py_trees.display.dot_tree(root, collapse_decorators=False)
    always = {b.name for b in root.iterate() if isinstance(b, py_trees.decorators.FailureIsSuccess)}
    for node in graph.get_nodes():
        name = node.get_name().strip('"')
        label = node.get("label")
        if isinstance(label, str) and "Ⓜ" in label:
            node.set("label", label.replace("Ⓜ ", ""))
        if name in always:
            node.set("fillcolor", "pink")
    return graph


def dot_source(root: py_trees.behaviour.Behaviour) -> str:
    """DOT text of the tree under `root` (decorators shown, as in the paper's figure)."""
    return str(_graph(root).to_string())


def twist_insert_dot(policy: Policy = "preemptive", params: TwistInsertParams | None = None) -> str:
    """DOT text of the twist-insert PBT of Fig. 4C."""
    tree = build_tree(FakeRobot(), ScriptedClassifier(), params, policy)
    try:
        return dot_source(tree.root)
    finally:
        tree.close()


def render_tree(
    out_stem: str | Path,
    policy: Policy = "preemptive",
    params: TwistInsertParams | None = None,
    formats: tuple[str, ...] = ("png", "svg"),
) -> dict[str, Path]:
    """Write `<out_stem>.dot` and, if `dot` exists, `<out_stem>.<fmt>` for each format.

    Returns the written paths by format. Without Graphviz only the DOT file is written
    (logged as a warning), so the caller can still commit the figure's source.
    """
    stem = Path(out_stem)
    tree = build_tree(FakeRobot(), ScriptedClassifier(), params, policy)
    try:
        graph = _graph(tree.root)
        written = {"dot": stem.with_suffix(".dot")}
        write_text(written["dot"], str(graph.to_string()))
        if not have_dot():
            log.warning("Graphviz 'dot' not found: wrote %s only (apt-get install graphviz)", stem)
            return written
        for fmt in formats:
            if fmt not in ("png", "svg", "pdf"):
                raise ValueError(f"render_tree: unsupported format {fmt!r} (png, svg, pdf)")
            data = graph.create(format=fmt)
            path = stem.with_suffix(f".{fmt}")
            with atomic_path(path) as tmp:
                tmp.write_bytes(data)
            written[fmt] = path
        return written
    finally:
        tree.close()
