"""The uncertainty rule every figure follows where it compares two numbers.

The rule: a compared mean or rate carries its 95 % interval on the page, and the figure
says which interval it is (`INTERVAL_WORDS`). Means over episodes use the episode
bootstrap (episodes resampled, the unit the makespan is measured on); success or failure
rates use the Wilson interval of their count; values over a few training seeds are drawn
seed by seed (no SD whisker: three seeds do not make an SD worth drawing) with the paired
per-seed differences beside them. Intervals a stage already computed (zoo.json,
experiment_stats.json) are drawn as they are, so the figure and `results.md` agree.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.stats import norm

from preempt.analysis.experiment_stats import bootstrap_means

#: how a figure names each kind of interval (legend or note)
INTERVAL_WORDS: Mapping[str, str] = {
    "episodes": "95 % bootstrap interval over episodes",
    "wilson": "Wilson 95 % interval",
    "seeds": "each seed a marker",
}
#: marker per training seed (0, 1, 2, ...), so seeds can be told apart in every panel
SEED_MARKERS = ("o", "^", "s", "v", "D", "P")


@dataclass(frozen=True)
class Bootstrap:
    """How a figure resamples: replicates, confidence level and seed (from params)."""

    replicates: int
    confidence: float
    seed: int

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> Bootstrap:
        """The settings of experiment_stats (`stats.bootstrap_resamples`, ...)."""
        stats = params["stats"]
        return cls(
            int(stats["bootstrap_resamples"]), float(stats["confidence"]), int(params["seed"])
        )


def mean_interval(values: np.ndarray, boot: Bootstrap) -> tuple[float, float]:
    """Percentile interval of the mean of `values` (one per episode), resampled."""
    x = np.asarray(values, dtype=float)
    draws = bootstrap_means(x, boot.replicates, np.random.default_rng(boot.seed))
    alpha = (1.0 - boot.confidence) / 2.0
    low, high = np.quantile(draws, [alpha, 1.0 - alpha])
    return float(low), float(high)


def wilson(successes: float, n: float, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a rate `successes / n` (n may be an effective count)."""
    if n <= 0:
        return float("nan"), float("nan")
    z = float(norm.ppf(0.5 + confidence / 2.0))
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return float(max(0.0, centre - half)), float(min(1.0, centre + half))


def seed_marker(seed: int) -> str:
    """The marker that identifies training seed `seed` in every panel."""
    return SEED_MARKERS[seed % len(SEED_MARKERS)]
