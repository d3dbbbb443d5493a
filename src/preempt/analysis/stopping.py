"""Makespan-optimal stopping: abort a running attempt when no way of going on beats a restart.

The derivation is docs/stopping.md; in short. Let V be the policy's expected makespan
from a fresh start (each attempt's 1 s step included, as in Eq. 1's derived chain) and c
an extra cost of an abort over a natural failure (`restart_cost_s`, 0 under the
makespan's own convention: a cut attempt resets like a failed one). An attempt still
running at t with failure probability p can go on to any later horizon u and then be
aborted (u = ∞: never aborted). Going on to u costs, beyond aborting now,

    f_u(p) = (1 - p) [A_S(t, u) - (V + c) B_S(t, u)] + p [A_F(t, u) - c B_F(t, u)]

where A_X = E[min(D, u) - t | X, D > t] (time still spent) and B_X = P(D <= u | X, D > t)
(the attempt ends by u), from the durations D of the training attempts of class X.
Aborting is optimal iff f_u(p) > 0 for every u > t: nothing is worth waiting for. f_u is
linear in p, so for each t the abort set is an interval `lo(t) < p < hi(t)` (for c = 0
simply p > lo(t): a time-dependent threshold), computed once on the sample-period grid.
The minimum over u sits where a B jumps (a training duration), so those and u = ∞ are
the horizons (`horizon="any"`).

`horizon="end"` keeps only u = ∞: abort iff P_F (R_F + V) + P_S R_S > V + c, issue 17's
inequality, which compares aborting with never aborting. It aborts wherever the full rule
does and also where waiting a little (until the short successes are done) would pay:
docs/stopping.md and the exhaustive search in the tests.

Assumptions: p is the attempt's failure probability given everything seen at t (a
calibrated probability of a running attempt: the zoo's `_cal` variants read calibrated
traces, `preempt.analysis.policies`; the others raw model outputs), and beyond t only
survival informs (the option value of the model's later outputs is not counted, which
makes the rule a little eager).
V is the policy's own makespan: a fixed point `V <- makespan(policy(V))` (Dinkelbach's
iteration for a ratio of expectations), started from the never-abort makespan.

Optional hysteresis (`commit_threshold`): the paper's Pos decision, P(success) above the
threshold, ends the watching: the attempt runs to its end.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from preempt.analysis.select import Traces, grid_makespan
from preempt.detect.rule import NEG, NONE, POS, first_crossings
from preempt.makespan.formulas import PAPER_STEP_S

HORIZONS: tuple[str, ...] = ("any", "end")
OBJECTIVES: tuple[str, ...] = ("eq1", "renewal")


@dataclass(frozen=True)
class Durations:
    """Sorted durations (s) of the successes and failures the rule is built from."""

    success_s: np.ndarray
    failure_s: np.ndarray

    @classmethod
    def from_outcomes(cls, success: np.ndarray, duration_s: np.ndarray) -> Durations:
        s = np.asarray(success, dtype=bool)
        d = np.asarray(duration_s, dtype=np.float64)
        if s.shape != d.shape or not np.isfinite(d).all():
            raise ValueError("one finite duration per attempt")
        if not s.any():
            raise ValueError("no success among the attempts: no duration model")
        return cls(np.sort(d[s]), np.sort(d[~s]))


def _conditional(d: np.ndarray, t: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, ...]:
    """(A, B, alive) for durations `d` (sorted), times t (K, 1) and horizons u (1, H):
    A = E[min(D, u) - t | D > t], B = P(D <= u | D > t); alive = any D > t (K, 1)."""
    csum = np.concatenate([[0.0], np.cumsum(d)])
    n_le_t = np.searchsorted(d, t, side="right")
    n_le_u = np.searchsorted(d, u, side="right")
    n_le_u = np.maximum(n_le_u, n_le_t)  # u <= t: nothing ends in between
    alive = d.size - n_le_t
    uu = np.where(np.isinf(u), 0.0, u)  # survivors past u = ∞: none (n_le_u = size)
    spent = csum[n_le_u] - csum[n_le_t] + uu * (d.size - n_le_u) - t * alive
    with np.errstate(divide="ignore", invalid="ignore"):
        a = spent / alive
        b = (n_le_u - n_le_t) / alive
    return a, b, alive > 0


def abort_band(
    durations: Durations,
    value_s: float,
    t_s: np.ndarray,
    horizon: str = "any",
    restart_cost_s: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) per time of `t_s`: abort iff lo < P_F < hi (module doc).

    Where no training success outlasts t the attempt is taken for a failure (abort at any
    p unless a natural end comes cheaper than the restart cost); where no failure does,
    for a success (never abort).
    """
    if horizon not in HORIZONS:
        raise ValueError(f"horizon {horizon!r}: expected one of {HORIZONS}")
    if restart_cost_s < 0:
        raise ValueError("restart_cost_s must be >= 0")
    t = np.asarray(t_s, dtype=np.float64).reshape(-1, 1)
    if horizon == "end":
        u = np.array([[np.inf]])
    else:
        jumps = durations.success_s
        if restart_cost_s > 0:  # an abort cost makes the failures' ends count too
            jumps = np.concatenate([jumps, durations.failure_s])
        u = np.append(np.unique(jumps), np.inf).reshape(1, -1)
    a_s, b_s, s_alive = _conditional(durations.success_s, t, u)
    a_f, b_f, f_alive = _conditional(durations.failure_s, t, u)
    c, v = float(restart_cost_s), float(value_s)
    with np.errstate(invalid="ignore"):
        at0 = a_s - (v + c) * b_s  # f_u(0)
        at1 = np.nan_to_num(a_f - c * b_f)  # f_u(1)
    slope = at1 - at0
    active = u > t  # horizons after t (the others are "abort now")
    with np.errstate(divide="ignore", invalid="ignore"):
        root = -at0 / slope
    lower = np.where(active & (slope > 0), root, -np.inf)
    upper = np.where(active & (slope < 0), root, np.inf)
    never = active & (slope == 0) & (at0 <= 0)
    lo = np.where(never.any(axis=1), np.inf, lower.max(axis=1))
    hi = upper.min(axis=1)
    # no success can still run: a failure, aborted iff no horizon costs less than c
    only_failures = ~s_alive[:, 0] & f_alive[:, 0]
    failure_aborts = np.where(active, at1 > 0, True).all(axis=1)
    lo = np.where(s_alive[:, 0] & f_alive[:, 0], lo, np.inf)
    lo = np.where(only_failures & failure_aborts, -np.inf, lo)
    hi = np.where(only_failures, np.inf, hi)
    return lo, hi


