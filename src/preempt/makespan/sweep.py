"""Data for Fig. 6: makespan and time saved as one parameter varies, the others fixed.

The operating point is the experiment's (reactive p_success, MTS, MTF from
`metrics/experiment_stats.json`) plus the predictor's (MTN and the confusion matrix's
conditional rates; see `OperatingPoint`). Each swept parameter takes a grid that always
contains its experimental value (row flagged `is_experimental`, the figure's "X"). The
table is tidy: one row per (parameter, value), every makespan form side by side, the
joint probabilities (`p_tp` ... `p_ncf`) and times the row was evaluated at, and
`preemption_helps` marking where the preemptive policy saves time.

A swept rate moves against one other rate given the same outcome (`ABSORBED_BY`), the
rest held. It is never its equal-cost twin: in Eq. 1 a TP and an NCS both cost MTS and
end the episode, an FP and an NCF both cost MTF and restart, so trading TP against NCS
or FP against NCF leaves the makespan flat by construction. P(Pos | success) moves
against FN (a low TP rate means more aborted successes), P(Pos | failure) against TN
(an FP is a failure not caught); the Neg rates move against the undecided share.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pandas as pd

from preempt.makespan import formulas
from preempt.makespan.chains import regime_of
from preempt.makespan.params import (
    MakespanInputError,
    PredictorRates,
    PreemptiveParams,
    ReactiveParams,
    check_time,
)

#: The parameters a sweep can vary, in the figure's order.
SWEEP_PARAMETERS: tuple[str, ...] = (
    "p_fail",
    "pos_given_success",
    "neg_given_success",
    "neg_given_failure",
    "pos_given_failure",
    "mtn_s",
    "mtf_s",
    "mts_s",
)
#: swept rate -> the rate given the same outcome that absorbs its change (None: the
#: undecided share, NCS or NCF); never the twin of equal cost (module docstring)
ABSORBED_BY: dict[str, str | None] = {
    "pos_given_success": "neg_given_success",
    "neg_given_success": None,
    "neg_given_failure": None,
    "pos_given_failure": "neg_given_failure",
}
#: the other decided rate given the same outcome (with it, at most 1; the rest undecided)
_OTHER_RATE = {
    "pos_given_success": "neg_given_success",
    "neg_given_success": "pos_given_success",
    "neg_given_failure": "pos_given_failure",
    "pos_given_failure": "neg_given_failure",
}

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class OperatingPoint:
    """Where the experiment sits: task timing and success rate, predictor's rates and MTN."""

    p_success: float
    mts_s: float
    mtf_s: float
    mtn_s: float
    rates: PredictorRates

    def __post_init__(self) -> None:
        ReactiveParams(self.p_success, self.mts_s, self.mtf_s)
        check_time("mtn_s", self.mtn_s)

    def reactive(self) -> ReactiveParams:
        return ReactiveParams(self.p_success, self.mts_s, self.mtf_s)

    def preemptive(self) -> PreemptiveParams:
        return self.rates.joint(self.p_success, self.mts_s, self.mtf_s, self.mtn_s)

    def value(self, parameter: str) -> float:
        if parameter == "p_fail":
            return 1.0 - self.p_success
        if parameter in ABSORBED_BY:
            return float(getattr(self.rates, parameter))
        return float(getattr(self, parameter))

    def rate_range(self, parameter: str) -> float:
        """The most a swept rate can reach: its pair's sum when another rate absorbs it,
        else 1 minus the other decided rate given its outcome."""
        absorber = ABSORBED_BY[parameter]
        if absorber is not None:
            return self.value(parameter) + float(getattr(self.rates, absorber))
        return 1.0 - float(getattr(self.rates, _OTHER_RATE[parameter]))

    def with_value(self, parameter: str, value: float) -> OperatingPoint:
        """A copy with one parameter changed (the others at their experimental values)."""
        if parameter == "p_fail":
            return replace(self, p_success=1.0 - value)
        if parameter in ABSORBED_BY:
            change = {parameter: value}
            absorber = ABSORBED_BY[parameter]
            # the pair's sum stays, so the undecided share is held
            if absorber is not None and value != self.value(parameter):
                change[absorber] = max(0.0, self.rate_range(parameter) - value)
            return replace(self, rates=replace(self.rates, **change))
        if parameter in ("mtn_s", "mtf_s", "mts_s"):
            return replace(self, **{parameter: value})
        raise MakespanInputError(f"unknown sweep parameter {parameter!r}; use {SWEEP_PARAMETERS}")


