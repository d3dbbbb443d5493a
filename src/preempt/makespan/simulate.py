"""Seeded, vectorised Monte Carlo of the retry process.

An episode repeats attempts until one ends it (a success, or an unrecoverable failure).
Nothing is drawn attempt by attempt: per episode the number of non-terminal attempts is
geometric, their split over outcome types is multinomial (drawn as successive binomials),
a sum of k exponential dwells of mean m is Gamma(k, m), and the terminal attempt's type
is one categorical draw. Dwell times are exponential (the paper's Poisson assumption) or,
per outcome type, resampled with replacement from measured attempts.

Each visit of Run may cost `step_s` (the paper's discrete-time step; 0 for the
continuous-time process), so the simulated mean estimates `formulas.*_array(step_s=...)`.

Episodes are drawn in batches of at most `EPISODE_CHUNK` from one generator, and only
their count, mean and variance are kept, so memory does not grow with the number of
episodes. A run of up to `EPISODE_CHUNK` episodes is one batch: the same random stream
and the same numbers as an unbatched simulation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from preempt.makespan.params import (
    MakespanInputError,
    PreemptiveParams,
    ReactiveParams,
    check_distribution,
    check_time,
)
from preempt.numfmt import sci

#: Episodes per batch (about 100 bytes each while a batch is drawn).
EPISODE_CHUNK = 1_000_000
#: Below this P(an attempt ends the episode), episodes of more than 1e15 attempts: numpy's
#: geometric draw saturates near 2**63, so they are refused rather than simulated wrongly.
MIN_P_END = 1e-15


@dataclass(frozen=True)
class OutcomeType:
    """One way an attempt can end: its probability, mean duration, and whether it ends
    the episode. `samples` (seconds), when given, replace the exponential dwell."""

    name: str
    prob: float
    mean_s: float
    terminal: bool
    samples: npt.NDArray[np.float64] | None = None


@dataclass(frozen=True)
class SimulationResult:
    """Mean makespan over `episodes` simulated episodes and its standard error."""

    mean_s: float
    se_s: float
    episodes: int
    mean_attempts: float
    makespans_s: npt.NDArray[np.float64] | None = None


def _check_samples(name: str, samples: npt.ArrayLike) -> npt.NDArray[np.float64]:
    arr = np.asarray(samples, dtype=float).ravel()
    if arr.size == 0:
        raise MakespanInputError(f"measured dwell times for {name!r}: empty array")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise MakespanInputError(f"measured dwell times for {name!r}: must be finite seconds >= 0")
    return arr


def _durations(
    rng: np.random.Generator, counts: np.ndarray, t: OutcomeType, episode_ids: np.ndarray
) -> np.ndarray:
    """Per episode, the summed duration of `counts[i]` attempts of type `t`."""
    if t.samples is None:
        out = np.zeros(len(counts))
        if t.mean_s > 0:
            nz = counts > 0
            out[nz] = rng.gamma(counts[nz], t.mean_s)
        return out
    total = int(counts.sum())
    values = t.samples[rng.integers(0, t.samples.size, size=total)]
    owners = np.repeat(episode_ids, counts)
    return np.bincount(owners, weights=values, minlength=len(counts))


def _merge_alike(types: Sequence[OutcomeType]) -> list[OutcomeType]:
    """Pool outcome types that are indistinguishable in time (same terminal flag and the
    same dwell law), e.g. FP and NCF both cost MTF: fewer splits and sums to draw."""
    groups: dict[tuple[bool, float | None, int | None], OutcomeType] = {}
    for t in types:
        key = (
            t.terminal,
            t.mean_s if t.samples is None else None,
            None if t.samples is None else id(t.samples),
        )
        if key in groups:
            g = groups[key]
            groups[key] = replace(g, name=f"{g.name}+{t.name}", prob=g.prob + t.prob)
        else:
            groups[key] = t
    return list(groups.values())


def simulate_outcomes(
    types: Sequence[OutcomeType],
    episodes: int,
    seed: int = 0,
    step_s: float = 0.0,
    keep_makespans: bool = False,
) -> SimulationResult:
    """Simulate `episodes` episodes of a retry loop with the given outcome types."""
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 2:
        raise MakespanInputError(f"episodes = {episodes!r}: must be an integer >= 2")
    check_time("step_s", step_s, allow_zero=True)
    check_distribution({t.name: t.prob for t in types})
    for t in types:
        check_time(f"mean dwell of {t.name}", t.mean_s, allow_zero=True)
    merged = _merge_alike([t for t in types if t.prob > 0])
    terminal = [t for t in merged if t.terminal]
    other = [t for t in merged if not t.terminal]
    p_term = math.fsum(t.prob for t in terminal)
    if p_term <= 0:
        raise MakespanInputError("no outcome ends the episode: the makespan is infinite")
    if p_term < MIN_P_END:
        raise MakespanInputError(
            f"P(an attempt ends the episode) = {p_term:g} < {sci(MIN_P_END)}: episodes of "
            f"more than {sci(1 / MIN_P_END)} attempts cannot be simulated (the closed forms "
            "still hold)"
        )
    rng = np.random.default_rng(seed)
    batches, kept = [], []
    for size in _batch_sizes(episodes):
        total, k = _simulate_batch(rng, terminal, other, p_term, size, step_s)
        sd = float(total.std(ddof=1))
        batches.append((size, float(total.mean()), sd, float(k.mean())))
        if keep_makespans:
            kept.append(total)
    mean, sd, attempts = _pooled(batches)
    if not (math.isfinite(mean) and math.isfinite(sd)):
        raise MakespanInputError(
            "the simulated makespans overflow double precision (times too long or episodes "
            "too many attempts long)"
        )
    return SimulationResult(
        mean_s=mean,
        se_s=sd / math.sqrt(episodes),
        episodes=episodes,
        mean_attempts=attempts + 1.0,
        makespans_s=np.concatenate(kept) if keep_makespans else None,
    )


def _batch_sizes(episodes: int) -> list[int]:
    """`episodes` split into near-equal batches of at most `EPISODE_CHUNK` (each >= 2)."""
    n = -(-episodes // EPISODE_CHUNK)
    base, extra = divmod(episodes, n)
    return [base + 1] * extra + [base] * (n - extra)


def _pooled(batches: list[tuple[int, float, float, float]]) -> tuple[float, float, float]:
    """Mean, sample SD and mean non-terminal attempts over batches of (n, mean, sd, attempts).

    One batch is returned as it is (so small runs match an unbatched one bit for bit);
    several are pooled exactly: the total sum of squares is the within-batch sums plus
    n_b (mean_b - mean)^2 (Chan et al.).
    """
    if len(batches) == 1:
        _, mean, sd, attempts = batches[0]
        return mean, sd, attempts
    n = np.array([b[0] for b in batches], dtype=float)
    means, sds, att = (np.array([b[i] for b in batches]) for i in (1, 2, 3))
    total = n.sum()
    mean = float(n @ means / total)
    m2 = float(((n - 1.0) * sds**2).sum() + (n * (means - mean) ** 2).sum())
    return mean, math.sqrt(m2 / (total - 1.0)), float(n @ att / total)


def _simulate_batch(
    rng: np.random.Generator,
    terminal: list[OutcomeType],
    other: list[OutcomeType],
    p_term: float,
    episodes: int,
    step_s: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Makespans of `episodes` episodes and their non-terminal attempt counts."""
    # Non-terminal attempts per episode: geometric number of trials minus the last one.
    k = rng.geometric(min(p_term, 1.0), size=episodes) - 1
    total = np.zeros(episodes)
    # Only episodes with at least one non-terminal attempt need the split and the sums.
    active = np.flatnonzero(k > 0)
    remaining = k[active]
    sub_total = np.zeros(active.size)
    sub_ids = np.arange(active.size)
    mass = math.fsum(t.prob for t in other)
    for j, t in enumerate(other):
        if j == len(other) - 1:
            counts = remaining
        else:
            counts = rng.binomial(remaining, min(1.0, t.prob / mass))
            remaining = remaining - counts
            mass -= t.prob
        sub_total += _durations(rng, counts, t, sub_ids)
    total[active] = sub_total
    # The terminal attempt.
    probs = np.array([t.prob for t in terminal]) / p_term
    which = None
    if len(terminal) > 1:
        which = np.searchsorted(np.cumsum(probs)[:-1], rng.random(episodes), side="right")
    for j, t in enumerate(terminal):
        mask = np.ones(episodes, dtype=bool) if which is None else which == j
        n = int(mask.sum())
        if t.samples is None:
            total[mask] += rng.exponential(t.mean_s, size=n) if t.mean_s > 0 else 0.0
        else:
            total[mask] += t.samples[rng.integers(0, t.samples.size, size=n)]
    total += step_s * (k + 1)
    return total, k


