"""The zoo's policies on synthetic traces: the calibrated stopping variants fitted out of
fold, what calibration changes, and their paired difference against the raw twin."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from preempt.analysis import calibration, intervals, policies, stopping
from preempt.analysis.select import Traces, cv_folds

RAW = {"horizon": "any", "commit": True}
CAL = {"horizon": "any", "commit": True, "calibrated": True}
CFG: dict[str, Any] = {
    "stopping": {"stop_commit": RAW, "stop_commit_cal": CAL},
    "calibration": {"method": "temperature", "weighting": "attempt"},
    "restart_cost_s": 0.0,
    "fixed_point": {"iterations": 30, "tolerance_s": 1e-6},
    "timed_threshold": {
        "edges_s": [20.0],
        "thresholds": {"start": 0.5, "stop": 0.9, "step": 0.1, "extra": []},
        "rounds": 1,
    },
}


def _traces(rng: np.random.Generator, n: int, scale: float) -> Traces:
    """Successes end after 15-25 s, failures after 50-70 s; one window per second from
    5 s; P(failure) = sigmoid(scale z), z ~ N(+-0.4, 1): over-confident for scale > 1."""
    success = rng.random(n) < 0.5
    duration = np.where(success, rng.uniform(15, 25, n), rng.uniform(50, 70, n)).round()
    lengths = (duration - 5).astype(np.int64)
    z = np.concatenate(
        [rng.normal(-0.4 if s else 0.4, 1.0, k) for s, k in zip(success, lengths, strict=True)]
    )
    p = calibration.sigmoid(scale * z)
    return Traces(
        probs=np.column_stack([1 - p, p]),
        step_time_s=np.concatenate([5.0 + np.arange(k) for k in lengths]),
        offsets=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        success=success,
        duration_s=duration,
        attempt_ids=np.arange(n),
    )


def _context(val: Traces, ver: Traces, folds: int = 3) -> policies.Context:
    """The training durations are the training traces' own attempts (as in the zoo)."""
    return policies.Context(
        val=val,
        ver=ver,
        fold=cv_folds(val.success, folds, 0),
        train_ids=val.attempt_ids,
        train_success=val.success,
        train_duration_s=val.duration_s,
        commit_threshold=0.9,
        dt_s=1.0,
        weights=intervals.weights(np.arange(ver.n), 50, 0),
        confidence=0.95,
    )


