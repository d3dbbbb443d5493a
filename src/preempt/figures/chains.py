"""Fig. 2A/2B (the MDPs) and Fig. 3A/3B (the Markov jump processes), drawn from the chains.

The pictures come from the same `ChainSpec` objects the makespan mathematics solves
(`preempt.makespan.chains.reactive_chain` / `preemptive_chain`), so a state or edge added
to the model appears in the figure, and the figure cannot show a chain the maths does not
use. Each chain edge becomes one DOT edge whose style follows its `EdgeKind`, as the
paper's captions prescribe: success paths green long-dashed (cost MTS), failure paths red
short-dashed (cost MTF), negative classifications orange dot-dash (cost MTN).

- **MDP** (Fig. 2): the embedded jump chain. Edges out of Run carry the outcome's
  per-attempt probability; the edge that ends an attempt carries its time cost (the
  reward that adds up to the makespan: MTS, MTF or MTN).
- **MJP** (Fig. 3): the discrete-time chain of the paper's Materials & Methods (time in
  steps of h = 1 s): an outcome state of mean dwell d stays with probability 1 - 1/d
  (a self-loop, drawn grey and solid: it is not a chain edge) and leaves with 1/d.

Graphviz (`dot -Tjson`) lays the graph out; matplotlib draws it, because Graphviz has
no dot-dash or long/short dash patterns. The `.dot` file is written beside the images.
Numbers appear next to symbols where they are measured (`metrics/makespan.json`'s
operating point); the predictor's rates are printed only when they are not the
placeholder (`predictor_is_placeholder`), so no assumed number is shown as a result.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import sympy as sp
from matplotlib.lines import Line2D
from matplotlib.patches import Ellipse, FancyArrow, PathPatch
from matplotlib.path import Path as MplPath

from preempt.figures.style import FigureInputError, Style, read_json, save_figure
from preempt.io import write_text
from preempt.makespan import chains as mc
from preempt.makespan.spec import ChainSpec, EdgeKind

View = Literal["mdp", "mjp"]

#: matplotlib dash patterns (on, off, ... in line widths) per edge kind (the captions)
DASHES: dict[str, tuple[float, ...]] = {
    EdgeKind.SUCCESS: (7.0, 3.0),  # long dashes
    EdgeKind.FAILURE: (2.5, 2.0),  # short dashes
    EdgeKind.NEGATIVE: (6.0, 2.0, 1.2, 2.0),  # dot-dash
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
FIGURES: dict[str, tuple[str, View]] = {
    "fig2a_mdp_reactive": ("reactive", "mdp"),
    "fig2b_mdp_preemptive": ("preemptive", "mdp"),
    "fig3a_mjp_reactive": ("reactive", "mjp"),
    "fig3b_mjp_preemptive": ("preemptive", "mjp"),
}
FONT_PT = 12.0


@dataclass(frozen=True)
class DotEdge:
    """One drawn edge: its chain edge (or None for an MJP self-loop) and its label."""

    src: str
    dst: str
    kind: str  # an EdgeKind value, or "dwell" for a self-loop
    label: str  # plain text (layout), e.g. "p_TP = 0.30"
    math: str  # matplotlib mathtext of the same label
    chain_edge: bool


def _sym(name: str) -> str:
    """mathtext of a chain symbol: p_TP -> $p_{TP}$, MTS -> $\\mathrm{MTS}$."""
    if name.startswith("p_"):
        return f"p_{{{name[2:]}}}"
    return rf"\mathrm{{{name}}}"


def _value_text(expr: Any, values: Mapping[str, float], unit: str = "") -> tuple[str, str]:
    """(plain, mathtext) of a probability or time: the symbol, and its value when known."""
    e = sp.sympify(expr)
    if e.is_number:
        v = float(e)
        return f"{v:g}", f"${v:g}$"
    symbols = sorted(e.free_symbols, key=lambda s: s.name)
    plain = str(e)
    math_ = sp.latex(e, symbol_names={s: _sym(s.name) for s in symbols})
    if all(s.name in values for s in symbols):
        v = float(e.subs({s: values[s.name] for s in symbols}))
        shown = f"{v:.3g}{unit}"
        shown_math = shown.replace(" s", r"\,\mathrm{s}")
        return f"{plain} = {shown}", f"${math_} = {shown_math}$"
    return plain, f"${math_}$"


def _is_zero(v: Any) -> bool:
    e = sp.sympify(v)
    return bool(e.is_number and float(e) == 0)


def _dwell_symbol(spec: ChainSpec, state: str) -> sp.Expr:
    return sp.sympify(spec.state(state).dwell)


def drawn_edges(spec: ChainSpec, view: View, values: Mapping[str, float]) -> list[DotEdge]:
    """The edges the figure draws: one per chain edge, plus MJP self-loops (dwell)."""
    out: list[DotEdge] = []
    for e in spec.edges:
        src = spec.state(e.src)
        if view == "mdp":
            if _is_zero(src.dwell):
                plain, math_ = _value_text(e.prob, values)
            else:
                # the edge that ends the attempt carries its time cost
                dwell = _dwell_symbol(spec, e.src)
                p, m = _value_text(dwell, values, " s")
                plain, math_ = f"+{p}", f"$+${m}"
        else:
            dwell = _dwell_symbol(spec, e.src)
            if _is_zero(dwell):
                plain, math_ = _value_text(e.prob, values)
            else:
                plain, math_ = _value_text(sp.Integer(1) / dwell * sp.sympify(e.prob), values)
        out.append(DotEdge(e.src, e.dst, str(e.kind), plain, math_, True))
    if view == "mjp":
        for s in spec.transient:
            dwell = _dwell_symbol(spec, s.name)
            if _is_zero(dwell):
                continue
            plain, math_ = _value_text(1 - sp.Integer(1) / dwell, values)
            out.append(DotEdge(s.name, s.name, "dwell", plain, math_, False))
    return out


def _node_label(spec: ChainSpec, name: str, view: View) -> str:
    state = spec.state(name)
    if name in ("Run", "Done", "Broken"):
        return name
    text = name
    if view == "mdp" and name in PREDICTION and spec.name != "reactive":
        text += f"\n({PREDICTION[name]})"
    elif view == "mdp":
        text += f"\n({state.label})"
    return text


def _quote(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def chain_dot(spec: ChainSpec, view: View, values: Mapping[str, float], style: Style) -> str:
    """DOT text of the chain: one edge per chain edge (attribute chain_edge=true)."""
    lines = [
        f"digraph {_quote(spec.name + ' ' + view)} {{",
        '  graph [rankdir=LR, nodesep=0.35, ranksep=1.1, fontname="Helvetica"];',
        f'  node [shape=ellipse, fontname="Helvetica", fontsize={FONT_PT:g}];',
        f'  edge [fontname="Helvetica", fontsize={FONT_PT:g}];',
    ]
    for s in spec.states:
        shape = "doublecircle" if s.absorbing else "ellipse"
        lines.append(
            f"  {_quote(s.name)} [label={_quote(_node_label(spec, s.name, view))}, shape={shape}];"
        )
    for e in drawn_edges(spec, view, values):
        if e.chain_edge:
            color = style.edges[e.kind]
            attrs = (
                f"kind={_quote(e.kind)}, chain_edge=true, style=dashed, "
                f"class={_quote(PATTERN[EdgeKind(e.kind)])}, color={_quote(color)}, "
                "penwidth=2"
            )
        else:
            attrs = (
                f'kind="dwell", chain_edge=false, style=solid, color="{style.palette["neutral"]}"'
            )
        lines.append(f"  {_quote(e.src)} -> {_quote(e.dst)} [label={_quote(e.label)}, {attrs}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _layout(dot_text: str) -> dict[str, Any]:
    exe = shutil.which("dot")
    if exe is None:
        raise FigureInputError("Graphviz 'dot' not found on PATH (apt-get install graphviz)")
    res = subprocess.run([exe, "-Tjson"], input=dot_text.encode(), capture_output=True, check=False)
    if res.returncode != 0:
        raise FigureInputError(f"dot -Tjson failed: {res.stderr.decode()}")
    return json.loads(res.stdout)


def _points(pos: str) -> tuple[np.ndarray, np.ndarray | None]:
    """Control points of a Graphviz spline and its arrow tip ('e,x,y' prefix)."""
    tip = None
    pts = []
    for tok in pos.split():
        if tok.startswith("e,"):
            _, x, y = tok.split(",")
            tip = np.array([float(x), float(y)])
        elif tok.startswith("s,"):
            continue
        else:
            x, y = tok.split(",")[:2]
            pts.append((float(x), float(y)))
    return np.array(pts), tip


def draw_chain(dot_text: str, edges: list[DotEdge], style: Style, title: str) -> Any:
    """A matplotlib figure of the laid-out chain, with the captions' dash patterns."""
    layout = _layout(dot_text)
    x0, y0, x1, y1 = (float(v) for v in layout["bb"].split(","))
    pad = 10.0
    width_in, height_in = (x1 - x0 + 2 * pad) / 72.0, (y1 - y0 + 2 * pad) / 72.0
    fig, ax = style.figure(figsize=(width_in, height_in))
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(title, fontsize=FONT_PT + 1, loc="left")
    objects = layout.get("objects", [])
    for obj in objects:
        cx, cy = (float(v) for v in obj["pos"].split(","))
        w, h = float(obj["width"]) * 72, float(obj["height"]) * 72
        double = obj.get("shape") == "doublecircle"
        ax.add_patch(Ellipse((cx, cy), w, h, fill=False, lw=1.2, color="black"))
        if double:
            ax.add_patch(Ellipse((cx, cy), w - 8, h - 8, fill=False, lw=1.2, color="black"))
        label = obj.get("label", obj["name"]).replace("\\n", "\n").replace("\\N", obj["name"])
        ax.text(cx, cy, label, ha="center", va="center", fontsize=FONT_PT - 1)
    by_key: dict[tuple[str, str], list[DotEdge]] = {}
    for e in edges:
        by_key.setdefault((e.src, e.dst), []).append(e)
    names = {int(o["_gvid"]): o["name"] for o in objects}
    for raw in layout.get("edges", []):
        src, dst = names[int(raw["tail"])], names[int(raw["head"])]
        edge = by_key[(src, dst)].pop(0)
        pts, tip = _points(raw["pos"])
        if edge.chain_edge:
            color = style.edges[edge.kind]
            dashes = DASHES[EdgeKind(edge.kind)]
            lw = 2.0
        else:
            color, dashes, lw = style.palette["neutral"], (), 1.2
        codes = [MplPath.MOVETO] + [MplPath.CURVE4] * (len(pts) - 1)
        patch = PathPatch(MplPath(pts, codes), fill=False, color=color, lw=lw)
        if dashes:
            patch.set_linestyle((0, dashes))
        ax.add_patch(patch)
        if tip is not None:
            d = tip - pts[-1]
            n = float(np.hypot(*d)) or 1.0
            ax.add_patch(
                FancyArrow(
                    *pts[-1],
                    *d,
                    width=0.0,
                    head_width=7.0,
                    head_length=min(n, 10.0),
                    length_includes_head=True,
                    color=color,
                    lw=0,
                )
            )
        if "lp" in raw:
            lx, ly = (float(v) for v in raw["lp"].split(","))
            ax.text(
                lx,
                ly,
                edge.math,
                ha="center",
                va="center",
                fontsize=FONT_PT - 1,
                color="black",
                bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.85},
            )
    _legend(ax, edges, style)
    return fig


