"""Counterfactual replay: what the reactive episodes would have cost under preemption.

The reactive-verification experiment ran every attempt to its end. Replaying it under a
detector's decisions (`preempt.detect.offline.decide`) asks what the same attempts would
have cost had the detector stopped each one at its first Neg:

- an attempt decided Neg (TN or FN) costs its decision time; every other attempt (TP,
  FP, NCS, NCF) costs its full duration (one time convention, `stats.time_source`);
- a TN was a failure anyway: the episode goes on with its next recorded attempt;
- a FN cuts the episode's success, so the episode needs more attempts than the data
  holds. They are drawn independently from the pool of attempts (with their decisions)
  until one ends the episode (a success that is not cut: TP or NCS).

Assumptions (docs/detector.md): attempts are independent and identically distributed
given the policy, so an attempt after a cut success is a fresh draw from the pool; a cut
attempt leaves the task as a failed one does (same reset, no extra cost: the makespan
sums attempt times only, as stage experiment_stats does); the detector's decisions on an
attempt do not depend on what came before it.

Two replays, both vectorised and seeded:
- `structure`: the real episodes in their order, extra attempts drawn only after an FN;
  bootstrap over episodes (the unit of the experiment_stats intervals);
- `resampled`: every attempt drawn from the pool; bootstrap over attempts.

Expected makespans, exactly: with every attempt's cost c_i and E = the attempts that end
an episode (TP + NCS), the resampled replay's mean is sum(c) / |E| (a renewal-reward
ratio). When every recorded episode ends in exactly one success (true of the real data)
the structure-preserving mean is the same number: sum over episodes of their cut costs
plus, for the |FN| episodes, one resampled tail of mean sum(c) / |E|, over the |E| + |FN|
episodes. So the two differ in spread and shape, not in the mean. That mean is Eq. 1's
continuous form with each cell's own mean time (TP + NCS durations instead of MTS over
all successes, FP + NCF durations instead of MTF over all failures): an identity, as the
continuous Eq. 9 is with same-sample estimates.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from preempt.detect.rule import NEG


class InfiniteMakespanError(ValueError):
    """No attempt ends an episode under the replayed policy (every success is cut)."""


@dataclass(frozen=True)
class EpisodeAttempts:
    """One experiment's attempts in time order, grouped into episodes.

    `episode[i]`: episode of attempt i (0 .. E-1, non-decreasing); `cost_s[i]`: what
    attempt i costs under the replayed policy; `ends[i]`: whether it ends its episode
    under that policy; `cut_success[i]`: a success cut by a Neg (FN).
    """

    episode: np.ndarray
    cost_s: np.ndarray
    ends: np.ndarray
    cut_success: np.ndarray

    def __post_init__(self) -> None:
        n = self.episode.shape
        if not (self.cost_s.shape == self.ends.shape == self.cut_success.shape == n):
            raise ValueError("one entry per attempt in every array")
        if n[0] == 0:
            raise ValueError("no attempts to replay")
        if np.any(np.diff(self.episode) < 0) or self.episode[0] != 0:
            raise ValueError("attempts must be in episode order, episodes numbered from 0")
        if not np.isfinite(self.cost_s).all() or (self.cost_s < 0).any():
            raise ValueError("every attempt needs a finite, non-negative cost")
        if not self.ends.any():
            raise InfiniteMakespanError(
                "no attempt ends an episode under this policy (every success is cut): "
                "the makespan is infinite"
            )

    @property
    def n_episodes(self) -> int:
        return int(self.episode[-1]) + 1

    @property
    def bounds(self) -> np.ndarray:
        """First attempt of each episode and one past the last (E + 1,)."""
        return np.searchsorted(self.episode, np.arange(self.n_episodes + 1))

    def episode_cost_s(self) -> np.ndarray:
        """Sum of each episode's recorded attempt costs under the policy."""
        return np.bincount(self.episode, weights=self.cost_s, minlength=self.n_episodes)

    def episode_needs_tail(self) -> np.ndarray:
        """Episodes that the policy leaves unfinished: no attempt of theirs ends them."""
        ended = np.bincount(self.episode, weights=self.ends, minlength=self.n_episodes) > 0
        return ~ended


