"""Fig. 5D: the makespan distribution of the reactive and the preemptive experiment.

Left: one histogram per policy on shared bins (`figures.histogram_bin_s`), means
dashed. Right: the empirical CDFs of the same makespans (the overlap of two histograms
hides where they differ; the CDFs do not), single-attempt episodes (the same under both
policies) marked. Each episode's makespan is computed as in the stats stage.

The statistics are printed on the figure, from the stats stage's
`metrics/experiment_stats.json` (input `stats`), computed there from the same store:
per policy n, mean ± SD and the bootstrap 95 % interval of the mean; the saving with its
bootstrap interval; the Kruskal-Wallis test without single-attempt episodes (the
paper's) and on all episodes. The figure refuses a stats file whose means are not the
store's (a stale input), so the text always belongs to the bars.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from preempt.figures.episodes import (
    POLICIES,
    Conventions,
    load_attempts,
    mean_sd,
    policy_episodes,
)
from preempt.figures.style import FigureInputError, Style, read_json, require_inputs, save_figure


def _p(p: float) -> str:
    return f"{p:.2g}" if p >= 1e-3 else f"{p:.1e}"


def stats_text(stats: Mapping[str, Any]) -> str:
    """The saving and both rank tests, in words, from experiment_stats.json."""
    try:
        low, high = stats["savings_ci_pct"]
        kw, kw_all = stats["kruskal_wallis"], stats["kruskal_wallis_all_episodes"]
        level = float(stats["conventions"]["confidence"])
        saving = float(stats["savings_pct"])
    except (KeyError, TypeError, ValueError) as err:
        raise FigureInputError(
            f"experiment stats lack {err}; rerun `dvc repro experiment_stats`"
        ) from err
    zero = ": includes 0" if low <= 0 <= high else ""
    return (
        f"Saving of the mean makespan {saving:.1f} % (bootstrap {level:.0%} CI {low:.1f} to "
        f"{high:.1f} %{zero})\n"
        f"Kruskal–Wallis, multi-attempt episodes ({kw['n_a']} vs {kw['n_b']}): "
        f"H = {kw['h']:.1f}, p = {_p(kw['p'])}\n"
        f"Kruskal–Wallis, all episodes ({kw_all['n_a']} vs {kw_all['n_b']}): "
        f"H = {kw_all['h']:.2f}, p = {_p(kw_all['p'])}"
    )


def _check(stats: Mapping[str, Any], spans: Mapping[str, np.ndarray]) -> None:
    """The stats file must describe these episodes (same count and mean)."""
    for p in POLICIES:
        s = stats.get(p) or {}
        v = spans[p]
        if s.get("episodes") != v.size or not np.isclose(
            s.get("makespan_mean_s", np.nan), v.mean()
        ):
            raise FigureInputError(
                f"experiment stats ({p}: {s.get('episodes')} episodes, mean "
                f"{s.get('makespan_mean_s')}) are not the store's ({v.size}, {v.mean():.3f}): "
                "rerun `dvc repro experiment_stats`"
            )


def make(
    attempts: pd.DataFrame,
    stats: Mapping[str, Any],
    out_stem: str | Path,
    style: Style,
    conv: Conventions,
) -> dict[str, Path]:
    """Write the histogram and CDF figure; `attempts` is the store's attempts table."""
    episodes = policy_episodes(attempts, conv)
    spans = {p: episodes[p].table["makespan_s"].to_numpy(float) for p in POLICIES}
    single = {p: episodes[p].table["n_attempts"].to_numpy() == 1 for p in POLICIES}
    _check(stats, spans)
    top = max(float(v.max()) for v in spans.values())
    edges = np.arange(0.0, top + style.histogram_bin_s, style.histogram_bin_s)
    fig, (ax, bx) = style.print_figure("double", 3.3, ncols=2)
    for p in POLICIES:
        v = spans[p]
        mean, sd = mean_sd(v, conv.sd_ddof)
        low, high = stats[p]["makespan_mean_ci_s"]
        color = style.policy(p)
        ax.hist(v, bins=edges, histtype="stepfilled", alpha=0.25, color=color)
        label = f"{p}, n = {v.size}: {mean:.1f} ± {sd:.1f} s"
        label += f"\n(95 % CI of the mean {low:.1f}–{high:.1f})"
        ax.hist(v, bins=edges, histtype="step", lw=1.4, color=color, label=label)
        ax.axvline(mean, color=color, ls="--", lw=1.0)
        xs = np.sort(v)
        bx.step(xs, np.arange(1, v.size + 1) / v.size, where="post", color=color, lw=1.4, label=p)
        n_single = int(single[p].sum())
        bx.axhline(
            n_single / v.size, color=color, lw=0.8, ls=":",
            label=f"{p}: {n_single} single-attempt episodes",
        )  # fmt: skip
    ax.set_xlabel("makespan of an episode (s)")
    ax.set_ylabel("episodes per bin")
    ax.set_xlim(0, edges[-1])
    ax.set_title(f"Histogram ({style.histogram_bin_s:g} s bins; dashed: means)", loc="left")
    ax.legend(frameon=False, loc="upper right")
    bx.set_xlabel("makespan of an episode (s)")
    bx.set_ylabel("fraction of episodes ≤ makespan")
    bx.set_xlim(0, edges[-1])
    bx.set_ylim(0, 1.02)
    bx.set_title("Empirical CDF (dotted: single-attempt share)", loc="left")
    bx.legend(frameon=False, loc="lower right")
    fig.suptitle(stats_text(stats), x=0.01, ha="left", fontsize=style.small_font)
    return save_figure(fig, out_stem, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig5d_makespan_histogram --input store=... --input stats=...`."""
    require_inputs(name, inputs, "store", "stats")
    stats = read_json(inputs["stats"], "the experiment statistics")
    attempts = load_attempts(inputs["store"])
    return make(attempts, stats, out, style, Conventions.from_params(params))
