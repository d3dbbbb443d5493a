"""Per recording day: lab-local dates, and each day judged on its own attempts only."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
from builders import POLICY_CFG, policy_context, policy_traces

from preempt.analysis import days, intervals, policies
from preempt.analysis.select import Traces


def test_a_day_is_the_lab_local_calendar_date() -> None:
    utc = pd.Series(pd.to_datetime(["2022-09-09T17:47Z", "2022-09-10T03:10Z", "2022-09-13T18:00Z"]))
    assert list(days.recording_days(utc, -6.0)) == ["2022-09-09", "2022-09-09", "2022-09-13"]
    assert list(days.recording_days(utc, 0.0)) == ["2022-09-09", "2022-09-10", "2022-09-13"]
    assert days.days_between("2022-09-09", "2022-09-13") == 4
    with pytest.raises(ValueError, match="lab_utc_offset_h"):
        days.recording_days(utc, -30.0)


def _two_days(ver: Traces) -> np.ndarray:
    half = ver.n // 2
    return np.where(np.arange(ver.n) < half, "2022-09-13", "2022-09-14")


def _verdicts(
    split: list[days.Day], success: np.ndarray, duration: np.ndarray, decisions: dict
) -> dict:
    return days.verdicts(
        days.draws(split, success, duration, decisions), days.attempts(split), 0.95
    )


def test_each_day_is_its_own_attempts_with_its_own_episodes() -> None:
    """A day's value is Eq. 1 on its attempts alone (its own mean times), its replicates
    resample its own episodes; another day's outcomes do not move it."""
    rng = np.random.default_rng(0)
    ver = policy_traces(rng, 40, scale=2.0)
    labels, episode = _two_days(ver), np.arange(ver.n) // 2
    split = days.split(labels, episode, 100, 3)
    assert [d.date for d in split] == ["2022-09-13", "2022-09-14"]
    code = np.where(ver.success, 1, -1).astype(np.int8)  # a rule that is always right
    when = np.where(ver.success, np.nan, 6.0)
    decisions = {"paper_rule": (code, when), "other": (np.zeros_like(code), np.full(ver.n, np.nan))}
    out = _verdicts(split, ver.success, ver.duration_s, decisions)
    for day in split:
        m = day.mask
        alone = intervals.draws(day.weights, ver.success[m], code[m], when[m], ver.duration_s[m])
        got = out["paper_rule"][day.date]
        assert got["attempts"] == int(m.sum())
        assert got["eq1"]["value_s"] == pytest.approx(alone.eq1_s)
        assert got["eq1"]["ci_s"] == intervals.interval(alone.eq1_draws, 0.95)
        assert got["vs_paper_rule"]["eq1"]["value_s"] == 0.0
        assert out["other"][day.date]["vs_paper_rule"]["eq1"]["value_s"] > 0  # never aborts
    flipped = ver.success.copy()
    flipped[labels == "2022-09-14"] = ~flipped[labels == "2022-09-14"]
    moved = _verdicts(split, flipped, ver.duration_s, decisions)
    assert moved["paper_rule"]["2022-09-13"] == out["paper_rule"]["2022-09-13"]
    assert moved["paper_rule"]["2022-09-14"] != out["paper_rule"]["2022-09-14"]


def test_every_policy_gets_its_verdict_per_day() -> None:
    """With the days in the context, each rule's verification verdict holds `per_day`,
    and the days together hold every verification attempt once."""
    rng = np.random.default_rng(1)
    val, ver = policy_traces(rng, 45, scale=2.0), policy_traces(rng, 30, scale=2.0)
    ctx = policy_context(val, ver)
    split = tuple(days.split(_two_days(ver), np.arange(ver.n), 50, 0))
    ctx = dataclasses.replace(ctx, by_day=split)
    code = np.where(ver.success, 1, 0).astype(np.int8)
    fixed = {"paper_rule": (code, np.where(ver.success, 5.0, np.nan))}
    entries, fixed_intervals, *_ = policies.evaluate(ctx, POLICY_CFG, fixed)
    verdicts = [
        fixed_intervals["paper_rule"],
        *(e["verification_intervals"] for e in entries.values()),
    ]
    for v in verdicts:
        assert list(v["per_day"]) == ["2022-09-13", "2022-09-14"]
        assert sum(d["attempts"] for d in v["per_day"].values()) == ver.n
