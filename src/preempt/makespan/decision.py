"""Should the robot switch to the preemptive policy? (The paper's Discussion, made Bayesian.)

From observed attempts of the reactive process, each classified by the predictor after
the fact (TP, FN, TN, FP, NCS, NCF, as the paper measures its P_X), and their measured
times:

- outcome probabilities ~ Dirichlet(counts + prior_alpha);
- each mean time (MTS over successes, MTF over failures, MTN over negative
  classifications) has, for exponential dwells, a conjugate posterior on the rate:
  lambda ~ Gamma(time_prior_shape + n, time_prior_rate + sum of times), mean = 1/lambda.

Posterior draws of the reactive and the preemptive makespan give P(preemption is
faster), the expected saving and its credible interval. Switch only when that probability
exceeds `level`. `online_decisions` does the same after every attempt as they arrive and
marks where the recommendation flips; it is vectorised over attempts and draws at once.

`decide` draws in batches of `DRAW_CHUNK` from one generator (a run of up to that many
draws is one batch: the random stream of an unbatched run) and keeps only the saving of
each draw, for its quantiles: memory is bounded by `MAX_DRAWS`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from preempt.columns import FAILURE_OUTCOMES, OUTCOMES, SUCCESS_OUTCOMES
from preempt.makespan import formulas
from preempt.makespan.params import (
    MAX_DRAWS,
    MAX_PRIOR_ALPHA,
    MakespanInputError,
    check_count,
    check_time,
)
from preempt.numfmt import sci

#: Posterior draws per batch (about 1 kB each while a batch is drawn).
DRAW_CHUNK = 200_000
#: `decide`'s defaults (the `preempt makespan decide` command's too): posterior draws,
#: recommend above this P(preemption faster), the credible interval's mass, and the
#: Dirichlet prior pseudo-count per outcome (uniform).
DEFAULT_DRAWS = 20_000
DEFAULT_LEVEL = 0.95
DEFAULT_CREDIBLE_MASS = 0.95
DEFAULT_PRIOR_ALPHA = 1.0


@dataclass(frozen=True)
class TimeSummary:
    """n measured durations with mean `mean_s` (all a gamma posterior needs)."""

    mean_s: float
    n: int

    def __post_init__(self) -> None:
        check_time("mean_s", self.mean_s)
        check_count("n", self.n, low=1)


@dataclass(frozen=True)
class Observations:
    """Outcome counts over reactive attempts and summaries of MTS, MTF, MTN."""

    counts: Mapping[str, int]
    mts: TimeSummary
    mtf: TimeSummary
    mtn: TimeSummary

    def __post_init__(self) -> None:
        _check_counts(self.counts)

    def count_vector(self) -> npt.NDArray[np.float64]:
        return np.array([self.counts.get(o, 0) for o in OUTCOMES], dtype=float)

    @classmethod
    def from_mapping(cls, raw: Any, source: str = "observations") -> Observations:
        """Build from a parsed YAML/JSON mapping (see `preempt makespan observed --help`).

        `counts` holds the six outcome counts; `times` holds `mts_s`, `mtf_s`, `mtn_s`,
        each a number (the mean; n then defaults to the successes, the failures, or the
        negative classifications TN + FN) or a mapping `{mean: .., n: ..}`.
        """
        if not isinstance(raw, Mapping) or "counts" not in raw or "times" not in raw:
            raise MakespanInputError(f"{source}: expected a mapping with keys 'counts' and 'times'")
        counts_raw, times = raw["counts"], raw["times"]
        if not isinstance(counts_raw, Mapping) or not isinstance(times, Mapping):
            raise MakespanInputError(f"{source}: 'counts' and 'times' must be mappings")
        counts = {str(k).lower(): v for k, v in counts_raw.items()}
        try:
            _check_counts(counts)
        except MakespanInputError as err:
            raise MakespanInputError(f"{source}: {err}") from err
        defaults_n = {
            "mts_s": sum(counts.get(o, 0) for o in SUCCESS_OUTCOMES),
            "mtf_s": sum(counts.get(o, 0) for o in FAILURE_OUTCOMES),
            "mtn_s": counts.get("tn", 0) + counts.get("fn", 0),
        }
        unknown = sorted(str(k) for k in times if k not in defaults_n)
        if unknown:
            raise MakespanInputError(
                f"{source}: times: unknown keys {unknown}; expected {list(defaults_n)}"
            )
        summaries: dict[str, TimeSummary] = {}
        for key, n_default in defaults_n.items():
            if key not in times:
                raise MakespanInputError(f"{source}: times.{key} missing")
            value = times[key]
            if isinstance(value, Mapping) and ("mean" not in value or set(value) - {"mean", "n"}):
                raise MakespanInputError(
                    f"{source}: times.{key} = {dict(value)!r}: expected a mean or {{mean, n}}"
                )
            try:
                if isinstance(value, Mapping):
                    summaries[key] = TimeSummary(value["mean"], value.get("n", n_default))
                else:
                    summaries[key] = TimeSummary(value, n_default)
            except MakespanInputError as err:
                raise MakespanInputError(f"{source}: times.{key}: {err}") from err
        try:
            return cls(counts, summaries["mts_s"], summaries["mtf_s"], summaries["mtn_s"])
        except MakespanInputError as err:
            raise MakespanInputError(f"{source}: {err}") from err


def _check_counts(counts: Mapping[str, Any]) -> None:
    unknown = sorted(set(counts) - set(OUTCOMES))
    if unknown:
        raise MakespanInputError(f"counts: unknown outcomes {unknown}; expected {OUTCOMES}")
    for o in OUTCOMES:
        check_count(f"counts.{o}", counts.get(o, 0))
    if sum(counts.get(o, 0) for o in OUTCOMES) == 0:
        raise MakespanInputError("counts: no attempts observed")


@dataclass(frozen=True)
class Decision:
    """The posterior verdict on switching to the preemptive policy."""

    p_preemption_faster: float
    expected_saving_s: float
    saving_interval_s: tuple[float, float]
    credible_mass: float
    reactive_mean_s: float
    preemptive_mean_s: float
    level: float
    draws: int
    recommend_preemption: bool


def _posterior_means(
    rng: np.random.Generator,
    n: npt.ArrayLike,
    total_s: npt.ArrayLike,
    draws: int,
    shape0: float,
    rate0: float,
) -> np.ndarray:
    """Draws of an exponential mean, shape (*n.shape, draws); NaN where undefined."""
    n = np.asarray(n, dtype=float)
    total = np.asarray(total_s, dtype=float)
    a = shape0 + n
    b = rate0 + total
    ok = (a > 0) & (b > 0)
    safe_a = np.where(ok, a, 1.0)[..., None]
    rate = rng.gamma(np.broadcast_to(safe_a, (*a.shape, draws))) / np.where(ok, b, 1.0)[..., None]
    means = 1.0 / rate
    return np.where(ok[..., None], means, np.nan)


def _dirichlet(rng: np.random.Generator, alpha: np.ndarray, draws: int) -> np.ndarray:
    """Dirichlet draws, shape (*alpha.shape[:-1], draws, k), via normalised gammas."""
    g = rng.gamma(np.broadcast_to(alpha[..., None, :], (*alpha.shape[:-1], draws, alpha.shape[-1])))
    return g / g.sum(axis=-1, keepdims=True)


def _savings(probs: np.ndarray, mts: np.ndarray, mtf: np.ndarray, mtn: np.ndarray, step_s: float):
    tp, fn, tn, fp, ncs, ncf = (probs[..., i] for i in range(6))
    reactive = formulas.reactive_array(tp + fn + ncs, mts, mtf, step_s)
    preemptive = formulas.preemptive_array(tp, fn, tn, fp, ncs, ncf, mts, mtf, mtn, step_s)
    return reactive, preemptive


def _check_common(
    draws: int,
    level: float,
    credible_mass: float,
    prior_alpha: float,
    time_prior: tuple[float, float],
    step_s: float,
) -> None:
    if isinstance(draws, bool) or not isinstance(draws, int) or not 100 <= draws <= MAX_DRAWS:
        raise MakespanInputError(
            f"draws = {draws!r}: must be an integer >= 100 (and <= {sci(MAX_DRAWS)})"
        )
    for name, v in (("level", level), ("credible_mass", credible_mass)):
        if not 0 < v < 1:
            raise MakespanInputError(f"{name} = {v!r}: must be in (0, 1)")
    if not (math.isfinite(prior_alpha) and 0 < prior_alpha <= MAX_PRIOR_ALPHA):
        raise MakespanInputError(
            f"prior_alpha = {prior_alpha!r}: must be a number > 0 (and <= {sci(MAX_PRIOR_ALPHA)})"
        )
    shape0, rate0 = time_prior
    if not (math.isfinite(shape0) and shape0 >= 0):
        raise MakespanInputError(f"time_prior_shape = {shape0!r}: must be a finite number >= 0")
    check_time("time_prior_rate_s", rate0, allow_zero=True)
    check_time("step_s", step_s, allow_zero=True)


def _batches(draws: int) -> list[int]:
    """`draws` as batches of `DRAW_CHUNK` (the last one smaller)."""
    full, rest = divmod(draws, DRAW_CHUNK)
    return [DRAW_CHUNK] * full + ([rest] if rest else [])


def _pooled_mean(means: list[float], sizes: list[int]) -> float:
    """The mean over batches; one batch's mean unchanged (bit for bit)."""
    if len(means) == 1:
        return means[0]
    return math.fsum(m * n for m, n in zip(means, sizes, strict=True)) / sum(sizes)


