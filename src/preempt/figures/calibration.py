"""Reliability of the failure probabilities, raw and calibrated (stage fig_calibration).

Input (`--input crossfit=PATH`): a `crossfit` stage's metrics JSON
(metrics/crossfit/NAME.json): per calibration method, the reliability data and Brier
score / ECE of the out-of-fold P(failure) with the calibrator itself cross-fitted over
the same folds (`preempt.analysis.calibration`), so every point is judged on attempts
neither the model nor the calibrator saw.

One panel per method (raw, temperature, Platt, isotonic) and level: windows (each
attempt's windows weigh one in all, or equally: the JSON's `weighting`) and attempts
(mean P(failure) over the attempt's windows). In each bin, the observed failure rate
against the mean predicted P(failure), with its Wilson 95 % interval on the bin's
attempts: the bin's share of the attempt weight times the number of attempts (windows
of one attempt are not independent, so they do not count one each); the diagonal is
perfect calibration, the panel's Brier score and ECE in its corner. With more inputs
`crossfit_NAME` (every zoo model's cross-fit), a row below compares the models: the
cross-fitted Brier score and ECE of each method, one value each (the crossfit JSON
keeps no per-fold scores, so no fold spread can be drawn).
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
from preempt.figures.uncertainty import INTERVAL_WORDS, wilson
from preempt.vocabulary import calibrator_name, model_name

#: each method's colour and marker (identity = the raw model)
METHOD_LOOK = {
    "identity": (OKABE_ITO["black"], "o"),
    "temperature": (OKABE_ITO["sky_blue"], "s"),
    "platt": (OKABE_ITO["vermillion"], "^"),
    "isotonic": (OKABE_ITO["bluish_green"], "D"),
}
LEVELS = (("window", "windows"), ("attempt", "attempts (mean P)"))
SCORES = (("brier", "Brier score"), ("ece", "ECE"))


def _methods(report: Mapping[str, Any]) -> list[str]:
    found = [m for m in METHOD_LOOK if isinstance(report.get(m), Mapping)]
    if not found:
        raise FigureInputError("crossfit metrics have no calibration method; run stage crossfit")
    return found


def bins(reliability: Mapping[str, Any], attempts: int) -> list[tuple[float, float, float]]:
    """(mean P, observed rate, attempts in the bin) of every non-empty bin."""
    return [
        (float(m), float(o), float(w) * attempts)
        for m, o, w in zip(
            reliability["mean_p"], reliability["observed"], reliability["weight"], strict=True
        )
        if m is not None and o is not None and w
    ]


def _panel(ax: Any, scores: Mapping[str, Any], method: str, attempts: int, style: Style) -> None:
    """One method at one level: the bins with their Wilson intervals, and the scores."""
    colour, marker = METHOD_LOOK[method]
    ax.plot([0, 1], [0, 1], color=style.policy("neutral"), lw=0.8, ls="--")
    rows = bins(scores["reliability"], attempts)
    for mean_p, observed, n in rows:
        lo, hi = wilson(observed * n, n)
        ax.plot([mean_p, mean_p], [lo, hi], color=colour, lw=0.9, alpha=0.7)
    x, y = (np.array(v) for v in zip(*((m, o) for m, o, _ in rows), strict=True))
    ax.plot(x, y, color=colour, lw=0.9, marker=marker, ms=3.2, mfc="white", mew=1.0)
    ax.text(
        0.97, 0.03, f"Brier {scores['brier']:.3f}\nECE {scores['ece']:.3f}",
        transform=ax.transAxes, ha="right", va="bottom", fontsize=style.small_font,
    )  # fmt: skip
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_aspect("equal")
    ax.set_xticks([0, 0.5, 1])
    ax.set_yticks([0, 0.5, 1])


def _report(metrics: Mapping[str, Any]) -> Mapping[str, Any]:
    report = metrics.get("calibration")
    if not isinstance(report, Mapping):
        raise FigureInputError("crossfit metrics lack 'calibration'; run stage crossfit")
    return report


def _dots(ax: Any, every: list[Mapping[str, Any]], level: str, score: str) -> None:
    """One row per model: the cross-fitted `score` of each method at `level`."""
    y = np.arange(len(every))[::-1]
    for method in _methods(_report(every[0])):
        colour, marker = METHOD_LOOK[method]
        values = [
            _report(m).get(method, {}).get("cross_fitted", {}).get(level, {}).get(score)
            for m in every
        ]
        x = [np.nan if v is None else float(v) for v in values]
        ax.plot(x, y, ls="none", marker=marker, ms=4, mfc="white", mew=1.1, color=colour,
                label=calibrator_name(method))  # fmt: skip
    ax.set_yticks(y, [model_name(str(m.get("model", "?"))) for m in every])
    ax.set_ylim(-0.6, len(every) - 0.4)
    ax.set_xlabel(f"{level} {dict(SCORES)[score]}")
    ax.set_xlim(left=0)


def make(
    metrics: Mapping[str, Any],
    out: Path,
    style: Style,
    others: list[Mapping[str, Any]] | None = None,
) -> dict[str, Path]:
    """The reference's reliability diagrams, one per method and level; with `others`
    (more models' crossfit metrics) a row of Brier scores and ECEs per model below."""
    report, every = _report(metrics), [metrics, *(others or [])]
    methods = _methods(report)
    attempts = int(metrics.get("attempts", 0))
    if attempts <= 0:
        raise FigureInputError("crossfit metrics lack 'attempts'; run stage crossfit")
    scores_in = 0.45 + 0.2 * len(every) if len(every) > 1 else 0.0
    fig = style.print_canvas("double", 4.0 + scores_in + 0.35)
    upper, lower = fig.subfigures(2, 1, height_ratios=[4.0, scores_in + 0.35])
    grid = upper.subplots(2, len(methods), sharex=True, sharey=True, squeeze=False)
    for row, (level, what) in zip(grid, LEVELS, strict=True):
        for ax, method in zip(row, methods, strict=True):
            _panel(ax, report[method]["cross_fitted"][level], method, attempts, style)
        row[0].set_ylabel(f"{what}\nobserved failure rate")
    for ax, method in zip(grid[0], methods, strict=True):
        ax.set_title(calibrator_name(method), fontsize=style.font_size)
    for ax in grid[1]:
        ax.set_xlabel("mean predicted P(failure)")
    upper.suptitle(
        f"Reliability, {model_name(str(metrics.get('model', '?')))}, out-of-fold "
        f"P(failure): {attempts} training attempts, {metrics.get('folds', '?')} folds; "
        f"bars: {INTERVAL_WORDS['wilson']} on the bin's attempts",
        fontsize=style.font_size,
    )
    if len(every) > 1:
        axes = lower.subplots(1, 4, sharey=True)
        for ax, (level, score) in zip(
            axes, [(lv, sc) for sc, _ in SCORES for lv, _ in LEVELS], strict=True
        ):
            _dots(ax, every, level, score)
        lower.suptitle(
            "every model, out of fold, one value per model and method (lower is better)",
            fontsize=style.font_size,
        )
        lower.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center",
                     ncols=len(methods), frameon=False)  # fmt: skip
    else:
        lower.set_visible(False)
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