def _oof(ctx: policies.Context, spec: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    fit = policies.stopping_fit(ctx, spec, CFG)
    return stopping.out_of_fold(ctx.val, ctx.fold, lambda w: fit(w).decide(ctx.val))


def test_a_folds_calibrated_decisions_never_see_its_own_outcomes() -> None:
    """Flipping the outcomes of fold 0's attempts leaves fold 0's out-of-fold decisions
    as they were (its calibrator, rule and durations are fitted on the other folds) while
    the calibrator fitted on all attempts moves."""
    rng = np.random.default_rng(0)
    val = _traces(rng, 60, scale=4.0)
    ctx = _context(val, _traces(rng, 20, scale=4.0))
    on_0 = ctx.fold == 0
    flipped_val = dataclasses.replace(val, success=np.where(on_0, ~val.success, val.success))
    flipped = dataclasses.replace(ctx, val=flipped_val, train_success=flipped_val.success)
    code, time = _oof(ctx, CAL)
    code_f, time_f = _oof(flipped, CAL)
    np.testing.assert_array_equal(code[on_0], code_f[on_0])
    np.testing.assert_array_equal(time[on_0], time_f[on_0])
    assert not np.array_equal(code[~on_0], code_f[~on_0])  # the others are fitted on fold 0
    final = policies.stopping_fit(ctx, CAL, CFG)(None).calibrator
    final_f = policies.stopping_fit(flipped, CAL, CFG)(None).calibrator
    assert final is not None and final_f is not None
    assert abs(final.slope - final_f.slope) > 0.05


def test_a_folds_calibrator_is_fitted_on_the_other_folds_only() -> None:
    """The calibrator a fold's fit uses is the one fitted on the other folds' windows."""
    rng = np.random.default_rng(1)
    val = _traces(rng, 45, scale=3.0)
    ctx = _context(val, val)
    fit = policies.stopping_fit(ctx, CAL, CFG)
    for f in range(3):
        held = ctx.fold == f
        used = fit((~held).astype(np.float64)).calibrator
        alone = calibration.fit_traces(val.subset(np.flatnonzero(~held)), "temperature")
        assert used is not None and used.slope == pytest.approx(alone.slope, rel=1e-6)


def test_calibration_changes_an_over_confident_models_probabilities() -> None:
    rng = np.random.default_rng(2)
    val, ver = _traces(rng, 80, scale=4.0), _traces(rng, 40, scale=4.0)
    ctx = _context(val, ver)
    cal_fit = policies.stopping_fit(ctx, CAL, CFG)(None)
    raw_fit = policies.stopping_fit(ctx, RAW, CFG)(None)
    assert raw_fit.calibrator is None
    cal = cal_fit.calibrator
    assert cal is not None and cal.method == "temperature" and cal.slope < 0.5  # T > 2
    scores = policies._calibration_scores(ctx, policies.Calibrate(ctx, CFG["calibration"]))
    assert scores["ece_window_oof"] < 0.5 * scores["ece_window_raw"]
    assert scores["brier_window_oof"] < scores["brier_window_raw"]
    # the calibrated rule reads other probabilities: its decisions on verification differ
    assert not np.array_equal(cal_fit.decide(ver)[0], raw_fit.decide(ver)[0])
    # a calibrated model is left nearly alone
    honest = _context(_traces(rng, 80, scale=0.8), ver)
    near = policies.stopping_fit(honest, CAL, CFG)(None).calibrator
    assert near is not None and near.slope == pytest.approx(1.0, abs=0.25)


def test_the_calibrated_commit_is_the_papers_pos() -> None:
    """Calibrated P(success) above the mapped threshold is raw P(success) above 0.9."""
    rng = np.random.default_rng(3)
    tr = _traces(rng, 40, scale=4.0)
    cal = calibration.fit_traces(tr, "temperature")
    mapped = policies.commit_on_calibrated(cal, 0.9)
    raw_ps = tr.probs[:, 0]
    cal_ps = calibration.calibrated_traces(tr, cal).probs[:, 0]
    clear = np.abs(raw_ps - 0.9) > 1e-9
    assert mapped < 0.9 and (raw_ps > 0.9).sum() > 10
    np.testing.assert_array_equal((cal_ps > mapped)[clear], (raw_ps > 0.9)[clear])


def test_evaluate_pairs_each_calibrated_variant_with_its_raw_twin() -> None:
    rng = np.random.default_rng(4)
    ctx = _context(_traces(rng, 60, scale=4.0), _traces(rng, 30, scale=4.0))
    fixed = {"paper_rule": stopping.never_abort(ctx.ver), "cv_rule": stopping.never_abort(ctx.ver)}
    entries, _, draws, *_ = policies.evaluate(ctx, CFG, fixed)
    cal, raw = entries["stop_commit_cal"], entries["stop_commit"]
    assert cal["kind"] == raw["kind"] == "stopping"
    assert (
        raw["policy"]["calibrator"] is None
        and "vs_uncalibrated" not in (raw["verification_intervals"])
    )
    assert cal["policy"]["calibrator"]["method"] == "temperature"
    assert cal["policy"]["commit_threshold_raw"] == 0.9
    versus = cal["verification_intervals"]["vs_uncalibrated"]
    assert versus["policy"] == "stop_commit"
    expected = draws["stop_commit_cal"].eq1_s - draws["stop_commit"].eq1_s
    assert versus["eq1"]["value_s"] == pytest.approx(expected)
    no_twin = {"stop_cal": CAL, "stop": {"horizon": "any", "commit": False}}
    assert policies.uncalibrated_twin("stop_cal", no_twin) is None  # the commit differs


AUTO = {"method": "auto", "candidates": ["identity", "temperature", "isotonic"]}


def test_auto_calibration_chooses_by_cross_fitted_brier() -> None:
    """An over-confident model gets a calibrator, not the identity; a calibrated one may
    keep its probabilities; either way the choice is the candidate of lowest Brier."""
    rng = np.random.default_rng(4)
    over = _traces(rng, 60, scale=4.0)
    fold = cv_folds(over.success, 3, 0)
    method, briers = policies.choose_method(over, fold, None, AUTO["candidates"])
    assert method != "identity" and briers[method] == min(briers.values())
    assert briers["identity"] > briers[method] + 0.01
    ctx = _context(over, over)
    cal, chosen = policies.Calibrate(ctx, {**AUTO, "weighting": "attempt"}).fit(None)
    assert cal.method == method and chosen == briers


def test_a_folds_calibration_choice_never_sees_its_own_outcomes() -> None:
    """Flipping fold 0's outcomes leaves fold 0's chosen method and calibrator as they
    were: both are made on the other folds only (nested cross-fitting)."""
    rng = np.random.default_rng(5)
    val = _traces(rng, 60, scale=4.0)
    ctx = _context(val, val)
    on_0 = ctx.fold == 0
    flipped_val = dataclasses.replace(val, success=np.where(on_0, ~val.success, val.success))
    flipped = dataclasses.replace(ctx, val=flipped_val, train_success=flipped_val.success)
    settings = {**AUTO, "weighting": "attempt"}
    weight = (~on_0).astype(np.float64)
    mine, theirs = policies.Calibrate(ctx, settings), policies.Calibrate(flipped, settings)
    assert mine.fit(weight) == theirs.fit(weight)
    assert mine.fit(None) != theirs.fit(None)  # on all folds, the flip is seen


def test_auto_without_candidates_is_refused() -> None:
    ctx = _context(
        _traces(np.random.default_rng(6), 20, scale=1.0),
        _traces(np.random.default_rng(7), 10, scale=1.0),
    )
    with pytest.raises(ValueError, match="candidates"):
        policies.Calibrate(ctx, {"method": "auto", "weighting": "attempt"})