def decide(
    obs: Observations,
    *,
    draws: int = DEFAULT_DRAWS,
    seed: int = 0,
    level: float = DEFAULT_LEVEL,
    credible_mass: float = DEFAULT_CREDIBLE_MASS,
    prior_alpha: float = DEFAULT_PRIOR_ALPHA,
    time_prior_shape: float = 0.0,
    time_prior_rate_s: float = 0.0,
    step_s: float = formulas.PAPER_STEP_S,
) -> Decision:
    """Posterior probability that preemption is faster, and the expected saving."""
    time_prior = (time_prior_shape, time_prior_rate_s)
    _check_common(draws, level, credible_mass, prior_alpha, time_prior, step_s)
    rng = np.random.default_rng(seed)
    sizes = _batches(draws)
    savings, reactive_means, preemptive_means = [], [], []
    for size in sizes:
        probs = _dirichlet(rng, obs.count_vector() + prior_alpha, size)
        mts, mtf, mtn = (
            _posterior_means(rng, t.n, t.mean_s * t.n, size, *time_prior)
            for t in (obs.mts, obs.mtf, obs.mtn)
        )
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            reactive, preemptive = _savings(probs, mts, mtf, mtn, step_s)
            savings.append(reactive - preemptive)
        reactive_means.append(float(reactive.mean()))
        preemptive_means.append(float(preemptive.mean()))
    saving = savings[0] if len(savings) == 1 else np.concatenate(savings)
    if not np.all(np.isfinite(saving)):
        raise MakespanInputError(
            "some posterior draws leave no chance of success, so their makespan is infinite: "
            f"prior_alpha = {prior_alpha:g} is too small for these counts (or the counts "
            "hold no success at all)"
        )
    tail = (1.0 - credible_mass) / 2.0
    lo, hi = np.quantile(saving, [tail, 1.0 - tail])
    p_faster = float(np.mean(saving > 0))
    return Decision(
        p_preemption_faster=p_faster,
        expected_saving_s=float(saving.mean()),
        saving_interval_s=(float(lo), float(hi)),
        credible_mass=credible_mass,
        reactive_mean_s=_pooled_mean(reactive_means, sizes),
        preemptive_mean_s=_pooled_mean(preemptive_means, sizes),
        level=level,
        draws=draws,
        recommend_preemption=p_faster > level,
    )


