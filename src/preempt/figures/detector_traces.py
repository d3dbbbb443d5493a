"""Fig. 5A-C: F/T readings and the detector's output for unclassified, TN and FP attempts.

From the authors' own classifier: the preemptive experiment's files record the robot's
live detector output (P(success), P(failure)) beside the F/T samples; the store keeps it
as `detector` (NaN before the first output). One column per outcome, as in the paper:
"unclassified" (no output above the threshold before the attempt ended: NCS or NCF),
true negative (a failure classified Neg: preempted) and false positive (a failure
classified Pos). Which attempt (`RULES`): the one of median decision time among the
attempts of its outcome (B, C), and of median duration among the unclassified ones
(A, which has no decision), ties by attempt id (`preempt.figures.exemplars`): typical,
not the longest. Forces and torques are normalised per channel by their largest
|value| in the attempt (the paper does not say how it normalised).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from preempt import config
from preempt.data.store import Store
from preempt.figures.exemplars import median_row
from preempt.figures.style import FigureInputError, Style, save_figure

#: (column title, the attempts it may show)
PANELS = (
    ("A: unclassified", ("NCS", "NCF")),
    ("B: true negative", ("TN",)),
    ("C: false positive", ("FP",)),
)
#: per panel: the attempts' column it is the median of, and the words for it
RULES = {
    "A: unclassified": ("duration_s", "median duration"),
    "B: true negative": ("detector_decision_time_s", "median decision time"),
    "C: false positive": ("detector_decision_time_s", "median decision time"),
}
#: F/T channel colours x, y, z (also Fig. 4A's sensor axes): sky blue, grey, black, so
#: that no policy colour (reactive, preemptive, oracle, ours) marks a sensor axis
CHANNEL_COLOURS = ("#56B4E9", "#999999", "#000000")


def outcomes(attempts: pd.DataFrame) -> pd.Series:
    """The paper's outcome name of each attempt from its label and first decision."""
    decision = attempts["detector_decision"].astype(str)
    success = attempts["success"].astype(bool)
    names = np.select(
        [
            success & (decision == "success"),
            success & (decision == "failure"),
            success,
            ~success & (decision == "failure"),
            ~success & (decision == "success"),
        ],
        ["TP", "FN", "NCS", "TN", "FP"],
        default="NCF",
    )
    return pd.Series(names, index=attempts.index, name="outcome")


def pick(attempts: pd.DataFrame, experiment: str = "preemptive") -> dict[str, int | None]:
    """Per panel, the attempt id of its outcome's median (`RULES`; ties: the smallest id).

    None where no attempt has that outcome (a detector that never says Neg has no TN, as
    in a short simulated run): the column then says so instead of the figure failing.
    """
    exp = attempts[attempts["experiment"] == experiment]
    if exp.empty:
        raise FigureInputError(f"store has no {experiment!r} attempts (the recorded detector)")
    names = outcomes(exp)
    chosen: dict[str, int | None] = {}
    for title, allowed in PANELS:
        pool = exp[names.isin(allowed)].rename_axis("attempt_id").reset_index()
        row = None if pool.empty else median_row(pool, RULES[title][0], "attempt_id")
        chosen[title] = None if row is None else int(row["attempt_id"])
    return chosen


def _panel_title(title: str, aid: int, attempts: pd.DataFrame, name: str, n: int) -> str:
    """The column's title: what it shows, the attempt, and the rule that chose it."""
    truth = "success" if attempts.loc[aid, "success"] else "failure"
    group = "/".join(dict(PANELS)[title])
    return f"{title}\nattempt {aid}: {truth}, {name}\n({RULES[title][1]} of the {n} {group})"


def _decision(
    ax: Any, time_s: float, probs: np.ndarray, outputs: int, end_s: float, style: Style
) -> None:
    """The decision: a hollow star around the deciding output (so the output stays
    visible) and, in words, what was decided when; with a single output, that it was
    the only one (the Neg stopped the attempt)."""
    p_fail, p_success = float(probs[1]), float(probs[0])
    word, value = ("Neg", p_fail) if p_fail >= p_success else ("Pos", p_success)
    ax.plot(time_s, value, "*", mfc="none", mec="black", mew=0.9, ms=11, label="decision")
    note = f"{word} at {time_s:.1f} s, P = {value:.2f}"
    if outputs == 1 and word == "Neg":
        note += "\n(its only output: the Neg\nstopped the attempt)"
    right = time_s < 0.5 * end_s  # the words on the side with room, inside the panel
    ax.annotate(note, (time_s, value), xytext=(8 if right else -8, -16),
                textcoords="offset points", ha="left" if right else "right", va="top",
                fontsize=style.small_font,
                bbox={"fc": "white", "ec": "none", "alpha": 0.85, "pad": 0.5})  # fmt: skip


