"""The paper's experimental numbers, which need no classifier.

From the attempt table of the store: the training set's failure rate; the reactive
experiment's p_F, p_S, MTS and MTF; the makespan of each verification experiment's 120
episodes (mean and SD); the saving of the preemptive policy; the Kruskal–Wallis test on
makespans after removing single-attempt episodes; bootstrap 95 % intervals and a
Mann–Whitney cross-check.

The paper does not state its conventions, so every alternative is computed beside the
chosen one (`preempt.report.experiment_stats` says which reproduces each printed number):
- time: an attempt's duration from its timestamps (last minus first) or from its sample
  count times the nominal sample period (`stats.time_source`; docs/decisions/0004);
- spread: sample (ddof 1) or population (ddof 0) standard deviation (`stats.sd_ddof`;
  docs/decisions/0005);
- the test: on all episodes or without single-attempt episodes (the paper's text says the
  latter).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats as sps

from preempt import config
from preempt.data.episodes import TIME_SOURCES, attempt_durations, group_episodes

#: the two verification experiments, in the order they are reported
POLICIES = ("reactive", "preemptive")


@dataclass(frozen=True)
class Interval:
    """A point estimate with a two-sided bootstrap percentile interval."""

    value: float
    low: float
    high: float


@dataclass(frozen=True)
class Conventions:
    """The unstated conventions and the bootstrap's settings (params `stats`, `seed`)."""

    sample_period_s: float
    time_source: str
    ddof: int
    resamples: int
    confidence: float
    seed: int


def bootstrap_means(x: np.ndarray, resamples: int, rng: np.random.Generator) -> np.ndarray:
    """Bootstrap draws of the mean, vectorised (one index matrix, no Python loop)."""
    idx = rng.integers(0, len(x), size=(resamples, len(x)))
    return x[idx].mean(axis=1)


def _interval(point: float, draws: np.ndarray, confidence: float) -> Interval:
    alpha = (1.0 - confidence) / 2.0
    low, high = np.quantile(draws, [alpha, 1.0 - alpha])
    return Interval(float(point), float(low), float(high))


@dataclass(frozen=True)
class ExperimentSummary:
    """Attempt and episode statistics of one verification experiment."""

    attempts: int
    successes: int
    failures: int
    p_success: float
    p_fail: float
    mts_s: float
    mtf_s: float
    episodes: int
    trailing_failures: int
    multi_attempt_episodes: int
    makespan_mean_s: float
    makespan_sd_s: float


def summarise(
    attempts: pd.DataFrame, time_source: str, sample_period_s: float, ddof: int
) -> tuple[ExperimentSummary, pd.DataFrame]:
    """Statistics of one experiment's attempts and episodes (its bootstrap comes after)."""
    grouped = group_episodes(attempts, time_source, sample_period_s)
    episodes = grouped.table
    success = attempts["success"].to_numpy(bool)
    secs = attempt_durations(attempts, time_source, sample_period_s)
    makespans = episodes["makespan_s"].to_numpy(float)
    summary = ExperimentSummary(
        attempts=len(attempts),
        successes=int(success.sum()),
        failures=int((~success).sum()),
        p_success=float(success.mean()),
        p_fail=float(1.0 - success.mean()),
        mts_s=float(secs[success].mean()),
        mtf_s=float(secs[~success].mean()),
        episodes=len(episodes),
        trailing_failures=len(grouped.trailing),
        multi_attempt_episodes=int((episodes["n_attempts"] > 1).sum()),
        makespan_mean_s=float(makespans.mean()),
        makespan_sd_s=float(makespans.std(ddof=ddof)),
    )
    return summary, episodes


