"""fig_sim_closed_loop: simulated makespans of both policies, with the model's predictions.

Inputs (stage sim_closed_loop): `episodes` = metrics/sim/closed_loop_episodes.csv (one row
per episode: policy, attempts, makespan_s), `metrics` = metrics/sim/closed_loop.json
(predictions: Eq. 9 derived for the reactive policy, Eq. 1 derived and as printed for
the preemptive one, at the detector's confusion matrix on the reactive attempts),
`attempts` = metrics/sim/closed_loop_attempts.csv (one row per attempt with its peak
P(failure)).

A: the episodes' makespans per policy (reactive orange, preemptive blue), outlined
histograms of `figures.histogram_bin_s` bins. B: their empirical CDFs. C: each policy's
measured mean with its bootstrap interval over episodes (the settings of
experiment_stats) beside the model's predictions; a printed form equal to the derived
one (no unclassified failure) is one marker, and the label says so. D: each reactive
attempt's peak P(failure) by true outcome, against the decision threshold
`detect.threshold`: why the detector did or did not say Neg.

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
from preempt.figures.uncertainty import INTERVAL_WORDS, Bootstrap, mean_interval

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


def predictions(metrics: dict[str, Any]) -> dict[str, list[tuple[str, float]]]:
    """Per policy, the predictions as (label, s); equal printed and derived Eq. 1 merge."""
    pred = metrics.get("predictions", {})
    eq1 = pred.get("eq1") or {}
    out: dict[str, list[tuple[str, float]]] = {"reactive": [], "preemptive": []}
    if pred.get("eq9_derived_step1_s") is not None:
        out["reactive"].append(("Eq. 9", float(pred["eq9_derived_step1_s"])))
    derived, printed = eq1.get("derived_step1_s"), eq1.get("eq1_printed_s")
    if derived is not None and printed is not None and np.isclose(derived, printed):
        out["preemptive"].append(("Eq. 1 derived = printed\n(no unclassified failure)", derived))
    else:
        for label, value in (("Eq. 1 derived", derived), ("Eq. 1 as printed", printed)):
            if value is not None:
                out["preemptive"].append((label, float(value)))
    return out


def _means_panel(
    cx: Any, spans: dict[str, np.ndarray], metrics: dict[str, Any], style: Style, boot: Bootstrap
) -> None:
    """C: measured means with their episode-bootstrap intervals, and the predictions."""
    rows: list[tuple[str, str, float, tuple[float, float] | None, str]] = []
    for p in POLICIES:
        x = spans[p]
        if x.size:
            rows.append((p, f"{p}, measured\n(n = {x.size} episodes)", float(x.mean()),
                         mean_interval(x, boot), "o"))  # fmt: skip
        rows += [(p, label, v, None, "D") for label, v in predictions(metrics)[p]]
    y = np.arange(len(rows))[::-1]
    for yi, (p, _, value, ci, marker) in zip(y, rows, strict=True):
        colour = style.policy(p)
        if ci is not None:
            cx.plot(ci, [yi, yi], color=colour, lw=1.2)
            cx.text(ci[1], yi, f"  {value:.1f} s ({ci[0]:.1f}–{ci[1]:.1f})", va="center",
                    fontsize=style.small_font, color=colour)  # fmt: skip
        else:
            cx.text(value, yi, f"  {value:.1f} s", va="center", fontsize=style.small_font,
                    color=colour)  # fmt: skip
        cx.plot([value], [yi], ls="none", marker=marker, ms=4.5,
                mfc=colour if ci is not None else "white", mec=colour, mew=1.1)  # fmt: skip
    cx.set_yticks(y, [r[1] for r in rows], fontsize=style.small_font)
    cx.set_ylim(-0.6, len(rows) - 0.4)
    lo = min(min(r[3][0] if r[3] else r[2] for r in rows), 0.0)
    hi = max(r[3][1] if r[3] else r[2] for r in rows)
    cx.set_xlim(lo, hi * 1.45)  # room for the numbers right of each bar
    cx.set_xlabel(f"mean episode makespan (s); bars: {INTERVAL_WORDS['episodes']}")
    cx.set_title("C  measured means against the model", loc="left")


def make(
    table: pd.DataFrame,
    metrics: dict[str, Any],
    out: Path,
    style: Style,
    attempts: pd.DataFrame,
    threshold: float,
    boot: Bootstrap,
) -> dict[str, Path]:
    """The four panels at double-column width (2 x 2)."""
    missing = {"policy", "makespan_s"} - set(table.columns)
    if missing or table.empty:
        raise FigureInputError(
            f"episodes table lacks {sorted(missing)} or is empty; rerun `dvc repro sim_closed_loop`"
        )
    spans = {p: table.loc[table["policy"] == p, "makespan_s"].to_numpy(float) for p in POLICIES}
    top = max(float(np.max(v)) for v in spans.values() if v.size)
    step = float(style.histogram_bin_s)
    bins = np.arange(0.0, top + step, step)
    fig, grid = style.print_figure("double", 5.4, nrows=2, ncols=2)
    (ax, bx), (cx, dx) = grid
    for p in POLICIES:
        x = spans[p]
        if not x.size:
            continue
        colour = style.policy(p)
        label = f"{p}: {x.mean():.1f} ± {x.std():.1f} s (mean ± SD)"
        ax.hist(x, bins=bins, histtype="step", color=colour, lw=1.4)
        xs = np.sort(x)
        bx.step(
            xs, np.arange(1, xs.size + 1) / xs.size, where="post", color=colour, lw=1.4,
            label=label,
        )  # fmt: skip
    ax.set_xlabel("episode makespan (s)")
    ax.set_ylabel(f"episodes per {step:g} s bin")
    ax.set_title("A  makespans", loc="left")
    bx.set_xlabel("episode makespan (s)")
    bx.set_ylabel("fraction of episodes")
    bx.set_ylim(0, 1.02)
    bx.set_title("B  empirical CDF", loc="left")
    bx.legend(frameon=False, loc="lower right")
    _means_panel(cx, spans, metrics, style, boot)
    _peaks(dx, attempts, style, threshold)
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
    ax.set_title("D  peak P(failure), reactive attempts", loc="left")
    ax.legend(frameon=False, loc="center left")


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig_sim_closed_loop --input episodes=... --input attempts=...
    --input metrics=...`."""
    require_inputs(name, inputs, "episodes", "attempts", "metrics")
    table = pd.read_csv(inputs["episodes"])
    metrics = json.loads(Path(inputs["metrics"]).read_text())
    attempts = pd.read_csv(inputs["attempts"])
    threshold = float(config.section(dict(params), "detect", "threshold"))
    return make(table, metrics, out, style, attempts, threshold, Bootstrap.from_params(params))