def make(store: Any, out_stem: str | Path, style: Style, threshold: float) -> dict[str, Path]:
    """Write the 3 x 3 figure (forces, torques, detector output; one column per outcome)."""
    chosen = pick(store.attempts)
    fig, axes = style.print_figure("double", 5.6, nrows=3, ncols=3, sharex="col", sharey="row")
    shown = [aid for aid in chosen.values() if aid is not None]
    if not shown:
        raise FigureInputError("no preemptive attempt is unclassified, TN or FP: nothing to show")
    exp = store.attempts[store.attempts["experiment"] == "preemptive"]
    pool_names = outcomes(exp)
    names = outcomes(store.attempts.loc[shown])
    spans: list[float] = []
    for col, (title, aid) in enumerate(chosen.items()):
        allowed = dict(PANELS)[title]
        if aid is None:
            axes[0, col].set_title(title, loc="left", fontsize=style.font_size)
            axes[1, col].text(
                0.5, 0.5, f"no {'/'.join(allowed)} attempt\namong the {len(exp)} preemptive",
                ha="center", va="center", transform=axes[1, col].transAxes,
            )  # fmt: skip
            for row in range(3):
                axes[row, col].axis("off")
            continue
        a = store.attempt(aid)
        scale = np.abs(a.ft).max(axis=0)
        scale[scale == 0] = 1.0
        for k, axis in enumerate("xyz"):
            c = CHANNEL_COLOURS[k]
            for row in (0, 1):
                ch = 3 * row + k
                axes[row, col].plot(
                    a.t, a.ft[:, ch] / scale[ch], lw=0.5, color=c, label=f"{axis} axis"
                )
        det = axes[2, col]
        for column, outcome in ((1, "failure"), (0, "success")):  # legend order kept
            det.plot(
                a.t, a.detector[:, column], color=style.outcomes[outcome], lw=1.2,
                marker=".", ms=4, label=f"P({outcome})",
            )  # fmt: skip
        det.axhline(threshold, color="black", ls=":", lw=0.8, label=f"threshold {threshold:g}")
        first = a.info["detector_first_time_s"]
        if np.isfinite(first):
            for row in range(3):
                axes[row, col].axvline(
                    first, color=style.palette["neutral"], ls="--", lw=0.8,
                    label="first detector output" if row == 2 else None,
                )  # fmt: skip
        decided = a.info["detector_decision_time_s"]
        if np.isfinite(decided):
            at = a.detector[int(a.info["detector_decision_index"])]
            _decision(det, decided, at, int(np.isfinite(a.detector[:, 0]).sum()), a.t[-1], style)
        spans.append(float(a.t[-1]))
        det.set_ylim(-0.05, 1.05)
        det.set_xlabel("time in attempt (s)")
        n = int(pool_names.isin(allowed).sum())
        axes[0, col].set_title(
            _panel_title(title, aid, store.attempts, names[aid], n), loc="left",
            fontsize=style.small_font,
        )  # fmt: skip
        for row in (0, 1):
            axes[row, col].set_ylim(-1.1, 1.1)
    axes[0, 0].set_ylabel("force\n(normalised)")
    axes[1, 0].set_ylabel("torque\n(normalised)")
    axes[2, 0].set_ylabel("recorded\ndetector output")
    handles: dict[str, Any] = {}
    for row in range(3):
        for col in range(3):
            for h, label in zip(*axes[row, col].get_legend_handles_labels(), strict=True):
                handles.setdefault(label, h)
    fig.legend(handles.values(), handles.keys(), loc="outside lower center", ncol=5, frameon=False)
    fig.suptitle(
        "Preemptive experiment: F/T and the authors' recorded detector.\nEach column's "
        f"time axis spans its own attempt ({', '.join(f'{t:.0f}' for t in spans)} s long)",
        x=0.01, ha="left", fontsize=style.font_size,
    )  # fmt: skip
    return save_figure(fig, out_stem, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig5abc_detector_traces --input store=data/store`."""
    del name
    path = ("data", "detector", "decision_threshold")
    threshold = float(config.section(dict(params), *path))
    return make(Store.load(inputs["store"]), out, style, threshold)
