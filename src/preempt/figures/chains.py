"""Fig. 2A/2B (the MDPs) and Fig. 3A/3B (the Markov jump processes), drawn from the chains.

The pictures come from the same `ChainSpec` objects the makespan mathematics solves
(`preempt.makespan.chains.reactive_chain` / `preemptive_chain`), so a state or edge added
to the model appears in the figure, and the figure cannot show a chain the maths does not
use. Each chain edge becomes one DOT edge whose style follows its `EdgeKind`, as the
paper's captions prescribe: success paths green long-dashed (cost MTS), failure paths red
short-dashed (cost MTF), negative classifications orange dot-dash (cost MTN).

- **MDP** (Fig. 2): the embedded jump chain. Edges out of Run carry the outcome's
  per-attempt probability; the edge that ends an attempt carries its time cost (the
  reward that adds up to the makespan: MTS, MTF or MTN). Fig. 2B is the paper's MDP
  "with multiple policy choices": in a state the predictor called negative (FN, TN) the
  robot chooses to *abort* (the preemptive policy, the chain of Eq. 1) or to *continue*
  (what the reactive policy does). The continue edges are those of the chain that never
  aborts (`Regime.BOTH`, the preemptive chain with the predictor ignored), so both
  choices come from the maths too; the one not taken is drawn faint.
- **MJP** (Fig. 3): the discrete-time chain of the paper's Materials & Methods (time in
  steps of h = 1 s): an outcome state of mean dwell d stays with probability 1 - 1/d
  (a self-loop, drawn grey and solid: it is not a chain edge) and leaves with 1/d.

Graphviz lays the graph out with every label's measured size (`preempt.figures.graph`),
matplotlib draws it 1:1 at print size. The `.dot` file written beside the images is the
laid-out source (each edge's text in its `text` attribute). Numbers appear next to
symbols where they are measured (`metrics/makespan.json`'s operating point), with three
decimals for probabilities and one for seconds; the predictor's rates are printed only
when they are not the placeholder (`predictor_is_placeholder`), so no assumed number is
shown as a result.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import sympy as sp
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from preempt import paper
from preempt.figures import graph
from preempt.figures.style import (
    DOUBLE_COLUMN_IN,
    SINGLE_COLUMN_IN,
    FigureInputError,
    Style,
    read_json,
    save_figure,
)
from preempt.io import write_text
from preempt.makespan import chains as mc
from preempt.makespan.spec import ChainSpec, EdgeKind

View = Literal["mdp", "mjp"]
Action = Literal["", "abort", "continue"]

#: matplotlib dash patterns (on, off, ... in line widths) per edge kind (the captions)
DASHES: dict[str, tuple[float, ...]] = {
    EdgeKind.SUCCESS: (6.0, 2.5),  # long dashes
    EdgeKind.FAILURE: (2.0, 1.6),  # short dashes
    EdgeKind.NEGATIVE: (5.0, 1.8, 1.0, 1.8),  # dot-dash
    EdgeKind.CATASTROPHIC: (),  # solid
}
PATTERN = {
    EdgeKind.SUCCESS: "long-dash",
    EdgeKind.FAILURE: "short-dash",
    EdgeKind.NEGATIVE: "dot-dash",
    EdgeKind.CATASTROPHIC: "solid",
}
COST = {EdgeKind.SUCCESS: "MTS", EdgeKind.FAILURE: "MTF", EdgeKind.NEGATIVE: "MTN"}
#: what the predictor said for each outcome state (Fig. 2B's "Pos" / "Neg" / none)
PREDICTION = {
    "TP": "Pos",
    "FN": "Neg",
    "TN": "Neg",
    "FP": "Pos",
    "NCS": "no class.",
    "NCF": "no class.",
}
#: figure -> (policy, view, print width in inches)
FIGURES: dict[str, tuple[str, View, float]] = {
    "fig2a_mdp_reactive": ("reactive", "mdp", SINGLE_COLUMN_IN),
    "fig2b_mdp_preemptive": ("preemptive", "mdp", DOUBLE_COLUMN_IN),
    "fig3a_mjp_reactive": ("reactive", "mjp", SINGLE_COLUMN_IN),
    "fig3b_mjp_preemptive": ("preemptive", "mjp", DOUBLE_COLUMN_IN),
}
#: the printed size of every text in the chain figures (pt), labels and states alike
FONT_PT = 8.0
#: legend line length (pt): at lw 1.5 two long dashes exactly, and the short-dash and
#: dot-dash patterns also end on a dash, so no stub reads as another path's pattern
LEGEND_HANDLE_PT = 21.75
#: Run's height in the preemptive chains, as a share of the states' summed heights (the
#: MJP's states stand further apart: their stay loops and labels lie between them)
RUN_BAR_SHARE = {"mdp": 0.9, "mjp": 1.5}
#: the faint alpha of a choice the policy does not take
NOT_TAKEN_ALPHA = 0.4


@dataclass(frozen=True)
class DotEdge:
    """One drawn edge: a chain edge, an MJP self-loop (dwell) or a choice not taken."""

    src: str
    dst: str
    kind: str  # an EdgeKind value, or "dwell" for a self-loop
    label: str  # plain text, e.g. "p_TP = 0.300"
    math: str  # the drawn text of the same label (`printed`)
    chain_edge: bool  # an edge of the chain Eq. 1 solves
    action: Action = ""  # Fig. 2B's choice at a negative classification

    @property
    def taken(self) -> bool:
        """Whether the drawn policy takes it (every edge but a `continue` choice)."""
        return self.action != "continue"


def printed(text: str) -> str:
    """The drawn form of a label: p_TP -> P(TP) (no subscripts: they would print under
    7 pt), the rest as the chain's plain text (MTS, 1/MTS, ...)."""
    return re.sub(r"\bp_([A-Za-z]+)", r"P(\1)", text)


