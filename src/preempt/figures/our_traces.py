"""Fig. 5A-C from OUR detector: F/T readings and its output on reactive attempts.

The paper's Fig. 5A-C show forces (top), torques (middle) and the classifier's output
(bottom) of an attempt that stayed "unclassified" (A), a true negative (B) and a false
positive (C), forces and torques normalised, with prediction starting only after the
first full window. Here the classifier is the one the train stage exported
(`models/train/model.pt`), run by the detect stage's offline detector
(`preempt.detect.offline`) on the held-out reactive experiment: one probability per
20 ms step from the first full window after contact to the attempt's end.

Which attempt (`KEYS`): of the reactive attempts in the figure's cell (the detect
stage's `metrics/detect_decisions.csv`, rows `source == "ours"`, `set == "reactive"`),
the one of median decision time (B: TN, C: FP), or of median duration where the cell has
no decision (A: NCS or NCF); ties by attempt id, the lower median for an even count
(`preempt.figures.exemplars`), so the choice is deterministic and typical rather than
extreme. A model with no attempt in the cell (a CI-sized one may have no FP) gets the
median-duration attempt of the cell's true label instead, and the title says so. The trace is
recomputed from the store and the model and must reach the decision the table records
(else the table is stale: rerun `dvc repro detect`).

Normalisation (the paper does not say how): each channel divided by its largest
absolute value in the attempt, as in `detector_traces` (the authors' recorded detector),
so the two versions of the figure read alike.

Inputs (`--input KEY=PATH`): `store` (data/store), `model` (the train stage's `models`
folder: `model.pt`, or `model.npz` for MiniRocket), `decisions`
(metrics/detect_decisions.csv). Params: `detect` (the rule), `data.window`,
`data.sample_period_s`, `stats.time_source`.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from preempt import config
from preempt.data.store import Store
from preempt.detect.confusion import cells
from preempt.detect.offline import start_indices
from preempt.detect.rule import CODE_NAMES, DecisionRule, first_crossings
from preempt.detect.scorer import ModelFileError, load_scorer
from preempt.figures.detector_traces import CHANNEL_COLOURS
from preempt.figures.exemplars import median_row
from preempt.figures.style import FigureInputError, Style, require_inputs, save_figure

__all__ = ["CELLS", "FALLBACK", "KEYS", "Trace", "detector", "draw", "make", "pick", "trace"]

log = logging.getLogger(__name__)

#: figure name -> (panel letter and title, the outcome cells it may show)
CELLS: dict[str, tuple[str, tuple[str, ...]]] = {
    "fig5a_unclassified": ("A: unclassified", ("ncs", "ncf")),
    "fig5b_true_negative": ("B: true negative", ("tn",)),
    "fig5c_false_positive": ("C: false positive", ("fp",)),
}
#: when a cell is empty, the attempts drawn from instead (same true label)
FALLBACK: dict[str, tuple[str, ...]] = {
    "fig5a_unclassified": ("tp", "fn", "ncs", "tn", "fp", "ncf"),
    "fig5b_true_negative": ("tn", "fp", "ncf"),
    "fig5c_false_positive": ("tn", "fp", "ncf"),
}
#: figure name -> the decisions column its exemplar is the median of, and its words
KEYS: dict[str, tuple[str, str]] = {
    "fig5a_unclassified": ("duration_s", "median duration"),
    "fig5b_true_negative": ("decision_time_s", "median decision time"),
    "fig5c_false_positive": ("decision_time_s", "median decision time"),
}
FALLBACK_KEY = ("duration_s", "median duration")
CELL_NAMES = {"tp": "TP", "fn": "FN", "tn": "TN", "fp": "FP", "ncs": "NCS", "ncf": "NCF"}
REQUIRED = (
    "attempt_id", "success", "code", "duration_s", "decision_time_s", "decision_index",
    "source", "set",
)  # fmt: skip


def _bool(values: pd.Series) -> np.ndarray:
    return values.astype(str).str.lower().isin(("true", "1")).to_numpy()


def pick(decisions: pd.DataFrame, name: str, experiment: str = "reactive") -> pd.Series:
    """The decisions row of figure `name`'s exemplar (`KEYS`), with its `cell` and `rule`."""
    missing = [c for c in REQUIRED if c not in decisions.columns]
    if missing:
        raise FigureInputError(f"decisions table lacks columns {missing}; rerun `dvc repro detect`")
    rows = decisions[(decisions["source"] == "ours") & (decisions["set"] == experiment)]
    if rows.empty:
        raise FigureInputError(
            f"decisions table has no rows with source='ours', set={experiment!r}: "
            "the detect stage needs a trained model (`dvc repro train detect`)"
        )
    cell = cells(_bool(rows["success"]), rows["code"].to_numpy(int))
    title, allowed = CELLS[name]
    chosen = np.isin(cell, allowed)
    key, words = KEYS[name]
    group = allowed
    if not chosen.any():
        # e.g. a CI-sized model without a single FP: show the cell's true-label group
        # instead (the title names the substitution) rather than no figure at all
        chosen = np.isin(cell, FALLBACK[name])
        key, words = FALLBACK_KEY
        group = FALLBACK[name]
        log.warning(
            "%s: our detector has no %s attempt in %s; showing the median of %s instead",
            name,
            experiment,
            "/".join(allowed),
            "/".join(FALLBACK[name]),
        )
    if not chosen.any():
        raise FigureInputError(f"our detector has no {experiment} attempt in {allowed} ({title})")
    pool = rows[chosen].copy()
    pool["cell"] = cell[chosen]
    row = median_row(pool, key, "attempt_id").copy()
    row["rule"] = f"{words} of the {len(pool)} {'/'.join(CELL_NAMES[c] for c in group)}"
    return row


