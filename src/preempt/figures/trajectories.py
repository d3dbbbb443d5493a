"""fig_trajectories: the paper's three trajectories of classification over time, counted.

The paper says classification "seemed to follow 3 different trajectories": immediate
(the first window already over 0.90), fluctuating between the classes, and (least often)
nearly monotone, with no counts. Here every attempt's detector trace is classified by
the rule of `preempt.analysis.trajectories` (printed in the figure) and counted, for
three detector-by-attempt sets:

- our detector on the held-out reactive experiment (`models`, as the detect stage runs
  it: one output per 20 ms step from the first full window after contact);
- our detector on the preemptive experiment's attempts, from the first-window starts the
  detect stage used there (aligned to the authors' first output): the same F/T streams
  as the next set, cut where the authors' detector preempted them;
- the authors' recorded detector on the preemptive experiment (the store's `detector`
  columns: its live output, updated about every 10 s).

Top: the share of each kind per set (counts written). Bottom, per paper kind: one
exemplar trace per set, P(decided class) against time in the attempt, the exemplar being
the attempt of median decision time among the set's attempts of that kind (ties by
attempt id; `preempt.figures.exemplars`). Our traces are recomputed from the store and
the model and must reach the decisions of metrics/detect_decisions.csv; the recorded
decisions must be the store's `detector_decision` (else an input is stale).

Inputs: `store`, `model`, `decisions`. Params: `detect` (our rule), `data.window`,
`data.sample_period_s`, `stats.time_source`, `data.detector.decision_threshold` (the
recorded detector's threshold).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from preempt import config
from preempt.analysis.trajectories import KINDS, PAPER_KINDS, RULE_TEXT, classify
from preempt.data.store import Store
from preempt.detect.rule import NEG
from preempt.figures.exemplars import median_row
from preempt.figures.our_traces import detector
from preempt.figures.style import (
    MIN_FONT_PT,
    FigureInputError,
    Style,
    require_inputs,
    save_figure,
)

#: (key, label, decisions source, decisions set / store experiment)
SETS = (
    ("ours_reactive", "ours, reactive\n(held out)", "ours", "reactive"),
    ("ours_preemptive", "ours, preemptive\nattempts", "ours", "preemptive"),
    ("recorded", "authors' recorded,\npreemptive", "authors", "preemptive"),
)
KIND_COLOURS = {
    "immediate": "#444444",
    "monotone": "#999999",
    "fluctuating": "#F0E442",  # Okabe-Ito yellow
    "undecided": "#FFFFFF",
    "no output": "#DDDDDD",
}
SHORT = {
    "ours_reactive": "ours, reactive (held out)",
    "ours_preemptive": "ours, preemptive attempts",
    "recorded": "authors' recorded, preemptive",
}
LINE_STYLES = {"ours_reactive": "-", "ours_preemptive": "--", "recorded": "-"}
#: the decision's marker per set: filled, hollow and larger, black; two decisions at
#: the same time and probability stay two visible stars
DECISION_LOOK = {
    "ours_reactive": {"ms": 6, "mfc": None},
    "ours_preemptive": {"ms": 10, "mfc": "none"},
    "recorded": {"ms": 6, "mfc": None},
}


@dataclass(frozen=True)
class Attempt:
    """One attempt's classified trace: kind, times (s) and P(success), P(failure)."""

    attempt_id: int
    kind: str
    switches: int
    time_s: np.ndarray  # (K,) time in the attempt of each output
    probs: np.ndarray  # (K, 2)
    decision_index: int  # into time_s / probs, -1: none
    code: int

    @property
    def decision_time_s(self) -> float:
        return float(self.time_s[self.decision_index]) if self.decision_index >= 0 else np.nan


def _times(store: Any, aid: int, index: np.ndarray, time_source: str, period: float) -> np.ndarray:
    """Time (s) in attempt `aid` of its sample indices, under `stats.time_source`."""
    if time_source == "samples":
        return index * period
    t = np.asarray(store.attempt(aid).t, dtype=float)
    return t[index]


