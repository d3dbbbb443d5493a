"""fig_ablation: the training ablation (stages `ablation`, `ablation_eval`), every seed and
every paired difference.

Inputs: `summary` = `metrics/ablation/summary.json` (`preempt.training.aggregate`: one
record per configuration with `<metric>_mean` / `_sd`, and every job's row) and
`comparison` = `metrics/ablation/comparison.json` (the paired comparisons `results.md`
reports: per metric, alternative − baseline seed by seed, their mean and the paired t
test's p). One row per metric. Left: one line per arm, each seed its own marker (the
same seed the same marker in every panel), the mean a vertical bar with its value
beside it; no SD whisker (three seeds make a poor SD, and a whisker ran past AUC 1).
For the makespans, the reactive Eq. 9 makespan of the same attempts is an orange
diamond. Right: per comparison, each seed's difference, their mean, and the paired p;
zero is the dashed line. Validation metrics (the selection data) first, then the
downstream makespan on the validation attempts and on the held-out reactive experiment
(test; never used for selection). Without `comparison` only the left column is drawn.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.lines import Line2D

from preempt.figures.style import FigureInputError, Style, read_json, save_figure
from preempt.figures.uncertainty import seed_marker
from preempt.vocabulary import ARM_MODELS, ARM_SAMPLING, arm_name

#: metric -> (row title, x label, bounded by 1)
PANELS = {
    "val_loss": ("loss, validation", "cross-entropy per window", False),
    "val_window_auc": ("window AUC, validation", "ROC AUC", True),
    "val_attempt_auc": ("attempt AUC, validation", "ROC AUC of mean P(failure)", True),
    "val_attempt_bacc": ("balanced accuracy, validation", "balanced accuracy", True),
    "val_eq1_preemptive_s": ("makespan, validation", "Eq. 1 makespan (s)", False),
    "test_eq1_preemptive_s": ("makespan, held-out test", "Eq. 1 makespan (s)", False),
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
        msg = f"{path}: not readable JSON ({err}); rerun `dvc repro ablation_eval`"
        raise FigureInputError(msg) from err
    if not isinstance(data, dict) or not data.get("configurations") or "jobs" not in data:
        raise FigureInputError(
            f"{path}: expected {{'configurations': [...], 'jobs': [...]}} "
            "(preempt train_aggregate / ablation_eval)"
        )
    return data


def comparison_name(baseline: str, alternative: str) -> str:
    """'paper_stream' vs 'paper_windows' -> "random windows − stream segments\\n(paper's FCN)"."""
    (bm, _, bs), (am, _, as_) = baseline.partition("_"), alternative.partition("_")
    if bm == am and bs != as_:
        return (
            f"{ARM_SAMPLING.get(as_, as_)} − {ARM_SAMPLING.get(bs, bs)}\n({ARM_MODELS.get(bm, bm)})"
        )
    if bs == as_ and bm != am:
        return f"{ARM_MODELS.get(am, am)} − {ARM_MODELS.get(bm, bm)}\n({ARM_SAMPLING.get(bs, bs)})"
    return f"{arm_name(alternative)} −\n{arm_name(baseline)}"


def _fmt(value: float, metric: str, signed: bool = False) -> str:
    digits = 1 if metric.endswith("_s") else 3
    return f"{value:+.{digits}f}" if signed else f"{value:.{digits}f}"


def _seeds(ax: Any, values: Mapping[int, float], yi: float, colour: str) -> list[float]:
    """Each seed's value, its own marker, at height `yi`; returns the values."""
    for seed, v in sorted(values.items()):
        ax.plot([v], [yi], ls="none", marker=seed_marker(seed), ms=4, mfc="none", mec=colour,
                mew=1.0, zorder=4, clip_on=False)  # fmt: skip
    return list(values.values())


def _mean(ax: Any, mean: float, yi: float, colour: str, style: Style, text: str) -> None:
    ax.plot([mean], [yi], ls="none", marker="|", ms=10, mew=1.6, color=colour, zorder=3)
    ax.annotate(text, (mean, yi), xytext=(0, 6), textcoords="offset points", ha="center",
                va="bottom", fontsize=style.small_font, color=colour)  # fmt: skip


def _limits(ax: Any, values: list[float], bounded: bool, zero: bool = False) -> None:
    lo, hi = min(values + ([0.0] if zero else [])), max(values + ([0.0] if zero else []))
    pad = max(0.1 * (hi - lo), 0.02 * max(abs(lo), abs(hi)), 1e-3)
    ax.set_xlim(lo - pad, min(hi + pad, 1.0) if bounded and hi <= 1.0 else hi + pad)


