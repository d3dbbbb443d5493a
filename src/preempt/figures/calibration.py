"""Reliability of the failure probabilities, raw and calibrated (stage fig_calibration).

Input (`--input crossfit=PATH`): a `crossfit` stage's metrics JSON
(metrics/crossfit/NAME.json): per calibration method, the reliability data and Brier
score / ECE of the out-of-fold P(failure) with the calibrator itself cross-fitted over
the same folds (`preempt.analysis.calibration`), so every curve is judged on attempts
neither the model nor the calibrator saw.

Left: windows (each attempt's windows weigh one in all, or equally: the JSON's
`weighting`); right: attempts (mean P(failure) over the attempt's windows). Per method,
the observed failure rate against the mean predicted P(failure) in each bin, marker area
by the bin's share; the diagonal is perfect calibration. The legend gives Brier / ECE.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from preempt.figures.style import (
    OKABE_ITO,
    FigureInputError,
    Style,
    read_json,
    require_inputs,
    save_figure,
)

#: each method's colour and marker (identity = the raw model)
METHOD_LOOK = {
    "identity": (OKABE_ITO["black"], "o", "raw"),
    "temperature": (OKABE_ITO["sky_blue"], "s", "temperature"),
    "platt": (OKABE_ITO["vermillion"], "^", "Platt"),
    "isotonic": (OKABE_ITO["bluish_green"], "D", "isotonic"),
}
LEVELS = (("window", "windows"), ("attempt", "attempts (mean P)"))


def _methods(report: Mapping[str, Any]) -> list[str]:
    found = [m for m in METHOD_LOOK if isinstance(report.get(m), Mapping)]
    if not found:
        raise FigureInputError("crossfit metrics have no calibration method; run stage crossfit")
    return found


def _panel(ax: Any, report: Mapping[str, Any], level: str, title: str, style: Style) -> None:
    ax.plot([0, 1], [0, 1], color=style.policy("neutral"), lw=0.8, ls="--", label="perfect")
    for method in _methods(report):
        colour, marker, label = METHOD_LOOK[method]
        s = report[method]["cross_fitted"][level]
        r = s["reliability"]
        pairs = [
            (m, o, w)
            for m, o, w in zip(r["mean_p"], r["observed"], r["weight"], strict=True)
            if m is not None and o is not None
        ]
        x, y, w = (np.array(v, dtype=float) for v in zip(*pairs, strict=True))
        text = f"{label}: Brier {s['brier']:.3f}, ECE {s['ece']:.3f}"
        ax.plot(x, y, color=colour, lw=1.0, label=text)
        ax.scatter(x, y, s=8 + 120 * w, color=colour, marker=marker, zorder=3, lw=0)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_aspect("equal")
    ax.set_xlabel("mean predicted P(failure)")
    ax.set_title(title, fontsize=style.font_size)
    ax.legend(
        loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=style.small_font, frameon=False
    )


def make(metrics: Mapping[str, Any], out: Path, style: Style) -> dict[str, Path]:
    report = metrics.get("calibration")
    if not isinstance(report, Mapping):
        raise FigureInputError("crossfit metrics lack 'calibration'; run stage crossfit")
    fig, axes = style.print_figure("double", 4.3, ncols=2)
    scope = (
        f"{metrics.get('model', '?')}, {metrics.get('attempts', '?')} training attempts "
        f"({metrics.get('folds', '?')} folds)"
    )
    for ax, (level, what) in zip(axes, LEVELS, strict=True):
        _panel(ax, report, level, f"{what}: {scope}", style)
    axes[0].set_ylabel("observed failure rate")
    return save_figure(fig, out, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_calibration --input crossfit=metrics/crossfit/paper_fcn.json`."""
    del params
    require_inputs(name, inputs, "crossfit")
    return make(read_json(inputs["crossfit"], "the crossfit metrics"), Path(out), style)
