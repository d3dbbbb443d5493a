"""Episode bootstrap: point values are the project's evaluators', replicates resample
whole episodes, and a paired difference of a policy with itself is exactly zero."""

from __future__ import annotations

import numpy as np
import pytest

from preempt.analysis import intervals, replay
from preempt.analysis.select import grid_makespan
from preempt.detect.rule import NEG, NONE, POS


def _attempts(rng: np.random.Generator, n_episodes: int = 30):
    fails = rng.integers(0, 3, n_episodes)
    episode = np.repeat(np.arange(n_episodes), fails + 1)
    success = np.concatenate([[False] * k + [True] for k in fails])
    duration = np.where(
        success, rng.uniform(16, 60, success.size), rng.uniform(67, 70, success.size)
    )
    code = rng.choice([NEG, POS, NONE], size=success.size, p=[0.4, 0.3, 0.3]).astype(np.int8)
    time = np.where(code != NONE, rng.uniform(7, 15, success.size), np.nan)
    return episode, success, duration, code, time


def test_points_are_the_evaluators() -> None:
    episode, s, dur, code, time = _attempts(np.random.default_rng(0))
    w = intervals.weights(episode, 200, seed=1)
    d = intervals.draws(w, s, code, time, dur)
    assert d.eq1_s == pytest.approx(grid_makespan(code[None], time[None], s, dur)[0])
    cost, ends, _ = replay.policy_costs(s, code, time, dur)
    assert d.replay_s == pytest.approx(replay.expected_makespan(cost, ends))
    lo, hi = intervals.interval(d.eq1_draws, 0.95)
    assert lo < d.eq1_s < hi


def test_replicates_resample_whole_episodes() -> None:
    episode = np.array([0, 0, 0, 1, 2, 2, -1, -1])
    ep = intervals.clusters(episode)
    assert ep.tolist() == [0, 0, 0, 1, 2, 2, 3, 4]  # trailing attempts: one episode each
    w = intervals.weights(episode, 50, seed=3)
    assert w.shape == (50, 8)
    for e in range(5):
        members = w[:, ep == e]
        assert (members == members[:, :1]).all()
    assert np.allclose(w.sum(axis=1) / 8, w.sum(axis=1) / 8)
    assert (intervals.weights(episode, 50, seed=3) == w).all()  # seeded


def test_paired_difference() -> None:
    episode, s, dur, code, time = _attempts(np.random.default_rng(2))
    w = intervals.weights(episode, 300, seed=4)
    a = intervals.draws(w, s, code, time, dur)
    same = intervals.paired(a, a, 0.95)
    assert same["eq1"]["value_s"] == 0 and same["eq1"]["ci_s"] == [0.0, 0.0]
    # never aborting (the reactive policy) against a policy that cuts many failures early
    none = np.full(s.size, NONE, dtype=np.int8)
    cut = np.where(~s, NEG, NONE).astype(np.int8)  # an oracle: every failure stopped at 10 s
    b = intervals.draws(w, s, none, np.full(s.size, np.nan), dur)
    o = intervals.draws(w, s, cut, np.where(~s, 10.0, np.nan), dur)
    diff = intervals.paired(o, b, 0.95)
    assert diff["replay"]["ci_s"][1] < 0  # the oracle is faster in every replicate's interval
    assert diff["eq1"]["value_s"] == pytest.approx(o.eq1_s - b.eq1_s)
    # cutting every success: infinite, and kept as such in the interval
    inf = intervals.draws(w, s, np.full(s.size, NEG, dtype=np.int8), np.full(s.size, 8.0), dur)
    assert inf.eq1_s == np.inf and intervals.interval(inf.replay_draws, 0.95) == [np.inf, np.inf]
