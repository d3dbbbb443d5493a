"""Draw the Preemptive Behavior Tree (for the figure `fig4c_behavior_tree`).

`dot_source` gives Graphviz DOT text from py_trees' own painter (`py_trees.display.
dot_tree`), which needs no Graphviz binary; `render_tree` writes the .dot file and, when
Graphviz's `dot` is on PATH, a .png (and .svg) next to it, all written atomically. The
tree is drawn from a build on the fake robot, since drawing needs no robot.
"""

from __future__ import annotations

import logging
import shutil
from pathlib import Path

import py_trees
import pydot

from preempt.bt.fake import FakeRobot, ScriptedClassifier
from preempt.bt.tree import Policy, TwistInsertParams, build_tree
from preempt.io import atomic_path, write_text

__all__ = ["dot_source", "have_dot", "render_tree", "twist_insert_dot"]

log = logging.getLogger(__name__)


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
