"""Eq. 1 as printed against Eq. 1 derived, across P_NCF: the erratum at a glance.

The printed Eq. 1 divides by 1 - P_FN - P_FP - P_TN; the chain of Fig. 3B gives
1 - P_FN - P_FP - P_TN - P_NCF (an unclassified failure restarts the task as well), so
the two agree only at P_NCF = 0 and the printed form is too small by a share that grows
with P_NCF (`metrics/makespan.json`'s `printed_minus_derived`). Drawn from the makespan
stage's sweep of P(Neg | failure) with P(Pos | failure) held, i.e. TN traded against NCF
(`metrics/makespan_sweep.csv`, rows `neg_given_failure`), with MTS, MTF, MTN and the
success rates at the experiment's operating point, which is marked. Both forms carry
the paper's 1 s step (the "1 +" of the numerator), so only the denominator differs.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from preempt.figures.style import (
    SUBSCRIPT_TEXT_PT,
    FigureInputError,
    Style,
    save_figure,
    subscripted,
)

#: the sweep whose rows vary P_NCF with everything but P_TN held
SWEPT = "neg_given_failure"
REQUIRED = (
    "parameter",
    "is_experimental",
    "regime",
    "p_ncf",
    "preemptive_s",
    "preemptive_printed_s",
)


def curve(table: pd.DataFrame, source: str = "sweep") -> pd.DataFrame:
    """The rows of the TN-against-NCF sweep by P_NCF, with the printed form's error (%)."""
    missing = [c for c in REQUIRED if c not in table.columns]
    if missing:
        raise FigureInputError(f"{source}: lacks columns {missing}; rerun `dvc repro makespan`")
    rows = table[table["parameter"] == SWEPT].sort_values("p_ncf", kind="stable")
    if rows.empty:
        raise FigureInputError(f"{source}: no {SWEPT} rows (params makespan.sweep.parameters)")
    if (rows["regime"] != "valid").any():
        raise FigureInputError(
            f"{source}: the operating point is off Eq. 1's chain (regime "
            f"{rows['regime'].iloc[0]}): printed and derived Eq. 1 are not comparable there"
        )
    rows = rows.assign(
        error_pct=100.0
        * (rows["preemptive_printed_s"] - rows["preemptive_s"])
        / rows["preemptive_s"]
    )
    return rows.reset_index(drop=True)


def make(
    table: pd.DataFrame, out_stem: str | Path, style: Style, source: str = "sweep"
) -> dict[str, Path]:
    """Write the two-panel erratum figure at single-column width."""
    rows = curve(table, source)
    fig, (ax, bx) = style.print_figure(
        "single", 3.6, nrows=2, sharex=True, height_ratios=(2.0, 1.0)
    )
    x = rows["p_ncf"]
    colour = style.policy("preemptive")
    ax.plot(x, rows["preemptive_s"], color=colour, lw=1.5, label="derived (chain of Fig. 3B)")
    ax.plot(x, rows["preemptive_printed_s"], color="black", lw=1.2, ls="--", label="as printed")
    bx.plot(x, rows["error_pct"], color="black", lw=1.2, ls="--")
    bx.axhline(0.0, color=colour, lw=1.0)
    exp = rows[rows["is_experimental"].astype(bool)]
    if not exp.empty:
        e = exp.iloc[0]
        for y, mfc in ((e["preemptive_s"], colour), (e["preemptive_printed_s"], "white")):
            ax.plot(e["p_ncf"], y, "o", ms=5, mfc=mfc, mec="black", mew=0.7, zorder=4)
        ax.annotate(
            f"at the experiment ({e['p_ncf']:.3f}):\n"
            f"derived {e['preemptive_s']:.1f} s, printed {e['preemptive_printed_s']:.1f} s",
            (e["p_ncf"], e["preemptive_printed_s"]),
            xytext=(12, -26),
            textcoords="offset points",
            fontsize=style.small_font,
            arrowprops={"arrowstyle": "-", "lw": 0.6, "color": "#555555"},
        )
        bx.plot(e["p_ncf"], e["error_pct"], "o", ms=5, mfc="white", mec="black", mew=0.7)
        bx.annotate(
            f"at the experiment: {e['error_pct']:+.1f} %",
            (e["p_ncf"], e["error_pct"]),
            xytext=(0.3, 0.6),
            textcoords="axes fraction",
            fontsize=style.small_font,
            va="center",
            arrowprops={"arrowstyle": "-", "lw": 0.6, "color": "#555555"},
        )
    fn, fp, tn, ncf = (subscripted("P", k) for k in ("FN", "FP", "TN", "NCF"))
    ax.set_ylabel("Eq. 1 makespan (s)")
    ax.set_ylim(0, None)
    ax.legend(loc="upper left", frameon=False)
    ax.text(
        0.98,
        0.04,
        f"denominator\nprinted: 1 − {fn} − {fp} − {tn}\nderived: 1 − {fn} − {fp} − {tn} − {ncf}",
        transform=ax.transAxes,
        ha="right",
        va="bottom",
        fontsize=SUBSCRIPT_TEXT_PT,
    )
    bx.set_ylabel("printed error (%)")
    bx.set_xlabel(f"{ncf} (unclassified failures per attempt)", fontsize=SUBSCRIPT_TEXT_PT)
    bx.set_xlim(0, float(x.max()))
    return save_figure(fig, out_stem, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_eq1_erratum --input sweep=metrics/makespan_sweep.csv`."""
    del name, params
    path = inputs["sweep"]
    return make(pd.read_csv(path), out, style, str(path))