def ours(
    store: Any, rows: pd.DataFrame, scorer: Any, rule: Any, time_source: str, period: float
) -> list[Attempt]:
    """Our detector's trace of each decisions row, checked against the row's decision."""
    out = []
    for row in rows.itertuples():
        aid, start = int(row.attempt_id), int(row.start_index)
        ft = store.ft[store.rows(aid)]
        empty = start < 0 or ft.shape[0] - start < scorer.window
        probs = np.empty((0, 2)) if empty else scorer.stream_probs(ft[start:])
        tr = classify(probs, rule.threshold, rule.inclusive)
        index = start + scorer.window - 1 + np.arange(probs.shape[0])
        decided = start + scorer.window - 1 + tr.decision_step if tr.decision_step >= 0 else -1
        if tr.code != int(row.code) or decided != int(row.decision_index):
            raise FigureInputError(
                f"attempt {aid}: our detector decides code {tr.code} at sample {decided}, the "
                f"decisions table says {int(row.code)} at {int(row.decision_index)}: rerun detect"
            )
        times = _times(store, aid, index, time_source, period)
        out.append(Attempt(aid, tr.kind, tr.switches, times, probs, tr.decision_step, tr.code))
    return out


def recorded(
    store: Any, ids: np.ndarray, threshold: float, time_source: str, period: float
) -> list[Attempt]:
    """The authors' recorded trace of each attempt, checked against the store's decision."""
    codes = {"success": 1, "failure": NEG, "none": 0}
    out = []
    for aid in ids:
        aid = int(aid)
        probs = np.asarray(store.detector[store.rows(aid)], dtype=float)
        tr = classify(probs, threshold)
        stored = store.attempts.loc[aid]
        if tr.code != codes[str(stored["detector_decision"])] or (
            tr.decision_step != int(stored["detector_decision_index"])
        ):
            raise FigureInputError(
                f"attempt {aid}: the recorded trace decides {tr.code} at {tr.decision_step}, the "
                f"store says {stored['detector_decision']} at {stored['detector_decision_index']}"
            )
        keep = np.flatnonzero(~np.isnan(probs).any(axis=1))
        step = int(np.searchsorted(keep, tr.decision_step)) if tr.decision_step >= 0 else -1
        times = _times(store, aid, keep, time_source, period)
        out.append(Attempt(aid, tr.kind, tr.switches, times, probs[keep], step, tr.code))
    return out


def exemplar(attempts: list[Attempt], kind: str) -> Attempt | None:
    """The attempt of median decision time among those of `kind` (ties: smallest id)."""
    pool = [a for a in attempts if a.kind == kind]
    if not pool:
        return None
    frame = pd.DataFrame(
        {"attempt_id": [a.attempt_id for a in pool], "t": [a.decision_time_s for a in pool]}
    )
    aid = int(median_row(frame, "t", "attempt_id")["attempt_id"])
    return next(a for a in pool if a.attempt_id == aid)


def _shares(ax: Any, sets: Mapping[str, list[Attempt]], labels: Mapping[str, str]) -> None:
    """One 100 % bar per set, split by kind, with each count written."""
    for y, attempts in enumerate(sets.values()):
        n = len(attempts)
        left = 0.0
        for kind in KINDS:
            k = sum(a.kind == kind for a in attempts)
            if not k:
                continue
            ax.barh(
                y, k / n, left=left, height=0.6, color=KIND_COLOURS[kind], edgecolor="#555555",
                lw=0.5, hatch="///" if kind == "undecided" else None,
            )  # fmt: skip
            if k / n >= 0.06:
                dark = kind == "immediate"
                ax.text(
                    left + k / (2 * n), y, f"{k}\n{k / n:.0%}", ha="center", va="center",
                    color="white" if dark else "black", linespacing=0.9,
                )  # fmt: skip
            else:  # too narrow to hold its count: the count under the segment
                ax.text(
                    min(left + k / (2 * n), 0.985), y + 0.33, f"{k} ({k / n:.0%})",
                    ha="center" if left + k / n < 0.95 else "right", va="top",
                    fontsize=MIN_FONT_PT,
                )  # fmt: skip
            left += k / n
    ax.set_yticks(range(len(sets)), [f"{labels[k]}, n = {len(v)}" for k, v in sets.items()])
    ax.set_ylim(len(sets) - 0.5, -0.5)
    ax.set_xlim(0, 1)
    ax.set_xlabel("share of the set's attempts")
    ax.grid(False)


