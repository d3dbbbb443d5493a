"""θ(t) search: its makespan is the applied policy's, and time bins beat a constant where
the signal means different things early and late."""

from __future__ import annotations

import numpy as np

from preempt.analysis import timed_threshold as tt
from preempt.analysis.select import Traces, grid_makespan

GRID = np.round(np.arange(0.5, 0.99, 0.01), 6)


def _traces(rng: np.random.Generator, n: int = 40) -> Traces:
    """Successes: a spurious P(failure) ~0.9 early (t < 10 s), then low; failures: ~0.7
    early, ~0.8 late. A constant either cuts every success early or never aborts a
    failure; a high early and a low late threshold do neither."""
    success = np.arange(n) % 2 == 0
    lengths = np.where(success, 600, 900)
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    t = np.concatenate([np.arange(k) * 0.02 + 7.0 for k in lengths])
    early = t < 10.0
    s_rows = np.repeat(success, lengths)
    pf = np.where(early, np.where(s_rows, 0.9, 0.7), np.where(s_rows, 0.2, 0.8))
    pf = np.clip(pf + rng.normal(0, 0.02, pf.size), 0, 1)
    return Traces(
        probs=np.stack([1 - pf, pf], axis=1),
        step_time_s=t,
        offsets=offsets,
        success=success,
        duration_s=lengths * 0.02 + 7.0,
        attempt_ids=np.arange(n),
    )


def test_search_value_is_the_applied_policys() -> None:
    tr = _traces(np.random.default_rng(0))
    for edges, commit in (([], [None]), ([10.0, 15.0], [None, 0.9])):
        policy, value = tt.search(tr, np.array(edges), GRID, commit, rounds=3)
        code, time = tt.apply(policy, tr)
        assert grid_makespan(code[None], time[None], tr.success, tr.duration_s)[0] == value


def test_time_bins_beat_every_constant() -> None:
    tr = _traces(np.random.default_rng(1))
    _, constant = tt.search(tr, np.array([]), GRID, [None], rounds=3)
    policy, timed = tt.search(tr, np.array([10.0]), GRID, [None], rounds=3)
    assert timed < constant - 5.0
    assert policy.thresholds[0] > 0.9 and policy.thresholds[1] < 0.8
    # weights select attempts: a search on half of them is the search on that half
    half = np.arange(tr.n) < tr.n // 2
    _, weighted = tt.search(tr, np.array([10.0]), GRID, [None], 3, half.astype(float))
    _, subset = tt.search(tr.subset(np.flatnonzero(half)), np.array([10.0]), GRID, [None], 3)
    assert weighted == subset
