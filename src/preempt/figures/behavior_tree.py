"""Fig. 4C: the Preemptive Behavior Tree, drawn from the py_trees tree the simulator runs.

The nodes come from `preempt.bt.render.tree_nodes`, i.e. from a build of
`preempt.bt.tree.build_tree`, so the figure is the tree that runs, not a drawing of it;
each node is labelled in plain words read from the node (the loop's N, the timeout, the
condition's tolerance) and styled by its kind, which the legend names and explains. The
two Expression nodes (the paper's blackboard expressions that compute each iteration's
twist) are boxed in the preemptive colour with their expression under their name. The
paper's pink "always succeed" decorators stay pink (the project palette's reddish
purple, lightened). Graphviz lays the tree out with every label's measured size and
matplotlib draws it 1:1 at double-column width (`preempt.figures.graph`); the `.dot`
file beside the images is the laid-out source.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from matplotlib.colors import to_hex, to_rgb
from matplotlib.legend_handler import HandlerPatch
from matplotlib.patches import Ellipse, FancyBboxPatch, Patch

from preempt.bt.render import NodeKind, TreeNode, tree_nodes
from preempt.figures import graph
from preempt.figures.style import DOUBLE_COLUMN_IN, OKABE_ITO, Style, save_figure
from preempt.io import write_text

__all__ = ["KINDS", "draw", "make", "tree_dot"]

#: text sizes (pt) at print size: node names, the expressions under them
FONT_PT = 8.0
CODE_PT = 7.0


def _light(colour: str, amount: float = 0.3) -> str:
    """`colour` mixed with white (`amount` of the colour kept): a fill behind black text."""
    r, g, b = to_rgb(colour)
    return to_hex((1 - amount + amount * r, 1 - amount + amount * g, 1 - amount + amount * b))


@dataclass(frozen=True)
class KindStyle:
    """How the figure draws one kind of node, and what the legend says it does."""

    shape: str  # graph.draw_node's: ellipse, box or rounded
    fill: str
    edge: str
    lw: float
    meaning: str


KINDS: dict[NodeKind, KindStyle] = {
    NodeKind.PARALLEL: KindStyle(
        "box",
        _light(OKABE_ITO["yellow"], 0.6),
        "black",
        1.0,
        "parallel: ticks its children together",
    ),
    NodeKind.SEQUENCE: KindStyle(
        "box", _light(OKABE_ITO["orange"], 0.5), "black", 1.0, "sequence: children in order (→)"
    ),
    NodeKind.DECORATOR: KindStyle(
        "rounded", _light(OKABE_ITO["sky_blue"], 0.4), "black", 1.0, "decorator: timeout, repeat"
    ),
    NodeKind.ALWAYS_SUCCEED: KindStyle(
        "rounded",
        _light(OKABE_ITO["reddish_purple"], 0.45),
        "black",
        1.0,
        "always succeed (the paper's pink)",
    ),
    NodeKind.ACTION: KindStyle("ellipse", "#E6E6E6", "black", 0.8, "action: a robot motion"),
    NodeKind.CONDITION: KindStyle(
        "ellipse", "white", OKABE_ITO["bluish_green"], 1.6, "condition: a check"
    ),
    NodeKind.EXPRESSION: KindStyle(
        "box", "white", OKABE_ITO["blue"], 1.8, "Expression: sets a blackboard value"
    ),
    NodeKind.PROCESS: KindStyle(
        "ellipse", "white", "black", 0.8, "process: runs all along the attempt"
    ),
}
_PREFIX = {NodeKind.SEQUENCE: "→ ", NodeKind.PARALLEL: "⇉ "}


def _text(node: TreeNode) -> str:
    return _PREFIX.get(node.kind, "") + node.label


def _node_size(node: TreeNode) -> tuple[float, float]:
    """(width, height) in points of the node's drawn box (text plus margins)."""
    w, h = graph.text_size(_text(node), FONT_PT)
    if node.expression:
        cw, ch = graph.text_size(node.expression, CODE_PT, code=True)
        w, h = max(w, cw), h + ch
    grow = 1.3 if KINDS[node.kind].shape == "ellipse" else 1.0
    return w * grow + 8, h * grow + 5