@dataclass(frozen=True)
class StoppingPolicy:
    """The rule on the sample grid: at time t (s) abort iff lo[k] < P_F < hi[k], k the
    grid step of t (the last beyond it); commit (Pos) iff P_S > commit_threshold."""

    lo: np.ndarray
    hi: np.ndarray
    dt_s: float
    value_s: float
    horizon: str
    commit_threshold: float | None

    def __post_init__(self) -> None:
        # plain lists for `decide`: indexing a list is cheaper than a numpy scalar
        object.__setattr__(self, "_lo", self.lo.tolist())
        object.__setattr__(self, "_hi", self.hi.tolist())
        object.__setattr__(self, "_inv_dt", 1.0 / self.dt_s)

    def grid_index(self, t_s: np.ndarray) -> np.ndarray:
        k = np.rint(np.asarray(t_s, dtype=np.float64) / self.dt_s).astype(np.int64)
        return np.clip(k, 0, self.lo.size - 1)

    def abort_rows(self, step_time_s: np.ndarray, p_failure: np.ndarray) -> np.ndarray:
        """Per trace row: would the rule abort there (NaN never aborts)."""
        k = self.grid_index(step_time_s)
        with np.errstate(invalid="ignore"):
            return (p_failure > self.lo[k]) & (p_failure < self.hi[k])

    def decide(self, t_s: float, p_success: float, p_failure: float) -> int:
        """One step, plain Python (the online path): NEG, POS (commit) or NONE.

        Abort goes first where both hold; a caller stops asking after a NEG or a POS.
        """
        k = int(t_s * self._inv_dt + 0.5)
        lo, hi = self._lo, self._hi
        if k >= len(lo):
            k = len(lo) - 1
        if lo[k] < p_failure < hi[k]:
            return NEG
        c = self.commit_threshold
        if c is not None and p_success > c:
            return POS
        return NONE

    def as_dict(self) -> dict[str, Any]:
        finite = np.isfinite(self.lo)
        return {
            "value_s": self.value_s,
            "horizon": self.horizon,
            "commit_threshold": self.commit_threshold,
            "grid_step_s": self.dt_s,
            "threshold_min": float(self.lo[finite].min()) if finite.any() else None,
            "threshold_max": float(self.lo[finite].max()) if finite.any() else None,
            "upper_bound_used": bool(np.isfinite(self.hi).any()),
        }


