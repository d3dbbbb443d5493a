"""Fig. 4C: the tree's nodes styled by kind, Expression nodes marked, at print size."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from PIL import Image

from preempt.bt.render import NodeKind
from preempt.figures import behavior_tree
from preempt.figures.style import DOUBLE_COLUMN_IN, MIN_FONT_PT, OKABE_ITO, Style


def test_every_kind_has_a_legend_entry_in_the_palette() -> None:
    assert set(behavior_tree.KINDS) == set(NodeKind)
    meanings = [k.meaning for k in behavior_tree.KINDS.values()]
    assert len(set(meanings)) == len(meanings)  # the legend tells each kind apart
    looks = {(k.shape, k.fill, k.edge) for k in behavior_tree.KINDS.values()}
    assert len(looks) == len(behavior_tree.KINDS)  # and so does the drawing
    assert behavior_tree.KINDS[NodeKind.EXPRESSION].edge == OKABE_ITO["blue"]
    assert min(behavior_tree.FONT_PT, behavior_tree.CODE_PT) >= MIN_FONT_PT


def test_dot_marks_the_expression_nodes_with_their_expression(
    tmp_path: Path, style: Style, readable_png: Callable[[Path], None]
) -> None:
    out = behavior_tree.make(tmp_path / "bt", style)
    dot = out["dot"].read_text()
    assert "Loop (N=6)" in dot and dot.count('kind="expression"') == 2
    assert "Repeat until success,\\nat most 6 times" in dot  # plain words, from the node
    readable_png(out["png"])
    assert Image.open(out["png"]).size[0] / style.dpi <= DOUBLE_COLUMN_IN + 0.02


def test_legend_swatches_have_the_shape_of_their_kind() -> None:
    from matplotlib.patches import Ellipse

    nodes = behavior_tree.tree_nodes("preemptive")
    fig = behavior_tree.draw_tree(nodes, behavior_tree.tree_dot(nodes), Style())
    legend = fig.legends[0]
    shapes = {
        text.get_text(): type(patch).__name__
        for text, patch in zip(legend.get_texts(), legend.get_patches(), strict=True)
    }
    for kind, look in behavior_tree.KINDS.items():
        if look.meaning in shapes:
            drawn_as_ellipse = shapes[look.meaning] == Ellipse.__name__
            assert drawn_as_ellipse == (look.shape == "ellipse"), kind
