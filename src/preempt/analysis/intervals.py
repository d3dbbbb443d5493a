"""Bootstrap intervals over episodes for a policy's makespan, and paired differences.

Per policy, on the same attempts: Eq. 1 (derived chain, unit step, `apply_validity=False`,
via `preempt.analysis.bounds.ours_arrays`, the one evaluator) and the counterfactual
replay's exact mean (`preempt.analysis.replay`: every attempt costs its Neg time or its
duration, makespan = sum of costs / attempts that end an episode; continuous time, the
measured makespan's convention). Replicate b resamples the episodes with replacement
(weights per attempt, `replay.episode_weights`), the same replicates for every policy and
every model of one run, so the difference of two policies is judged replicate by
replicate (a paired interval) rather than by overlapping intervals.

Intervals are percentile intervals that keep infinite replicates (a replicate where the
policy cuts every success has an infinite makespan: dropping it would flatter the
policy); `undefined` counts replicates where a difference is inf - inf.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from preempt.analysis import replay
from preempt.analysis.bounds import episode_ratio, ours_arrays

#: the Eq. 1 form of the intervals (a key of `bounds.ours_arrays`)
EQ1_KEY = "eq1_derived_step1_s"


def clusters(episode: np.ndarray) -> np.ndarray:
    """Episode numbers 0..E-1 per attempt; attempts outside every episode (-1: trailing
    failures) become episodes of their own."""
    ep = np.asarray(episode, dtype=np.int64)
    key = np.where(ep >= 0, ep, ep.max(initial=-1) + 1 + np.arange(ep.size))
    _, number = np.unique(key, return_inverse=True)
    return number.astype(np.int64)


def weights(episode: np.ndarray, replicates: int, seed: int) -> np.ndarray:
    """(B, n) attempt multiplicities of `replicates` resamples of the episodes (seeded)."""
    ep = clusters(episode)
    n_ep = int(ep.max()) + 1
    picks = np.random.default_rng(seed).integers(0, n_ep, size=(replicates, n_ep))
    return replay.episode_weights(ep, picks)


@dataclass(frozen=True)
class Draws:
    """A policy's point values and bootstrap replicates (Eq. 1 and replay)."""

    eq1_s: float
    eq1_draws: np.ndarray
    replay_s: float
    replay_draws: np.ndarray


def draws(
    w: np.ndarray,
    success: np.ndarray,
    code: np.ndarray,
    time_s: np.ndarray,
    duration_s: np.ndarray,
) -> Draws:
    """Point values and replicates of one policy's decisions on the attempts."""
    s = np.asarray(success, dtype=bool)
    ones = np.ones((1, s.size))
    point = ours_arrays(ones, s, code, time_s, duration_s)[EQ1_KEY][0]
    boot = ours_arrays(w, s, code, time_s, duration_s)[EQ1_KEY]
    cost, ends, _ = replay.policy_costs(s, code, time_s, duration_s)
    return Draws(
        eq1_s=_inf_for_undefined(point),
        eq1_draws=_inf_for_undefined(boot),
        replay_s=replay.expected_makespan(cost, ends),
        replay_draws=_inf_for_undefined(episode_ratio(w, cost, ends)),
    )


def _inf_for_undefined(x: Any) -> Any:
    """NaN (0 / 0: no attempt ends an episode) as inf, the makespan it means."""
    return np.where(np.isnan(x), np.inf, x) if np.ndim(x) else (np.inf if np.isnan(x) else x)


def interval(values: np.ndarray, confidence: float) -> list[float]:
    """Percentile interval of the replicates, infinite ones kept (NaN ones dropped)."""
    v = np.asarray(values, dtype=np.float64)
    v = v[~np.isnan(v)]
    if v.size == 0:
        return [float("nan"), float("nan")]
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(v, [alpha, 1.0 - alpha], method="inverted_cdf")
    return [float(lo), float(hi)]


def _value(point: float, values: np.ndarray, confidence: float) -> dict[str, Any]:
    return {
        "value_s": float(point),
        "ci_s": interval(values, confidence),
        "undefined_replicates": int(np.isnan(values).sum()),
    }


def summary(d: Draws, confidence: float) -> dict[str, Any]:
    """{eq1, replay}: value and interval of each."""
    return {
        "eq1": _value(d.eq1_s, d.eq1_draws, confidence),
        "replay": _value(d.replay_s, d.replay_draws, confidence),
    }


def paired(a: Draws, b: Draws, confidence: float) -> dict[str, Any]:
    """a - b on the same replicates: {eq1, replay} differences with their intervals
    (negative: a is faster)."""
    with np.errstate(invalid="ignore"):
        return {
            "eq1": _value(a.eq1_s - b.eq1_s, a.eq1_draws - b.eq1_draws, confidence),
            "replay": _value(a.replay_s - b.replay_s, a.replay_draws - b.replay_draws, confidence),
        }
