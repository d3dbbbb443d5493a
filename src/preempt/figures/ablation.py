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
    "val_attempt_bacc": ("validation attempt BA", "balanced accuracy"),
    "val_eq1_preemptive_s": ("makespan, validation", "expected makespan (s)"),
    "test_eq1_preemptive_s": ("makespan, held-out test", "expected makespan (s)"),
}
#: plain words for the parts of an arm's name (`<model>_<sampling>`, conf/ablation/arm)
MODEL_WORDS = {"paper": "paper's FCN", "khanna": "Khanna's FCN"}
SAMPLING_WORDS = {"stream": "stream segments", "windows": "random windows"}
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


def arm_label(name: str) -> str:
    """An arm's plain label: 'paper_windows' -> "paper's FCN, random windows"."""
    model, _, sampling = name.partition("_")
    if model in MODEL_WORDS and sampling in SAMPLING_WORDS:
        return f"{MODEL_WORDS[model]},\n{SAMPLING_WORDS[sampling]}"
    return name.replace("_", " ")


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
    ncol = 3
    nrow = int(np.ceil(len(panels) / ncol))
    fig, axes = style.print_figure(
        "double", 0.9 + nrow * (0.5 * len(names) + 0.9), nrows=nrow, ncols=ncol, sharey=True,
        squeeze=False,
    )  # fmt: skip
    axes = axes.ravel()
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
            ax.plot(seeds, [yi] * len(seeds), "o", ms=3.5, mfc="none", color="#555555", zorder=4)
            mean, sd = c.get(f"{metric}_mean"), c.get(f"{metric}_sd")
            if mean is None:
                continue
            ax.errorbar(
                mean, yi, xerr=sd or 0.0, fmt="|", ms=8, color=colour, capsize=2, lw=1, zorder=3
            )
            ax.annotate(
                _fmt(mean, sd), (mean, yi), xytext=(0, 5), textcoords="offset points",
                ha="center", va="bottom", fontsize=style.small_font, color=colour,
            )  # fmt: skip
            lo, hi = min(lo, mean - (sd or 0), *seeds), max(hi, mean + (sd or 0), *seeds)
            r_mean = c.get(f"{reactive}_mean") if reactive else None
            if r_mean is not None:
                ax.plot(r_mean, yi - 0.25, "D", ms=4, mfc="none", color=orange, zorder=3)
                lo, hi = min(lo, r_mean), max(hi, r_mean)
        if np.isfinite(lo) and np.isfinite(hi):
            pad = max(0.08 * (hi - lo), 0.02 * max(abs(lo), abs(hi)), 1e-3)
            ax.set_xlim(lo - pad, hi + pad)
        ax.ticklabel_format(axis="x", useOffset=False, style="plain")
        ax.set_yticks(y, [arm_label(n) for n in names])
        ax.set_ylim(-0.6, len(names) - 0.35)
        ax.set_title(title, loc="left")
        ax.set_xlabel(xlabel)
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    seeds = sorted({int(j["seed"]) for j in jobs})
    fig.suptitle(
        f"Training ablation: each seed a circle (seeds {', '.join(map(str, seeds))}), "
        "mean ± SD over seeds",
        x=0.01, ha="left", fontsize=style.large_font,
    )  # fmt: skip
    handles = [
        Line2D([], [], ls="none", marker="o", mfc="none", color="#555555", ms=3.5, label="seed"),
        Line2D([], [], ls="none", marker="|", ms=8, color="#000000", label="mean ± SD"),
        Line2D([], [], ls="none", marker="|", ms=8, color=blue, label="preemptive (Eq. 1)"),
        Line2D(
            [], [], ls="none", marker="D", ms=4, mfc="none", color=orange,
            label="reactive (Eq. 9), mean",
        ),
    ]  # fmt: skip
    fig.legend(handles=handles, loc="outside lower center", ncol=4, frameon=False)
    return save_figure(fig, out, style)


def draw(
    name: str, inputs: dict[str, Path], out: Path, style: Style, params: dict[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_ablation --input summary=metrics/ablation/summary.json`."""
    if "summary" not in inputs:
        raise FigureInputError(f"{name}: needs --input summary=metrics/ablation/summary.json")
    return make(read_summary(inputs["summary"]), out, style)
