"""The makespan-optimal stopping rule against exhaustive policy search on small problems.

Each problem: an attempt is a success or a failure (prior), lasts one of a few integer
durations (class-dependent), shows one binary signal at t = 1 and afterwards only whether
it is still running. A policy is a first-abort time per signal value (every deterministic
map (signal, t) -> abort/continue acts as one), so enumerating those enumerates every
policy; its makespan is the exact renewal ratio E[step + cost] / P(success). The traces
carry the exact posterior P(F | signal, still running at t) at every integer step.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from preempt.analysis import stopping as st
from preempt.analysis.select import Traces, crossing_grid
from preempt.detect.rule import NEG, NONE, POS

Attempt = tuple[bool, int, int, float]  # success, duration, signal, probability


def _problem(
    prior_s: float, s_dur: np.ndarray, s_n: np.ndarray, f_dur: np.ndarray, f_n: np.ndarray,
    lik_s: float, lik_f: float,
) -> list[Attempt]:  # fmt: skip
    out: list[Attempt] = []
    for success, durs, counts, prior, lik in (
        (True, s_dur, s_n, prior_s, lik_s),
        (False, f_dur, f_n, 1 - prior_s, lik_f),
    ):
        for d, q in zip(durs, counts / counts.sum(), strict=True):
            for sig in (0, 1):
                out.append((success, int(d), sig, prior * q * (lik if sig else 1 - lik)))
    return out


def _posterior(att: list[Attempt], sig: int, t: int) -> float:
    alive = [(s, w) for s, d, g, w in att if g == sig and d > t]
    return sum(w for s, w in alive if not s) / sum(w for _, w in alive)


def _traces(att: list[Attempt]) -> Traces:
    probs, times, lengths = [], [], []
    for _, d, g, _ in att:
        steps = range(1, d)  # a decision at t needs the attempt running at t
        probs += [[1 - _posterior(att, g, t), _posterior(att, g, t)] for t in steps]
        times += [float(t) for t in steps]
        lengths.append(len(steps))
    return Traces(
        probs=np.array(probs),
        step_time_s=np.array(times),
        offsets=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        success=np.array([a[0] for a in att]),
        duration_s=np.array([float(a[1]) for a in att]),
        attempt_ids=np.arange(len(att)),
    )


def _exhaustive(att: list[Attempt], t_max: int, restart_cost: float) -> float:
    """The smallest makespan over every policy (first-abort time per signal)."""
    best = np.inf
    for tau in itertools.product([*range(1, t_max + 1), np.inf], repeat=2):
        num = den = 0.0
        for s, d, g, w in att:
            cut = d > tau[g]
            num += w * (1.0 + (tau[g] + restart_cost if cut else d))
            den += w * (s and not cut)
        best = min(best, num / den if den else np.inf)
    return best


def _random_problem(rng: np.random.Generator) -> tuple[list[Attempt], st.Durations]:
    s_dur = np.sort(rng.choice(np.arange(2, 9), size=2, replace=False))
    f_dur = np.sort(rng.choice(np.arange(3, 10), size=2, replace=False))
    s_n, f_n = rng.integers(1, 5, 2), rng.integers(1, 5, 2)
    lik_s, lik_f = rng.uniform(0.1, 0.9, 2)
    att = _problem(rng.uniform(0.2, 0.8), s_dur, s_n, f_dur, f_n, lik_s, lik_f)
    durations = st.Durations(np.repeat(s_dur, s_n) * 1.0, np.repeat(f_dur, f_n) * 1.0)
    return att, durations


def _solve(att: list[Attempt], durations: st.Durations, horizon: str, c: float) -> float:
    settings = st.Settings(horizon, None, c, dt_s=1.0, t_max_s=10.0, objective="renewal")
    weight = np.array([a[3] for a in att])
    tr = _traces(att)
    sol = st.solve(tr, durations, settings, weight)
    # the full rule is Dinkelbach's iteration, which converges; the issue's may cycle
    assert sol.converged or horizon == "end"
    # V is the policy's own makespan
    code, time = st.apply(sol.policy, tr)
    own = st.renewal_makespan(code, time, tr.success, tr.duration_s, weight, c)
    assert own == pytest.approx(sol.makespan_s, abs=1e-9)
    return sol.makespan_s


@pytest.mark.parametrize("restart_cost", [0.0, 1.5])
def test_rule_equals_exhaustive_search(restart_cost: float) -> None:
    rng = np.random.default_rng(7)
    excess = []
    for _ in range(30):
        att, durations = _random_problem(rng)
        best = _exhaustive(att, 10, restart_cost)
        assert _solve(att, durations, "any", restart_cost) == pytest.approx(best, abs=1e-9)
        excess.append(_solve(att, durations, "end", restart_cost) - best)
    # the issue's inequality (abort vs never abort) is never better and often worse
    assert min(excess) > -1e-9
    assert sum(e > 1e-3 for e in excess) >= 3


def test_a_problem_where_waiting_pays() -> None:
    """Short successes end at 2 s, long ones at 8 s, failures at 9 s: the optimum waits for
    the short successes, then aborts everything (V = 10 s); the issue's rule aborts the
    suspicious attempts at once and loses 1.9 s."""
    att = _problem(0.5, np.array([2, 8]), np.array([3, 2]), np.array([9]), np.array([1]), 0.3, 0.7)
    durations = st.Durations(np.array([2.0, 2, 2, 8, 8]), np.array([9.0]))
    assert _exhaustive(att, 10, 0.0) == pytest.approx(10.0)
    assert _solve(att, durations, "any", 0.0) == pytest.approx(10.0)
    assert _solve(att, durations, "end", 0.0) == pytest.approx(11.9047619, abs=1e-6)


def test_end_horizon_is_the_issue_inequality() -> None:
    """horizon 'end' aborts exactly where P_F (R_F + V) + P_S R_S > V + c."""
    rng = np.random.default_rng(3)
    durations = st.Durations(np.sort(rng.uniform(10, 60, 30)), np.sort(rng.uniform(40, 70, 20)))
    t = np.linspace(0.0, 55.0, 50)
    v, c = 45.0, 2.0
    lo, hi = st.abort_band(durations, v, t, "end", c)
    r_s = np.array([np.mean(durations.success_s[durations.success_s > x] - x) for x in t])
    r_f = np.array([np.mean(durations.failure_s[durations.failure_s > x] - x) for x in t])
    for p in np.linspace(0.01, 0.99, 25):
        direct = p * (r_f + v) + (1 - p) * r_s > v + c
        assert np.array_equal((p > lo) & (p < hi), direct)


def test_band_edges_without_survivors() -> None:
    durations = st.Durations(np.array([5.0, 6.0]), np.array([8.0, 9.0]))
    lo, hi = st.abort_band(durations, 20.0, np.array([7.0, 9.5]))
    assert lo[0] == -np.inf and hi[0] == np.inf  # no success can still run: abort
    assert lo[1] == np.inf  # beyond every training attempt: never abort


def _random_traces(rng: np.random.Generator, n: int = 30) -> Traces:
    lengths = rng.integers(5, 40, n)
    m = int(lengths.sum())
    pf = rng.uniform(0, 1, m)
    pf[rng.random(m) < 0.05] = np.nan
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    local = np.arange(m) - np.repeat(offsets[:-1], lengths)
    return Traces(
        probs=np.stack([1 - pf, pf], axis=1),
        step_time_s=(local + 350) * 0.02,
        offsets=offsets,
        success=np.arange(n) % 2 == 0,
        duration_s=(lengths + 350) * 0.02,
        attempt_ids=np.arange(n),
    )


def test_fixed_threshold_reproduces_the_papers_rule() -> None:
    """A constant band lo = θ with commit at θ decides as the rule's crossing grid does."""
    tr = _random_traces(np.random.default_rng(1))
    for theta in (0.6, 0.9, 0.97):
        policy = st.StoppingPolicy(np.full(5, theta), np.full(5, np.inf), 1.0, 0.0, "fixed", theta)
        code, time = st.apply(policy, tr)
        grid = crossing_grid(tr, np.array([theta]), np.array([0]))
        assert np.array_equal(code, grid.code[0, 0])
        assert np.array_equal(np.isnan(time), np.isnan(grid.time_s[0, 0]))
        assert np.allclose(time[~np.isnan(time)], grid.time_s[0, 0][~np.isnan(time)])


def test_decide_matches_the_vectorised_rows() -> None:
    rng = np.random.default_rng(2)
    durations = st.Durations(np.sort(rng.uniform(10, 60, 40)), np.full(30, 68.0))
    settings = st.Settings("any", 0.9, 0.0, dt_s=0.02, t_max_s=70.0)
    policy = st.build(durations, 40.0, settings)
    t = rng.uniform(0, 80, 2000)
    pf = rng.uniform(0, 1, 2000)
    ps = 1 - pf
    rows = policy.abort_rows(t, pf)
    codes = np.array([policy.decide(a, b, c) for a, b, c in zip(t, ps, pf, strict=True)])
    assert np.array_equal(codes == NEG, rows)
    assert np.array_equal(codes == POS, ~rows & (ps > 0.9))
    assert (codes[~rows & (ps <= 0.9)] == NONE).all()
