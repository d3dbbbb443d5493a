"""Rendering the PBT for the figure fig4c_behavior_tree: DOT always, PNG with Graphviz."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from preempt.bt.render import NodeKind, have_dot, render_tree, tree_nodes, twist_insert_dot

NODES = [
    "Preemptive twist insert (preemptive)",
    "Classification",
    "Insertion timeout",
    "Recording",
    "Twist insert",
    "Move above hole",
    "Descend to contact",
    "Loop (N=6)",
    "Insertion iteration",
    "Twist sign",
    "Twist angle",
    "Loop relief",
    "Always succeed (twist)",
    "Twist",
    "Always succeed (lift)",
    "Lift 1 mm",
    "Always succeed (push)",
    "Push down",
    "At Z",
]
EDGES = [
    ("Preemptive twist insert (preemptive)", "Classification"),
    ("Preemptive twist insert (preemptive)", "Insertion timeout"),
    ("Preemptive twist insert (preemptive)", "Recording"),
    ("Insertion timeout", "Twist insert"),
    ("Twist insert", "Loop (N=6)"),
    ("Loop (N=6)", "Insertion iteration"),
    ("Insertion iteration", "Loop relief"),
    ("Loop relief", "Always succeed (twist)"),
    ("Always succeed (twist)", "Twist"),
    ("Insertion iteration", "At Z"),
]


def quoted(name: str) -> str:
    return name if re.fullmatch(r"\w+", name) else f'"{name}"'


def test_dot_text_has_the_tree_of_fig_4c() -> None:
    dot = twist_insert_dot()
    assert dot.startswith("digraph")
    for name in NODES:
        assert f"{quoted(name)} [" in dot, name
    for parent, child in EDGES:
        assert f"{quoted(parent)} -> {quoted(child)};" in dot
    # the parallel's children in tick order, the iteration's in sequence order
    order = [dot.index(f"-> {quoted(n)};") for n in ("Classification", "Insertion timeout")]
    assert order == sorted(order)
    # the paper draws the always-succeed decorators pink; py_trees' glyph is dropped
    for deco in ("Always succeed (twist)", "Always succeed (lift)", "Always succeed (push)"):
        line = next(ln for ln in dot.splitlines() if ln.startswith(f"{quoted(deco)} ["))
        assert "fillcolor=pink" in line
    assert "Ⓜ" not in dot
    assert "Preemptive twist insert (reactive)" in twist_insert_dot("reactive")


def test_render_writes_dot_and_png_when_graphviz_exists(tmp_path: Path) -> None:
    written = render_tree(tmp_path / "fig4c_behavior_tree")
    assert written["dot"].read_text().startswith("digraph")
    if not have_dot():
        pytest.skip("Graphviz 'dot' not installed: only the DOT text was checked")
    assert written["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "<svg" in written["svg"].read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "fig4c_behavior_tree.dot",
        "fig4c_behavior_tree.png",
        "fig4c_behavior_tree.svg",
    ]


def test_tree_nodes_describe_every_node_in_plain_words() -> None:
    nodes = tree_nodes()
    assert [n.name for n in nodes if n.parent == "Insertion iteration"] == [
        "Twist sign",
        "Twist angle",
        "Loop relief",
        "Always succeed (push)",
        "At Z",
    ]  # tick order
    assert sorted(n.name for n in nodes) == sorted(NODES)
    kind = {n.name: n.kind for n in nodes}
    assert kind["Twist sign"] is kind["Twist angle"] is NodeKind.EXPRESSION
    assert kind["Always succeed (lift)"] is NodeKind.ALWAYS_SUCCEED
    assert kind["At Z"] is NodeKind.CONDITION and kind["Lift 1 mm"] is NodeKind.ACTION
    label = {n.name: n.label for n in nodes}
    assert label["Loop (N=6)"] == "Repeat until success,\nat most 6 times"  # from the node's N
    assert label["Insertion timeout"].startswith("Fail after 120 s")
    sign = next(n for n in nodes if n.name == "Twist sign")
    assert sign.expression == "twist_sign =\n1 if $iteration % 2 == 0 else -1"
    reactive = {n.name: n.label for n in tree_nodes("reactive")}
    assert "only logs" in reactive["Classification"] and "stops" in label["Classification"]