def _number(v: float, seconds: bool) -> str:
    """Seconds with one decimal, probabilities with three: one format per quantity."""
    return f"{v:.1f} s" if seconds else f"{v:.3f}"


def _value_text(expr: Any, values: Mapping[str, float], seconds: bool = False) -> tuple[str, str]:
    """(plain, drawn) text of a probability or time: the symbol, and its value when known."""
    e = sp.sympify(expr)
    if e.is_number:
        return f"{float(e):g}", f"{float(e):g}"
    symbols = sorted(e.free_symbols, key=lambda s: s.name)
    plain = str(e)
    if all(s.name in values for s in symbols):
        plain += " = " + _number(float(e.subs({s: values[s.name] for s in symbols})), seconds)
    return plain, printed(plain)


def _is_zero(v: Any) -> bool:
    e = sp.sympify(v)
    return bool(e.is_number and float(e) == 0)


def _dwell_symbol(spec: ChainSpec, state: str) -> sp.Expr:
    return sp.sympify(spec.state(state).dwell)


def _cost_text(spec: ChainSpec, state: str, values: Mapping[str, float], action: Action) -> tuple:
    """(plain, drawn) text of the time cost that ends an attempt in `state` (MDP view)."""
    plain, shown = _value_text(_dwell_symbol(spec, state), values, seconds=True)
    prefix = f"{action}: " if action else ""
    return f"{prefix}+{plain}", f"{prefix}+{shown}"


def drawn_edges(
    spec: ChainSpec, view: View, values: Mapping[str, float], alternative: ChainSpec | None = None
) -> list[DotEdge]:
    """The edges the figure draws: one per chain edge, plus MJP self-loops (dwell) and,
    for an MDP with an `alternative` chain, the choice each differing state offers."""
    choices = _choice_states(spec, alternative) if view == "mdp" else set()
    out: list[DotEdge] = []
    for e in spec.edges:
        src = spec.state(e.src)
        action: Action = "abort" if e.src in choices else ""
        if view == "mdp":
            if _is_zero(src.dwell):
                plain, math_ = _value_text(e.prob, values)
            else:  # the edge that ends the attempt carries its time cost
                plain, math_ = _cost_text(spec, e.src, values, action)
        else:
            dwell = _dwell_symbol(spec, e.src)
            rate = e.prob if _is_zero(dwell) else sp.Integer(1) / dwell * sp.sympify(e.prob)
            plain, math_ = _value_text(rate, values)
        out.append(DotEdge(e.src, e.dst, str(e.kind), plain, math_, True, action))
    if alternative is not None and choices:
        for e in alternative.edges:
            if e.src in choices:
                plain, math_ = _cost_text(alternative, e.src, values, "continue")
                out.append(DotEdge(e.src, e.dst, str(e.kind), plain, math_, False, "continue"))
    if view == "mjp":
        for s in spec.transient:
            dwell = _dwell_symbol(spec, s.name)
            if not _is_zero(dwell):
                plain, math_ = _value_text(1 - sp.Integer(1) / dwell, values)
                if " = " in plain:  # the loop shows its number; the legend says 1 - 1/dwell
                    math_ = plain.split(" = ")[1]
                out.append(DotEdge(s.name, s.name, "dwell", plain, math_, False))
    return out


