"""Eq. 1 and Eq. 9 at measured statistics: one conversion, one evaluator.

Every reader of a measured confusion matrix (stage detect, the downstream evaluation of
training runs, the bounds and bootstrap intervals of `preempt.analysis.bounds`, rule
selection, the zoo, the simulated closed loop) turns its rates and mean times into
Eq. 1's arguments with `eq1_args` and evaluates the forms it reports with `eq1_forms`.
Scalars and arrays (bootstrap replicates, grids of rules) alike: the array forms of
`preempt.makespan.formulas` broadcast, so a vectorised caller gets the same numbers as a
scalar one, element by element.

Why not `PreemptiveParams`: a measured matrix may have no Neg decision (no MTN) or an
empty cell, which the checked parameter objects rightly refuse; here the missing-MTN
rule is the caller's explicit choice (`mtn_if_no_neg_s`). With no Neg, P_FN = P_TN = 0
and MTN enters Eq. 1 only multiplied by them, so any finite stand-in gives the same
makespan (every call site passes 0 s, which the metrics then report as MTN).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from preempt.makespan.formulas import (
    PAPER_STEP_S,
    eq1_printed,
    eq9_printed,
    preemptive_array,
    reactive_array,
)

ArrayLike = npt.ArrayLike

#: Eq. 1's forms: None = as printed; else (step_s, apply_validity) of the derived chain.
#: `apply_validity=False` is Eq. 1's own chain: every FN and TN of a measured matrix was
#: decided before its attempt ended, so it is cut at its decision and restarts.
EQ1_FORMS: dict[str, tuple[float, bool] | None] = {
    "printed": None,
    "derived_step1": (PAPER_STEP_S, False),
    "derived_step0": (0.0, False),
    "derived_validity_rule": (PAPER_STEP_S, True),
}
#: Eq. 9's forms: None = as printed; else the derived form's step (s)
EQ9_FORMS: dict[str, float | None] = {
    "printed": None,
    "derived_step1": PAPER_STEP_S,
    "derived_step0": 0.0,
}
#: the keys of `eq1_prediction`, by form (the metrics' names since stage detect had them)
PREDICTION_KEYS = {
    "printed": "eq1_printed_s",
    "derived_step1": "derived_step1_s",
    "derived_step0": "derived_step0_s",
    "derived_validity_rule": "derived_validity_rule_s",
}


class Eq1Args(NamedTuple):
    """The arguments of Eq. 1's array forms, in their order (floats or arrays)."""

    p_tp: ArrayLike
    p_fn: ArrayLike
    p_tn: ArrayLike
    p_fp: ArrayLike
    p_ncs: ArrayLike
    p_ncf: ArrayLike
    mts_s: ArrayLike
    mtf_s: ArrayLike
    mtn_s: ArrayLike


def eq1_args(
    rates: Mapping[str, ArrayLike],
    mts_s: ArrayLike,
    mtf_s: ArrayLike,
    mtn_s: ArrayLike | None,
    *,
    mtn_if_no_neg_s: float,
) -> Eq1Args:
    """Eq. 1's arguments from measured joint rates (keys tp, fn, tn, fp, ncs, ncf), MTS,
    MTF and MTN, where MTN is None (a scalar) or NaN (elementwise) without a Neg.

    `mtn_if_no_neg_s` stands in for that missing MTN (module docstring: any finite value
    gives the same makespan; it is explicit so that the reported MTN says what was used).
    """
    mtn = np.asarray(np.nan if mtn_s is None else mtn_s, dtype=np.float64)
    mtn = np.where(np.isnan(mtn), mtn_if_no_neg_s, mtn)
    r = rates
    return Eq1Args(r["tp"], r["fn"], r["tn"], r["fp"], r["ncs"], r["ncf"], mts_s, mtf_s, mtn)


def eq1_forms(args: Eq1Args, forms: Iterable[str] = tuple(EQ1_FORMS)) -> dict[str, np.ndarray]:
    """Eq. 1 in each of `forms` (keys of `EQ1_FORMS`); inf / NaN where undefined (no
    episode ends: P_TP + P_NCS = 0, or a success without MTS)."""
    out: dict[str, np.ndarray] = {}
    with np.errstate(divide="ignore", invalid="ignore"):
        for form in forms:
            derived = EQ1_FORMS[form]
            if derived is None:
                out[form] = eq1_printed(*args)
            else:
                step_s, validity = derived
                out[form] = preemptive_array(*args, step_s=step_s, apply_validity=validity)
    return out


def eq9_forms(
    p_s: ArrayLike, mts_s: ArrayLike, mtf_s: ArrayLike, forms: Iterable[str] = tuple(EQ9_FORMS)
) -> dict[str, np.ndarray]:
    """Eq. 9 in each of `forms` (keys of `EQ9_FORMS`) at a success rate and mean times."""
    p_s = np.asarray(p_s, dtype=np.float64)
    out: dict[str, np.ndarray] = {}
    with np.errstate(divide="ignore", invalid="ignore"):
        for form in forms:
            step_s = EQ9_FORMS[form]
            if step_s is None:
                out[form] = eq9_printed(p_s, 1.0 - p_s, mts_s, mtf_s)
            else:
                out[form] = reactive_array(p_s, mts_s, mtf_s, step_s)
    return out


def positive(value: ArrayLike) -> float | None:
    """A scalar makespan, or None where it is undefined (not finite, or not positive)."""
    v = float(value)  # type: ignore[arg-type]
    return v if np.isfinite(v) and v > 0 else None


def eq1_prediction(args: Eq1Args | None) -> dict[str, float | None]:
    """Every form of Eq. 1 at one measured matrix, None where undefined (`positive`);
    all None without arguments (no success or no failure: no MTS or MTF)."""
    if args is None:
        return dict.fromkeys(PREDICTION_KEYS.values())
    values = eq1_forms(args)
    return {PREDICTION_KEYS[form]: positive(v) for form, v in values.items()}
