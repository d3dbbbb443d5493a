"""Episodes of the verification experiments under the stats stage's conventions.

The makespan figures must show the same numbers as `metrics/experiment_stats.json`, so
they group attempts with the same function (`preempt.data.episodes.group_episodes`) and
the same parameters (`stats.time_source`, `data.sample_period_s`, `stats.sd_ddof`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from preempt.data.episodes import Episodes, attempt_durations, group_episodes
from preempt.data.store import Store
from preempt.figures.style import FigureInputError

POLICIES = ("reactive", "preemptive")


@dataclass(frozen=True)
class Conventions:
    """How attempt time and SD are computed (params `stats`, `data.sample_period_s`)."""

    time_source: str = "samples"
    sample_period_s: float = 0.02
    sd_ddof: int = 0

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> Conventions:
        try:
            return cls(
                time_source=str(params["stats"]["time_source"]),
                sample_period_s=float(params["data"]["sample_period_s"]),
                sd_ddof=int(params["stats"]["sd_ddof"]),
            )
        except (KeyError, TypeError) as err:
            raise FigureInputError(
                f"params.yaml lacks {err} "
                "(needs stats.time_source, stats.sd_ddof, data.sample_period_s)"
            ) from err


def load_attempts(store_dir: str | Path) -> pd.DataFrame:
    """The store's attempts table (the figures need no F/T samples)."""
    return Store.load(store_dir).attempts


def policy_episodes(attempts: pd.DataFrame, conv: Conventions) -> dict[str, Episodes]:
    """Episodes of the reactive and preemptive experiments."""
    missing = [p for p in POLICIES if p not in set(attempts["experiment"])]
    if missing:
        raise FigureInputError(f"store has no attempts of experiment(s) {missing}")
    return {
        p: group_episodes(
            attempts[attempts["experiment"] == p], conv.time_source, conv.sample_period_s
        )
        for p in POLICIES
    }


def durations(attempts: pd.DataFrame, conv: Conventions) -> pd.Series:
    """Each attempt's time (s) under the conventions, indexed by attempt id."""
    return pd.Series(
        attempt_durations(attempts, conv.time_source, conv.sample_period_s),
        index=attempts.index,
    )


def mean_sd(x: np.ndarray, ddof: int) -> tuple[float, float]:
    return float(np.mean(x)), float(np.std(x, ddof=ddof))
