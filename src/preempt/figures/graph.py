"""Graphviz layouts drawn by matplotlib at print size (the chains of Fig. 2/3, the tree of 4C).

Why not Graphviz's own renderer: it has no dot-dash or long/short dash patterns, no
mathtext, and sizes its labels with its own font metrics, so labels drawn in another
font overlap the edges beside them. Here every label is measured first with
matplotlib's metrics at the size it is printed (`text_size`) and handed to Graphviz as
a fixed-size box (`fixed_label`), so the layout reserves exactly the space the drawn
text takes; `dot -Tjson` then gives positions in points, and the figure is drawn 1:1
(one layout point is one printed point), so fonts print at the size they are set.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.patches import Ellipse, FancyArrow, FancyBboxPatch, PathPatch
from matplotlib.path import Path as MplPath

from preempt.figures.style import FigureInputError, Style

__all__ = [
    "Canvas",
    "curve",
    "draw_edge",
    "draw_node",
    "fixed_label",
    "label_position",
    "layout",
    "quote",
    "spline",
    "text_size",
]

#: Graphviz's unit: 72 points per inch
POINTS_PER_IN = 72.0
_RENDERER = RendererAgg(1, 1, POINTS_PER_IN)  # at 72 dpi one pixel is one point


def text_size(text: str, size_pt: float, *, code: bool = False) -> tuple[float, float]:
    """(width, height) in points of `text` as matplotlib draws it: mathtext where a line
    has `$`, or with `code` monospace taken literally (`ax.text(..., parse_math=False)`)."""
    prop = FontProperties(size=size_pt, family="monospace" if code else None)
    widths, heights = [], []
    for line in text.split("\n"):
        math = "$" in line and not code
        w, h, _ = _RENDERER.get_text_width_height_descent(line or " ", prop, ismath=math)
        widths.append(w)
        heights.append(max(h, size_pt * 1.15))
    return max(widths), sum(heights)


def quote(s: str) -> str:
    """A DOT string literal."""
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def fixed_label(width_pt: float, height_pt: float) -> str:
    """An empty HTML label of exactly this size: Graphviz reserves the space, we draw."""
    return (
        f'<<TABLE BORDER="0" CELLBORDER="0" CELLPADDING="0" CELLSPACING="0" FIXEDSIZE="TRUE" '
        f'WIDTH="{max(1, round(width_pt))}" HEIGHT="{max(1, round(height_pt))}"><TR><TD></TD>'
        "</TR></TABLE>>"
    )


def layout(dot_text: str) -> dict[str, Any]:
    """Graphviz's layout of `dot_text` (`dot -Tjson`): positions in points."""
    exe = shutil.which("dot")
    if exe is None:
        raise FigureInputError("Graphviz 'dot' not found on PATH (apt-get install graphviz)")
    res = subprocess.run([exe, "-Tjson"], input=dot_text.encode(), capture_output=True, check=False)
    if res.returncode != 0:
        raise FigureInputError(f"dot -Tjson failed: {res.stderr.decode()}")
    return json.loads(res.stdout)


def spline(pos: str) -> tuple[np.ndarray, np.ndarray | None]:
    """Control points of a Graphviz edge spline and its arrow tip (the 'e,x,y' prefix)."""
    tip = None
    pts = []
    for tok in pos.split():
        if tok.startswith("e,"):
            _, x, y = tok.split(",")
            tip = np.array([float(x), float(y)])
        elif not tok.startswith("s,"):
            x, y = tok.split(",")[:2]
            pts.append((float(x), float(y)))
    return np.array(pts), tip


