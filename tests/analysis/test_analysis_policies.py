"""The zoo's policies on synthetic traces: the calibrated stopping variants fitted out of
fold, what calibration changes, and their paired difference against the raw twin."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from builders import POLICY_CAL, POLICY_CFG, POLICY_RAW, policy_context, policy_traces

from preempt.analysis import calibration, policies, stopping
from preempt.analysis.select import cv_folds


def _oof(ctx: policies.Context, spec: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    fit = policies.stopping_fit(ctx, spec, POLICY_CFG)
    return stopping.out_of_fold(ctx.val, ctx.fold, lambda w: fit(w).decide(ctx.val))


def test_a_folds_calibrated_decisions_never_see_its_own_outcomes() -> None:
    """Flipping the outcomes of fold 0's attempts leaves fold 0's out-of-fold decisions
    as they were (its calibrator, rule and durations are fitted on the other folds) while
    the calibrator fitted on all attempts moves."""
    rng = np.random.default_rng(0)
    val = policy_traces(rng, 60, scale=4.0)
    ctx = policy_context(val, policy_traces(rng, 20, scale=4.0))
    on_0 = ctx.fold == 0
    flipped_val = dataclasses.replace(val, success=np.where(on_0, ~val.success, val.success))
    flipped = dataclasses.replace(ctx, val=flipped_val, train_success=flipped_val.success)
    code, time = _oof(ctx, POLICY_CAL)
    code_f, time_f = _oof(flipped, POLICY_CAL)
    np.testing.assert_array_equal(code[on_0], code_f[on_0])
    np.testing.assert_array_equal(time[on_0], time_f[on_0])
    assert not np.array_equal(code[~on_0], code_f[~on_0])  # the others are fitted on fold 0
    final = policies.stopping_fit(ctx, POLICY_CAL, POLICY_CFG)(None).calibrator
    final_f = policies.stopping_fit(flipped, POLICY_CAL, POLICY_CFG)(None).calibrator
    assert final is not None and final_f is not None
    assert abs(final.slope - final_f.slope) > 0.05


def test_a_folds_calibrator_is_fitted_on_the_other_folds_only() -> None:
    """The calibrator a fold's fit uses is the one fitted on the other folds' windows."""
    rng = np.random.default_rng(1)
    val = policy_traces(rng, 45, scale=3.0)
    ctx = policy_context(val, val)
    fit = policies.stopping_fit(ctx, POLICY_CAL, POLICY_CFG)
    for f in range(3):
        held = ctx.fold == f
        used = fit((~held).astype(np.float64)).calibrator
        alone = calibration.fit_traces(val.subset(np.flatnonzero(~held)), "temperature")
        assert used is not None and used.slope == pytest.approx(alone.slope, rel=1e-6)


def test_calibration_changes_an_over_confident_models_probabilities() -> None:
    rng = np.random.default_rng(2)
    val, ver = policy_traces(rng, 80, scale=4.0), policy_traces(rng, 40, scale=4.0)
    ctx = policy_context(val, ver)
    cal_fit = policies.stopping_fit(ctx, POLICY_CAL, POLICY_CFG)(None)
    raw_fit = policies.stopping_fit(ctx, POLICY_RAW, POLICY_CFG)(None)
    assert raw_fit.calibrator is None
    cal = cal_fit.calibrator
    assert cal is not None and cal.method == "temperature" and cal.slope < 0.5  # T > 2
    scores = policies._calibration_scores(ctx, policies.Calibrate(ctx, POLICY_CFG["calibration"]))
    assert scores["ece_window_oof"] < 0.5 * scores["ece_window_raw"]
    assert scores["brier_window_oof"] < scores["brier_window_raw"]
    # the calibrated rule reads other probabilities: its decisions on verification differ
    assert not np.array_equal(cal_fit.decide(ver)[0], raw_fit.decide(ver)[0])
    # a calibrated model is left nearly alone
    honest = policy_context(policy_traces(rng, 80, scale=0.8), ver)
    near = policies.stopping_fit(honest, POLICY_CAL, POLICY_CFG)(None).calibrator
    assert near is not None and near.slope == pytest.approx(1.0, abs=0.25)


def test_the_calibrated_commit_is_the_papers_pos() -> None:
    """Calibrated P(success) above the mapped threshold is raw P(success) above 0.9."""
    rng = np.random.default_rng(3)
    tr = policy_traces(rng, 40, scale=4.0)
    cal = calibration.fit_traces(tr, "temperature")
    mapped = policies.commit_on_calibrated(cal, 0.9)
    raw_ps = tr.probs[:, 0]
    cal_ps = calibration.calibrated_traces(tr, cal).probs[:, 0]
    clear = np.abs(raw_ps - 0.9) > 1e-9
    assert mapped < 0.9 and (raw_ps > 0.9).sum() > 10
    np.testing.assert_array_equal((cal_ps > mapped)[clear], (raw_ps > 0.9)[clear])


def test_evaluate_pairs_each_calibrated_variant_with_its_raw_twin() -> None:
    rng = np.random.default_rng(4)
    ctx = policy_context(policy_traces(rng, 60, scale=4.0), policy_traces(rng, 30, scale=4.0))
    fixed = {"paper_rule": stopping.never_abort(ctx.ver), "cv_rule": stopping.never_abort(ctx.ver)}
    entries, _, draws, *_ = policies.evaluate(ctx, POLICY_CFG, fixed)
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
    no_twin = {"stop_cal": POLICY_CAL, "stop": {"horizon": "any", "commit": False}}
    assert policies.uncalibrated_twin("stop_cal", no_twin) is None  # the commit differs


AUTO = {"method": "auto", "candidates": ["identity", "temperature", "isotonic"]}


def test_auto_calibration_chooses_by_cross_fitted_brier() -> None:
    """An over-confident model gets a calibrator, not the identity; a calibrated one may
    keep its probabilities; either way the choice is the candidate of lowest Brier."""
    rng = np.random.default_rng(4)
    over = policy_traces(rng, 60, scale=4.0)
    fold = cv_folds(over.success, 3, 0)
    method, briers = policies.choose_method(over, fold, None, AUTO["candidates"])
    assert method != "identity" and briers[method] == min(briers.values())
    assert briers["identity"] > briers[method] + 0.01
    ctx = policy_context(over, over)
    cal, chosen = policies.Calibrate(ctx, {**AUTO, "weighting": "attempt"}).fit(None)
    assert cal.method == method and chosen == briers


def test_a_folds_calibration_choice_never_sees_its_own_outcomes() -> None:
    """Flipping fold 0's outcomes leaves fold 0's chosen method and calibrator as they
    were: both are made on the other folds only (nested cross-fitting)."""
    rng = np.random.default_rng(5)
    val = policy_traces(rng, 60, scale=4.0)
    ctx = policy_context(val, val)
    on_0 = ctx.fold == 0
    flipped_val = dataclasses.replace(val, success=np.where(on_0, ~val.success, val.success))
    flipped = dataclasses.replace(ctx, val=flipped_val, train_success=flipped_val.success)
    settings = {**AUTO, "weighting": "attempt"}
    weight = (~on_0).astype(np.float64)
    mine, theirs = policies.Calibrate(ctx, settings), policies.Calibrate(flipped, settings)
    assert mine.fit(weight) == theirs.fit(weight)
    assert mine.fit(None) != theirs.fit(None)  # on all folds, the flip is seen


def test_auto_without_candidates_is_refused() -> None:
    ctx = policy_context(
        policy_traces(np.random.default_rng(6), 20, scale=1.0),
        policy_traces(np.random.default_rng(7), 10, scale=1.0),
    )
    with pytest.raises(ValueError, match="candidates"):
        policies.Calibrate(ctx, {"method": "auto", "weighting": "attempt"})