def tree_dot(nodes: list[TreeNode]) -> str:
    """DOT text of the tree: fixed-size nodes (their drawn size), parent -> child edges."""
    ids = {n.name: f"n{i}" for i, n in enumerate(nodes)}
    lines = [
        'digraph "Fig. 4C" {',
        "  graph [rankdir=TB, nodesep=0.06, ranksep=0.16, margin=0];",
        "  node [fixedsize=true, margin=0, shape=box];",
        "  edge [arrowsize=0.5];",
    ]
    for n in nodes:
        w, h = _node_size(n)
        lines.append(
            f"  {ids[n.name]} [tree_node={graph.quote(n.name)}, kind={graph.quote(n.kind.value)}, "
            f'text={graph.quote(_text(n))}, label="", width={w / 72:.3f}, height={h / 72:.3f}];'
        )
    lines += [f"  {ids[n.parent]} -> {ids[n.name]};" for n in nodes if n.parent is not None]
    lines.append("}")
    return "\n".join(lines) + "\n"


def draw_tree(nodes: list[TreeNode], dot_text: str, style: Style) -> Any:
    """The laid-out tree at double-column width, with the legend of node kinds."""
    lay = graph.layout(dot_text)
    bb = [float(v) for v in lay["bb"].split(",")]
    kinds = [k for k in KINDS if any(n.kind == k for n in nodes)]
    rows = -(-len(kinds) // 3)
    canvas = graph.Canvas.make(style, bb, DOUBLE_COLUMN_IN, below_pt=rows * FONT_PT * 1.9 + 4)
    ax = canvas.ax
    by_id = {f"n{i}": n for i, n in enumerate(nodes)}
    objects = lay.get("objects", [])
    for raw in lay.get("edges", []):  # edges first, so that nodes cover their ends
        graph.draw_edge(ax, raw["pos"], "black", lw=0.7, head_pt=4.0)
    for obj in objects:
        node = by_id[obj["name"]]
        k = KINDS[node.kind]
        graph.draw_node(ax, obj, "", FONT_PT, shape=k.shape, fill=k.fill, edge=k.edge, lw=k.lw)
        cx, cy = (float(v) for v in obj["pos"].split(","))
        if node.expression:  # the name above, the expression under it
            _, ch = graph.text_size(node.expression, CODE_PT, code=True)
            _, nh = graph.text_size(_text(node), FONT_PT)
            ax.text(cx, cy + ch / 2, _text(node), ha="center", va="center", fontsize=FONT_PT)
            ax.text(
                cx,
                cy - nh / 2,
                node.expression,
                ha="center",
                va="center",
                fontsize=CODE_PT,
                family="monospace",
                color=OKABE_ITO["blue"],
                parse_math=False,
            )
        else:
            ax.text(cx, cy, _text(node), ha="center", va="center", fontsize=FONT_PT)
    handles = [
        Patch(fc=KINDS[k].fill, ec=KINDS[k].edge, lw=KINDS[k].lw, label=KINDS[k].meaning)
        for k in kinds
    ]
    canvas.fig.legend(
        handles=handles,
        handler_map={h: _swatch(KINDS[k].shape) for h, k in zip(handles, kinds, strict=True)},
        loc="upper left",
        bbox_to_anchor=(0.0, canvas.below_frac),
        ncol=3,
        frameon=False,
        fontsize=FONT_PT,
        handlelength=1.6,
        columnspacing=1.0,
        borderaxespad=0.2,
    )
    return canvas.fig


def _swatch(shape: str) -> HandlerPatch:
    """A legend swatch of the node's own shape (an ellipse for the kinds drawn as one)."""

    def patch(*, xdescent: float, ydescent: float, width: float, height: float, **_: Any) -> Any:
        if shape == "ellipse":
            return Ellipse((width / 2 - xdescent, height / 2 - ydescent), width, height)
        rounding = "round,pad=0,rounding_size=2" if shape == "rounded" else "square,pad=0"
        return FancyBboxPatch((-xdescent, -ydescent), width, height, boxstyle=rounding)

    return HandlerPatch(patch_func=patch)


def make(out_stem: str | Path, style: Style, policy: str = "preemptive") -> dict[str, Path]:
    """Write `<stem>.dot` (the laid-out source) and the style's formats."""
    if policy not in ("preemptive", "reactive"):
        raise ValueError(f"policy {policy!r}: expected preemptive or reactive")
    nodes = tree_nodes(policy)  # type: ignore[arg-type]
    dot_text = tree_dot(nodes)
    fig = draw_tree(nodes, dot_text, style)
    stem = Path(out_stem)
    written = {"dot": stem.parent / f"{stem.name}.dot"}
    write_text(written["dot"], dot_text)
    written.update(save_figure(fig, stem, style))
    return written


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig4c_behavior_tree` (no inputs: the tree `preempt.bt.tree` builds)."""
    del name, inputs, params
    return make(out, style)
