"""Fig. 5D: the makespan distribution of the reactive and the preemptive experiment.

One histogram per policy on shared bins (`figures.histogram_bin_s`), each episode's
makespan computed as in the stats stage, means marked; the legend gives n, mean and SD
so the figure can be checked against `metrics/experiment_stats.json`.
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
from preempt.figures.style import Style, save_figure


def make(
    attempts: pd.DataFrame, out_stem: str | Path, style: Style, conv: Conventions
) -> dict[str, Path]:
    """Write the histogram figure; `attempts` is the store's attempts table."""
    episodes = policy_episodes(attempts, conv)
    spans = {p: episodes[p].table["makespan_s"].to_numpy(float) for p in POLICIES}
    top = max(float(v.max()) for v in spans.values())
    edges = np.arange(0.0, top + style.histogram_bin_s, style.histogram_bin_s)
    fig, ax = style.figure(figsize=(6.0, 3.6))
    for p in POLICIES:
        v = spans[p]
        mean, sd = mean_sd(v, conv.sd_ddof)
        color = style.policy(p)
        ax.hist(v, bins=edges, histtype="stepfilled", alpha=0.25, color=color)
        ax.hist(
            v,
            bins=edges,
            histtype="step",
            lw=1.8,
            color=color,
            label=f"{p} (n = {v.size} episodes): {mean:.1f} ± {sd:.1f} s",
        )
        ax.axvline(mean, color=color, ls="--", lw=1.4)
    ax.set_xlabel("makespan of an episode (s)")
    ax.set_ylabel("episodes per bin")
    ax.set_xlim(0, edges[-1])
    ax.set_title(
        f"Makespan distribution ({style.histogram_bin_s:g} s bins; dashed: means)", loc="left"
    )
    ax.legend(frameon=False, loc="upper right")
    return save_figure(fig, out_stem, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig5d_makespan_histogram --input store=data/store`."""
    del name
    return make(load_attempts(inputs["store"]), out, style, Conventions.from_params(params))