def reactive_types(
    p: ReactiveParams, measured: Mapping[str, npt.ArrayLike] | None = None
) -> list[OutcomeType]:
    """Outcome types of Fig. 3A; `measured` may hold arrays under "success"/"failure"."""
    m = measured or {}
    return [
        OutcomeType("success", p.p_success, p.mts_s, True, _opt(m, "success")),
        OutcomeType("failure", p.p_fail, p.mtf_s, False, _opt(m, "failure")),
    ]


def preemptive_types(
    p: PreemptiveParams,
    measured: Mapping[str, npt.ArrayLike] | None = None,
    apply_validity: bool = True,
) -> list[OutcomeType]:
    """Outcome types of Fig. 3B under the regime the validity conditions select.

    `measured` may hold arrays under "success" (for TP, NCS, averted FN), "failure" (FP,
    NCF, and TN where MTN >= MTF) and "negative" (TN, FN aborted at classification).
    """
    m = measured or {}
    fn_averted = apply_validity and p.mtn_s >= p.mts_s
    tn_fails = apply_validity and p.mtn_s >= p.mtf_s
    succ, fail, neg = _opt(m, "success"), _opt(m, "failure"), _opt(m, "negative")
    return [
        OutcomeType("tp", p.p_tp, p.mts_s, True, succ),
        OutcomeType("ncs", p.p_ncs, p.mts_s, True, succ),
        OutcomeType(
            "fn",
            p.p_fn,
            p.mts_s if fn_averted else p.mtn_s,
            fn_averted,
            succ if fn_averted else neg,
        ),
        OutcomeType(
            "tn", p.p_tn, p.mtf_s if tn_fails else p.mtn_s, False, fail if tn_fails else neg
        ),
        OutcomeType("fp", p.p_fp, p.mtf_s, False, fail),
        OutcomeType("ncf", p.p_ncf, p.mtf_s, False, fail),
    ]


def _opt(m: Mapping[str, npt.ArrayLike], key: str) -> npt.NDArray[np.float64] | None:
    return _check_samples(key, m[key]) if key in m and m[key] is not None else None


def simulate_reactive(
    p: ReactiveParams,
    episodes: int,
    seed: int = 0,
    step_s: float = 0.0,
    measured: Mapping[str, npt.ArrayLike] | None = None,
) -> SimulationResult:
    """Monte Carlo of the reactive process (Fig. 3A)."""
    return simulate_outcomes(reactive_types(p, measured), episodes, seed, step_s)


def simulate_preemptive(
    p: PreemptiveParams,
    episodes: int,
    seed: int = 0,
    step_s: float = 0.0,
    measured: Mapping[str, npt.ArrayLike] | None = None,
    apply_validity: bool = True,
) -> SimulationResult:
    """Monte Carlo of the preemptive process (Fig. 3B; `apply_validity=False`: Eq. 1's
    chain whatever MTN is)."""
    types = preemptive_types(p, measured, apply_validity)
    return simulate_outcomes(types, episodes, seed, step_s)