def grid(op: OperatingPoint, parameter: str, points: int, time_factor: float) -> np.ndarray:
    """The values of `parameter` to evaluate, including its experimental value."""
    if points < 3:
        raise MakespanInputError(f"points = {points}: need at least 3 grid points")
    here = op.value(parameter)
    if parameter == "p_fail":
        lo, hi = 0.0, 0.95
    elif parameter in ABSORBED_BY:
        lo, hi = 0.0, op.rate_range(parameter)
    else:
        if time_factor <= 1:
            raise MakespanInputError(f"time_factor = {time_factor}: must be > 1")
        lo, hi = here / time_factor, here * time_factor
    return np.unique(np.append(np.linspace(lo, hi, points), here))


def sweep(
    op: OperatingPoint,
    parameters: Sequence[str] = SWEEP_PARAMETERS,
    *,
    points: int,
    time_factor: float,
    step_s: float = formulas.PAPER_STEP_S,
    apply_validity: bool = True,
) -> pd.DataFrame:
    """The tidy sweep table (see the module docstring).

    `points` and `time_factor` come from params `makespan.sweep` (conf/ holds their
    values); `apply_validity=False` evaluates Eq. 1's chain everywhere (no regime switch).
    """
    rows: list[dict[str, Any]] = []
    for parameter in parameters:
        here = op.value(parameter)
        for value in grid(op, parameter, points, time_factor):
            point = op.with_value(parameter, float(value))
            try:
                row = _row(
                    parameter, float(value), bool(value == here), point, step_s, apply_validity
                )
            except MakespanInputError as err:
                # e.g. P(Neg | success) = 1 - P(Pos | success) with P(Pos | success) = 0:
                # no attempt can end the episode, the makespan is infinite; not a point
                log.info("sweep %s = %.4g skipped: %s", parameter, value, err)
                continue
            rows.append(row)
    return pd.DataFrame(rows)


def _row(
    parameter: str,
    value: float,
    is_exp: bool,
    point: OperatingPoint,
    step_s: float,
    apply_validity: bool,
) -> dict[str, Any]:
    r, p = point.reactive(), point.preemptive()
    reactive = formulas.reactive_makespan(r, step_s)
    preemptive = formulas.preemptive_makespan(p, step_s, apply_validity)
    saved = reactive - preemptive
    return {
        "parameter": parameter,
        "value": value,
        "is_experimental": is_exp,
        "regime": regime_of(p.mts_s, p.mtf_s, p.mtn_s).value if apply_validity else "eq1_chain",
        "reactive_s": reactive,
        "preemptive_s": preemptive,
        "reactive_printed_s": formulas.eq9_printed_for(r),
        "preemptive_printed_s": formulas.eq1_printed_for(p),
        "reactive_continuous_s": formulas.reactive_makespan(r, 0.0),
        "preemptive_continuous_s": formulas.preemptive_makespan(p, 0.0, apply_validity),
        "saved_s": saved,
        "saved_pct": 100.0 * saved / reactive,
        "preemption_helps": bool(saved > 0),
        **{f"p_{k}": float(v) for k, v in p.probs.items()},
        "mts_s": p.mts_s,
        "mtf_s": p.mtf_s,
        "mtn_s": p.mtn_s,
    }


def operating_point_from(
    stats: Mapping[str, Any], predictor: Mapping[str, Any], source: str = "inputs"
) -> OperatingPoint:
    """Combine experiment statistics (`reactive.*`) with a predictor operating point.

    `predictor` holds `mtn_s` and the four conditional rates (`pos_given_success`,
    `neg_given_success`, `neg_given_failure`, `pos_given_failure`).
    """
    try:
        reactive = stats["reactive"]
        rates = PredictorRates(
            **{k: float(predictor[k]) for k in ABSORBED_BY}  # type: ignore[arg-type]
        )
        return OperatingPoint(
            p_success=float(reactive["p_success"]),
            mts_s=float(reactive["mts_s"]),
            mtf_s=float(reactive["mtf_s"]),
            mtn_s=float(predictor["mtn_s"]),
            rates=rates,
        )
    except KeyError as err:
        raise MakespanInputError(f"{source}: missing key {err}") from err
    except (TypeError, ValueError) as err:
        raise MakespanInputError(f"{source}: {err}") from err


def break_even(table: pd.DataFrame) -> dict[str, list[float]]:
    """Per swept parameter, the values where the saving changes sign (linear interpolation
    between grid points): the borders between "preemption helps" and "hurts"."""
    out: dict[str, list[float]] = {}
    for parameter, g in table.groupby("parameter", sort=False):
        g = g.sort_values("value")
        x, y = g["value"].to_numpy(), g["saved_s"].to_numpy()
        sign = np.sign(y)
        idx = np.flatnonzero(sign[:-1] * sign[1:] < 0)
        roots = x[idx] - y[idx] * (x[idx + 1] - x[idx]) / (y[idx + 1] - y[idx])
        out[str(parameter)] = [float(r) for r in roots]
    return out
