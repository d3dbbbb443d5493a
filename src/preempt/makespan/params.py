"""The model's inputs, checked: outcome probabilities per attempt and mean times.

The paper defines each P_X as "the count of event X over the total number of attempts"
(Materials & Methods): joint probabilities per attempt, one per outcome, summing to 1.
Inputs that are not a distribution or not times raise `MakespanInputError` with the
offending name; nothing here ever returns a number computed from bad input.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

from preempt.columns import OUTCOMES
from preempt.numfmt import sci

#: Probabilities must sum to 1 within this tolerance (inputs are often rounded counts).
DIST_TOL = 1e-6
#: The longest mean time accepted, in seconds (about 31,700 years): beyond it sums of
#: times and their squares (Monte Carlo variances) could leave the range of a float.
MAX_TIME_S = 1e12
#: The largest outcome count or sample size accepted (below 2**53: exact as a float).
MAX_COUNT = 10**15
#: The most posterior draws of a decision (8 bytes each are kept for the quantiles).
MAX_DRAWS = 10_000_000
#: The largest Dirichlet prior pseudo-count per outcome (beyond it the prior is the answer,
#: and gamma draws of that shape sum past the float range).
MAX_PRIOR_ALPHA = 1e6


class MakespanInputError(ValueError):
    """An input is not a probability distribution, not a time, or otherwise unusable."""


def check_time(name: str, value: Any, *, allow_zero: bool = False) -> float:
    """A finite positive number of seconds up to `MAX_TIME_S` (or >= 0 with `allow_zero`)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise MakespanInputError(f"{name} = {value!r}: must be a number of seconds")
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero) or v > MAX_TIME_S:
        low = "[0" if allow_zero else "(0"
        raise MakespanInputError(
            f"{name} = {value!r}: must be a finite time in {low}, {sci(MAX_TIME_S)}] seconds"
        )
    return v


def check_count(name: str, value: Any, *, low: int = 0) -> int:
    """An integer in [low, MAX_COUNT] (a count of attempts or a sample size)."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= MAX_COUNT:
        raise MakespanInputError(
            f"{name} = {value!r}: must be an integer >= {low} (and <= {sci(MAX_COUNT)})"
        )
    return value


def check_distribution(probs: Mapping[str, Any], tol: float = DIST_TOL) -> dict[str, float]:
    """Each value a finite number in [0, 1], together summing to 1 within `tol`."""
    out: dict[str, float] = {}
    for name, value in probs.items():
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise MakespanInputError(f"{name} = {value!r}: must be a probability (a number)")
        v = float(value)
        if not math.isfinite(v) or v < 0 or v > 1:
            raise MakespanInputError(f"{name} = {value!r}: must be a probability in [0, 1]")
        out[name] = v
    total = math.fsum(out.values())
    if abs(total - 1.0) > tol:
        listing = ", ".join(f"{k}={v:g}" for k, v in out.items())
        raise MakespanInputError(
            f"probabilities {listing} sum to {total:.9g}, not 1 (within {tol:g}); they are "
            "joint per-attempt probabilities, one per outcome, and must form a distribution"
        )
    return out


@dataclass(frozen=True)
class ReactiveParams:
    """Fig. 3A: each attempt succeeds (p_success, after MTS) or fails (after MTF)."""

    p_success: float
    mts_s: float
    mtf_s: float

    def __post_init__(self) -> None:
        p = self.p_success
        if isinstance(p, bool) or not isinstance(p, int | float) or not math.isfinite(p):
            raise MakespanInputError(f"p_success = {p!r}: must be a probability")
        if not 0 < p <= 1:
            raise MakespanInputError(
                f"p_success = {p!r}: must be in (0, 1]; with p_success = 0 no episode ends"
            )
        check_time("mts_s", self.mts_s)
        check_time("mtf_s", self.mtf_s)

    @property
    def p_fail(self) -> float:
        return 1.0 - self.p_success


@dataclass(frozen=True)
class PreemptiveParams:
    """Fig. 3B: the six joint outcome probabilities per attempt and MTS, MTF, MTN."""

    p_tp: float
    p_fn: float
    p_tn: float
    p_fp: float
    p_ncs: float
    p_ncf: float
    mts_s: float
    mtf_s: float
    mtn_s: float

    def __post_init__(self) -> None:
        check_distribution({f"p_{o}": getattr(self, f"p_{o}") for o in OUTCOMES})
        check_time("mts_s", self.mts_s)
        check_time("mtf_s", self.mtf_s)
        check_time("mtn_s", self.mtn_s)
        if self.p_tp + self.p_fn + self.p_ncs <= 0:
            raise MakespanInputError(
                "p_tp + p_fn + p_ncs = 0: no attempt ever succeeds, so no episode ends"
            )

    @property
    def probs(self) -> dict[str, float]:
        return {o: getattr(self, f"p_{o}") for o in OUTCOMES}

    @property
    def p_success(self) -> float:
        """Probability that an attempt truly succeeds (TP + FN + NCS)."""
        return self.p_tp + self.p_fn + self.p_ncs

    def reactive(self) -> ReactiveParams:
        """The reactive baseline implied by the same inputs (no predictor acts)."""
        return ReactiveParams(self.p_success, self.mts_s, self.mtf_s)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class PredictorRates:
    """The predictor's conditional rates given the true outcome of an attempt.

    Given a success: Pos (TP), Neg (FN), or no classification (NCS);
    given a failure: Neg (TN), Pos (FP), or no classification (NCF).
    """

    pos_given_success: float
    neg_given_success: float
    neg_given_failure: float
    pos_given_failure: float

    def __post_init__(self) -> None:
        check_distribution(
            {
                "pos_given_success": self.pos_given_success,
                "neg_given_success": self.neg_given_success,
                "nc_given_success": max(0.0, 1.0 - self.pos_given_success - self.neg_given_success),
            }
        )
        check_distribution(
            {
                "neg_given_failure": self.neg_given_failure,
                "pos_given_failure": self.pos_given_failure,
                "nc_given_failure": max(0.0, 1.0 - self.neg_given_failure - self.pos_given_failure),
            }
        )

    def joint(self, p_success: float, mts_s: float, mtf_s: float, mtn_s: float) -> PreemptiveParams:
        """Joint per-attempt probabilities for a task with success rate `p_success`."""
        ps, pf = p_success, 1.0 - p_success
        return PreemptiveParams(
            p_tp=ps * self.pos_given_success,
            p_fn=ps * self.neg_given_success,
            p_ncs=ps * max(0.0, 1.0 - self.pos_given_success - self.neg_given_success),
            p_tn=pf * self.neg_given_failure,
            p_fp=pf * self.pos_given_failure,
            p_ncf=pf * max(0.0, 1.0 - self.neg_given_failure - self.pos_given_failure),
            mts_s=mts_s,
            mtf_s=mtf_s,
            mtn_s=mtn_s,
        )