def _choice_states(spec: ChainSpec, alternative: ChainSpec | None) -> set[str]:
    """Outcome states whose way out (next state, time cost) differs between the two
    chains: where the robot chooses. Run's edges differ in kind only, not a choice."""
    if alternative is None:
        return set()

    def ways(c: ChainSpec, name: str) -> set[tuple[str, str]]:
        dwell = str(c.state(name).dwell)
        return {(e.dst, dwell) for e in c.edges if e.src == name}

    return {
        s.name
        for s in spec.transient
        if not _is_zero(s.dwell) and ways(spec, s.name) != ways(alternative, s.name)
    }


def _node_label(spec: ChainSpec, name: str, view: View) -> str:
    state = spec.state(name)
    if name in ("Run", "Done", "Broken") or view == "mjp":
        return name
    if name in PREDICTION and spec.name != "reactive":
        return f"{name}\n({PREDICTION[name]})"
    return f"{name}\n({state.label})"


def chain_dot(
    spec: ChainSpec,
    view: View,
    values: Mapping[str, float],
    style: Style,
    alternative: ChainSpec | None = None,
) -> str:
    """DOT text of the chain, every label a box of its drawn size (see the module doc).

    One DOT edge per chain edge (`chain_edge=true`), per MJP self-loop and per choice
    not taken (`chain_edge=false`); each edge's words are in its `text` attribute.
    """
    choices = _choice_states(spec, alternative) if view == "mdp" else set()
    # the reactive chain's four states fit a column top-down; the preemptive fans out, and
    # its MJP stay loops with their labels need room between the states of one rank
    rankdir = "TB" if spec.name == "reactive" else "LR"
    nodesep = {("LR", "mdp"): 0.12, ("LR", "mjp"): 0.2}.get((rankdir, view), 0.35)
    lines = [
        f"digraph {graph.quote(spec.name + ' ' + view)} {{",
        f"  graph [rankdir={rankdir}, nodesep={nodesep:g}, ranksep=0.22, margin=0];",
        "  node [fixedsize=true, margin=0];",
    ]
    sizes = {s.name: graph.text_size(_node_label(spec, s.name, view), FONT_PT) for s in spec.states}
    for s in spec.states:
        text = _node_label(spec, s.name, view)
        w, h = sizes[s.name]
        shape = "doublecircle" if s.absorbing else ("box" if s.name in choices else "ellipse")
        grow = 1.0 if shape == "box" else 1.35
        width, height = (w * grow + 8) / 72, (h * grow + 6) / 72
        if shape == "doublecircle":
            width = height = max(width, height)
        if s.name == "Run" and rankdir == "LR":
            # a tall bar beside the outcome column: the ten edges in and out of Run meet
            # it at ten heights instead of in one bundle
            shape, height = (
                "rect",
                RUN_BAR_SHARE[view] * sum(hh * 1.35 + 6 for _, hh in sizes.values()) / 72,
            )
        lines.append(
            f"  {graph.quote(s.name)} [text={graph.quote(text)}, shape={shape}, "
            f'width={width:.3f}, height={height:.3f}, label=""];'
        )
    for e in drawn_edges(spec, view, values, alternative):
        w, h = graph.text_size(e.math, FONT_PT)
        label = graph.fixed_label(w + 4, h + 1)
        if e.kind == "dwell":
            attrs = f'kind="dwell", chain_edge=false, color="{style.palette["neutral"]}"'
        else:
            attrs = (
                f"kind={graph.quote(e.kind)}, chain_edge={str(e.chain_edge).lower()}, "
                f"class={graph.quote(PATTERN[EdgeKind(e.kind)])}, "
                f"color={graph.quote(style.edges[e.kind])}"
            )
            if e.action:
                attrs += f", action={graph.quote(e.action)}"
        lines.append(
            f"  {graph.quote(e.src)} -> {graph.quote(e.dst)} "
            f"[text={graph.quote(e.label)}, {attrs}, label={label}];"
        )
    lines.append("}")
    return "\n".join(lines) + "\n"