def kruskal_wallis(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    """Kruskal–Wallis H test of two samples (SciPy, as the paper cites)."""
    h, p = sps.kruskal(a, b)
    return {"h": float(h), "p": float(p), "n_a": len(a), "n_b": len(b)}


def mann_whitney(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    """Two-sided Mann–Whitney U test, the usual cross-check of a two-sample Kruskal–Wallis."""
    u, p = sps.mannwhitneyu(a, b, alternative="two-sided")
    return {"u": float(u), "p": float(p), "n_a": len(a), "n_b": len(b)}


def _multi(episodes: pd.DataFrame) -> np.ndarray:
    """Makespans without single-attempt episodes (identical behaviour under both policies)."""
    return episodes.loc[episodes["n_attempts"] > 1, "makespan_s"].to_numpy(float)


def _makespans(episodes: pd.DataFrame) -> np.ndarray:
    return episodes["makespan_s"].to_numpy(float)


def _experiments(attempts: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """The attempts of each experiment; training and both verification ones must be there."""
    by_exp = dict(tuple(attempts.groupby("experiment", sort=False)))
    for key in ("training", *POLICIES):
        if key not in by_exp:
            raise ValueError(f"store has no attempts of experiment {key!r}")
    return by_exp


def _training(training: pd.DataFrame) -> dict[str, Any]:
    return {
        "attempts": len(training),
        "failures": int((~training["success"]).sum()),
        "failure_rate": float(1.0 - training["success"].mean()),
    }


def _policies(
    by_exp: dict[str, pd.DataFrame], conv: Conventions
) -> tuple[dict[str, Any], dict[str, pd.DataFrame], dict[str, np.ndarray]]:
    """Each policy's summary with its bootstrap interval; its episodes and bootstrap draws.

    One generator serves both policies in order, so the draws depend on the seed alone.
    """
    rng = np.random.default_rng(conv.seed)
    out: dict[str, Any] = {}
    episodes: dict[str, pd.DataFrame] = {}
    draws: dict[str, np.ndarray] = {}
    for key in POLICIES:
        summary, episodes[key] = summarise(
            by_exp[key], conv.time_source, conv.sample_period_s, conv.ddof
        )
        draws[key] = bootstrap_means(_makespans(episodes[key]), conv.resamples, rng)
        ci = _interval(summary.makespan_mean_s, draws[key], conv.confidence)
        out[key] = asdict(summary) | {"makespan_mean_ci_s": [ci.low, ci.high]}
    return out, episodes, draws


def _savings(out: dict[str, Any], draws: dict[str, np.ndarray], confidence: float) -> Interval:
    """Percent of the reactive mean makespan that preemption saves, with its interval."""
    mean_r, mean_p = out["reactive"]["makespan_mean_s"], out["preemptive"]["makespan_mean_s"]
    return _interval(
        100.0 * (1.0 - mean_p / mean_r),
        100.0 * (1.0 - draws["preemptive"] / draws["reactive"]),
        confidence,
    )


def _tests(episodes: dict[str, pd.DataFrame]) -> dict[str, Any]:
    """The rank tests: multi-attempt episodes (the paper's) and all episodes."""
    r_multi, p_multi = _multi(episodes["reactive"]), _multi(episodes["preemptive"])
    return {
        "kruskal_wallis": kruskal_wallis(r_multi, p_multi),
        "mann_whitney": mann_whitney(r_multi, p_multi),
        "kruskal_wallis_all_episodes": kruskal_wallis(
            _makespans(episodes["reactive"]), _makespans(episodes["preemptive"])
        ),
    }


def sample_period_ms(attempts: pd.DataFrame) -> dict[str, float]:
    """The logged sample period, from the timestamps: the paper's 20 ms is nominal."""
    period = attempts["duration_s"] / (attempts["n_samples"] - 1)
    return {
        "median": float(1e3 * period.median()),
        "mean": float(1e3 * period.mean()),
        "min": float(1e3 * period.min()),
        "max": float(1e3 * period.max()),
    }


def compute(attempts: pd.DataFrame, conv: Conventions) -> dict[str, Any]:
    """Every experimental statistic under the chosen conventions, plus the alternatives."""
    if conv.time_source not in TIME_SOURCES:
        raise config.ConfigError(
            f"stats.time_source: {conv.time_source!r} is not one of {', '.join(TIME_SOURCES)}"
        )
    by_exp = _experiments(attempts)
    out: dict[str, Any] = {
        "conventions": {
            "time_source": conv.time_source,
            "sd_ddof": conv.ddof,
            "confidence": conv.confidence,
        },
        "training": _training(by_exp["training"]),
    }
    policies, episodes, draws = _policies(by_exp, conv)
    out |= policies
    saving = _savings(out, draws, conv.confidence)
    out["savings_pct"] = saving.value
    out["savings_ci_pct"] = [saving.low, saving.high]
    out |= _tests(episodes)
    out["alternatives"] = alternatives(by_exp, conv.sample_period_s)
    out["sample_period_measured_ms"] = sample_period_ms(attempts)
    return out


def alternatives(by_exp: dict[str, pd.DataFrame], sample_period_s: float) -> list[dict[str, Any]]:
    """The printed numbers under every combination of the unstated conventions."""
    rows = []
    for source in TIME_SOURCES:
        eps = {k: group_episodes(by_exp[k], source, sample_period_s).table for k in POLICIES}
        mk = {k: _makespans(e) for k, e in eps.items()}
        for ddof in (0, 1):
            rows.append(
                {
                    "time_source": source,
                    "sd_ddof": ddof,
                    "reactive_mean_s": float(mk["reactive"].mean()),
                    "reactive_sd_s": float(mk["reactive"].std(ddof=ddof)),
                    "preemptive_mean_s": float(mk["preemptive"].mean()),
                    "preemptive_sd_s": float(mk["preemptive"].std(ddof=ddof)),
                    "kruskal_p_multi_attempt": kruskal_wallis(
                        _multi(eps["reactive"]), _multi(eps["preemptive"])
                    )["p"],
                    "kruskal_p_all_episodes": kruskal_wallis(mk["reactive"], mk["preemptive"])["p"],
                }
            )
    return rows
