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
With more inputs `crossfit_NAME` (every zoo model's cross-fit), two rows below compare
the models: the cross-fitted Brier score and ECE of each method, windows and attempts.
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


def _report(metrics: Mapping[str, Any]) -> Mapping[str, Any]:
    report = metrics.get("calibration")
    if not isinstance(report, Mapping):
        raise FigureInputError("crossfit metrics lack 'calibration'; run stage crossfit")
    return report


def _bars(ax: Any, every: list[Mapping[str, Any]], level: str, score: str, style: Style) -> None:
    """One group of bars per model: the cross-fitted `score` of each method at `level`."""
    names = [str(m.get("model", "?")) for m in every]
    found = _methods(_report(every[0]))
    width = 0.8 / len(found)
    for i, method in enumerate(found):
        colour, _, label = METHOD_LOOK[method]
        values = [
            _report(m).get(method, {}).get("cross_fitted", {}).get(level, {}).get(score)
            for m in every
        ]
        heights = [np.nan if v is None else float(v) for v in values]
        x = np.arange(len(names)) + (i - (len(found) - 1) / 2) * width
        ax.bar(x, heights, width=width, color=colour, label=label)
    ax.set_xticks(np.arange(len(names)), names, fontsize=style.small_font, rotation=25, ha="right")
    ax.set_ylabel(f"{level} {'Brier score' if score == 'brier' else 'ECE'}")


def make(
    metrics: Mapping[str, Any],
    out: Path,
    style: Style,
    others: list[Mapping[str, Any]] | None = None,
) -> dict[str, Path]:
    """The reference's reliability diagrams; with `others` (more models' crossfit
    metrics) a row of Brier scores and one of ECEs per model and method below them."""
    report, every = _report(metrics), [metrics, *(others or [])]
    rows = 1 if len(every) == 1 else 3
    height = 4.3 if rows == 1 else 8.4
    fig, axes = style.print_figure(
        "double", height, ncols=2, nrows=rows, squeeze=False, height_ratios=[2.1, 1, 1][:rows]
    )
    scope = (
        f"{metrics.get('model', '?')}, {metrics.get('attempts', '?')} training attempts "
        f"({metrics.get('folds', '?')} folds)"
    )
    for ax, (level, what) in zip(axes[0], LEVELS, strict=True):
        _panel(ax, report, level, what if rows > 1 else f"{what}: {scope}", style)
    axes[0][0].set_ylabel("observed failure rate")
    for row, score in zip(axes[1:], ("brier", "ece"), strict=False):
        for ax, (level, _) in zip(row, LEVELS, strict=True):
            _bars(ax, every, level, score, style)
    if rows > 1:
        fig.suptitle(f"reliability: {scope}", fontsize=style.font_size)
        axes[1][0].set_title("every model, out of fold (lower is better)", fontsize=style.font_size)
        handles, labels = axes[1][0].get_legend_handles_labels()
        fig.legend(
            handles,
            labels,
            loc="outside lower center",
            ncols=4,
            fontsize=style.small_font,
            frameon=False,
        )
    return save_figure(fig, out, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_calibration --input crossfit=metrics/crossfit/paper_fcn.json
    [--input crossfit_gru=metrics/crossfit/gru.json ...]` (the others in input order)."""
    del params
    require_inputs(name, inputs, "crossfit")
    others = [
        read_json(path, "the crossfit metrics")
        for key, path in inputs.items()
        if key.startswith("crossfit_")
    ]
    return make(read_json(inputs["crossfit"], "the crossfit metrics"), Path(out), style, others)