@dataclass(frozen=True)
class Trace:
    """One attempt with our detector's output at every step of its windows."""

    attempt_id: int
    cell: str  # tp .. ncf
    success: bool
    time_s: np.ndarray  # (n,) time of each sample from the attempt's first
    ft: np.ndarray  # (n, 6) raw forces (N) and torques (N m)
    prob_time_s: np.ndarray  # (K,) time of each window's last sample
    probs: np.ndarray  # (K, 2) P(success), P(failure)
    first_window_start_s: float  # first sample of the first window (contact; NaN: none)
    first_window_end_s: float  # when prediction starts (NaN: no window)
    decision_time_s: float  # first crossing (NaN: unclassified)
    decision: str  # "Pos", "Neg" or ""
    rule: str = ""  # how the attempt was chosen (`pick`), for the title


def trace(
    store: Any,
    row: pd.Series,
    scorer: Any,
    rule: Any,
    time_source: str = "samples",
    sample_period_s: float = 0.02,
) -> Trace:
    """Recompute our detector's trace of the attempt in `row`; check its decision."""
    aid = int(row["attempt_id"])
    a = store.attempt(aid)
    n = a.ft.shape[0]
    time_s = np.arange(n) * sample_period_s if time_source == "samples" else np.asarray(a.t)
    start = int(start_indices(store, np.array([aid]), rule)[0])
    if start < 0 or n - start < scorer.window:
        probs = np.empty((0, 2))
    else:
        probs = scorer.stream_probs(a.ft[start:])
    ends = start + scorer.window - 1 + np.arange(probs.shape[0])
    step, code = first_crossings(
        probs, np.array([0, probs.shape[0]]), rule.threshold, rule.inclusive
    )
    index = int(start + rule.window - 1 + step[0]) if step[0] >= 0 else -1
    if index != int(row["decision_index"]) or int(code[0]) != int(row["code"]):
        raise FigureInputError(
            f"attempt {aid}: the model decides {CODE_NAMES[int(code[0])]!r} at sample {index}, "
            f"the decisions table says code {int(row['code'])} at {int(row['decision_index'])}: "
            "the table is stale, rerun `dvc repro detect`"
        )
    return Trace(
        attempt_id=aid,
        cell=str(row["cell"]),
        success=bool(a.info["success"]),
        time_s=time_s,
        ft=np.asarray(a.ft, dtype=float),
        prob_time_s=time_s[ends] if probs.shape[0] else np.empty(0),
        probs=probs,
        first_window_start_s=float(time_s[start]) if probs.shape[0] else float("nan"),
        first_window_end_s=float(time_s[ends[0]]) if probs.shape[0] else float("nan"),
        decision_time_s=float(time_s[index]) if index >= 0 else float("nan"),
        decision=CODE_NAMES[int(code[0])],
        rule=str(row.get("rule", "")),
    )


