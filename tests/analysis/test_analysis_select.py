"""The makespan-optimal rule search: vectorised crossings, Eq. 1 per cell, CV folds."""

from __future__ import annotations

import numpy as np
import pytest

from preempt.analysis.select import (
    INFEASIBLE,
    Traces,
    cross_validate,
    crossing_grid,
    cv_folds,
    grid_makespan,
    threshold_grid,
)
from preempt.detect.confusion import Confusion
from preempt.detect.rule import NEG, NONE, POS, first_crossings
from preempt.makespan.formulas import preemptive_array
from preempt.makespan.measured import eq1_prediction


def make_traces(traces: list[np.ndarray], success: list[bool], durations: list[float]) -> Traces:
    """Traces from per-attempt (K, 2) arrays; step k decides at (k + 1) s."""
    lengths = [len(t) for t in traces]
    probs = np.concatenate(traces) if traces else np.empty((0, 2))
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    step_time = np.concatenate([np.arange(n) + 1.0 for n in lengths])
    return Traces(
        probs=probs,
        step_time_s=step_time,
        offsets=offsets,
        success=np.asarray(success),
        duration_s=np.asarray(durations, dtype=float),
        attempt_ids=np.arange(len(traces)),
    )


def random_traces(rng: np.random.Generator, n: int) -> Traces:
    traces = []
    for _ in range(n):
        k = int(rng.integers(0, 60))
        p = np.round(rng.random(k), 2)  # rounded: exact ties with thresholds and 0.5 occur
        t = np.stack([p, 1 - p], axis=1)
        if k:
            t[rng.random(k) < 0.1] = np.nan  # no output yet
            t[rng.random(k) < 0.1] = 0.5  # exact tie
        traces.append(t)
    success = list(rng.random(n) < 0.5)
    return make_traces(traces, success, [60.0] * n)


@pytest.mark.parametrize("inclusive", [False, True])
def test_grid_equals_the_rule_for_every_threshold_and_offset(inclusive: bool) -> None:
    rng = np.random.default_rng(0)
    tr = random_traces(rng, 40)
    thresholds = np.array([0.3, 0.5, 0.6, 0.75, 0.8, 0.9, 0.97, 0.99, 1.0])
    offsets = np.array([0, 1, 5, 20])
    grid = crossing_grid(tr, thresholds, offsets, inclusive)
    local = np.concatenate([np.arange(n) for n in tr.lengths])
    for d, delta in enumerate(offsets):
        masked = tr.probs.copy()
        masked[local < delta] = np.nan  # a later start: those windows are never classified
        for t, thr in enumerate(thresholds):
            step, code = first_crossings(masked, tr.offsets, thr, inclusive)
            np.testing.assert_array_equal(grid.step[d, t], step)
            np.testing.assert_array_equal(grid.code[d, t], code)
    assert (grid.code != NONE).any() and (grid.code == NONE).any()


def test_grid_makespan_equals_eq1_from_the_confusion_matrix() -> None:
    rng = np.random.default_rng(1)
    tr = random_traces(rng, 30)
    tr = Traces(
        tr.probs, tr.step_time_s, tr.offsets, tr.success, rng.uniform(20, 90, 30), tr.attempt_ids
    )
    grid = crossing_grid(tr, np.array([0.6, 0.8, 0.95]), np.array([0, 3]))
    surface = grid_makespan(grid.code, grid.time_s, tr.success, tr.duration_s)
    for d in range(2):
        for t in range(3):
            conf = Confusion.from_decisions(
                tr.success, grid.code[d, t], grid.time_s[d, t], tr.duration_s
            )
            ref = eq1_prediction(conf.eq1_args(mtn_if_no_neg_s=0.0))["derived_step1_s"]
            assert ref is not None
            assert surface[d, t] == pytest.approx(ref, rel=1e-12)


