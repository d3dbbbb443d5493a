"""Eq. 1 and Eq. 9 at measured statistics: the one conversion and the one evaluator."""

from __future__ import annotations

import numpy as np
import pytest

from preempt.detect.confusion import Confusion
from preempt.makespan.formulas import (
    eq1_printed,
    eq1_printed_for,
    preemptive_makespan,
    reactive_array,
)
from preempt.makespan.measured import (
    EQ1_FORMS,
    eq1_args,
    eq1_forms,
    eq1_prediction,
    eq9_forms,
    positive,
)
from preempt.makespan.params import PreemptiveParams

SUCCESS = np.array([True, True, True, False, False, False, False])
CODE = np.array([1, -1, 0, -1, -1, 1, 0])
TIME = np.array([20.0, 15.0, np.nan, 16.0, 26.0, 40.0, np.nan])
DURATION = np.array([30.0, 40.0, 35.0, 60.0, 70.0, 80.0, 90.0])


def test_eq1_prediction_derived_chain_and_printed_form() -> None:
    c = Confusion.from_decisions(SUCCESS, CODE, TIME, DURATION)
    r = c.rates
    expected = eq1_printed(
        r["tp"], r["fn"], r["tn"], r["fp"], r["ncs"], r["ncf"], c.mts_s, c.mtf_s, c.mtn_s
    )
    pred = eq1_prediction(c.eq1_args(mtn_if_no_neg_s=0.0))
    assert pred["eq1_printed_s"] == pytest.approx(float(expected))
    # Eq. 1's chain: one step + expected attempt time, over P(episode ends) = TP + NCS
    cost = c.mts_s * (r["tp"] + r["ncs"]) + c.mtn_s * (r["fn"] + r["tn"])
    cost += c.mtf_s * (r["fp"] + r["ncf"])
    assert pred["derived_step1_s"] == pytest.approx((1 + cost) / (r["tp"] + r["ncs"]))
    assert pred["derived_step0_s"] == pytest.approx(cost / (r["tp"] + r["ncs"]))
    # never a Neg: P_FN = P_TN = 0 and MTN's term vanishes; Eq. 1 is still defined
    c = Confusion.from_decisions(
        SUCCESS, np.where(CODE == -1, 0, CODE), np.where(CODE == -1, np.nan, TIME), DURATION
    )
    assert c.mtn_s is None
    r = c.rates
    expected = (1 + c.mtf_s * (r["fp"] + r["ncf"]) + c.mts_s * (r["tp"] + r["ncs"])) / (1 - r["fp"])
    assert eq1_prediction(c.eq1_args(mtn_if_no_neg_s=0.0))["eq1_printed_s"] == pytest.approx(
        expected
    )


def test_the_forms_are_the_checked_closed_forms_at_a_valid_point() -> None:
    """Where the matrix is a valid parameter set, each form is the checked function's."""
    c = Confusion.from_decisions(SUCCESS, CODE, TIME, DURATION)
    r = c.rates
    p = PreemptiveParams(*(r[k] for k in ("tp", "fn", "tn", "fp", "ncs", "ncf")),
                         c.mts_s, c.mtf_s, c.mtn_s)  # fmt: skip
    pred = eq1_prediction(c.eq1_args(mtn_if_no_neg_s=0.0))
    assert pred["eq1_printed_s"] == eq1_printed_for(p)
    assert pred["derived_step1_s"] == preemptive_makespan(p, apply_validity=False)
    assert pred["derived_step0_s"] == preemptive_makespan(p, step_s=0.0, apply_validity=False)
    assert pred["derived_validity_rule_s"] == preemptive_makespan(p, apply_validity=True)


def test_the_missing_mtn_stand_in_is_explicit_and_changes_no_makespan() -> None:
    rates = {"tp": 0.3, "fn": 0.0, "tn": 0.0, "fp": 0.2, "ncs": 0.2, "ncf": 0.3}
    zero = eq1_args(rates, 30.0, 60.0, None, mtn_if_no_neg_s=0.0)
    other = eq1_args(rates, 30.0, 60.0, None, mtn_if_no_neg_s=123.0)
    assert float(zero.mtn_s) == 0.0 and float(other.mtn_s) == 123.0
    assert eq1_prediction(zero) == eq1_prediction(other)
    # elementwise: NaN means no Neg in that element only
    arr = eq1_args(rates, 30.0, 60.0, np.array([np.nan, 12.0]), mtn_if_no_neg_s=0.0)
    np.testing.assert_array_equal(arr.mtn_s, [0.0, 12.0])


def test_vectorised_forms_equal_the_scalar_ones() -> None:
    rng = np.random.default_rng(0)
    raw = rng.dirichlet(np.ones(6), size=5)
    rates = dict(zip(("tp", "fn", "tn", "fp", "ncs", "ncf"), raw.T, strict=True))
    mts, mtf, mtn = rng.uniform(20, 40, 5), rng.uniform(40, 90, 5), rng.uniform(5, 50, 5)
    vec = eq1_forms(eq1_args(rates, mts, mtf, mtn, mtn_if_no_neg_s=0.0))
    assert set(vec) == set(EQ1_FORMS)
    for i in range(5):
        one = {k: float(v[i]) for k, v in rates.items()}
        scalar = eq1_forms(eq1_args(one, mts[i], mtf[i], mtn[i], mtn_if_no_neg_s=0.0))
        for form in EQ1_FORMS:
            assert float(vec[form][i]) == float(scalar[form])


def test_undefined_makespans_are_none() -> None:
    assert eq1_prediction(None) == dict.fromkeys(
        ("eq1_printed_s", "derived_step1_s", "derived_step0_s", "derived_validity_rule_s")
    )
    # no success ends an episode (P_TP + P_NCS = 0): the chain's makespan is infinite
    rates = {"tp": 0.0, "fn": 0.5, "tn": 0.5, "fp": 0.0, "ncs": 0.0, "ncf": 0.0}
    pred = eq1_prediction(eq1_args(rates, 30.0, 60.0, 10.0, mtn_if_no_neg_s=0.0))
    assert pred["derived_step1_s"] is None and pred["derived_step0_s"] is None
    assert positive(np.inf) is None and positive(-1.0) is None and positive(2.5) == 2.5
    # no failure: no MTF, so no matrix to predict from
    c = Confusion.from_decisions(SUCCESS[:3], CODE[:3], TIME[:3], DURATION[:3])
    assert c.mtf_s is None and c.eq1_args(mtn_if_no_neg_s=0.0) is None


def test_eq9_forms() -> None:
    out = eq9_forms(0.5, 30.0, 60.0)
    assert float(out["printed"]) == pytest.approx((1 + 0.5 * 60 + 0.5 * 30) / 0.5)
    assert float(out["derived_step1"]) == float(reactive_array(0.5, 30.0, 60.0, 1.0))
    assert float(out["derived_step0"]) == pytest.approx(90.0)
    assert set(eq9_forms(np.array([0.4, 0.6]), 30.0, 60.0, ["derived_step0"])) == {"derived_step0"}
