"""Beyond the paper: should the robot adopt preemption? The decision as attempts accrue.

The paper notes that its closed form "might allow us to switch to an optimal policy
after the robot has undergone sufficient training". This figure shows that decision
made online (`preempt.makespan.decision.online_decisions`): after each reactive attempt
(in time order), the posterior probability that the preemptive policy is faster, the
expected saving with its credible interval, and where the recommendation flips. The
per-attempt outcomes (TP, FN, TN, FP, NCS, NCF), durations and Neg times are our
detector's on the held-out reactive experiment, from the detect stage's
`metrics/detect_decisions.csv` (rows `source == "ours"`, `set == "reactive"`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.ticker import ScalarFormatter

from preempt import config
from preempt.figures.style import FigureInputError, Style, save_figure
from preempt.makespan.decision import DEFAULT_PRIOR_ALPHA, online_decisions

REQUIRED = ("attempt_id", "success", "code", "duration_s", "decision_time_s", "source", "set")
POS, NEG, NONE = 1, -1, 0  # the detect stage's decision codes (preempt.detect.rule)
#: recommend preemption once P(faster) exceeds this (the `decide` command's default)
LEVEL = 0.95
#: the priors of `online_decisions` at its defaults, in words (printed on the figure)
PRIOR_WORDS = (
    f"prior: uniform Dirichlet ({DEFAULT_PRIOR_ALPHA:g} per outcome) on the six "
    "outcomes,\nflat on each mean time's rate"
)


def outcome_sequence(
    decisions: pd.DataFrame, experiment: str = "reactive", source: str = "ours"
) -> tuple[list[str], np.ndarray, np.ndarray]:
    """(outcomes, durations_s, negative_s) of one experiment's attempts, in time order."""
    missing = [c for c in REQUIRED if c not in decisions.columns]
    if missing:
        raise FigureInputError(f"decisions table lacks columns {missing}; rerun `dvc repro detect`")
    rows = decisions[(decisions["source"] == source) & (decisions["set"] == experiment)]
    if rows.empty:
        raise FigureInputError(
            f"decisions table has no rows with source={source!r}, set={experiment!r} "
            "(the detect stage needs a trained model: `dvc repro train detect`)"
        )
    rows = rows.sort_values("attempt_id", kind="stable")  # ids are in start-time order
    success = rows["success"].astype(str).str.lower().isin(("true", "1")).to_numpy()
    code = rows["code"].to_numpy(int)
    bad = sorted(set(code) - {POS, NEG, NONE})
    if bad:
        raise FigureInputError(f"decisions table: unknown decision codes {bad}")
    names = np.select(
        [
            success & (code == POS),
            success & (code == NEG),
            success,
            ~success & (code == NEG),
            ~success & (code == POS),
        ],
        ["tp", "fn", "ncs", "tn", "fp"],
        default="ncf",
    )
    neg = np.where(code == NEG, rows["decision_time_s"].to_numpy(float), np.nan)
    return list(names), rows["duration_s"].to_numpy(float), neg


#: the saving panel's y range (s): the first attempts' intervals are far wider, and
#: drawn whole they would flatten everything after them (the panel says where it clips)
SAVING_LIMITS_S = (-100.0, 150.0)


def make(
    decisions: pd.DataFrame, out_stem: str | Path, style: Style, seed: int = 0
) -> dict[str, Path]:
    """Write the two-panel figure (P(preemption faster); expected saving), single column.

    The attempt axis is logarithmic: the decision is made in the first tens of attempts,
    and a linear axis leaves that to a sliver of a mostly flat panel.
    """
    outcomes, durations, negative = outcome_sequence(decisions)
    online = online_decisions(outcomes, durations, negative, seed=seed, level=LEVEL)
    n = np.arange(1, len(outcomes) + 1)
    fig, (top, bottom) = style.print_figure("single", 3.9, nrows=2, sharex=True)
    blue = style.policy("preemptive")
    top.plot(n, online.p_preemption_faster, color=blue, lw=1.3)
    top.axhline(LEVEL, color="black", ls=":", lw=0.8, label=f"adopt above {LEVEL:g}")
    top.fill_between(
        n,
        0,
        1,
        where=online.recommend,
        color=blue,
        alpha=0.1,
        lw=0,
        transform=top.get_xaxis_transform(),
        label="preemption recommended",
    )
    for i in online.flips:
        top.axvline(n[i], color=style.palette["neutral"], ls="--", lw=0.8)
        top.annotate(
            f"adopted after\n{n[i]} attempts",
            xy=(n[i], 0.62),
            xycoords=("data", "axes fraction"),
            xytext=(4, 0),
            textcoords="offset points",
            va="center",
        )
    finite = online.p_preemption_faster[np.isfinite(online.p_preemption_faster)]
    top.set_ylim(min(0.5, float(finite.min()) - 0.05) if finite.size else 0.0, 1.02)
    top.set_ylabel("P(preemption faster)")
    top.legend(frameon=False, loc="lower right")
    bottom.fill_between(
        n,
        online.interval_low_s,
        online.interval_high_s,
        color=blue,
        alpha=0.2,
        lw=0,
        label=f"95 % credible interval (at the end: {online.interval_low_s[-1]:.0f} to "
        f"{online.interval_high_s[-1]:.0f} s)",
    )
    bottom.plot(
        n,
        online.expected_saving_s,
        color=blue,
        lw=1.3,
        label=f"expected saving ({online.expected_saving_s[-1]:.0f} s after {n[-1]})",
    )
    bottom.axhline(0, color="black", lw=0.6)
    lo, hi = SAVING_LIMITS_S
    bottom.set_ylim(lo, hi)
    wide = np.flatnonzero((online.interval_low_s < lo) | (online.interval_high_s > hi))
    if wide.size:
        bottom.text(
            0.02,
            0.04,
            f"interval off the axis until\nattempt {n[wide[-1]]} "
            f"({np.nanmin(online.interval_low_s):.0f} to "
            f"{np.nanmax(online.interval_high_s):.0f} s)",
            transform=bottom.transAxes,
            va="bottom",
        )
    bottom.set_ylabel("saved by preemption\n(s per episode)")
    bottom.set_xlabel("held-out reactive attempts seen, in time order")
    bottom.set_xscale("log")
    first = int(n[np.flatnonzero(np.isfinite(online.p_preemption_faster))[0]])
    bottom.set_xticks(sorted({first, *(t for t in (10, 100) if first < t < n[-1]), int(n[-1])}))
    bottom.xaxis.set_major_formatter(ScalarFormatter())
    bottom.legend(frameon=False, loc="upper right")
    top.set_title("Adopting preemption online (our detector)", loc="left")
    fig.supxlabel(
        f"{PRIOR_WORDS}; drawn from attempt {first},\nthe first with every mean time observed",
        fontsize=style.small_font, color="#333333", x=0.0, ha="left",
    )  # fmt: skip
    return save_figure(fig, out_stem, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_adoption_decision --input decisions=metrics/detect_decisions.csv`."""
    del name
    seed = int(config.section(dict(params), "seed"))
    return make(pd.read_csv(inputs["decisions"]), out, style, seed=seed)
