"""The experiment's statistics on hand-made attempt tables with known answers."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from preempt.analysis.experiment_stats import Conventions, compute


def _attempts(spec: dict[str, list[tuple[int, int]]]) -> pd.DataFrame:
    """spec: experiment -> [(success, n_samples)] in time order (1 s apart per sample)."""
    rows = []
    t0 = pd.Timestamp("2022-09-13 10:00:00", tz="UTC")
    for exp, attempts in spec.items():
        for i, (ok, n) in enumerate(attempts):
            rows.append(
                {
                    "experiment": exp,
                    "start_time": t0 + pd.Timedelta(minutes=i),
                    "n_samples": n,
                    "duration_s": (n - 1) * 0.02,
                    "success": bool(ok),
                }
            )
    frame = pd.DataFrame(rows)
    # shuffle: grouping must sort by start time, not trust the row order
    return frame.sample(frac=1.0, random_state=1).reset_index(drop=True)


REACTIVE = [(0, 100), (1, 50), (1, 60), (0, 100), (0, 200), (1, 40), (0, 150), (1, 50)]
PREEMPTIVE = [(0, 30), (1, 50), (0, 30), (0, 30), (1, 60), (1, 70), (0, 30), (1, 40)]
TABLE = _attempts(
    {
        "training": [(0, 10), (1, 10), (1, 10), (1, 10)],
        "reactive": REACTIVE,
        "preemptive": PREEMPTIVE,
    }
)
CONV = Conventions(
    sample_period_s=0.02, time_source="samples", ddof=0, resamples=2000, confidence=0.95, seed=0
)


def _compute(**kw):
    return compute(TABLE, replace(CONV, **kw))


def test_counts_rates_and_mean_times() -> None:
    out = _compute()
    assert out["training"]["failure_rate"] == pytest.approx(0.25)
    r = out["reactive"]
    assert (r["attempts"], r["successes"], r["failures"]) == (8, 4, 4)
    assert r["p_fail"] == pytest.approx(0.5)
    assert r["mts_s"] == pytest.approx(np.mean([50, 60, 40, 50]) * 0.02)
    assert r["mtf_s"] == pytest.approx(np.mean([100, 100, 200, 150]) * 0.02)


def test_episode_makespans_population_and_sample_sd() -> None:
    # reactive episodes: [F,S]=150, [S]=60, [F,F,S]=340, [F,S]=200 samples
    mk = np.array([150, 60, 340, 200]) * 0.02
    out0, out1 = _compute(ddof=0), _compute(ddof=1)
    assert out0["reactive"]["episodes"] == 4
    assert out0["reactive"]["makespan_mean_s"] == pytest.approx(mk.mean())
    assert out0["reactive"]["makespan_sd_s"] == pytest.approx(mk.std(ddof=0))
    assert out1["reactive"]["makespan_sd_s"] == pytest.approx(mk.std(ddof=1))
    lo, hi = out0["reactive"]["makespan_mean_ci_s"]
    assert lo < mk.mean() < hi


def test_time_source_timestamps_uses_durations() -> None:
    out = _compute(time_source="timestamps")
    mk = (np.array([150, 60, 340, 200]) - np.array([2, 1, 3, 2])) * 0.02
    assert out["reactive"]["makespan_mean_s"] == pytest.approx(mk.mean())
    with pytest.raises(ValueError, match="time_source"):
        _compute(time_source="wall")


def test_savings_and_tests_drop_single_attempt_episodes() -> None:
    out = _compute()
    r_mk = np.array([150, 340, 200]) * 0.02  # [S]=60 dropped
    # preemptive episodes: [F,S]=80, [F,F,S]=120, [S]=70, [F,S]=70 -> multi: 80, 120, 70
    p_mk = np.array([80, 120, 70]) * 0.02
    assert out["kruskal_wallis"]["p"] == pytest.approx(sps.kruskal(r_mk, p_mk).pvalue)
    assert out["kruskal_wallis"]["n_a"] == 3 and out["kruskal_wallis"]["n_b"] == 3
    mean_r = np.mean([150, 60, 340, 200]) * 0.02
    mean_p = np.mean([80, 120, 70, 70]) * 0.02
    assert out["savings_pct"] == pytest.approx(100 * (1 - mean_p / mean_r))
    lo, hi = out["savings_ci_pct"]
    assert lo < out["savings_pct"] < hi


def test_alternatives_cover_every_convention() -> None:
    out = _compute()
    combos = {(a["time_source"], a["sd_ddof"]) for a in out["alternatives"]}
    assert combos == {("samples", 0), ("samples", 1), ("timestamps", 0), ("timestamps", 1)}
    chosen = next(
        a for a in out["alternatives"] if (a["time_source"], a["sd_ddof"]) == ("samples", 0)
    )
    assert chosen["reactive_sd_s"] == pytest.approx(out["reactive"]["makespan_sd_s"])
    assert chosen["kruskal_p_multi_attempt"] == pytest.approx(out["kruskal_wallis"]["p"])


def test_sample_period_is_measured_from_timestamps() -> None:
    period = _compute()["sample_period_measured_ms"]
    assert period["min"] <= period["median"] <= period["max"]
    assert period["median"] == pytest.approx(20.0)  # duration_s = (n - 1) * 0.02


def test_missing_experiment_is_named() -> None:
    with pytest.raises(ValueError, match="'preemptive'"):
        compute(TABLE[TABLE["experiment"] != "preemptive"], CONV)


def test_same_seed_same_intervals() -> None:
    assert _compute()["savings_ci_pct"] == _compute()["savings_ci_pct"]
    assert _compute()["savings_ci_pct"] != _compute(seed=1)["savings_ci_pct"]