def _legend(ax: Any, edges: list[DotEdge], style: Style) -> None:
    kinds = [k for k in EdgeKind if any(e.kind == k for e in edges)]
    handles = [
        Line2D(
            [],
            [],
            color=style.edges[k],
            lw=2.0,
            linestyle=(0, DASHES[k]) if DASHES[k] else "-",
            label=f"{k.value} path" + (f" (cost {COST[k]})" if k in COST else ""),
        )
        for k in kinds
    ]
    if any(not e.chain_edge for e in edges):
        handles.append(
            Line2D([], [], color=style.palette["neutral"], lw=1.2, label="stay (time step h = 1 s)")
        )
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, 0.0),
        frameon=False,
        fontsize=FONT_PT - 2,
        handlelength=3.5,
        ncol=2,
    )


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


def make(
    name: str, out_stem: str | Path, style: Style, makespan: Mapping[str, Any] | None = None
) -> dict[str, Path]:
    """Write one of the four chain figures (`FIGURES`) as .dot plus the style's formats."""
    if name not in FIGURES:
        raise ValueError(f"unknown chain figure {name!r}; one of {sorted(FIGURES)}")
    policy, view = FIGURES[name]
    spec = spec_for(policy)
    values = chain_values(makespan)
    dot_text = chain_dot(spec, view, values, style)
    edges = drawn_edges(spec, view, values)
    what = "MDP" if view == "mdp" else "Markov jump process"
    fig = draw_chain(dot_text, edges, style, f"{what}, {policy} policy")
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