def make(name: str, tr: Trace, threshold: float, out: Path, style: Style) -> dict[str, Path]:
    """Write one column of Fig. 5 (single-column width): forces, torques, our detector."""
    title = CELLS[name][0]
    fig, axes = style.print_figure("single", 4.6, nrows=3, ncols=1, sharex=True)
    scale = np.abs(tr.ft).max(axis=0)
    scale[scale == 0] = 1.0
    for k, axis in enumerate("xyz"):
        for row in (0, 1):
            ch = 3 * row + k
            axes[row].plot(
                tr.time_s, tr.ft[:, ch] / scale[ch], lw=0.5, color=CHANNEL_COLOURS[k],
                label=f"{axis} axis" if row == 0 else None,
            )  # fmt: skip
    det = axes[2]
    for column, outcome in ((1, "failure"), (0, "success")):
        det.plot(
            tr.prob_time_s, tr.probs[:, column], color=style.outcomes[outcome], lw=1.0,
            label=f"P({outcome})",
        )  # fmt: skip
    det.axhline(threshold, color="black", ls=":", lw=0.8, label=f"threshold {threshold:g}")
    if np.isfinite(tr.first_window_end_s):
        for ax in axes:
            is_det = ax is det
            ax.axvspan(tr.time_s[0], tr.first_window_end_s, color="0.92", lw=0, zorder=0)
            ax.axvline(
                tr.first_window_start_s, color=style.palette["neutral"], ls=":", lw=0.8,
                label=f"contact ({tr.first_window_start_s:.1f} s)" if is_det else None,
            )  # fmt: skip
            ax.axvline(
                tr.first_window_end_s, color=style.palette["neutral"], ls="--", lw=0.8,
                label=f"first full window ({tr.first_window_end_s:.1f} s)" if is_det else None,
            )  # fmt: skip
    if np.isfinite(tr.decision_time_s):
        p = tr.probs[np.searchsorted(tr.prob_time_s, tr.decision_time_s)]
        value = p[1] if tr.decision == "Neg" else p[0]
        det.plot(
            tr.decision_time_s, value, marker="*", ms=8, color="black", ls="",
            label=f"{tr.decision} at {tr.decision_time_s:.1f} s",
        )  # fmt: skip
    det.set_ylim(-0.05, 1.05)
    det.set_xlabel("time in attempt (s)")
    axes[0].set_ylabel("force\n(normalised)")
    axes[1].set_ylabel("torque\n(normalised)")
    det.set_ylabel("our detector\noutput")
    for ax in axes[:2]:
        ax.set_ylim(-1.1, 1.1)
    handles = [h for ax in axes for h in ax.get_legend_handles_labels()[0]]
    fig.legend(handles=handles, loc="outside lower center", ncol=2, frameon=False)
    truth = "success" if tr.success else "failure"
    if tr.cell not in CELLS[name][1]:
        title += f"\n(none at this model: a {truth} instead)"
    rule = f"\n({tr.rule})" if tr.rule else ""
    axes[0].set_title(
        f"{title}\nreactive attempt {tr.attempt_id}: {truth}, {CELL_NAMES[tr.cell]}{rule}",
        loc="left", fontsize=style.font_size,
    )  # fmt: skip
    fig.align_ylabels(axes)
    return save_figure(fig, out, style)


def detector(
    name: str, inputs: Mapping[str, Path], params: Mapping[str, Any]
) -> tuple[Any, DecisionRule]:
    """Our scorer (`--input model`) and the detect stage's rule (params `detect`)."""
    window = int(config.section(params, "data", "window"))
    rule = DecisionRule.from_params(dict(config.section(params, "detect")), window=window)
    try:
        scorer = load_scorer(inputs["model"])
    except ModelFileError as err:  # a bad model file is the user's to fix: one line
        raise FigureInputError(f"{name}: {err}") from err
    return scorer, rule


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig5{a,b,c}_...`: inputs `store`, `model`, `decisions`."""
    require_inputs(name, inputs, "store", "model", "decisions")
    row = pick(pd.read_csv(inputs["decisions"]), name)
    scorer, rule = detector(name, inputs, params)
    tr = trace(
        Store.load(inputs["store"]),
        row,
        scorer,
        rule,
        time_source=str(config.section(params, "stats", "time_source")),
        sample_period_s=float(config.section(params, "data", "sample_period_s")),
    )
    return make(name, tr, rule.threshold, out, style)
