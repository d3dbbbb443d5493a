"""Fig. 2C: a sample task execution with and without prediction, from real episodes.

One reactive and one preemptive episode, each drawn as its attempts laid end to end on
the makespan's time axis (time on task: the sum of attempt times, as in the stats
stage). Attempts are coloured by outcome; a preemptive attempt the recorded detector
classified negative (`detector_decision == "failure"`) is a preempted attempt, with the
time of the classification marked. Episodes are picked deterministically: among the
episodes with at least `figures.timeline_min_attempts` attempts, the one whose makespan
is closest to those episodes' median (ties: the earliest episode).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.patches import Patch

from preempt.data.episodes import Episodes
from preempt.figures.episodes import (
    POLICIES,
    Conventions,
    durations,
    load_attempts,
    policy_episodes,
)
from preempt.figures.style import FigureInputError, Style, save_figure


def pick_episode(episodes: Episodes, min_attempts: int) -> int:
    """The episode (number) closest to the median makespan among those long enough."""
    table = episodes.table
    long = table[table["n_attempts"] >= min_attempts]
    if long.empty:
        raise FigureInputError(
            f"no episode has >= {min_attempts} attempts (lower figures.timeline_min_attempts)"
        )
    median = float(np.median(long["makespan_s"]))
    gap = (long["makespan_s"] - median).abs().to_numpy()
    return int(long["episode"].to_numpy()[int(np.argmin(gap))])  # argmin: first on ties


def episode_bars(
    attempts: pd.DataFrame, episodes: Episodes, episode: int, conv: Conventions
) -> pd.DataFrame:
    """One row per attempt of the episode: start, duration, outcome, decision time."""
    ids = episodes.attempt_episode.index[episodes.attempt_episode == episode]
    rows = attempts.loc[ids].sort_values("start_time", kind="stable")
    dur = durations(rows, conv).to_numpy()
    decided_neg = rows.get("detector_decision", pd.Series("none", index=rows.index)) == "failure"
    outcome = np.where(rows["success"], "success", np.where(decided_neg, "preempted", "failure"))
    dec_t = rows.get("detector_decision_time_s", pd.Series(np.nan, index=rows.index))
    return pd.DataFrame(
        {
            "attempt_id": rows.index.to_numpy(),
            "start_s": np.concatenate([[0.0], np.cumsum(dur)[:-1]]),
            "duration_s": dur,
            "outcome": outcome,
            "decision_s": np.where(decided_neg, dec_t.to_numpy(float), np.nan),
        }
    )


def make(
    attempts: pd.DataFrame, out_stem: str | Path, style: Style, conv: Conventions
) -> dict[str, Path]:
    """Write the timeline figure from the store's attempts table."""
    episodes = policy_episodes(attempts, conv)
    fig, ax = style.figure(figsize=(7.5, 2.8))
    rows = list(reversed(POLICIES))  # reactive on top
    for y, p in enumerate(rows):
        k = pick_episode(episodes[p], style.timeline_min_attempts)
        bars = episode_bars(attempts, episodes[p], k, conv)
        colors = [style.outcomes[o] for o in bars["outcome"]]
        ax.barh(
            y,
            bars["duration_s"],
            left=bars["start_s"],
            height=0.55,
            color=colors,
            edgecolor="white",
            lw=1.5,
        )
        for b in bars.itertuples():
            ax.text(
                b.start_s + b.duration_s / 2,
                y,
                f"{b.duration_s:.0f} s",
                ha="center",
                va="center",
                fontsize=style.font_size - 1,
                color="black",
            )
            if np.isfinite(b.decision_s):
                ax.plot(b.start_s + b.decision_s, y + 0.34, marker="v", color="black", ms=6)
        end = float(bars["start_s"].iloc[-1] + bars["duration_s"].iloc[-1])
        ax.plot([end, end], [y - 0.4, y + 0.4], color=style.policy(p), lw=2.5)
        ax.text(
            end + 2,
            y,
            f"makespan {end:.1f} s",
            va="center",
            color=style.policy(p),
            fontsize=style.font_size - 1,
        )
    ax.set_yticks(
        range(len(rows)),
        [f"{p}\n(episode {pick_episode(episodes[p], style.timeline_min_attempts)})" for p in rows],
    )
    for tick, p in zip(ax.get_yticklabels(), rows, strict=True):
        tick.set_color(style.policy(p))
    ax.set_xlabel("time on task (s; attempt times summed, resets excluded)")
    ax.set_ylim(-0.6, len(rows) - 0.2)
    xmax = ax.get_xlim()[1]
    ax.set_xlim(0, xmax * 1.15)
    ax.grid(axis="y", visible=False)
    handles = [Patch(color=style.outcomes[o], label=o) for o in ("failure", "preempted", "success")]
    handles.append(ax.plot([], [], "v", color="black", label="negative classification")[0])
    ax.legend(
        handles=handles, ncol=4, frameon=False, loc="upper center", bbox_to_anchor=(0.5, -0.3)
    )
    ax.set_title(
        f"Sample task execution: the episode closest to the median makespan of those with "
        f"≥ {style.timeline_min_attempts} attempts",
        loc="left",
        fontsize=style.font_size,
    )
    return save_figure(fig, out_stem, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig2c_timeline --input store=data/store`."""
    del name
    return make(load_attempts(inputs["store"]), out, style, Conventions.from_params(params))
