"""Episodes: the attempts of one experiment, in time order, until and including a success.

The paper's makespan is "the accumulated total time on task from first attempt to first
success"; each verification experiment of the real data splits into exactly 120 such
episodes. A trailing run of failures without a success is not an episode; it is returned
as `Episodes.trailing` (attempt ids) and logged, never silently dropped.

The time of an attempt comes from one of two sources (the paper does not say which it
used; `stats.time_source` picks): "timestamps" (`duration_s`, last minus first
timestamp) or "samples" (`n_samples * sample_period_s`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pandas as pd

log = logging.getLogger(__name__)
TIME_SOURCES = ("timestamps", "samples")


def attempt_durations(
    attempts: pd.DataFrame, time_source: str, sample_period_s: float
) -> np.ndarray:
    """Duration of each attempt (s) under the chosen time source."""
    if time_source == "timestamps":
        return attempts["duration_s"].to_numpy(dtype=np.float64)
    if time_source == "samples":
        return attempts["n_samples"].to_numpy(dtype=np.float64) * sample_period_s
    raise ValueError(f"time_source {time_source!r}: expected one of {TIME_SOURCES}")


@dataclass(frozen=True)
class Episodes:
    """`table`: one row per complete episode; `attempt_episode`: episode of each attempt."""

    table: pd.DataFrame  # episode, first_attempt_id, last_attempt_id, n_attempts, makespan_s
    attempt_episode: pd.Series  # attempt_id -> episode number (-1: trailing failures)
    trailing: tuple[int, ...]


def group_episodes(attempts: pd.DataFrame, time_source: str, sample_period_s: float) -> Episodes:
    """Split one experiment's attempts into episodes (vectorised over attempts).

    `attempts` are the experiment's rows of the store's attempts table (e.g.
    `store.select("reactive")`); they are put in start-time order first.
    """
    if attempts["experiment"].nunique() > 1:
        raise ValueError("group_episodes expects the attempts of one experiment")
    ordered = attempts.sort_values("start_time", kind="stable")
    success = ordered["success"].to_numpy(dtype=bool)
    durations = attempt_durations(ordered, time_source, sample_period_s)
    # episode number of attempt k = number of successes strictly before k
    episode = np.concatenate([[0], np.cumsum(success)[:-1]]) if success.size else np.array([])
    episode = episode.astype(np.int64)
    n_complete = int(success.sum())
    complete = episode < n_complete
    ids = ordered.index.to_numpy()
    trailing = tuple(int(i) for i in ids[~complete])
    if trailing:
        log.warning(
            "%d trailing failed attempt(s) after the last success form no episode: %s",
            len(trailing),
            list(trailing),
        )
    frame = pd.DataFrame(
        {"episode": episode[complete], "attempt_id": ids[complete], "t": durations[complete]}
    )
    table = frame.groupby("episode").agg(
        first_attempt_id=("attempt_id", "first"),
        last_attempt_id=("attempt_id", "last"),
        n_attempts=("attempt_id", "size"),
        makespan_s=("t", "sum"),
    )
    table = table.reset_index()
    attempt_episode = pd.Series(np.where(complete, episode, -1), index=ids, name="episode")
    return Episodes(table=table, attempt_episode=attempt_episode, trailing=trailing)