def first_decisions(
    traces: Traces, abort: np.ndarray, commit: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(code, decision time) per attempt: its first abort (NEG) or commit (POS) row.

    The two row masks go through `preempt.detect.rule.first_crossings` as a two-column
    trace (commit 0.75, abort 1.0, threshold 0.5), so an abort wins a shared step.
    """
    enc = np.stack([0.75 * commit, 1.0 * abort], axis=1)
    step, code = first_crossings(enc, traces.offsets, 0.5)
    decided = step >= 0
    rows = traces.offsets[:-1] + np.where(decided, step, 0)
    rows = np.minimum(rows, max(traces.probs.shape[0] - 1, 0))
    time = np.where(decided, traces.step_time_s[rows] if rows.size else np.nan, np.nan)
    return code.astype(np.int8), time


def renewal_makespan(
    code: np.ndarray,
    time_s: np.ndarray,
    success: np.ndarray,
    duration_s: np.ndarray,
    weight: np.ndarray | None = None,
    restart_cost_s: float = 0.0,
    step_s: float = PAPER_STEP_S,
) -> float:
    """Expected makespan with every attempt's own cost: sum(w (cost + step)) / sum(w ends),
    cost = Neg time + restart cost or duration, ends = a success not cut (the replay's
    exact mean plus the unit step per attempt); inf where nothing ends an episode."""
    neg = np.asarray(code) == NEG
    cost = np.where(neg, np.nan_to_num(time_s) + restart_cost_s, duration_s) + step_s
    ends = np.asarray(success, dtype=bool) & ~neg
    w = np.ones(cost.shape) if weight is None else np.asarray(weight, dtype=np.float64)
    n_end = float(w @ ends)
    return float(w @ cost / n_end) if n_end > 0 else np.inf


def makespan(
    code: np.ndarray,
    time_s: np.ndarray,
    traces: Traces,
    weight: np.ndarray | None,
    objective: str,
    restart_cost_s: float = 0.0,
) -> float:
    """A policy's makespan on `traces`: Eq. 1 (derived, unit step) or the renewal form."""
    if objective == "eq1" and restart_cost_s:
        raise ValueError("Eq. 1 has no restart cost: use the renewal objective")
    if objective == "eq1":
        return float(
            grid_makespan(code[None], time_s[None], traces.success, traces.duration_s, weight)[0]
        )
    if objective == "renewal":
        return renewal_makespan(
            code, time_s, traces.success, traces.duration_s, weight, restart_cost_s
        )
    raise ValueError(f"objective {objective!r}: expected one of {OBJECTIVES}")


@dataclass(frozen=True)
class Settings:
    """What defines a stopping policy besides V (params zoo.policies)."""

    horizon: str
    commit_threshold: float | None
    restart_cost_s: float
    dt_s: float
    t_max_s: float
    objective: str = "renewal"
    iterations: int = 50
    tolerance_s: float = 1e-6


def build(durations: Durations, value_s: float, settings: Settings) -> StoppingPolicy:
    """The policy for a given V on the grid 0, dt, ..., t_max."""
    grid = np.arange(int(np.ceil(settings.t_max_s / settings.dt_s)) + 1) * settings.dt_s
    v = value_s if np.isfinite(value_s) else np.finfo(float).max / 4
    lo, hi = abort_band(durations, v, grid, settings.horizon, settings.restart_cost_s)
    return StoppingPolicy(
        lo, hi, settings.dt_s, value_s, settings.horizon, settings.commit_threshold
    )


def apply(policy: StoppingPolicy, traces: Traces) -> tuple[np.ndarray, np.ndarray]:
    """(code, time) of every attempt of `traces` under the policy."""
    p = traces.probs
    abort = policy.abort_rows(traces.step_time_s, p[:, 1])
    c = policy.commit_threshold
    with np.errstate(invalid="ignore"):
        commit = p[:, 0] > c if c is not None else np.zeros(p.shape[0], dtype=bool)
    return first_decisions(traces, abort, commit)


def never_abort(traces: Traces) -> tuple[np.ndarray, np.ndarray]:
    """The reactive policy's decisions: nothing decided."""
    return np.full(traces.n, NONE, dtype=np.int8), np.full(traces.n, np.nan)


@dataclass(frozen=True)
class Solution:
    """A fixed point of V and the path to it."""

    policy: StoppingPolicy
    makespan_s: float  # the policy's own makespan on the fitting attempts
    converged: bool
    path_s: list[float]


def solve(
    traces: Traces,
    durations: Durations,
    settings: Settings,
    weight: np.ndarray | None = None,
) -> Solution:
    """V <- makespan(policy(V)) from the never-abort makespan, until it moves less than
    the tolerance; without convergence (an empirical surface can cycle) the iterate with
    the smallest own makespan."""
    c = settings.restart_cost_s
    v = makespan(*never_abort(traces), traces, weight, settings.objective, c)
    path = [v]
    best: tuple[float, StoppingPolicy] | None = None
    for _ in range(settings.iterations):
        policy = build(durations, v, settings)
        m = makespan(*apply(policy, traces), traces, weight, settings.objective, c)
        path.append(m)
        if best is None or m < best[0]:
            best = (m, policy)
        if abs(m - v) <= settings.tolerance_s or (np.isinf(m) and np.isinf(v)):
            return Solution(policy, m, True, path)
        v = m
    assert best is not None
    return Solution(best[1], best[0], False, path)


def out_of_fold(
    traces: Traces,
    fold: np.ndarray,
    fit_apply: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
) -> tuple[np.ndarray, np.ndarray]:
    """Pooled out-of-fold decisions: for each fold f, `fit_apply(weight)` fits a policy on
    the attempts outside f (weight 1, the others 0) and decides every attempt; the fold's
    own attempts keep those decisions."""
    code = np.zeros(traces.n, dtype=np.int8)
    time = np.full(traces.n, np.nan)
    for f in np.unique(fold):
        held = fold == f
        c, t = fit_apply((~held).astype(np.float64))
        code[held], time[held] = c[held], t[held]
    return code, time
