"""Fig. 6: the parameter sweep (stage `makespan`'s `metrics/makespan_sweep.csv`).

Small multiples, one panel per swept parameter: the model's makespan of the reactive and
the preemptive policy (Eq. 9 / Eq. 1 derived, the paper's 1 s step) against the
parameter, all others at the experimental point, on one y-range (the region around the
measured makespans). At the experimental value each panel marks the model (X) and the
measured mean with its 95 % bootstrap interval over episodes (a tick and bar,
`metrics/experiment_stats.json`) just either side of the experiment's value (reactive
left, preemptive right), so the model's error is read off every panel. Shaded:
preemption helps; dotted: a switch of Eq. 1's validity rule (`regime`), labelled with
what changes there; the break-even value, where the saving changes sign, is printed at
the border of the shade.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib import patheffects
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from preempt.figures.style import FigureInputError, Style, read_json, save_figure
from preempt.makespan.sweep import break_even

#: column -> axis label; a swept rate names the rate that absorbs its change
PARAMETERS = {
    "p_fail": "P(failure) per attempt",
    "pos_given_success": "TP rate P(Pos | success)\n(against FN; NCS held)",
    "neg_given_success": "FN rate P(Neg | success)\n(against NCS; TP held)",
    "neg_given_failure": "TN rate P(Neg | failure)\n(against NCF; FP held)",
    "pos_given_failure": "FP rate P(Pos | failure)\n(against TN; NCF held)",
    "mts_s": "MTS (s)",
    "mtf_s": "MTF (s)",
    "mtn_s": "MTN (s)",
}
#: regime off Eq. 1's chain -> what its validity rule changes there (docs/makespan.md)
SWITCHES = {
    "mtn_ge_mts": "MTN ≥ MTS: a success\nends before its Neg,\nno FN restarts",
    "mtn_ge_mtf": "MTN ≥ MTF: a failure\nends before its Neg,\na TN costs MTF",
    "both": "MTN ≥ MTS, MTF:\nthe detector never acts",
}
REQUIRED = (
    "parameter",
    "value",
    "is_experimental",
    "regime",
    "reactive_s",
    "preemptive_s",
    "saved_s",
    "preemption_helps",
)
POLICIES = ("reactive", "preemptive")


@dataclass(frozen=True)
class Measured:
    """A measured mean makespan (s), its interval and its number of episodes."""

    mean_s: float
    ci_s: tuple[float, float]
    episodes: int


def read_sweep(path: str | Path) -> pd.DataFrame:
    """The sweep table, with a clear error when a column is missing."""
    table = pd.read_csv(path)
    missing = [c for c in REQUIRED if c not in table.columns]
    if missing:
        raise FigureInputError(f"{path}: lacks columns {missing}; rerun `dvc repro makespan`")
    return table


def measured(stats: Mapping[str, Any], source: str) -> dict[str, Measured]:
    """Each policy's measured makespan from the experiment statistics."""
    try:
        return {
            pol: Measured(
                float(stats[pol]["makespan_mean_s"]),
                (
                    float(stats[pol]["makespan_mean_ci_s"][0]),
                    float(stats[pol]["makespan_mean_ci_s"][1]),
                ),
                int(stats[pol]["episodes"]),
            )
            for pol in POLICIES
        }
    except (KeyError, TypeError, IndexError, ValueError) as err:
        raise FigureInputError(
            f"{source}: no {err} in the experiment statistics; rerun `dvc repro experiment_stats`"
        ) from err


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of each run of True."""
    padded = np.concatenate([[False], mask, [False]]).astype(int)
    d = np.diff(padded)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1, strict=True))


def _shade(ax: Axes, x: np.ndarray, helps: np.ndarray, style: Style) -> None:
    for a, b in _runs(helps):
        lo = x[a] if a == 0 else 0.5 * (x[a - 1] + x[a])
        hi = x[b] if b == len(x) - 1 else 0.5 * (x[b] + x[b + 1])
        ax.axvspan(lo, hi, color=style.policy("preemptive"), alpha=0.10, lw=0)


def _switches(ax: Axes, d: pd.DataFrame, style: Style) -> None:
    """A dotted line where the regime changes, labelled with what the validity rule
    changes on the side off Eq. 1's chain: on that side where it has room, else on the
    other side with the side said in words."""
    x, regime = d["value"].to_numpy(float), d["regime"].to_numpy(str)
    span = float(x.max() - x.min()) or 1.0
    for i in np.flatnonzero(regime[1:] != regime[:-1]):
        at = 0.5 * (x[i] + x[i + 1])
        ax.axvline(at, color="#555555", lw=0.8, ls=":")
        left, right = regime[i], regime[i + 1]
        off_right = right != "valid"
        lines = SWITCHES.get(right if off_right else left, right if off_right else left)
        room = (x.max() - at if off_right else at - x.min()) / span
        if room >= 0.4:  # on its own side
            text, ha = (lines, "left") if off_right else (lines, "right")
        else:
            side = "right" if off_right else "left"
            text, ha = (f"{side} of the dotted line:\n{lines}", "right" if off_right else "left")
        pad = " " if ha == "left" else ""
        ax.text(
            at,
            0.97,
            "\n".join(f"{pad}{line}{'' if pad else ' '}" for line in text.split("\n")),
            transform=ax.get_xaxis_transform(),
            ha=ha,
            va="top",
            fontsize=style.small_font,
            color="#333333",
            bbox={"fc": "white", "ec": "none", "pad": 0.3, "alpha": 0.8},
        )


def _break_even(ax: Axes, roots: list[float], style: Style) -> None:
    for root in roots:
        ax.text(
            root,
            0.02,
            f"{root:.3g}",
            transform=ax.get_xaxis_transform(),
            ha="center",
            va="bottom",
            fontsize=style.small_font,
            color=style.policy("preemptive"),
            bbox={"fc": "white", "ec": "none", "pad": 0.5, "alpha": 0.8},
        )


def _points(ax: Axes, d: pd.DataFrame, meas: Mapping[str, Measured], style: Style) -> None:
    """The model (X) at the experiment's value, on its curve, and the measured mean (a
    tick) with its interval (a bar) just either side of that value, reactive left,
    preemptive right, so the two intervals stay apart where they overlap."""
    exp = d[d["is_experimental"].astype(bool)]
    if exp.empty:
        return
    x = float(exp["value"].iloc[0])
    dodge = 0.012 * float(np.ptp(d["value"].to_numpy(float)))
    for pol, at in zip(POLICIES, (x - dodge, x + dodge), strict=True):
        colour = style.policy(pol)
        m = meas[pol]
        halo = [patheffects.withStroke(linewidth=3.2, foreground="white")]  # off the curve
        ax.plot([at, at], m.ci_s, color=colour, lw=1.1, zorder=4, path_effects=halo)
        ax.plot([at], [m.mean_s], "_", ms=7, mew=1.6, color=colour, zorder=4, path_effects=halo)
        ax.plot(x, exp[f"{pol}_s"].iloc[0], "X", color=colour, ms=5, mec="black", mew=0.5, zorder=5)


def _legend(ax: Axes, meas: Mapping[str, Measured], style: Style) -> None:
    """The last grid cell: the key, and what the model and the measurement are."""
    ax.set_axis_off()
    n = " / ".join(str(meas[p].episodes) for p in POLICIES)
    handles = [
        Line2D([], [], color=style.policy(p), lw=1.5, label=f"{p} (model)") for p in POLICIES
    ]
    handles += [
        Patch(color=style.policy("preemptive"), alpha=0.2, label="preemption helps"),
        Line2D([], [], ls="", marker="X", color="#777777", mec="black", mew=0.5, ms=6,
               label="model at the experiment"),
        Line2D([], [], ls="-", marker="_", color="#555555", ms=7, mew=1.6, lw=1.1,
               label=f"measured mean, 95 % interval\nover episodes (n = {n})"),
        Line2D([], [], color="#555555", lw=0.8, ls=":", label="validity-rule switch"),
    ]  # fmt: skip
    ax.legend(handles=handles, loc="upper left", frameon=False, borderaxespad=0.0)
    ax.text(
        0.0,
        -0.12,
        "model: Eq. 9 / Eq. 1 derived (1 s step),\nour detector's rates on the reactive\n"
        "attempts; the measured preemptive\nrun used the authors' detector",
        transform=ax.transAxes,
        fontsize=style.small_font,
        va="bottom",
        color="#333333",
    )


def make(
    table: pd.DataFrame, meas: Mapping[str, Measured], out_stem: str | Path, style: Style
) -> dict[str, Path]:
    """Write the small-multiples figure at double-column width."""
    params = [p for p in PARAMETERS if p in set(table["parameter"])]
    params += sorted(set(table["parameter"]) - set(params))
    if not params:
        raise FigureInputError("sweep table is empty")
    ncol = 3
    nrow = math.ceil((len(params) + 1) / ncol)
    fig, axes = style.print_figure("double", 1.95 * nrow, nrows=nrow, ncols=ncol, sharey=True)
    axes = np.atleast_2d(axes)
    roots = break_even(table)
    top = 50.0 * math.ceil(2.0 * meas["reactive"].ci_s[1] / 50.0)
    for k, (ax, name) in enumerate(zip(axes.flat, params, strict=False)):
        d = table[table["parameter"] == name].sort_values("value", kind="stable")
        x = d["value"].to_numpy(float)
        _shade(ax, x, d["preemption_helps"].to_numpy(bool), style)
        for pol in POLICIES:
            ax.plot(x, d[f"{pol}_s"], color=style.policy(pol), lw=1.5)
        _switches(ax, d, style)
        _break_even(ax, roots.get(name, []), style)
        _points(ax, d, meas, style)
        ax.set_xlabel(PARAMETERS.get(name, name))
        ax.set_xlim(x.min(), x.max())
        ax.set_ylim(0, top)
        ax.text(0.02, 0.97, "ABCDEFGHI"[k], transform=ax.transAxes, fontweight="bold",
                fontsize=style.large_font, va="top")  # fmt: skip
    for ax in axes[:, 0]:
        ax.set_ylabel("expected makespan (s)")
    for ax in axes.flat[len(params) + 1 :]:
        ax.set_visible(False)
    _legend(axes.flat[len(params)], meas, style)
    if "predictor_is_placeholder" in table.columns and table["predictor_is_placeholder"].any():
        fig.suptitle("predictor rates: ASSUMED placeholder until the detect stage runs",
                     fontsize=style.font_size)  # fmt: skip
    return save_figure(fig, out_stem, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig6_sweep --input sweep=... --input stats=...`."""
    del name, params
    stats = read_json(inputs["stats"], "the experiment statistics")
    return make(read_sweep(inputs["sweep"]), measured(stats, str(inputs["stats"])), out, style)
