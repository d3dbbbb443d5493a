"""Issue 15, helper B: exemplars chosen by a stated median rule, statistics on the page, the
three-trajectories figure. Synthetic stores and hand-made tables; the numbers each figure
prints are checked against what it reads."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
import yaml

from preempt.analysis import trajectories as traj
from preempt.data.store import Store
from preempt.detect.rule import NEG, NONE, POS, DecisionRule
from preempt.figures import (
    detector_traces,
    histogram,
    sim_closed_loop,
    timeline,
    timing_confusion,
    trajectories,
)
from preempt.figures.episodes import Conventions
from preempt.figures.exemplars import median_row
from preempt.figures.style import FigureInputError, Style

PROJECT_ROOT = Path(__file__).resolve().parents[2]


def _params() -> dict[str, Any]:
    return yaml.safe_load((PROJECT_ROOT / "params.yaml").read_text())


# --- the rule ---------------------------------------------------------------------------


def test_median_row_is_the_lower_median_with_ties_by_id() -> None:
    frame = pd.DataFrame({"id": [5, 3, 9, 1], "t": [2.0, 1.0, 2.0, 4.0]})
    assert median_row(frame, "t", "id")["id"] == 5  # 1.0 (3), 2.0 (5), 2.0 (9), 4.0 (1)
    assert median_row(frame.iloc[:3], "t", "id")["id"] == 5
    with pytest.raises(FigureInputError):
        median_row(frame.iloc[:0], "t", "id")


def _trace(*p_failure: float) -> np.ndarray:
    f = np.array(p_failure, dtype=float)
    return np.column_stack([1 - f, f])


@pytest.mark.parametrize(
    ("trace", "kind", "switches", "code"),
    [
        (_trace(0.95, 0.99), "immediate", 0, NEG),
        (_trace(0.3, 0.5, 0.7, 0.95), "monotone", 1, NEG),  # one change of lead, then Neg
        (_trace(0.4, 0.3, 0.2, 0.05), "monotone", 0, POS),
        (_trace(0.3, 0.7, 0.35, 0.8, 0.95), "fluctuating", 3, NEG),
        (_trace(0.45, 0.55, 0.45, 0.55, 0.97), "monotone", 1, NEG),  # hysteresis: 1 change
        (_trace(0.3, 0.7, 0.3), "undecided", 2, NONE),
        (np.full((3, 2), np.nan), "no output", 0, NONE),
    ],
)
def test_classify_by_the_stated_rule(
    trace: np.ndarray, kind: str, switches: int, code: int
) -> None:
    t = traj.classify(trace, 0.9)
    assert (t.kind, t.switches, t.code) == (kind, switches, code)


def test_nan_rows_before_the_first_output_are_skipped() -> None:
    trace = np.vstack([np.full((4, 2), np.nan), _trace(0.96)])
    t = traj.classify(trace, 0.9)
    assert (t.kind, t.first_step, t.decision_step) == ("immediate", 4, 4)
    assert traj.counts(["immediate", "immediate", "undecided"])["immediate"] == 2


# --- Fig. 5A-C, the recorded detector -------------------------------------------------------


def test_detector_traces_pick_median_decision_time_and_duration() -> None:
    attempts = pd.DataFrame(
        {
            "experiment": "preemptive",
            "success": [False, False, False, True, False, False],
            "detector_decision": ["failure", "failure", "failure", "none", "none", "success"],
            "detector_decision_time_s": [30.0, 17.0, 20.0, np.nan, np.nan, 40.0],
            "duration_s": [30.0, 17.0, 20.0, 25.0, 70.0, 70.0],
        },
        index=pd.Index(range(6), name="attempt_id"),
    )
    chosen = detector_traces.pick(attempts)
    assert chosen["B: true negative"] == 2  # 17 (1), 20 (2), 30 (0): the median
    assert chosen["A: unclassified"] == 3  # NCS 25 s, NCF 70 s: the lower median
    assert chosen["C: false positive"] == 5


# --- Fig. 2C ----------------------------------------------------------------------------------


def _ours_decisions(store: Store, scorer: Any, rule: DecisionRule) -> pd.DataFrame:
    from preempt.detect.offline import decide
    from preempt.detect.recorded import reconstruct

    ours = [
        decide(store, store.ids(s), scorer, rule).assign(source="ours", set=s)
        for s in ("reactive", "preemptive")
    ]
    authors = reconstruct(store, store.ids("preemptive"), rule).assign(
        source="authors", set="preemptive"
    )
    return pd.concat([*ours, authors], ignore_index=True)


@pytest.fixture(scope="module")
def synthetic_decisions(synthetic_store: Store) -> tuple[pd.DataFrame, Any, DecisionRule]:
    from preempt.detect.scorer import untrained_scorer

    scorer = untrained_scorer(_params()["model"]["net"], seed=3, logit_scale=3.0)
    rule = DecisionRule(threshold=0.9, window=scorer.window)
    return _ours_decisions(synthetic_store, scorer, rule), scorer, rule


def test_timeline_pairs_one_episode_recorded_and_replayed(
    synthetic_store: Store,
    synthetic_decisions: tuple[pd.DataFrame, Any, DecisionRule],
    tmp_path: Path,
    style: Style,
    readable_png: Callable[[Path], None],
) -> None:
    decisions = synthetic_decisions[0]
    pairs = timeline.pick_pairs(synthetic_store.attempts, decisions, Conventions())
    assert pairs
    ours = timeline.our_reactive(decisions)
    for p in pairs:
        # the same attempts, in both rows; recorded at full length, replayed cut at Neg
        assert list(p.recorded["attempt_id"]) == list(p.replayed["attempt_id"])[: len(p.recorded)]
        ids = p.recorded["attempt_id"].to_numpy()
        assert p.recorded_s == pytest.approx(ours.loc[ids, "duration_s"].sum())
        assert p.replayed["duration_s"].iloc[: len(ids)].tolist() == pytest.approx(
            ours.loc[ids, "cost_s"].tolist()
        )
        # a cut success leaves the rest of the episode to the replay's expected time
        assert (len(p.replayed) > len(ids)) == bool(ours.loc[ids, "cut"].any())
    png = timeline.make(pairs, tmp_path / "fig2c", style)["png"]
    readable_png(png)


def test_timeline_refuses_missing_decisions(
    synthetic_store: Store, synthetic_decisions: tuple[pd.DataFrame, Any, DecisionRule]
) -> None:
    decisions = synthetic_decisions[0]
    reactive = decisions[(decisions["source"] == "ours") & (decisions["set"] == "reactive")]
    with pytest.raises(FigureInputError, match="no decision of ours"):
        timeline.pick_pairs(
            synthetic_store.attempts, decisions.drop(reactive.index[:1]), Conventions()
        )


# --- Fig. 2D ------------------------------------------------------------------------------


def test_timing_confusion_times_come_with_n_and_sd(
    synthetic_decisions: tuple[pd.DataFrame, Any, DecisionRule],
    tmp_path: Path,
    style: Style,
    readable_png: Callable[[Path], None],
) -> None:
    decisions = synthetic_decisions[0]
    samples = timing_confusion.time_samples(decisions, "held_out")
    ours = decisions[(decisions["source"] == "ours") & (decisions["set"] == "reactive")]
    assert samples["mts_s"].size == int(ours["success"].sum())
    assert samples["mtn_s"].size == int((ours["code"] == NEG).sum())
    authors = timing_confusion.time_samples(decisions, "authors_detector")
    rows = decisions[decisions["source"] == "authors"]
    assert authors["mtf_s"].size == int(((~rows["success"]) & (rows["code"] != NEG)).sum())
    counts = dict.fromkeys(timing_confusion.AUTHORS_KEYS, 1)
    times = {t: float(np.mean(v)) if v.size else None for t, v in samples.items()}
    detect = {"held_out": {"counts": counts, **times}}
    readable_png(timing_confusion.make(detect, decisions, tmp_path / "fig2d", style)["png"])
    stale = {"held_out": {"counts": counts, **times, "mts_s": times["mts_s"] + 1.0}}
    with pytest.raises(FigureInputError, match="rerun `dvc repro detect`"):
        timing_confusion.make(stale, decisions, tmp_path / "stale", style)


# --- Fig. 5D --------------------------------------------------------------------------------


def _stats(attempts: pd.DataFrame) -> dict[str, Any]:
    from preempt.analysis.experiment_stats import Conventions as StatsConventions
    from preempt.analysis.experiment_stats import compute

    return compute(attempts, StatsConventions(0.02, "samples", 0, 200, 0.95, 0))


def test_histogram_prints_the_tests_and_the_interval(
    synthetic_attempts: pd.DataFrame,
    tmp_path: Path,
    style: Style,
    readable_png: Callable[[Path], None],
) -> None:
    stats = _stats(synthetic_attempts)
    text = histogram.stats_text(stats)
    low, high = stats["savings_ci_pct"]
    assert f"{stats['savings_pct']:.1f} %" in text and f"{low:.1f} to {high:.1f}" in text
    assert ("includes 0" in text) == (low <= 0 <= high)
    assert "multi-attempt" in text and "all episodes" in text
    png = histogram.make(synthetic_attempts, stats, tmp_path / "fig5d", style, Conventions())
    readable_png(png["png"])
    stale = {**stats, "reactive": {**stats["reactive"], "makespan_mean_s": 1.0}}
    with pytest.raises(FigureInputError, match="experiment_stats"):
        histogram.make(synthetic_attempts, stale, tmp_path / "stale", style, Conventions())


# --- fig_sim_closed_loop -----------------------------------------------------------------------


def test_sim_closed_loop_tests_both_populations() -> None:
    table = pd.DataFrame(
        {
            "policy": ["reactive"] * 4 + ["preemptive"] * 4,
            "attempts": [1, 2, 3, 1, 1, 2, 2, 1],
            "makespan_s": [20.0, 90.0, 160.0, 25.0, 21.0, 50.0, 60.0, 24.0],
        }
    )
    tests = sim_closed_loop.rank_tests(table)
    assert tests["all"]["n_a"] == 4 and tests["multi"]["n_a"] == 2 and tests["multi"]["n_b"] == 2
    assert 0 < tests["all"]["p"] <= 1


# --- fig_trajectories ------------------------------------------------------------------------


def test_trajectories_count_every_attempt_and_match_the_decisions(
    synthetic_store: Store,
    synthetic_decisions: tuple[pd.DataFrame, Any, DecisionRule],
    tmp_path: Path,
    style: Style,
    readable_png: Callable[[Path], None],
) -> None:
    decisions, scorer, rule = synthetic_decisions
    sets = {}
    for key, _, source, which in trajectories.SETS:
        rows = decisions[(decisions["source"] == source) & (decisions["set"] == which)]
        if source == "ours":
            sets[key] = trajectories.ours(synthetic_store, rows, scorer, rule, "samples", 0.02)
        else:
            ids = rows["attempt_id"].to_numpy()
            sets[key] = trajectories.recorded(synthetic_store, ids, 0.9, "samples", 0.02)
        assert len(sets[key]) == len(rows)
        assert all(a.kind in traj.KINDS for a in sets[key])
    png = trajectories.make(sets, {"ours": 0.9, "recorded": 0.9}, tmp_path / "traj", style)
    readable_png(png["png"])
    stale = decisions.copy()
    first = stale.index[(stale["source"] == "ours") & (stale["set"] == "reactive")][0]
    stale.loc[first, "decision_index"] += 3
    rows = stale[(stale["source"] == "ours") & (stale["set"] == "reactive")]
    with pytest.raises(FigureInputError, match="rerun detect"):
        trajectories.ours(synthetic_store, rows, scorer, rule, "samples", 0.02)