def _values_panel(ax: Any, metric: str, summary: dict[str, Any], style: Style) -> None:
    """One metric: every arm's seeds, mean and (for a makespan) the reactive diamond."""
    title, xlabel, bounded = PANELS[metric]
    configs, jobs = summary["configurations"], summary["jobs"]
    reactive = REACTIVE_OF.get(metric)
    colour = style.policy("preemptive") if reactive else "#000000"
    y = np.arange(len(configs))[::-1]
    seen: list[float] = []
    for yi, c in zip(y, configs, strict=True):
        mine = [j for j in jobs if j["config"] == c["config"] and j.get(metric) is not None]
        seen += _seeds(ax, {int(j["seed"]): float(j[metric]) for j in mine}, yi, colour)
        mean = c.get(f"{metric}_mean")
        if mean is not None:
            _mean(ax, mean, yi, colour, style, _fmt(mean, metric))
        r_mean = c.get(f"{reactive}_mean") if reactive else None
        if r_mean is not None:
            ax.plot(r_mean, yi - 0.3, "D", ms=4, mfc="none", color=style.policy("reactive"))
            seen.append(float(r_mean))
    if seen:
        _limits(ax, seen, bounded and not reactive)
    ax.set_yticks(y, [arm_name(str(c["config"])) for c in configs])
    ax.set_ylim(-0.7, len(configs) - 0.2)
    ax.set_title(title, loc="left", fontsize=style.font_size)
    ax.set_xlabel(xlabel)


def _differences_panel(
    ax: Any, metric: str, comparisons: list[dict[str, Any]], style: Style
) -> None:
    """One metric: per comparison, each seed's paired difference, their mean and p."""
    y = np.arange(len(comparisons))[::-1]
    seen: list[float] = []
    for yi, comp in zip(y, comparisons, strict=True):
        m = comp["metrics"].get(metric)
        if not m:
            continue
        seen += _seeds(ax, dict(zip(m["seeds"], m["diff_per_seed"], strict=True)), yi, "#000000")
        p = m.get("paired_t_p")
        text = _fmt(m["diff_mean"], metric, signed=True) + ("" if p is None else f" (p {p:.2f})")
        _mean(ax, m["diff_mean"], yi, "#000000", style, text)
    ax.axvline(0.0, color=style.policy("neutral"), lw=0.9, ls="--", zorder=1)
    if seen:
        _limits(ax, seen, bounded=False, zero=True)
    ax.set_yticks(y, [comparison_name(c["baseline"], c["alternative"]) for c in comparisons])
    ax.set_ylim(-0.7, len(comparisons) - 0.2)
    ax.set_xlabel("alternative − baseline")


def make(
    summary: dict[str, Any], out: Path, style: Style, comparison: dict[str, Any] | None = None
) -> dict[str, Path]:
    """Write the figure (PNG + configured formats) to `out`.<fmt>."""
    configs = summary["configurations"]
    panels = [m for m in PANELS if any(c.get(f"{m}_mean") is not None for c in configs)]
    if not panels:
        raise FigureInputError("ablation summary has none of the metrics " + ", ".join(PANELS))
    comparisons = list((comparison or {}).get("comparisons") or [])
    ncols = 3
    chunks = [panels[k : k + ncols] for k in range(0, len(panels), ncols)]
    heights = (
        [0.5 + 0.27 * len(configs), 0.5 + 0.3 * len(comparisons)]
        if comparisons
        else [0.5 + 0.27 * len(configs)]
    )
    fig, axes = style.print_figure(
        "double", 0.55 + len(chunks) * sum(heights), nrows=len(chunks) * len(heights),
        ncols=ncols, squeeze=False, height_ratios=heights * len(chunks),
    )  # fmt: skip
    for k, chunk in enumerate(chunks):
        values, differences = axes[k * len(heights)], axes[k * len(heights) + len(heights) - 1]
        for col in range(ncols):
            if col >= len(chunk):
                values[col].set_visible(False)
                differences[col].set_visible(False)
                continue
            _values_panel(values[col], chunk[col], summary, style)
            if comparisons:
                _differences_panel(differences[col], chunk[col], comparisons, style)
            if col:
                values[col].tick_params(labelleft=False)
                differences[col].tick_params(labelleft=False)
    seeds = sorted({int(j["seed"]) for j in summary["jobs"]})
    handles = [
        Line2D([], [], ls="none", marker=seed_marker(s), mfc="none", color="#555555", ms=4,
               label=f"seed {s}")
        for s in seeds
    ]  # fmt: skip
    handles += [
        Line2D([], [], ls="none", marker="|", ms=9, mew=1.6, color="#000000", label="mean"),
        Line2D([], [], ls="none", marker="D", ms=4, mfc="none", color=style.policy("reactive"),
               label="reactive Eq. 9 makespan, mean"),
    ]  # fmt: skip
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), frameon=False)
    fig.suptitle(
        "Training ablation, every seed. Under each metric: the paired differences of "
        "results.md\n(the same seed's alternative − baseline, their mean and the paired "
        "t test's p)"
        if comparisons
        else "Training ablation: every seed",
        x=0.01, ha="left", fontsize=style.font_size,
    )  # fmt: skip
    return save_figure(fig, out, style)


def draw(
    name: str, inputs: dict[str, Path], out: Path, style: Style, params: dict[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_ablation --input summary=metrics/ablation/summary.json
    --input comparison=metrics/ablation/comparison.json`."""
    del params
    if "summary" not in inputs:
        raise FigureInputError(f"{name}: needs --input summary=metrics/ablation/summary.json")
    comparison = (
        read_json(inputs["comparison"], "the ablation's comparisons")
        if "comparison" in inputs
        else None
    )
    return make(read_summary(inputs["summary"]), out, style, comparison)
