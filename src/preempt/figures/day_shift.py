"""Makespan against days since the training day (stage fig_day_shift, issue 25).

Reads `zoo`: metrics/zoo.json (stage zoo): the best detector's out-of-fold training score
with its interval (`best_training_vs_verification`, drawn at day 0), and per recording day
its verification Eq. 1 (derived, unit step) and the reference model's paper rule beside it
(`per_day`: that day's attempts alone, 95 % bootstrap of that day's episodes); the pooled
verification value of the best detector as a dashed line. A day whose interval reaches an
infinite makespan (a replicate that aborts every success) is drawn to the top edge with a
caret.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from preempt.figures.style import OKABE_ITO, FigureInputError, Style, read_json, save_figure
from preempt.figures.uncertainty import INTERVAL_WORDS

#: (colour, marker, x shift in days) of the best detector and the reference's paper rule
SERIES = {"best": ("reddish_purple", "o", -0.12), "reference": ("black", "s", 0.12)}


def _rule_days(zoo: Mapping[str, Any], model: str, rule: str) -> dict[str, Any]:
    entry = zoo["models"][model]
    key = {"paper": "paper_rule", "cv": "cv_rule"}.get(rule)
    found = entry[key] if key else entry["policies"][rule]
    return found["verification_intervals"].get("per_day") or {}


def series(zoo: Mapping[str, Any]) -> dict[str, list[tuple[int, float, float, float]]]:
    """{name: [(days since training, Eq. 1, low, high)]} of the best detector (where the
    zoo has one) and the reference's paper rule (raises without recording days)."""
    best, rec = zoo.get("best"), zoo.get("recording_days")
    if rec is None:
        raise FigureInputError("zoo metrics have no recording days: rerun `dvc repro zoo`")
    since = rec["days_since_training"]
    picks = {"reference": (zoo["reference"], "paper")}
    if best is not None:  # none where no row has a training score (every one undefined)
        picks = {"best": (best["model"], best["rule"]), **picks}
    out: dict[str, list[tuple[int, float, float, float]]] = {}
    for name, (model, rule) in picks.items():
        days = _rule_days(zoo, model, rule)
        out[name] = [
            (int(since[d]), _num(v["eq1"]["value_s"]), *(_num(x) for x in v["eq1"]["ci_s"]))
            for d, v in days.items()
        ]
    return out


def _num(x: float | None) -> float:
    return math.inf if x is None else float(x)


def _label(zoo: Mapping[str, Any], name: str) -> str:
    best = zoo["best"]
    if name == "best":
        return f"best detector ({best['model']}, {best['rule']} rule)"
    return f"{zoo['reference']}, paper's rule"


def make(zoo: Mapping[str, Any], out: Path, style: Style) -> dict[str, Path]:
    """The figure from the zoo's metrics, at single-column print size."""
    lines = series(zoo)
    gap = zoo.get("best_training_vs_verification")
    finite = [y for pts in lines.values() for p in pts for y in p[1:] if math.isfinite(y)]
    if gap is not None:
        finite += [y for y in gap["training"]["eq1"]["ci_s"] if y is not None]
    top = 1.1 * max(finite) if finite else 100.0
    fig, ax = style.print_figure("single", 3.2)
    for name, pts in lines.items():
        colour, marker, shift = SERIES[name]
        c = OKABE_ITO[colour]
        for x, _, lo, hi in pts:
            ax.vlines(x + shift, min(lo, top), min(hi, top), colors=c, linewidth=1.0)
            if not math.isfinite(hi):
                ax.scatter([x + shift], [top], marker="^", s=14, color=c)
        ax.scatter(
            [p[0] + shift for p in pts],
            [min(p[1], top) for p in pts],
            marker=marker,
            s=18,
            color=c,
            zorder=3,
            label=_label(zoo, name),
        )
    if gap is not None:
        train = gap["training"]["eq1"]
        c = OKABE_ITO[SERIES["best"][0]]
        lo, hi = (_num(x) for x in train["ci_s"])
        ax.vlines(0, lo, min(hi, top), colors=c, linewidth=1.0)
        ax.scatter(
            [0],
            [min(_num(train["value_s"]), top)],
            marker="o",
            s=18,
            facecolor="white",
            edgecolor=c,
            label="best detector, out of fold on training",
        )
        pooled = gap["verification"]["eq1"]["value_s"]
        if pooled is not None and math.isfinite(pooled):
            ax.axhline(
                pooled,
                color=c,
                linestyle="--",
                linewidth=0.8,
                label="best detector, all verification days",
            )
    ax.set_ylim(top=1.04 * top)  # room for the carets
    ax.set_xlabel("days since the training day (0: out-of-fold on training)")
    ax.set_ylabel("Eq. 1 makespan (s)")
    ax.set_title(
        f"Per recording day; bars: {INTERVAL_WORDS['episodes']}", fontsize=style.small_font
    )
    fig.legend(loc="outside lower center", frameon=False, ncols=1)
    return save_figure(fig, out, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_day_shift --input zoo=metrics/zoo.json` (`params` unread: the
    metrics hold the days and the intervals)."""
    del name, params
    zoo = read_json(inputs["zoo"], "the zoo metrics")
    return make(zoo, Path(out), style)
