"""fig_sim_closed_loop: simulated makespans of both policies, with the model's predictions.

Inputs (stage sim_closed_loop): `episodes` = metrics/sim/closed_loop_episodes.csv (one row
per episode: policy, attempts, makespan_s), `metrics` = metrics/sim/closed_loop.json
(predictions: Eq. 9 derived for the reactive policy, Eq. 1 derived and as printed for
the preemptive one, at the detector's confusion matrix on the reactive attempts).
`attempts` = metrics/sim/closed_loop_attempts.csv (optional: one row per attempt with
its peak P(failure)). Left: histograms of the episodes' makespans per policy (reactive
orange, preemptive blue) with the measured means (solid) and the predictions (dashed:
derived, dotted: printed). Middle: empirical CDFs of the same makespans. Right (with
`attempts`): each reactive attempt's peak P(failure) by true outcome, against the
decision threshold `detect.threshold`: why the detector did or did not say Neg.

On the figure: n, mean ± SD per policy, and the Kruskal-Wallis test of the makespans on
all episodes (the stage's `kruskal_p`, which the figure recomputes and must match) and
without single-attempt episodes (the paper's population; `rank_tests`).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from preempt import config
from preempt.analysis.experiment_stats import kruskal_wallis
from preempt.figures.style import FigureInputError, Style, require_inputs, save_figure

POLICIES = ("reactive", "preemptive")


def _p(p: float) -> str:
    return f"{p:.2g}" if p >= 1e-3 else f"{p:.1e}"


def rank_tests(table: pd.DataFrame) -> dict[str, dict[str, float]]:
    """Kruskal-Wallis, reactive vs preemptive makespans: all episodes and multi-attempt."""
    span = {p: table[table["policy"] == p] for p in POLICIES}
    multi = {p: t[t["attempts"] > 1]["makespan_s"].to_numpy(float) for p, t in span.items()}
    every = {p: t["makespan_s"].to_numpy(float) for p, t in span.items()}
    out = {"all": kruskal_wallis(every["reactive"], every["preemptive"])}
    if min(v.size for v in multi.values()) > 0:
        out["multi"] = kruskal_wallis(multi["reactive"], multi["preemptive"])
    return out


def tests_text(tests: dict[str, dict[str, float]], stage_p: float | None) -> str:
    """The tests in words; the stage's own p-value must be the recomputed one."""
    a = tests["all"]
    if stage_p is not None and not np.isclose(a["p"], stage_p, rtol=1e-6):
        raise FigureInputError(
            f"closed_loop.json kruskal_p = {stage_p}, the episodes give {a['p']}: rerun "
            "`dvc repro sim_closed_loop`"
        )
    text = f"Kruskal–Wallis, all episodes ({a['n_a']} vs {a['n_b']}): p = {_p(a['p'])}"
    if "multi" in tests:
        m = tests["multi"]
        text += f"; multi-attempt episodes ({m['n_a']} vs {m['n_b']}): p = {_p(m['p'])}"
    return text


def make(
    table: pd.DataFrame,
    metrics: dict[str, Any],
    out: Path,
    style: Style,
    attempts: pd.DataFrame | None = None,
    threshold: float = 0.9,
) -> dict[str, Path]:
    missing = {"policy", "makespan_s"} - set(table.columns)
    if missing or table.empty:
        raise FigureInputError(
            f"episodes table lacks {sorted(missing)} or is empty; rerun `dvc repro sim_closed_loop`"
        )
    pred = metrics.get("predictions", {})
    eq1 = pred.get("eq1") or {}
    lines = {
        "reactive": [("Eq. 9 derived", pred.get("eq9_derived_step1_s"), "--")],
        "preemptive": [
            ("Eq. 1 derived", eq1.get("derived_step1_s"), "--"),
            ("Eq. 1 printed", eq1.get("eq1_printed_s"), ":"),
        ],
    }
    spans = {p: table.loc[table["policy"] == p, "makespan_s"].to_numpy(float) for p in POLICIES}
    top = max(float(np.max(v)) for v in spans.values() if v.size)
    step = float(style.histogram_bin_s)
    bins = np.arange(0.0, top + step, step)
    ncols = 3 if attempts is not None else 2
    fig, axes = style.print_figure("double", 3.1, ncols=ncols)
    ax, bx = axes[0], axes[1]
    for p in POLICIES:
        x = spans[p]
        if not x.size:
            continue
        colour = style.policy(p)
        ax.hist(x, bins=bins, color=colour, alpha=0.45)
        ax.axvline(
            x.mean(), color=colour, lw=1.6,
            label=f"{p}, n = {x.size}: {x.mean():.1f} ± {x.std():.1f} s",
        )  # fmt: skip
        for label, value, ls in lines[p]:
            if value is not None:
                ax.axvline(value, color=colour, lw=1.0, ls=ls, label=f"{label} {value:.1f} s")
        xs = np.sort(x)
        bx.step(
            xs, np.arange(1, xs.size + 1) / xs.size, where="post", color=colour, lw=1.8, label=p
        )
        bx.axvline(x.mean(), color=colour, lw=1.0, alpha=0.6)
    ax.set_xlabel("episode makespan (s)")
    ax.set_ylabel("episodes")
    ax.set_title("Makespans, predictions", loc="left")
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=3, frameon=False)
    bx.set_xlabel("episode makespan (s)")
    bx.set_ylabel("fraction of episodes")
    bx.set_ylim(0, 1.02)
    bx.set_title("Empirical CDF", loc="left")
    bx.legend(frameon=False, loc="lower right")
    if attempts is not None:
        _peaks(axes[2], attempts, style, threshold)
    fig.suptitle(
        "Simulated closed loop. " + tests_text(rank_tests(table), metrics.get("kruskal_p")),
        x=0.01, ha="left", fontsize=style.small_font,
    )  # fmt: skip
    return save_figure(fig, out, style)


def _peaks(ax: Any, attempts: pd.DataFrame, style: Style, threshold: float) -> None:
    """Peak P(failure) of each reactive attempt, failures and successes side by side."""
    r = attempts[attempts["policy"] == "reactive"]
    groups = [
        ("failure", "failures", r[r["label"] == 0]),
        ("success", "successes", r[r["label"] == 1]),
    ]
    rng = np.random.default_rng(0)
    for k, (name, plural, g) in enumerate(groups):
        y = g["peak_p_failure"].to_numpy(float)
        y = y[np.isfinite(y)]
        ax.scatter(
            k + rng.uniform(-0.18, 0.18, y.size),
            y,
            s=6,
            alpha=0.7,
            color=style.outcomes[name],
            label=f"{plural} ({y.size})",
        )
    ax.axhline(threshold, color="black", lw=1.0, ls="--", label=f"Neg threshold {threshold:g}")
    ax.set_xticks([0, 1], ["true failures", "true successes"])
    ax.set_ylabel("peak P(failure) in the attempt")
    ax.set_ylim(0, 1.02)
    ax.set_title("Peak P(failure), reactive", loc="left")
    ax.legend(frameon=False, loc="center left")


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_sim_closed_loop --input episodes=... --input metrics=...`."""
    require_inputs(name, inputs, "episodes", "metrics")
    table = pd.read_csv(inputs["episodes"])
    metrics = json.loads(Path(inputs["metrics"]).read_text())
    attempts = pd.read_csv(inputs["attempts"]) if "attempts" in inputs else None
    threshold = float(config.section(dict(params), "detect", "threshold"))
    return make(table, metrics, out, style, attempts, threshold)