def make(
    sets: Mapping[str, list[Attempt]],
    thresholds: Mapping[str, float],
    out: Path,
    style: Style,
) -> dict[str, Path]:
    """Write the figure: shares per set on top, one exemplar per paper kind below."""
    labels = {k: label for k, label, _, _ in SETS}
    colours = {
        "ours_reactive": style.policy("ours"),
        "ours_preemptive": style.policy("ours"),
        "recorded": "#000000",
    }
    fig, axes = style.print_figure(
        "double", 5.0, nrows=2, ncols=len(PAPER_KINDS), gridspec_kw={"height_ratios": [0.8, 1.0]}
    )
    grid = axes[0, 0].get_gridspec()
    for ax in axes[0]:
        ax.remove()
    top = fig.add_subplot(grid[0, :])
    _shares(top, sets, labels)
    top.set_title("Trajectory kinds per detector and attempt set", loc="left")
    handles = [
        Patch(
            facecolor=KIND_COLOURS[k], edgecolor="#555555", label=k,
            hatch="///" if k == "undecided" else None,
        )
        for k in KINDS
    ]  # fmt: skip
    top.legend(handles=handles, loc="lower left", bbox_to_anchor=(0.0, 1.08), ncol=5, frameon=False)
    bottom = axes[1]
    for ax, kind in zip(bottom, PAPER_KINDS, strict=True):
        for key, attempts in sets.items():
            a = exemplar(attempts, kind)
            if a is None:
                continue
            final = 1 if a.code == NEG else 0
            upto = a.decision_index + 1  # the trajectory is what leads to the decision
            ax.step(
                a.time_s[:upto], a.probs[:upto, final], where="post", color=colours[key],
                ls=LINE_STYLES[key], lw=1.0,
                label=f"attempt {a.attempt_id}: {'Neg' if a.code == NEG else 'Pos'}",
            )  # fmt: skip
            decided = a.probs[a.decision_index, final]
            look = DECISION_LOOK[key]
            ax.plot(a.decision_time_s, decided, "*", color=colours[key], ms=look["ms"],
                    mfc=look["mfc"] or colours[key], mew=0.9, zorder=4)  # fmt: skip
        for value in sorted(set(thresholds.values())):
            ax.axhline(value, color="black", ls=":", lw=0.8)
        ax.set_title(kind, loc="left")
        ax.set_xlabel("time in attempt (s)")
        ax.set_ylim(0, 1.03)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(frameon=False, loc="lower right", handlelength=1.5)
        else:
            ax.text(0.5, 0.5, f"no {kind} attempt", ha="center", transform=ax.transAxes)
    bottom[0].set_ylabel("P(the class decided)")
    sets_key = [
        Line2D([], [], color=colours[key], ls=LINE_STYLES[key], lw=1.0, marker="*",
               ms=DECISION_LOOK[key]["ms"], mfc=DECISION_LOOK[key]["mfc"] or colours[key],
               label=SHORT[key])
        for key in sets
    ]  # fmt: skip
    fig.legend(handles=sets_key, loc="outside lower center", ncol=len(sets_key), frameon=False,
               title="line and decision (★) per set; each panel names its attempts",
               title_fontsize=style.small_font)  # fmt: skip
    rule = "Rule: " + ";\n".join(RULE_TEXT.split("; "))
    rule += (
        ".\nBelow: per kind and set, the attempt of median decision time, up to its decision (star)"
    )
    fig.suptitle(rule, x=0.01, ha="left", fontsize=style.small_font)
    return save_figure(fig, out, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_trajectories`: inputs `store`, `model`, `decisions`."""
    require_inputs(name, inputs, "store", "model", "decisions")
    scorer, rule = detector(name, inputs, params)
    threshold = float(config.section(dict(params), "data", "detector", "decision_threshold"))
    time_source = str(config.section(params, "stats", "time_source"))
    period = float(config.section(params, "data", "sample_period_s"))
    store = Store.load(inputs["store"])
    decisions = pd.read_csv(inputs["decisions"])
    sets: dict[str, list[Attempt]] = {}
    for key, _, source, which in SETS:
        rows = decisions[(decisions["source"] == source) & (decisions["set"] == which)]
        if rows.empty:
            raise FigureInputError(f"decisions table: no {source} rows on {which}; rerun detect")
        if source == "ours":
            sets[key] = ours(store, rows, scorer, rule, time_source, period)
        else:
            ids = rows["attempt_id"].to_numpy()
            sets[key] = recorded(store, ids, threshold, time_source, period)
    return make(sets, {"ours": rule.threshold, "recorded": threshold}, out, style)
