"""Episode grouping: failures until and including a success; trailing failures reported."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from preempt.data.episodes import attempt_durations, group_episodes

#: the dataset's sample period (conf/data `sample_period_s`)
PERIOD_S = 0.02


def table(labels: list[int], durations: list[float], shuffle: bool = False) -> pd.DataFrame:
    n = len(labels)
    frame = pd.DataFrame(
        {
            "experiment": "reactive",
            "start_time": pd.date_range("2022-09-13", periods=n, freq="min", tz="UTC"),
            "success": np.array(labels, dtype=bool),
            "duration_s": durations,
            "n_samples": [int(d * 50) + 1 for d in durations],
        },
        index=pd.RangeIndex(10, 10 + n, name="attempt_id"),
    )
    return frame.sample(frac=1.0, random_state=0) if shuffle else frame


def test_grouping_and_makespan() -> None:
    attempts = table([0, 0, 1, 1, 0, 1], [10, 20, 30, 40, 50, 60], shuffle=True)
    ep = group_episodes(attempts, "timestamps", PERIOD_S)
    assert ep.table["n_attempts"].tolist() == [3, 1, 2]
    assert ep.table["makespan_s"].tolist() == [60, 40, 110]
    assert ep.table["first_attempt_id"].tolist() == [10, 13, 14]
    assert ep.table["last_attempt_id"].tolist() == [12, 13, 15]
    assert ep.trailing == ()
    assert ep.attempt_episode.sort_index().tolist() == [0, 0, 0, 1, 2, 2]


def test_trailing_failures_are_reported(caplog: pytest.LogCaptureFixture) -> None:
    ep = group_episodes(table([1, 0, 0], [5, 6, 7]), "timestamps", PERIOD_S)
    assert len(ep.table) == 1 and ep.trailing == (11, 12)
    assert ep.attempt_episode.tolist() == [0, -1, -1]
    assert "trailing failed attempt" in caplog.text


def test_time_sources() -> None:
    t = table([0, 1], [10.0, 20.0])
    ep = group_episodes(t, time_source="samples", sample_period_s=PERIOD_S)
    assert ep.table["makespan_s"].tolist() == pytest.approx([(501 + 1001) * 0.02])
    assert attempt_durations(t, "timestamps", PERIOD_S).tolist() == [10.0, 20.0]
    with pytest.raises(ValueError, match="time_source"):
        attempt_durations(t, "clock", PERIOD_S)


def test_one_experiment_only() -> None:
    t = table([0, 1], [1.0, 2.0])
    t.loc[11, "experiment"] = "preemptive"
    with pytest.raises(ValueError, match="one experiment"):
        group_episodes(t, "timestamps", PERIOD_S)
