"""Bad inputs get a clear error, never a number."""

from __future__ import annotations

import math

import pytest

from preempt.makespan import formulas
from preempt.makespan.params import (
    MakespanInputError,
    PredictorRates,
    PreemptiveParams,
    ReactiveParams,
)

GOOD = dict(
    p_tp=0.3, p_fn=0.05, p_tn=0.25, p_fp=0.05, p_ncs=0.15, p_ncf=0.2,
    mts_s=40.0, mtf_s=60.0, mtn_s=30.0,
)  # fmt: skip


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"p_tp": -0.1, "p_fn": 0.45}, "in \\[0, 1\\]"),
        ({"p_tp": math.nan}, "in \\[0, 1\\]"),
        ({"p_tp": 0.4}, "sum to"),
        ({"p_tp": "0.3"}, "must be a probability"),
        ({"p_tp": True}, "must be a probability"),
        ({"mts_s": 0.0}, "mts_s"),
        ({"mtf_s": -3.0}, "mtf_s"),
        ({"mtn_s": math.nan}, "mtn_s"),
        ({"mtn_s": math.inf}, "mtn_s"),
        ({"p_tp": 0.0, "p_fn": 0.0, "p_ncs": 0.0, "p_tn": 0.5, "p_fp": 0.3}, "ever succeeds"),
    ],
)
def test_preemptive_bad_inputs(change, message: str) -> None:
    with pytest.raises(MakespanInputError, match=message):
        PreemptiveParams(**{**GOOD, **change})


def test_tolerance_accepts_rounding() -> None:
    p = PreemptiveParams(**{**GOOD, "p_tp": 0.3 + 5e-7})
    assert math.isfinite(formulas.preemptive_makespan(p))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((0.0, 40.0, 60.0), "no episode ends"),
        ((1.2, 40.0, 60.0), "must be in"),
        ((math.nan, 40.0, 60.0), "must be a probability"),
        ((0.5, 0.0, 60.0), "mts_s"),
        ((0.5, 40.0, math.nan), "mtf_s"),
        ((0.5, 40.0, "60"), "mtf_s"),
    ],
)
def test_reactive_bad_inputs(args, message: str) -> None:
    with pytest.raises(MakespanInputError, match=message):
        ReactiveParams(*args)


def test_predictor_rates() -> None:
    rates = PredictorRates(0.6, 0.1, 0.5, 0.1)
    p = rates.joint(0.5, 40.0, 60.0, 30.0)
    assert p.p_tp == pytest.approx(0.3) and p.p_ncs == pytest.approx(0.15)
    assert p.p_ncf == pytest.approx(0.2) and sum(p.probs.values()) == pytest.approx(1.0)
    with pytest.raises(MakespanInputError, match="sum to"):
        PredictorRates(0.8, 0.3, 0.5, 0.1)
    with pytest.raises(MakespanInputError, match="in \\[0, 1\\]"):
        PredictorRates(0.5, 0.1, -0.2, 0.1)


def test_reactive_baseline_from_preemptive_inputs() -> None:
    p = PreemptiveParams(**GOOD)
    base = p.reactive()
    assert base.p_success == pytest.approx(0.3 + 0.05 + 0.15)
    assert (base.mts_s, base.mtf_s) == (40.0, 60.0)


def test_all_successes_aborted_is_an_error() -> None:
    p = PreemptiveParams(**{**GOOD, "p_tp": 0.0, "p_ncs": 0.0, "p_fn": 0.5})
    with pytest.raises(MakespanInputError, match="infinite"):
        formulas.preemptive_makespan(p)
