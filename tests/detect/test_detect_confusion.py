"""Confusion bookkeeping: one cell per attempt, rates, mean times and their conventions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from preempt.data.store import Store
from preempt.detect.confusion import CELLS, Confusion, cells, durations, sample_times
from preempt.detect.rule import NEG, NONE, POS


def test_cells_cover_the_paper_definitions() -> None:
    success = np.array([True, True, True, False, False, False])
    code = np.array([POS, NEG, NONE, NEG, POS, NONE])
    assert cells(success, code).tolist() == ["tp", "fn", "ncs", "tn", "fp", "ncf"]
    with pytest.raises(ValueError, match="codes"):
        cells(success, np.array([2, 0, 0, 0, 0, 0]))


def test_counts_rates_and_mean_times() -> None:
    success = np.array([True, True, True, True, False, False, False, False])
    code = np.array([POS, POS, NEG, NONE, NEG, NEG, POS, NONE])
    t = np.array([20.0, 30.0, 15.0, np.nan, 16.0, 26.0, 40.0, np.nan])
    dur = np.array([30.0, 40.0, 35.0, 45.0, 60.0, 70.0, 80.0, 90.0])
    c = Confusion.from_decisions(success, code, t, dur)
    assert c.counts == {"tp": 2, "fn": 1, "tn": 2, "fp": 1, "ncs": 1, "ncf": 1}
    assert c.rates["tp"] == 2 / 8 and sum(c.rates.values()) == pytest.approx(1.0)
    assert c.mts_s == pytest.approx(37.5)  # all true successes: what they took, unpreempted
    assert c.mtf_s == pytest.approx(75.0)
    assert c.mtn_s == pytest.approx((15 + 16 + 26) / 3)  # every Neg decision: TN and FN
    assert c.mtp_s == pytest.approx((20 + 30 + 40) / 3)
    assert c.extra["mtn_tn_s"] == pytest.approx(21.0) and c.extra["mtn_fn_s"] == 15.0
    d = c.as_dict()
    assert d["counts"] == c.counts and d["attempts"] == 8


def test_missing_times_are_rejected_and_empty_means_are_none() -> None:
    with pytest.raises(ValueError, match="time"):
        Confusion.from_decisions(
            np.array([True]), np.array([POS]), np.array([np.nan]), np.array([1.0])
        )
    c = Confusion.from_decisions(
        np.array([True]), np.array([NONE]), np.array([np.nan]), np.array([3.0])
    )
    assert c.mtn_s is None and c.mtp_s is None and c.mtf_s is None and c.mts_s == 3.0


@given(
    st.lists(st.tuples(st.booleans(), st.sampled_from([POS, NEG, NONE])), min_size=1, max_size=60)
)
@settings(max_examples=100, deadline=None)
def test_every_attempt_lands_in_exactly_one_cell(rows) -> None:
    success = np.array([s for s, _ in rows])
    code = np.array([c for _, c in rows])
    t = np.where(code != NONE, 10.0, np.nan)
    c = Confusion.from_decisions(success, code, t, np.full(len(rows), 20.0))
    assert sum(c.counts.values()) == len(rows) == c.attempts
    assert set(c.counts) == set(CELLS)
    assert c.counts["tp"] + c.counts["fn"] + c.counts["ncs"] == int(success.sum())
    assert c.counts["tn"] + c.counts["fp"] + c.counts["ncf"] == int((~success).sum())


def test_time_conventions_end_at_the_attempt_duration(synthetic_store: Store) -> None:
    s = synthetic_store
    ids = np.arange(s.n_attempts)
    last = s.attempts["n_samples"].to_numpy() - 1
    for source in ("samples", "timestamps"):
        at_last = sample_times(s, ids, last, source, 0.02)
        np.testing.assert_allclose(at_last, durations(s, ids, source, 0.02))
    np.testing.assert_allclose(sample_times(s, ids, np.zeros_like(ids), "samples"), 0.02)
    np.testing.assert_array_equal(sample_times(s, ids, np.zeros_like(ids), "timestamps"), 0.0)
    assert np.isnan(sample_times(s, ids, np.full_like(ids, -1), "samples")).all()
    with pytest.raises(ValueError, match="past"):
        sample_times(s, ids, last + 1, "samples")
