"""The experiment-statistics rows, built from a small hand-written metrics dict."""

from __future__ import annotations

import copy
from typing import Any

import pytest

from preempt.paper import printed
from preempt.report import SECTIONS, experiment_stats

PARAMS = {"data": {"sample_period_s": 0.02}}


def _policy(successes: int, failures: int, mean: float, sd: float, ci: list[float]) -> dict:
    n = successes + failures
    return {
        "attempts": n,
        "successes": successes,
        "failures": failures,
        "p_success": successes / n,
        "p_fail": failures / n,
        "mts_s": 31.7,
        "mtf_s": 69.3,
        "episodes": successes,
        "trailing_failures": 0,
        "multi_attempt_episodes": 5,
        "makespan_mean_s": mean,
        "makespan_sd_s": sd,
        "makespan_mean_ci_s": ci,
    }


def _alternative(source: str, ddof: int, preemptive_mean: float) -> dict:
    return {
        "time_source": source,
        "sd_ddof": ddof,
        "reactive_mean_s": 101.56 if source == "samples" else 102.17,
        "reactive_sd_s": 105.51 + ddof,
        "preemptive_mean_s": preemptive_mean,
        "preemptive_sd_s": 69.71 + ddof,
        "kruskal_p_multi_attempt": 2.24e-5,
        "kruskal_p_all_episodes": 0.83,
    }


STATS: dict[str, Any] = {
    "conventions": {"time_source": "samples", "sd_ddof": 0, "confidence": 0.95},
    "training": {"attempts": 250, "failures": 109, "failure_rate": 0.436},
    # 120 of 241 succeed: p_S = 0.498, the paper's printed p_F
    "reactive": _policy(120, 121, 101.56, 105.51, [83.3, 121.5]),
    "preemptive": _policy(120, 210, 83.4, 69.71, [71.3, 96.1]),
    "savings_pct": 17.9,
    "savings_ci_pct": [-4.8, 35.4],
    "kruskal_wallis": {"h": 17.97, "p": 2.24e-5, "n_a": 57, "n_b": 77},
    "mann_whitney": {"u": 3136.5, "p": 2.26e-5, "n_a": 57, "n_b": 77},
    "kruskal_wallis_all_episodes": {"h": 0.05, "p": 0.827, "n_a": 120, "n_b": 120},
    "alternatives": [
        _alternative(source, ddof, 83.4 if source == "samples" else 80.9)
        for source in ("timestamps", "samples")
        for ddof in (0, 1)
    ],
    "sample_period_measured_ms": {"median": 20.1, "mean": 20.12, "min": 19.9, "max": 20.4},
}


def _rows(stats: dict[str, Any] = STATS, params: dict[str, Any] = PARAMS) -> dict:
    frag = experiment_stats.fragment({"experiment_stats": stats}, params)
    return {r.id: r for r in frag.rows}


def test_rows_in_table_order_all_reproduced() -> None:
    rows = _rows()
    assert list(rows) == [
        "training_failure_rate",
        "reactive_p_fail",
        "reactive_p_success",
        "reactive_mts_s",
        "reactive_mtf_s",
        "reactive_makespan_mean_s",
        "reactive_makespan_sd_s",
        "preemptive_makespan_mean_s",
        "preemptive_makespan_sd_s",
        "makespan_savings_pct",
        "reactive_episodes",
        "preemptive_episodes",
        "abstract_reactive_makespan_s",
        "abstract_preemptive_makespan_s",
        "sample_period_ms",
        "kruskal_wallis_p",
    ]
    assert all(r.reproduced is not None for r in rows.values())
    assert experiment_stats in SECTIONS


def test_a_known_row() -> None:
    row = _rows()["reactive_makespan_mean_s"]
    assert (row.paper, row.reproduced, row.unit) == (101.6, 101.56, "s")
    assert row.note == (
        "attempt time from samples (sample count x 20 ms), population SD; mean over 120 "
        "episodes, 95 % bootstrap CI [83.3, 121.5]; other conventions: timestamps: 102.17; "
        "samples: 101.56"
    )


def test_swapped_p_fail_and_kruskal_exponent_are_named() -> None:
    rows = _rows()
    assert rows["reactive_p_fail"].reproduced == pytest.approx(121 / 241)
    assert "p_F and p_S are swapped" in rows["reactive_p_fail"].note
    assert rows["reactive_p_success"].note == rows["reactive_p_fail"].note
    assert "exponent differs by 1: most likely a typo" in rows["kruskal_wallis_p"].note
    stats = copy.deepcopy(STATS)
    stats["reactive"] = _policy(121, 120, 101.56, 105.51, [83.3, 121.5])
    stats["kruskal_wallis"]["p"] = 3.1e-5
    rows = _rows(stats)
    assert rows["reactive_p_fail"].note.endswith("counted from the files' labels")
    assert "typo" not in rows["kruskal_wallis_p"].note


def test_savings_interval_across_zero_is_flagged() -> None:
    assert "it includes 0" in _rows()["makespan_savings_pct"].note
    stats = copy.deepcopy(STATS)
    stats["savings_ci_pct"] = [2.0, 35.4]
    assert _rows(stats)["makespan_savings_pct"].note == (
        "1 - preemptive/reactive mean; 95 % bootstrap CI [2.0, 35.4] %"
    )


def test_abstract_preemptive_makespan_names_the_convention_that_gives_it() -> None:
    assert printed("abstract_preemptive_makespan_s") == 81.0
    row = _rows()["abstract_preemptive_makespan_s"]
    assert row.note == "the abstract's 81 s is reproduced by timestamps"
    assert _rows()["preemptive_makespan_mean_s"].note.endswith(row.note)


def test_sample_period_from_params() -> None:
    rows = _rows(params={"data": {"sample_period_s": 0.01}})
    assert rows["sample_period_ms"].reproduced == 20.1 and rows["sample_period_ms"].paper == 20.0
    assert rows["sample_period_ms"].note.endswith(
        "attempt times use the nominal 10 ms (stats.time_source: samples)"
    )
    assert rows["reactive_mts_s"].note.startswith(
        "attempt time from samples (sample count x 10 ms)"
    )