def policy_costs(
    success: np.ndarray, code: np.ndarray, decision_time_s: np.ndarray, duration_s: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(cost, ends, cut_success) of each attempt when a Neg stops it at its decision."""
    success = np.asarray(success, dtype=bool)
    neg = np.asarray(code) == NEG
    t = np.asarray(decision_time_s, dtype=np.float64)
    dur = np.asarray(duration_s, dtype=np.float64)
    if neg.any() and np.isnan(t[neg]).any():
        raise ValueError("a Neg decision needs a time")
    cost = np.where(neg, t, dur)
    return cost, success & ~neg, success & neg


def order_by_episode(frame: pd.DataFrame, episode: pd.Series) -> pd.DataFrame:
    """`frame` (one row per attempt, column attempt_id) with column `episode` (0 .. E-1
    from `Episodes.attempt_episode`), sorted by episode (stable; the order within an
    episode does not change any replayed cost). Attempts outside every complete episode
    (trailing failures: -1) are left out, as stage experiment_stats leaves them out."""
    ep = episode.reindex(frame["attempt_id"].to_numpy()).to_numpy(dtype=float)
    if np.isnan(ep).any():
        raise ValueError("an attempt of the decisions table has no episode")
    keep = ep >= 0
    f = frame.loc[keep].assign(episode=ep[keep].astype(np.int64))
    f = f.sort_values("episode", kind="stable").reset_index(drop=True)
    _, number = np.unique(f["episode"].to_numpy(), return_inverse=True)
    return f.assign(episode=number.astype(np.int64))


def from_frame(frame: pd.DataFrame) -> EpisodeAttempts:
    """Replay input from a decisions table ordered by `order_by_episode`."""
    cost, ends, cut = policy_costs(
        frame["success"].to_numpy(bool),
        frame["code"].to_numpy(),
        frame["decision_time_s"].to_numpy(float),
        frame["duration_s"].to_numpy(float),
    )
    return EpisodeAttempts(
        episode=frame["episode"].to_numpy(np.int64), cost_s=cost, ends=ends, cut_success=cut
    )


def expected_makespan(cost_s: np.ndarray, ends: np.ndarray) -> float:
    """Mean makespan of episodes drawn attempt by attempt from the pool: sum(c) / |E|."""
    n_end = int(np.count_nonzero(ends))
    if n_end == 0:
        return float("inf")
    return float(np.sum(cost_s) / n_end)


def expected_structure(a: EpisodeAttempts) -> float:
    """Exact mean of the structure-preserving replay over the recorded episodes."""
    tail = expected_makespan(a.cost_s, a.ends)
    return float(np.mean(a.episode_cost_s() + a.episode_needs_tail() * tail))


def tails(n: int, cost_s: np.ndarray, ends: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """`n` independent episodes drawn from the pool (cost_s, ends): draws until one ends.

    Vectorised: the number of non-ending draws is geometric with P(end) = |E| / pool;
    given their kind the draws are uniform within the ending / non-ending sub-pools.
    A pool without an ending attempt (a small bootstrap replicate can be one) never ends
    an episode: infinite makespans.
    """
    end_cost = cost_s[ends]
    other = cost_s[~ends]
    if end_cost.size == 0:
        return np.full(n, np.inf)
    k = rng.geometric(end_cost.size / cost_s.size, size=n) - 1
    total = end_cost[rng.integers(0, end_cost.size, size=n)]
    if other.size and k.sum():
        draws = other[rng.integers(0, other.size, size=int(k.sum()))]
        total = total + np.bincount(np.repeat(np.arange(n), k), weights=draws, minlength=n)
    return total


def simulate_structure(
    a: EpisodeAttempts, n: int, rng: np.random.Generator, pick: np.ndarray | None = None
) -> np.ndarray:
    """`n` replayed episodes: recorded episodes drawn uniformly (from `pick`, the episode
    numbers of a bootstrap replicate, default all), each with a tail where it needs one.
    The tail's pool is the attempts of the picked episodes (with multiplicity)."""
    pick = np.arange(a.n_episodes) if pick is None else np.asarray(pick, dtype=np.int64)
    base, needs = a.episode_cost_s(), a.episode_needs_tail()
    chosen = pick[rng.integers(0, pick.size, size=n)]
    out = base[chosen]
    if needs[chosen].any():
        pool = _pool_rows(a.bounds, pick)
        m = needs[chosen]
        out[m] += tails(int(m.sum()), a.cost_s[pool], a.ends[pool], rng)
    return out


def _pool_rows(bounds: np.ndarray, pick: np.ndarray) -> np.ndarray:
    """Attempt rows of the picked episodes, concatenated (with repeats)."""
    lo, hi = bounds[pick], bounds[pick + 1]
    lengths = hi - lo
    starts = np.repeat(lo - np.concatenate([[0], np.cumsum(lengths)[:-1]]), lengths)
    return starts + np.arange(int(lengths.sum()))


@dataclass(frozen=True)
class ReplayResult:
    """A replay's expected makespan, its Monte Carlo distribution and bootstrap interval."""

    method: str
    expected_s: float  # exact mean over the recorded data
    mc_mean_s: float  # Monte Carlo mean of `episodes` draws on the recorded data
    mc_sd_s: float  # spread of one episode's makespan (population SD, ddof 0)
    quantiles_s: dict[str, float]
    ci_s: tuple[float, float]  # percentile interval of the replicates' Monte Carlo means
    episodes: int
    replicates: int
    confidence: float
    bootstrap_unit: str

    def as_dict(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "expected_s": self.expected_s,
            "mc_mean_s": self.mc_mean_s,
            "mc_sd_s": self.mc_sd_s,
            "quantiles_s": dict(self.quantiles_s),
            "ci_s": list(self.ci_s),
            "episodes_per_replicate": self.episodes,
            "replicates": self.replicates,
            "confidence": self.confidence,
            "bootstrap_unit": self.bootstrap_unit,
        }


def _summary(
    method: str,
    expected: float,
    sample: np.ndarray,
    means: np.ndarray,
    episodes: int,
    confidence: float,
    unit: str,
) -> ReplayResult:
    alpha = (1.0 - confidence) / 2.0
    # inverted_cdf: the interval's ends are replicates' values (an infinite one stays inf)
    qs = [alpha, 1.0 - alpha]
    lo, hi = np.quantile(means, qs, method="inverted_cdf") if means.size else (np.nan, np.nan)
    q = np.quantile(sample, [0.05, 0.25, 0.5, 0.75, 0.95])
    return ReplayResult(
        method=method,
        expected_s=expected,
        mc_mean_s=float(sample.mean()),
        mc_sd_s=float(sample.std()),
        quantiles_s={
            k: float(v) for k, v in zip(("p05", "p25", "p50", "p75", "p95"), q, strict=True)
        },
        ci_s=(float(lo), float(hi)),
        episodes=episodes,
        replicates=int(means.size),
        confidence=confidence,
        bootstrap_unit=unit,
    )


def replay_structure(
    a: EpisodeAttempts,
    episodes: int,
    replicates: int,
    rng: np.random.Generator,
    confidence: float = 0.95,
    picks: np.ndarray | None = None,
) -> ReplayResult:
    """Structure-preserving replay; bootstrap over episodes (`picks`: (B, E) episode
    numbers, e.g. shared with other intervals; default drawn here)."""
    sample = simulate_structure(a, episodes, rng)
    if picks is None:
        picks = rng.integers(0, a.n_episodes, size=(replicates, a.n_episodes))
    means = np.array([simulate_structure(a, episodes, rng, p).mean() for p in picks])
    return _summary(
        "structure", expected_structure(a), sample, means, episodes, confidence, "episodes"
    )


def replay_resampled(
    a: EpisodeAttempts,
    episodes: int,
    replicates: int,
    rng: np.random.Generator,
    confidence: float = 0.95,
) -> ReplayResult:
    """Fully resampled replay: every attempt drawn from the pool; bootstrap over attempts."""
    n = a.cost_s.size
    sample = tails(episodes, a.cost_s, a.ends, rng)
    means = np.empty(replicates)
    for b in range(replicates):
        idx = rng.integers(0, n, size=n)
        ends = a.ends[idx]
        means[b] = tails(episodes, a.cost_s[idx], ends, rng).mean()
    return _summary(
        "resampled",
        expected_makespan(a.cost_s, a.ends),
        sample,
        means,
        episodes,
        confidence,
        "attempts",
    )


def episode_weights(episode: np.ndarray, picks: np.ndarray) -> np.ndarray:
    """(B, N) multiplicity of each attempt in each bootstrap replicate of episodes."""
    picks = np.asarray(picks, dtype=np.int64)
    n_ep = int(episode.max()) + 1
    counts = np.zeros((picks.shape[0], n_ep))
    np.add.at(counts, (np.repeat(np.arange(picks.shape[0]), picks.shape[1]), picks.ravel()), 1.0)
    return counts[:, episode]