def draw_chain(
    dot_text: str,
    edges: list[DotEdge],
    style: Style,
    width_in: float,
    note: str,
) -> Any:
    """A matplotlib figure of the laid-out chain at `width_in`, with the captions' dashes."""
    lay = graph.layout(dot_text)
    bb = [float(v) for v in lay["bb"].split(",")]
    handles = _legend_handles(edges, style)
    ncol = 1 if width_in <= SINGLE_COLUMN_IN else 2
    legend_rows = -(-len(handles) // ncol)
    note_lines = note.count("\n") + 1 if note else 0
    below = (legend_rows + note_lines) * FONT_PT * 1.45 + 6
    canvas = graph.Canvas.make(style, bb, width_in, below_pt=below)
    ax = canvas.ax
    objects = lay.get("objects", [])
    choice_shapes = {"box": "rounded", "rect": "box"}
    for obj in objects:
        shape = choice_shapes.get(obj.get("shape", ""), obj.get("shape", "ellipse"))
        text = obj["text"].replace("\\n", "\n")
        decision = shape == "rounded"
        graph.draw_node(ax, obj, text, FONT_PT, shape=shape, lw=1.6 if decision else 0.9)
    by_key: dict[tuple[str, str], list[DotEdge]] = {}
    for e in edges:
        by_key.setdefault((e.src, e.dst), []).append(e)
    names = {int(o["_gvid"]): o["name"] for o in objects}
    for raw in lay.get("edges", []):
        edge = by_key[(names[int(raw["tail"])], names[int(raw["head"])])].pop(0)
        alpha = 1.0 if edge.taken else NOT_TAKEN_ALPHA
        if edge.kind == "dwell":
            graph.draw_edge(ax, raw["pos"], style.palette["neutral"], lw=0.9, head_pt=4.0)
        else:
            graph.draw_edge(
                ax,
                raw["pos"],
                style.edges[edge.kind],
                dashes=DASHES[EdgeKind(edge.kind)],
                lw=1.5 if edge.taken else 1.1,
                alpha=alpha,
            )
        lp = tuple(float(v) for v in raw["lp"].split(","))
        size = graph.text_size(edge.math, FONT_PT)
        lx, ly = graph.label_position(raw["pos"], (lp[0], lp[1]), size)
        ground = {"boxstyle": "square,pad=0.05", "fc": "white", "ec": "none"}
        text = ax.text(
            lx, ly, edge.math, ha="center", va="center", fontsize=FONT_PT, bbox=ground, zorder=5
        )
        text.set_alpha(alpha)
    fig = canvas.fig
    fig.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(0.0, canvas.below_frac),
        frameon=False,
        fontsize=FONT_PT,
        handlelength=LEGEND_HANDLE_PT / FONT_PT,
        ncol=ncol,
        borderaxespad=0.2,
        columnspacing=1.2,
    )
    if note:
        fig.text(0.01, 0.01, note, fontsize=FONT_PT, ha="left", va="bottom", linespacing=1.3)
    return fig


def _legend_handles(edges: list[DotEdge], style: Style) -> list[Any]:
    kinds = [k for k in EdgeKind if any(e.kind == k for e in edges)]
    handles: list[Any] = [
        Line2D(
            [],
            [],
            color=style.edges[k],
            lw=1.5,
            linestyle=(0, DASHES[k]) if DASHES[k] else "-",
            label=f"{k.value} path" + (f" (cost {COST[k]})" if k in COST else ""),
        )
        for k in kinds
    ]
    if any(e.kind == "dwell" for e in edges):
        handles.append(
            Line2D(
                [],
                [],
                color=style.palette["neutral"],
                lw=0.9,
                label="stay: 1 − 1/(mean dwell) per 1 s step",
            )
        )
    if any(e.action for e in edges):
        handles.append(
            Patch(fc="white", ec="black", lw=1.6, label="choice: abort or continue on 'Neg'")
        )
        handles.append(
            Line2D([], [], color="black", alpha=NOT_TAKEN_ALPHA, lw=1.1, label="choice not taken")
        )
    return handles