def test_the_known_optimum_threshold_is_chosen() -> None:
    """Successes show a P(failure) blip of 0.85 at step 2 before P(success) 0.97 at step 10;
    failures reach P(failure) 0.9 at step 3. Only thresholds in [0.85, 0.9) cut the
    failures early without aborting a success (">"), so 0.87 is the optimum of the grid."""
    succ = np.full((12, 2), 0.5)
    succ[2] = [0.15, 0.85]
    succ[10:] = [0.97, 0.03]
    fail = np.full((30, 2), 0.5)
    fail[3:] = [0.1, 0.9]
    tr = make_traces(
        [succ, succ, fail, fail, fail], [True, True, False, False, False], [12] * 2 + [30] * 3
    )
    thresholds = np.array([0.8, 0.84, 0.87, 0.9, 0.95])
    grid = crossing_grid(tr, thresholds, np.array([0]))
    surface = grid_makespan(grid.code, grid.time_s, tr.success, tr.duration_s)[0]
    assert int(np.argmin(surface)) == 2
    # at 0.87: TP 2 at 11 s, TN 3 at 4 s; MTS 12, MTF 30
    want = preemptive_array(0.4, 0, 0.6, 0, 0, 0, 12.0, 30.0, 4.0, step_s=1.0, apply_validity=False)
    assert surface[2] == pytest.approx(float(want))
    # below the blip every success is aborted (FN) and no episode ends: infeasible
    assert surface[0] == surface[1] == INFEASIBLE
    # at and above 0.9 the failures are never decided (">"): NCF, full MTF
    assert surface[3] > surface[2]


def test_a_later_start_is_chosen_when_early_windows_mislead() -> None:
    """Successes look like failures for their first 5 steps; starting 5 steps later avoids
    aborting them, so the search picks offset 5 over 0."""
    succ = np.tile([0.97, 0.03], (20, 1))
    succ[:5] = [0.02, 0.98]
    fail = np.tile([0.02, 0.98], (40, 1))
    # four attempts so two stratified folds each hold one success and one failure
    tr = make_traces([succ, fail, succ, fail], [True, False, True, False], [20.0, 40.0] * 2)
    grid = crossing_grid(tr, np.array([0.9]), np.array([0, 5, 10]))
    sel = cross_validate(grid, tr.success, tr.duration_s, 2, seed=0)
    assert (sel.threshold, sel.start_offset_samples) == (0.9, 5)
    assert all(r["start_offset_samples"] == 5 for r in sel.fold_rules)
    # out-of-fold decisions are those of the chosen rule, so the CV estimate equals it
    assert sel.cv_makespan_s == pytest.approx(sel.makespan_s)
    assert np.isinf(sel.surface_s[0, 0])  # offset 0 aborts every success


def test_cv_folds_are_disjoint_stratified_and_seeded() -> None:
    rng = np.random.default_rng(2)
    success = rng.random(53) < 0.45
    folds = cv_folds(success, 5, seed=7)
    assert set(np.unique(folds)) == set(range(5))  # every attempt in exactly one fold
    sizes = np.bincount(folds)
    assert sizes.max() - sizes.min() <= 1
    for stratum in (True, False):
        per = np.bincount(folds[success == stratum], minlength=5)
        assert per.max() - per.min() <= 1
    np.testing.assert_array_equal(folds, cv_folds(success, 5, seed=7))
    assert not np.array_equal(folds, cv_folds(success, 5, seed=8))
    with pytest.raises(ValueError):
        cv_folds(success[:3], 5, seed=0)


def test_threshold_grid_from_params() -> None:
    g = threshold_grid({"start": 0.5, "stop": 0.9, "step": 0.1, "extra": [0.99, 0.9]})
    np.testing.assert_allclose(g, [0.5, 0.6, 0.7, 0.8, 0.9, 0.99])
    with pytest.raises(ValueError):
        threshold_grid({"start": 0.0, "stop": 0.9, "step": 0.1})


def test_codes_are_the_class_of_the_larger_probability() -> None:
    tr = make_traces([np.array([[0.95, 0.05]]), np.array([[0.04, 0.96]])], [True, False], [1, 1])
    grid = crossing_grid(tr, np.array([0.9]), np.array([0]))
    assert list(grid.code[0, 0]) == [POS, NEG]
    assert list(grid.time_s[0, 0]) == [1.0, 1.0]
