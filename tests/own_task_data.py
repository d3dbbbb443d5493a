"""A synthetic classifier's score traces for the own-task tests and `examples/scores.csv`.

The task of issue 16: 60 % of attempts succeed after about 20 s, failures end after
about 45 s, and the classifier emits a score (its P(failure)) every second; from about
8 s it rises towards 1 on most failures and falls towards 0 on successes, with noise,
so that a threshold between them is worth choosing. `examples/scores.csv` is
`scores_csv(60, seed=16)` (a test keeps them equal).
"""

from __future__ import annotations

import numpy as np
import pandas as pd


def scores_table(n: int, seed: int) -> pd.DataFrame:
    """`n` attempts as rows attempt, time_s, score, outcome (seeded)."""
    rng = np.random.default_rng(seed)
    rows = []
    for k in range(n):
        success = rng.random() < 0.6
        duration = rng.normal(20.0, 2.0) if success else rng.normal(45.0, 5.0)
        caught = not success and rng.random() < 0.85
        times = np.arange(0.0, duration, 1.0)
        drift = np.clip((times - 8.0) / 6.0, 0.0, 1.0)
        target = 0.95 if caught else 0.1
        score = 0.5 + (target - 0.5) * drift + rng.normal(0.0, 0.06, times.size)
        for t, v in zip(times, np.clip(score, 0.0, 1.0), strict=True):
            rows.append(
                {
                    "attempt": f"a{k:03d}",
                    "time_s": float(t),
                    "score": round(float(v), 3),
                    "outcome": "success" if success else "failure",
                    "duration_s": round(float(duration), 2),
                }
            )
    return pd.DataFrame(rows)


def scores_csv(n: int, seed: int) -> str:
    """The table as the CSV text of a scores file."""
    return scores_table(n, seed).to_csv(index=False)