def note_for(name: str, values: Mapping[str, float]) -> str:
    """The sentence under a figure: the p_S / p_F swap (2A), the choice (2B), the step (3)."""
    policy, view, _ = FIGURES[name]
    if policy == "reactive" and "p_S" in values:
        return (
            f"Data: P(S) = {values['p_S']:.3f}, P(F) = {values['p_F']:.3f}. The paper\n"
            f"prints them swapped: P(S) = {paper.printed('reactive_p_success'):.3f}, "
            f"P(F) = {paper.printed('reactive_p_fail'):.3f}."
        )
    if policy == "preemptive" and view == "mdp":
        return (
            "The robot sees only 'Neg', so FN and TN take one action: abort (+MTN, the preemptive\n"
            "policy, drawn full) or continue to the attempt's end (+MTS or +MTF, the reactive "
            "policy, faint)."
        )
    return ""


def chain_values(makespan: Mapping[str, Any] | None) -> dict[str, float]:
    """Symbol values from `metrics/makespan.json` (measured ones only; see the docstring)."""
    if makespan is None:
        return {}
    op = makespan.get("operating_point")
    if not isinstance(op, Mapping):
        raise FigureInputError("makespan JSON lacks 'operating_point' (rerun `dvc repro makespan`)")
    values = {
        "p_S": float(op["p_success"]),
        "p_F": 1.0 - float(op["p_success"]),
        "MTS": float(op["mts_s"]),
        "MTF": float(op["mtf_s"]),
    }
    if not op.get("predictor_is_placeholder", True):
        values["MTN"] = float(op["mtn_s"])
        for k, v in dict(op["joint"]).items():
            values[f"p_{k.upper()}"] = float(v)
    return values


def spec_for(policy: str) -> ChainSpec:
    """The chain a figure draws: reactive (Fig. 3A) or the paper's preemptive (Eq. 1's)."""
    if policy == "reactive":
        return mc.reactive_chain()
    if policy == "preemptive":
        return mc.preemptive_chain(mc.Regime.VALID)
    raise ValueError(f"unknown policy {policy!r}")


def alternative_for(policy: str, view: View) -> ChainSpec | None:
    """Fig. 2B's other choice: the preemptive chain that never aborts (None elsewhere)."""
    if policy == "preemptive" and view == "mdp":
        return mc.preemptive_chain(mc.Regime.BOTH)
    return None


def make(
    name: str, out_stem: str | Path, style: Style, makespan: Mapping[str, Any] | None = None
) -> dict[str, Path]:
    """Write one of the four chain figures (`FIGURES`) as .dot plus the style's formats."""
    if name not in FIGURES:
        raise ValueError(f"unknown chain figure {name!r}; one of {sorted(FIGURES)}")
    policy, view, width_in = FIGURES[name]
    spec, alternative = spec_for(policy), alternative_for(policy, view)
    values = chain_values(makespan)
    dot_text = chain_dot(spec, view, values, style, alternative)
    edges = drawn_edges(spec, view, values, alternative)
    fig = draw_chain(dot_text, edges, style, width_in, note_for(name, values))
    stem = Path(out_stem)
    written = {"dot": stem.parent / f"{stem.name}.dot"}
    write_text(written["dot"], dot_text)
    written.update(save_figure(fig, stem, style))
    return written


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig2a_mdp_reactive --input makespan=metrics/makespan.json` (2B, 3A, 3B)."""
    del params  # the chains are the model's; the numbers come from the makespan stage
    return make(name, out, style, read_json(inputs["makespan"], "the makespan metrics"))


__all__ = ["FIGURES", "chain_dot", "chain_values", "draw", "drawn_edges", "make"]
