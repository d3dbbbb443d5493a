"""fig_ablation: the training ablation (stage `ablation`), mean ± SD over seeds per arm.

Input `summary` = `metrics/ablation/summary.json` (`preempt.training.aggregate`: one
record per configuration with `<metric>_mean` / `_sd`, and every job's row). One panel
per metric, one line per configuration: each seed's value as a small grey dot, the mean
with a ±SD bar, and the mean ± SD written beside it, so the figure reads as a table.
Validation metrics (the selection data) first, then the downstream makespan: Eq. 1's
preemptive makespan (preemptive blue) beside the reactive Eq. 9 makespan of the same
attempts (reactive orange), on the validation attempts and on the held-out reactive
experiment (test; never used for selection).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.lines import Line2D

from preempt.figures.style import FigureInputError, Style, save_figure

#: metric -> (panel title, x label)
PANELS = {
    "val_loss": ("validation loss", "cross-entropy per window"),
    "val_window_auc": ("validation window AUC", "ROC AUC"),
    "val_attempt_auc": ("validation attempt AUC", "ROC AUC (mean P(failure))"),
    "val_attempt_bacc": ("validation attempt bal. acc.", "balanced accuracy"),
    "val_eq1_preemptive_s": ("makespan, validation attempts", "expected makespan (s)"),
    "test_eq1_preemptive_s": ("makespan, reactive test set (held out)", "expected makespan (s)"),
}
#: the reactive makespan drawn beside each preemptive one
REACTIVE_OF = {
    "val_eq1_preemptive_s": "val_eq9_reactive_s",
    "test_eq1_preemptive_s": "test_eq9_reactive_s",
}


def read_summary(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as err:
        msg = f"{path}: not readable JSON ({err}); rerun `dvc repro ablation`"
        raise FigureInputError(msg) from err
    if not isinstance(data, dict) or not data.get("configurations") or "jobs" not in data:
        raise FigureInputError(
            f"{path}: expected {{'configurations': [...], 'jobs': [...]}} "
            "(preempt train_aggregate / ablation)"
        )
    return data


def _fmt(mean: float, sd: float | None) -> str:
    digits = 1 if abs(mean) >= 10 else 3
    text = f"{mean:.{digits}f}"
    return text if sd is None else f"{text} ± {sd:.{digits}f}"


def make(summary: dict[str, Any], out: Path, style: Style) -> dict[str, Path]:
    """Write the figure (PNG + configured formats) to `out`.<fmt>."""
    configs = summary["configurations"]
    jobs = summary["jobs"]
    names = [str(c["config"]) for c in configs]
    panels = [m for m in PANELS if any(c.get(f"{m}_mean") is not None for c in configs)]
    if not panels:
        raise FigureInputError("ablation summary has none of the metrics " + ", ".join(PANELS))
    ncol = 2
    nrow = int(np.ceil(len(panels) / ncol))
    fig, axes = style.figure(
        nrows=nrow, ncols=ncol, figsize=(10.0, 0.6 + nrow * (0.55 * len(names) + 1.1))
    )
    axes = np.atleast_1d(axes).ravel()
    y = np.arange(len(names))[::-1]
    blue, orange = style.policy("preemptive"), style.policy("reactive")
    for ax, metric in zip(axes, panels, strict=False):
        title, xlabel = PANELS[metric]
        reactive = REACTIVE_OF.get(metric)
        colour = blue if reactive else "#000000"
        lo, hi = np.inf, -np.inf
        for yi, c in zip(y, configs, strict=True):
            seeds = [
                j[metric] for j in jobs if j["config"] == c["config"] and j.get(metric) is not None
            ]
            ax.plot(seeds, [yi + 0.12] * len(seeds), "o", ms=3, color="#999999", zorder=2)
            mean, sd = c.get(f"{metric}_mean"), c.get(f"{metric}_sd")
            if mean is None:
                continue
            ax.errorbar(mean, yi, xerr=sd or 0.0, fmt="o", color=colour, capsize=3, zorder=3)
            ax.annotate(
                _fmt(mean, sd),
                (1.0, yi),
                xycoords=("axes fraction", "data"),
                xytext=(4, 0),
                textcoords="offset points",
                va="center",
                fontsize=style.font_size - 1,
                color=colour,
                annotation_clip=False,
            )
            lo, hi = min(lo, mean - (sd or 0), *seeds), max(hi, mean + (sd or 0), *seeds)
            r_mean = c.get(f"{reactive}_mean") if reactive else None
            if r_mean is not None:
                ax.plot(r_mean, yi - 0.18, "D", ms=5, mfc="none", color=orange, zorder=3)
                lo, hi = min(lo, r_mean), max(hi, r_mean)
        if np.isfinite(lo) and np.isfinite(hi):
            pad = max(0.08 * (hi - lo), 0.02 * max(abs(lo), abs(hi)), 1e-3)
            ax.set_xlim(lo - pad, hi + pad)
        ax.ticklabel_format(axis="x", useOffset=False, style="plain")
        ax.set_yticks(y, names)
        ax.set_ylim(-0.6, len(names) - 0.4)
        ax.set_title(title, loc="left")
        ax.set_xlabel(xlabel)
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    seeds = sorted({int(j["seed"]) for j in jobs})
    fig.suptitle(
        f"Training ablation: mean ± SD over seeds {seeds} (grey: each seed)",
        x=0.01,
        ha="left",
    )
    handles = [
        Line2D([], [], ls="none", marker="o", color="#999999", ms=3, label="one seed"),
        Line2D([], [], ls="none", marker="o", color="#000000", label="mean ± SD"),
        Line2D([], [], ls="none", marker="o", color=blue, label="preemptive makespan (Eq. 1)"),
        Line2D(
            [], [], ls="none", marker="D", mfc="none", color=orange, label="reactive (Eq. 9), mean"
        ),
    ]
    fig.tight_layout(w_pad=8.0, rect=(0, 0.05, 1, 1))
    fig.legend(handles=handles, loc="lower center", ncol=4, frameon=False)
    return save_figure(fig, out, style)


def draw(
    name: str, inputs: dict[str, Path], out: Path, style: Style, params: dict[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_ablation --input summary=metrics/ablation/summary.json`."""
    if "summary" not in inputs:
        raise FigureInputError(f"{name}: needs --input summary=metrics/ablation/summary.json")
    return make(read_summary(inputs["summary"]), out, style)
