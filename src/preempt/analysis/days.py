"""Per recording day: each policy's verification makespan on each day, with its interval.

The training experiment was recorded on one day, reactive verification on four later
ones; a detector's out-of-fold score on the training day is a prediction for another
day. A recording day is the calendar date of an attempt's start time in the lab's local
time (params `zoo.days.lab_utc_offset_h`, decision 0042). Per day: Eq. 1 (derived chain, unit
step) and the counterfactual replay from that day's attempts alone, its confusion and
its mean times, with the episode bootstrap resampling that day's episodes only
(`preempt.analysis.intervals`), and the paired difference against the paper's rule on
the same replicates.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from preempt.analysis import intervals


def recording_days(start_time: pd.Series, utc_offset_h: float) -> np.ndarray:
    """ISO date (YYYY-MM-DD) of each start time in the lab's local time (UTC + offset)."""
    if not -12.0 <= float(utc_offset_h) <= 14.0:
        raise ValueError(f"zoo.days.lab_utc_offset_h {utc_offset_h}: expected hours in [-12, 14]")
    utc = pd.to_datetime(start_time, utc=True)
    local = utc.dt.tz_localize(None) + pd.Timedelta(hours=float(utc_offset_h))
    return local.dt.strftime("%Y-%m-%d").to_numpy(dtype=str)


def days_between(first: str, later: str) -> int:
    """Whole calendar days from ISO date `first` to ISO date `later`."""
    return int((pd.Timestamp(later) - pd.Timestamp(first)).days)


@dataclass(frozen=True)
class Day:
    """One recording day of the verification attempts and its own bootstrap."""

    date: str
    mask: np.ndarray  # (n_ver,) the day's attempts among the verification traces
    weights: np.ndarray  # (B, n_day) episode bootstrap within the day


def split(days: np.ndarray, episode: np.ndarray, replicates: int, seed: int) -> list[Day]:
    """The verification attempts by recording day (date order), each with `replicates`
    resamples of its own episodes: a day's interval says how much that day alone knows."""
    days, episode = np.asarray(days, dtype=str), np.asarray(episode, dtype=np.int64)
    return [
        Day(str(d), days == d, intervals.weights(episode[days == d], replicates, seed))
        for d in np.unique(days)
    ]


#: {rule: {date: Draws}}: each rule's bootstrap replicates per day
DayDraws = dict[str, dict[str, intervals.Draws]]


def draws(
    split_days: list[Day],
    success: np.ndarray,
    duration_s: np.ndarray,
    decisions: dict[str, tuple[np.ndarray, np.ndarray]],
) -> DayDraws:
    """Each rule's point values and replicates per day, from that day's attempts only.
    Every model's traces share the verification attempts and so a day's replicates:
    two models' draws of one day can be paired."""
    return {
        name: {
            day.date: intervals.draws(
                day.weights, success[day.mask], code[day.mask], when[day.mask], duration_s[day.mask]
            )
            for day in split_days
        }
        for name, (code, when) in decisions.items()
    }


def verdicts(drawn: DayDraws, attempts: dict[str, int], confidence: float) -> dict[str, Any]:
    """{rule: {date: {attempts, eq1, replay, vs_paper_rule}}} from the per-day draws
    ("paper_rule" among the rules: the paired reference of each day)."""
    paper = drawn["paper_rule"]
    return {
        name: {
            date: {
                "attempts": attempts[date],
                **intervals.summary(d, confidence),
                "vs_paper_rule": intervals.paired(d, paper[date], confidence),
            }
            for date, d in by_date.items()
        }
        for name, by_date in drawn.items()
    }


def attempts(split_days: list[Day]) -> dict[str, int]:
    """Attempts per day."""
    return {day.date: int(day.mask.sum()) for day in split_days}