@dataclass(frozen=True)
class OnlineDecisions:
    """After each attempt: P(preemption faster), expected saving, recommendation."""

    p_preemption_faster: npt.NDArray[np.float64]  # NaN until every time has one observation
    expected_saving_s: npt.NDArray[np.float64]
    interval_low_s: npt.NDArray[np.float64]
    interval_high_s: npt.NDArray[np.float64]
    recommend: npt.NDArray[np.bool_]
    flips: tuple[int, ...]  # attempt indices (0-based) where the recommendation changes

    def as_records(self) -> list[dict[str, Any]]:
        """One dict per attempt, for a tidy table (the later figure's data)."""
        return [
            {
                "attempt": i + 1,
                "p_preemption_faster": _nan_none(self.p_preemption_faster[i]),
                "expected_saving_s": _nan_none(self.expected_saving_s[i]),
                "interval_low_s": _nan_none(self.interval_low_s[i]),
                "interval_high_s": _nan_none(self.interval_high_s[i]),
                "recommend_preemption": bool(self.recommend[i]),
                "flip": i in self.flips,
            }
            for i in range(len(self.recommend))
        ]


def _nan_none(x: float) -> float | None:
    return None if not np.isfinite(x) else float(x)


def online_decisions(
    outcomes: Sequence[str],
    durations_s: npt.ArrayLike,
    negative_s: npt.ArrayLike | None = None,
    *,
    draws: int = 2_000,
    seed: int = 0,
    level: float = DEFAULT_LEVEL,
    credible_mass: float = DEFAULT_CREDIBLE_MASS,
    prior_alpha: float = DEFAULT_PRIOR_ALPHA,
    time_prior_shape: float = 0.0,
    time_prior_rate_s: float = 0.0,
    step_s: float = formulas.PAPER_STEP_S,
) -> OnlineDecisions:
    """The decision after each of a sequence of reactive attempts, as they arrive.

    `outcomes[i]` is one of TP, FN, TN, FP, NCS, NCF; `durations_s[i]` the attempt's
    time to its outcome (to success or to failure: reactive attempts run to the end);
    `negative_s[i]` the time of the negative classification for TN and FN attempts (NaN
    or ignored otherwise). Where `negative_s` is None the MTN posterior cannot be formed
    and an error is raised if any TN or FN occurs.
    """
    _check_common(
        draws, level, credible_mass, prior_alpha, (time_prior_shape, time_prior_rate_s), step_s
    )
    codes = [str(o).lower() for o in outcomes]
    bad = sorted({o for o in codes if o not in OUTCOMES})
    if bad:
        raise MakespanInputError(f"outcomes: unknown {bad}; expected one of {OUTCOMES}")
    t = len(codes)
    if t == 0:
        raise MakespanInputError("outcomes: empty sequence")
    dur = np.asarray(durations_s, dtype=float)
    if dur.shape != (t,) or not np.all(np.isfinite(dur)) or np.any(dur <= 0):
        raise MakespanInputError("durations_s: need one finite time > 0 per attempt")
    idx = np.array([OUTCOMES.index(o) for o in codes])
    onehot = np.zeros((t, 6))
    onehot[np.arange(t), idx] = 1.0
    counts = np.cumsum(onehot, axis=0)
    is_succ = np.isin(idx, [OUTCOMES.index(o) for o in SUCCESS_OUTCOMES])
    is_neg = np.isin(idx, [OUTCOMES.index("tn"), OUTCOMES.index("fn")])
    if negative_s is None:
        if is_neg.any():
            raise MakespanInputError("negative_s: required when TN or FN attempts occur")
        neg = np.zeros(t)
    else:
        neg = np.asarray(negative_s, dtype=float)
        if neg.shape != (t,):
            raise MakespanInputError("negative_s: need one entry per attempt")
        if not np.all(np.isfinite(neg[is_neg])) or np.any(neg[is_neg] <= 0):
            raise MakespanInputError("negative_s: TN and FN attempts need a finite time > 0")
        neg = np.where(is_neg, neg, 0.0)
    rng = np.random.default_rng(seed)
    probs = _dirichlet(rng, counts + prior_alpha, draws)
    n_s, sum_s = np.cumsum(is_succ), np.cumsum(np.where(is_succ, dur, 0.0))
    n_f, sum_f = np.cumsum(~is_succ), np.cumsum(np.where(~is_succ, dur, 0.0))
    n_n, sum_n = np.cumsum(is_neg), np.cumsum(neg)
    prior = (time_prior_shape, time_prior_rate_s)
    mts = _posterior_means(rng, n_s, sum_s, draws, *prior)
    mtf = _posterior_means(rng, n_f, sum_f, draws, *prior)
    mtn = _posterior_means(rng, n_n, sum_n, draws, *prior)
    with np.errstate(invalid="ignore"):
        reactive, preemptive = _savings(probs, mts, mtf, mtn, step_s)
    saving = reactive - preemptive
    defined = np.all(np.isfinite(saving), axis=1)
    tail = (1.0 - credible_mass) / 2.0
    filled = np.where(defined[:, None], saving, 0.0)
    p_faster = np.where(defined, np.mean(filled > 0, axis=1), np.nan)
    mean = np.where(defined, filled.mean(axis=1), np.nan)
    lo, hi = np.quantile(filled, [tail, 1.0 - tail], axis=1)
    lo, hi = np.where(defined, lo, np.nan), np.where(defined, hi, np.nan)
    recommend = defined & (np.nan_to_num(p_faster, nan=0.0) > level)
    changes = np.flatnonzero(np.diff(recommend.astype(int)) != 0) + 1
    return OnlineDecisions(p_faster, mean, lo, hi, recommend, tuple(int(i) for i in changes))
