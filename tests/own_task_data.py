"""A synthetic classifier's score traces for the own-task tests, `examples/scores.csv`
and `examples/scores_sessions.csv`.

The task of issue 16: 60 % of attempts succeed after about 20 s, failures end after
about 45 s, and the classifier emits a score (its P(failure)) every second; from about
8 s it rises towards 1 on most failures and falls towards 0 on successes, with noise,
so that a threshold between them is worth choosing. `examples/scores.csv` is
`scores_csv(60, seed=16)` (a test keeps them equal).

`examples/scores_sessions.csv` is `scores_sessions_csv(25, seed=7)`: the same task
recorded in three sessions (`SESSIONS`), where the classifier drifts on later days as a
sensor or a part wears: its score on successes settles higher and noisier, and it
catches fewer failures, so a rule that suits the first day over-promises on the others.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: (session, where the score settles on successes, its noise, share of failures caught)
SESSIONS = (
    ("2024-05-01", 0.10, 0.06, 0.85),
    ("2024-05-08", 0.35, 0.10, 0.80),
    ("2024-05-15", 0.45, 0.12, 0.70),
)


def scores_table(
    n: int,
    seed: int,
    *,
    success_score: float = 0.1,
    noise: float = 0.06,
    catch_rate: float = 0.85,
    session: str | None = None,
) -> pd.DataFrame:
    """`n` attempts as rows attempt, time_s, score, outcome, duration_s (seeded), with a
    `session` column (and the session in each attempt id) where `session` is given."""
    rng = np.random.default_rng(seed)
    prefix = "a" if session is None else f"{session}/a"
    rows = []
    for k in range(n):
        success = rng.random() < 0.6
        duration = rng.normal(20.0, 2.0) if success else rng.normal(45.0, 5.0)
        caught = not success and rng.random() < catch_rate
        times = np.arange(0.0, duration, 1.0)
        drift = np.clip((times - 8.0) / 6.0, 0.0, 1.0)
        target = 0.95 if caught else success_score
        score = 0.5 + (target - 0.5) * drift + rng.normal(0.0, noise, times.size)
        for t, v in zip(times, np.clip(score, 0.0, 1.0), strict=True):
            rows.append(
                {
                    "attempt": f"{prefix}{k:03d}",
                    "time_s": float(t),
                    "score": round(float(v), 3),
                    "outcome": "success" if success else "failure",
                    "duration_s": round(float(duration), 2),
                }
            )
    table = pd.DataFrame(rows)
    return table if session is None else table.assign(session=session)


def scores_csv(n: int, seed: int) -> str:
    """The table as the CSV text of a scores file."""
    return scores_table(n, seed).to_csv(index=False)


def scores_sessions_table(n: int, seed: int) -> pd.DataFrame:
    """`n` attempts in each session of `SESSIONS` (seeds `seed`, `seed` + 1, ...)."""
    parts = [
        scores_table(n, seed + i, success_score=level, noise=noise, catch_rate=catch,
                     session=name)
        for i, (name, level, noise, catch) in enumerate(SESSIONS)
    ]  # fmt: skip
    return pd.concat(parts, ignore_index=True)


def scores_sessions_csv(n: int, seed: int) -> str:
    """The sessions table as the CSV text of a scores file."""
    return scores_sessions_table(n, seed).to_csv(index=False)
