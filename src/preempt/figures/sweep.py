"""Fig. 6: the parameter sweep (stage `makespan`'s `metrics/makespan_sweep.csv`).

Small multiples, one panel per swept parameter: the predicted makespan of the reactive
and the preemptive policy (discrete-time chain, the paper's form) against the parameter,
all others at the experimental point. Where preemption helps (`preemption_helps`) the
panel is shaded; the experimental point is an X. When the predictor's rates are the
placeholder (`predictor_is_placeholder`), the title says so.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from preempt.figures.style import FigureInputError, Style, save_figure

#: column -> axis label with units, in panel order
PARAMETERS = {
    "p_fail": "P(failure) per attempt",
    "pos_given_success": "P(Pos | success)",
    "neg_given_success": "P(Neg | success)  (FN rate)",
    "neg_given_failure": "P(Neg | failure)  (TN rate)",
    "pos_given_failure": "P(Pos | failure)  (FP rate)",
    "mts_s": "MTS (s)",
    "mtf_s": "MTF (s)",
    "mtn_s": "MTN (s)",
}
REQUIRED = (
    "parameter",
    "value",
    "is_experimental",
    "reactive_s",
    "preemptive_s",
    "preemption_helps",
)


def read_sweep(path: str | Path) -> pd.DataFrame:
    """The sweep table, with a clear error when a column is missing."""
    table = pd.read_csv(path)
    missing = [c for c in REQUIRED if c not in table.columns]
    if missing:
        raise FigureInputError(f"{path}: lacks columns {missing}; rerun `dvc repro makespan`")
    return table


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of each run of True."""
    padded = np.concatenate([[False], mask, [False]]).astype(int)
    d = np.diff(padded)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1, strict=True))


def make(table: pd.DataFrame, out_stem: str | Path, style: Style) -> dict[str, Path]:
    """Write the small-multiples figure."""
    params = [p for p in PARAMETERS if p in set(table["parameter"])]
    params += sorted(set(table["parameter"]) - set(params))
    if not params:
        raise FigureInputError("sweep table is empty")
    ncol = 4
    nrow = int(np.ceil(len(params) / ncol))
    fig, axes = style.figure(
        nrows=nrow, ncols=ncol, figsize=(3.0 * ncol, 2.6 * nrow), squeeze=False
    )
    for ax, name in zip(axes.flat, params, strict=False):
        d = table[table["parameter"] == name].sort_values("value", kind="stable")
        x = d["value"].to_numpy(float)
        helps = d["preemption_helps"].to_numpy(bool)
        for a, b in _runs(helps):
            lo = x[a] if a == 0 else 0.5 * (x[a - 1] + x[a])
            hi = x[b] if b == len(x) - 1 else 0.5 * (x[b] + x[b + 1])
            ax.axvspan(lo, hi, color=style.policy("preemptive"), alpha=0.10, lw=0)
        for pol in ("reactive", "preemptive"):
            ax.plot(x, d[f"{pol}_s"], color=style.policy(pol), lw=1.8, label=pol)
        exp = d[d["is_experimental"].astype(bool)]
        for pol in ("reactive", "preemptive"):
            ax.plot(
                exp["value"],
                exp[f"{pol}_s"],
                "X",
                color=style.policy(pol),
                ms=9,
                mec="black",
                mew=0.8,
            )
        ax.set_xlabel(PARAMETERS.get(name, name))
        ax.set_xlim(x.min(), x.max())
        top = float(np.nanmax(d[["reactive_s", "preemptive_s"]].to_numpy(float)))
        ax.set_ylim(0, top * 1.08)
    for ax in axes[:, 0]:
        ax.set_ylabel("expected makespan (s)")
    for ax in axes.flat[len(params) :]:
        ax.set_visible(False)
    handles = [
        Line2D([], [], color=style.policy(p), lw=1.8, label=f"{p} policy")
        for p in ("reactive", "preemptive")
    ]
    handles.append(Patch(color=style.policy("preemptive"), alpha=0.2, label="preemption helps"))
    handles.append(
        Line2D(
            [], [], ls="", marker="X", color="grey", mec="black", ms=9, label="experimental point"
        )
    )
    fig.legend(
        handles=handles, loc="lower center", ncol=4, frameon=False, bbox_to_anchor=(0.5, -0.04)
    )
    title = "Predicted makespan, one parameter swept, others at the experimental point"
    if "predictor_is_placeholder" in table.columns and table["predictor_is_placeholder"].any():
        title += "\n(predictor rates: ASSUMED placeholder until the detect stage runs)"
    fig.suptitle(title, x=0.01, ha="left", fontsize=style.font_size + 1)
    with_pad = fig.get_layout_engine()
    if with_pad is None:
        fig.tight_layout(rect=(0, 0.04, 1, 1))
    return save_figure(fig, out_stem, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig6_sweep --input sweep=metrics/makespan_sweep.csv`."""
    del name, params
    return make(read_sweep(inputs["sweep"]), out, style)
