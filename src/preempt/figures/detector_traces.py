"""Fig. 5A-C: F/T readings and the detector's output for unclassified, TN and FP attempts.

From the authors' own classifier: the preemptive experiment's files record the robot's
live detector output (P(success), P(failure)) beside the F/T samples; the store keeps it
as `detector` (NaN before the first output). One column per outcome, as in the paper:
"unclassified" (no output above the threshold before the attempt ended: NCS or NCF),
true negative (a failure classified Neg) and false positive (a failure classified Pos).
Per outcome the attempt with the most detector outputs is shown (ties: the earliest),
so the choice is deterministic and shows the detector working longest. Forces and
torques are normalised per channel by their largest |value| in the attempt, as the
paper's caption says it did.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from preempt import config
from preempt.data.store import Store
from preempt.figures.style import FigureInputError, Style, save_figure

#: (column title, the attempts it may show)
PANELS = (
    ("A: unclassified", ("NCS", "NCF")),
    ("B: true negative", ("TN",)),
    ("C: false positive", ("FP",)),
)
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
    """Per panel, the attempt id with the most detector outputs (ties: the earliest).

    None where no attempt has that outcome (a detector that never says Neg has no TN, as
    in a short simulated run): the column then says so instead of the figure failing.
    """
    exp = attempts[attempts["experiment"] == experiment]
    if exp.empty:
        raise FigureInputError(f"store has no {experiment!r} attempts (the recorded detector)")
    names = outcomes(exp)
    chosen: dict[str, int | None] = {}
    for title, allowed in PANELS:
        pool = exp[names.isin(allowed)]
        chosen[title] = None if pool.empty else int(pool["detector_n_outputs"].idxmax())
    return chosen


def make(store: Any, out_stem: str | Path, style: Style, threshold: float) -> dict[str, Path]:
    """Write the 3 x 3 figure (forces, torques, detector output; one column per outcome)."""
    chosen = pick(store.attempts)
    fig, axes = style.figure(nrows=3, ncols=3, figsize=(11.0, 6.6), sharex="col")
    shown = [aid for aid in chosen.values() if aid is not None]
    if not shown:
        raise FigureInputError("no preemptive attempt is unclassified, TN or FP: nothing to show")
    names = outcomes(store.attempts.loc[shown])
    n_exp = int((store.attempts["experiment"] == "preemptive").sum())
    for col, (title, aid) in enumerate(chosen.items()):
        if aid is None:
            allowed = "/".join(dict(PANELS)[title])
            axes[0, col].set_title(title, loc="left", fontsize=style.font_size)
            axes[1, col].text(
                0.5, 0.5, f"no {allowed} attempt\namong the {n_exp} preemptive attempts",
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
            axes[0, col].plot(a.t, a.ft[:, k] / scale[k], lw=0.7, color=c, label=f"F{axis}")
            axes[1, col].plot(a.t, a.ft[:, 3 + k] / scale[3 + k], lw=0.7, color=c, label=f"T{axis}")
        det = axes[2, col]
        for column, outcome in ((1, "failure"), (0, "success")):  # legend order kept
            det.plot(
                a.t,
                a.detector[:, column],
                color=style.outcomes[outcome],
                lw=1.5,
                marker=".",
                ms=3,
                label=f"P({outcome})",
            )
        det.axhline(threshold, color="black", ls=":", lw=1, label=f"threshold {threshold:g}")
        first = a.info["detector_first_time_s"]
        if np.isfinite(first):
            for row in range(3):
                axes[row, col].axvline(first, color=style.palette["neutral"], ls="--", lw=1)
        det.set_ylim(-0.05, 1.05)
        det.set_xlabel("time in attempt (s)")
        truth = "success" if a.info["success"] else "failure"
        axes[0, col].set_title(
            f"{title}\nattempt {aid}: {truth}, {names[aid]}", loc="left", fontsize=style.font_size
        )
        for row in (0, 1):
            axes[row, col].set_ylim(-1.1, 1.1)
    axes[0, 0].set_ylabel("force (normalised)")
    axes[1, 0].set_ylabel("torque (normalised)")
    axes[2, 0].set_ylabel("recorded detector output")
    first_drawn = next(col for col, aid in enumerate(chosen.values()) if aid is not None)
    for row in range(3):  # beside the last column: the traces fill the axes
        axes[row, -1].legend(
            *axes[row, first_drawn].get_legend_handles_labels(),
            frameon=False,
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            fontsize=style.font_size - 2,
        )
    fig.suptitle(
        "Preemptive experiment: F/T and the authors' recorded detector "
        "(dashed: first detector output)",
        x=0.01,
        ha="left",
        fontsize=style.font_size + 1,
    )
    fig.tight_layout()
    return save_figure(fig, out_stem, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig5abc_detector_traces --input store=data/store`."""
    del name
    path = ("data", "detector", "decision_threshold")
    threshold = float(config.section(dict(params), *path))
    return make(Store.load(inputs["store"]), out, style, threshold)
