"""The ablation's paired comparisons: pairing by seed, the statistics, which metrics."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from preempt.analysis.ablation import COMPARED, compare, paired


def _jobs() -> pd.DataFrame:
    return pd.DataFrame(
        {
            "config": ["a", "a", "a", "b", "b", "b"],
            "seed": [0, 1, 2, 2, 0, 1],  # b listed in another seed order
            "val_loss": [1.0, 2.0, 3.0, 3.5, 1.5, 2.0],
            "val_window_auc": [None] * 6,  # reported by no job: not compared
        }
    )


def test_paired_comparison_pairs_by_seed() -> None:
    r = paired(_jobs(), "a", "b", "val_loss")
    assert r["seeds"] == [0, 1, 2]
    assert r["diff_per_seed"] == [0.5, 0.0, 0.5]
    assert r["diff_mean"] == pytest.approx(1 / 3)
    assert r["diff_sd"] == pytest.approx(np.std([0.5, 0.0, 0.5], ddof=1))
    expected_p = stats.ttest_rel([1.5, 2.0, 3.5], [1.0, 2.0, 3.0]).pvalue
    assert r["paired_t_p"] == pytest.approx(expected_p)
    assert r["baseline_mean"] == pytest.approx(2.0) and r["baseline_sd"] == pytest.approx(1.0)
    assert r["alternative_mean"] == pytest.approx(7 / 3)


def test_a_seed_missing_in_one_arm_is_left_out_and_one_seed_has_no_spread() -> None:
    jobs = _jobs()
    jobs.loc[(jobs["config"] == "b") & (jobs["seed"] != 0), "val_loss"] = np.nan
    r = paired(jobs, "a", "b", "val_loss")
    assert r["seeds"] == [0] and r["diff_per_seed"] == [0.5]
    assert r["diff_sd"] is None and r["paired_t_p"] is None and r["baseline_sd"] is None


def test_compare_covers_the_reported_metrics_of_each_comparison() -> None:
    out = compare(_jobs(), [{"id": "x", "baseline": "a", "alternative": "b"}])
    assert [c["id"] for c in out] == ["x"]
    assert list(out[0]["metrics"]) == ["val_loss"]  # in COMPARED and reported
    assert "val_window_auc" in COMPARED


def test_an_unknown_arm_is_named() -> None:
    with pytest.raises(ValueError, match="'c'"):
        paired(_jobs(), "a", "c", "val_loss")