def curve(pts: np.ndarray, per_segment: int = 24) -> np.ndarray:
    """Points along a Graphviz spline (a start point, then cubic Bezier triples)."""
    t = np.linspace(0.0, 1.0, per_segment)[:, None]
    out = [pts[:1]]
    for i in range(0, len(pts) - 3, 3):
        p0, p1, p2, p3 = pts[i : i + 4]
        out.append(
            (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t**2 * p2 + t**3 * p3
        )
    return np.vstack(out)


def label_position(
    pos: str, lp: tuple[float, float], size: tuple[float, float], reach_pt: float = 3.0
) -> tuple[float, float]:
    """Where to draw an edge's label of `size` (w, h): Graphviz's `lp` when its box lies
    within `reach_pt` of the edge, else on the edge at its point nearest `lp`.

    Graphviz reserves the label's space beside the edge's route, but a long edge may be
    routed away from it: the label would then float, so it is put on its edge instead
    (drawn on a white ground that breaks the line).
    """
    pts = curve(spline(pos)[0])
    centre = np.asarray(lp, dtype=float)
    half = np.asarray(size, dtype=float) / 2
    outside = np.maximum(np.abs(pts - centre) - half, 0.0)
    gap = np.hypot(outside[:, 0], outside[:, 1])
    if float(gap.min()) <= reach_pt:
        return float(centre[0]), float(centre[1])
    nearest = pts[int(np.argmin(np.hypot(*(pts - centre).T)))]
    return float(nearest[0]), float(nearest[1])


@dataclass(frozen=True)
class Canvas:
    """A figure whose data coordinates are layout points, drawn 1:1 at print size.

    The graph's bounding box sits at the top; `below_pt` points under it are left for
    a legend or a note (figure coordinates: `below_frac` of the height).
    """

    fig: Figure
    ax: Any
    below_frac: float

    @classmethod
    def make(
        cls, style: Style, bb: Sequence[float], width_in: float, below_pt: float = 0.0
    ) -> Canvas:
        """The canvas for a layout bounding box `bb` (x0, y0, x1, y1), `width_in` wide."""
        x0, y0, x1, y1 = bb
        pad = 4.0
        w_pt, h_pt = x1 - x0 + 2 * pad, y1 - y0 + 2 * pad
        if w_pt > width_in * POINTS_PER_IN + 0.5:
            raise FigureInputError(
                f"graph is {w_pt / POINTS_PER_IN:.2f} in wide, over its print width {width_in} in"
            )
        total_h = h_pt + below_pt
        fig, _ = style.figure(figsize=(width_in, total_h / POINTS_PER_IN))
        fig.clf()
        frac_w = w_pt / (width_in * POINTS_PER_IN)
        ax = fig.add_axes((0.0, below_pt / total_h, frac_w, h_pt / total_h))
        ax.set_xlim(x0 - pad, x1 + pad)
        ax.set_ylim(y0 - pad, y1 + pad)
        ax.set_aspect("equal")
        ax.axis("off")
        return cls(fig, ax, below_pt / total_h)


def draw_node(
    ax: Any,
    obj: dict[str, Any],
    text: str,
    size_pt: float,
    *,
    shape: str = "ellipse",
    fill: str = "white",
    edge: str = "black",
    lw: float = 1.0,
) -> None:
    """One laid-out node (`obj` from the layout's objects): ellipse, double circle or box."""
    cx, cy = (float(v) for v in obj["pos"].split(","))
    w, h = float(obj["width"]) * POINTS_PER_IN, float(obj["height"]) * POINTS_PER_IN
    if shape in ("box", "rounded"):
        style = "round,pad=0,rounding_size=4" if shape == "rounded" else "square,pad=0"
        ax.add_patch(
            FancyBboxPatch((cx - w / 2, cy - h / 2), w, h, boxstyle=style, fc=fill, ec=edge, lw=lw)
        )
    else:
        ax.add_patch(Ellipse((cx, cy), w, h, fc=fill, ec=edge, lw=lw))
        if shape == "doublecircle":
            ax.add_patch(Ellipse((cx, cy), w - 5, h - 5, fill=False, ec=edge, lw=lw))
    ax.text(
        cx,
        cy,
        text,
        ha="center",
        va="center",
        fontsize=size_pt,
        linespacing=1.1,
    )


def path_length(path: MplPath) -> float:
    """The length of a drawn path (in its own units, points here), by fine sampling."""
    v = path.interpolated(24).vertices
    return float(np.hypot(*np.diff(v, axis=0).T).sum())


def fitted_dashes(dashes: tuple[float, ...], length: float, lw: float) -> tuple[float, ...]:
    """`dashes` stretched (by at most half a period) so that a line `length` long ends
    on a whole dash: a cut-off stub at the arrowhead reads as another edge's pattern."""
    period, gap = sum(dashes) * lw, dashes[-1] * lw
    whole = max(1, round((length + gap) / period))  # n whole periods, less the last gap
    scale = length / (whole * period - gap)
    return tuple(d * scale for d in dashes)


def draw_edge(
    ax: Any,
    pos: str,
    color: str,
    *,
    dashes: tuple[float, ...] = (),
    lw: float = 1.5,
    alpha: float = 1.0,
    head_pt: float = 7.0,
) -> None:
    """One laid-out edge (its 'pos' spline) with an arrowhead `head_pt` long, dashed when
    `dashes` is set."""
    pts, tip = spline(pos)
    codes = [MplPath.MOVETO] + [MplPath.CURVE4] * (len(pts) - 1)
    path = MplPath(pts, codes)
    patch = PathPatch(path, fill=False, color=color, lw=lw, alpha=alpha)
    if dashes:
        patch.set_linestyle((0, fitted_dashes(dashes, path_length(path), lw)))
    ax.add_patch(patch)
    if tip is not None:
        d = tip - pts[-1]
        n = float(np.hypot(*d)) or 1.0
        ax.add_patch(
            FancyArrow(
                *pts[-1],
                *d,
                width=0.0,
                head_width=head_pt * 0.7,
                head_length=min(n, head_pt),
                length_includes_head=True,
                color=color,
                alpha=alpha,
                lw=0,
            )
        )
