"""Makespan Monte Carlo: one million episodes on one core (goal <= 0.5 s).

The baseline draws attempts round by round (every still-running episode draws one
attempt per round, vectorised over episodes), as a straightforward simulator would; the
library draws each episode's attempt counts and summed dwell times in closed form
(geometric, binomial split, gamma sums). Both are timed here, side by side.
"""

from __future__ import annotations

import numpy as np

from benchmarks.common import best_of, entry, sized
from preempt.makespan.params import PreemptiveParams
from preempt.makespan.simulate import preemptive_types, simulate_preemptive

EPISODES = 1_000_000
#: A point like the paper's: about half of attempts fail, MTN = 36.26 s.
POINT = PreemptiveParams(
    p_tp=0.30, p_fn=0.05, p_tn=0.25, p_fp=0.05, p_ncs=0.15, p_ncf=0.20,
    mts_s=41.0, mtf_s=58.0, mtn_s=36.26,
)  # fmt: skip


#: A hard task: one attempt in ten ends the episode (about ten attempts per episode).
HARD = PreemptiveParams(
    p_tp=0.06, p_fn=0.02, p_tn=0.5, p_fp=0.1, p_ncs=0.04, p_ncf=0.28,
    mts_s=41.0, mtf_s=58.0, mtn_s=36.26,
)  # fmt: skip


def _round_by_round(p: PreemptiveParams, episodes: int, seed: int = 0) -> float:
    types = preemptive_types(p)
    probs = np.array([t.prob for t in types])
    means = np.array([t.mean_s for t in types])
    terminal = np.array([t.terminal for t in types])
    rng = np.random.default_rng(seed)
    total = np.zeros(episodes)
    running = np.arange(episodes)
    while running.size:
        kind = rng.choice(len(types), size=running.size, p=probs)
        total[running] += rng.exponential(means[kind])
        running = running[~terminal[kind]]
    return float(total.mean())


def run(tiny: bool = False) -> list[dict]:
    n, repeat = sized(tiny, EPISODES, 1_000), sized(tiny, 3, 1)
    fast = best_of(lambda: simulate_preemptive(POINT, n, seed=0), repeat=repeat)
    slow = best_of(lambda: _round_by_round(POINT, n, seed=0), repeat=1)
    hard_fast = best_of(lambda: simulate_preemptive(HARD, n, seed=0), repeat=repeat)
    hard_slow = best_of(lambda: _round_by_round(HARD, n, seed=0), repeat=1)
    return [
        entry("montecarlo_1e6_s", fast, "s", baseline=slow, ratio=slow / fast),
        entry(
            "montecarlo_1e6_hard_task_s",
            hard_fast,
            "s",
            baseline=hard_slow,
            ratio=hard_slow / hard_fast,
        ),
    ]
