"""A classifier's quality as a user states it, converted to the model's joint probabilities.

The paper's P_X are joint per attempt (count of X over all attempts); a user thinks in
rates of the classifier given the true outcome. This module is the one place where one
becomes the other:

- `p_success`: the share of attempts that succeed (without preemption);
- `catch_rate`: the share of FAILURES the classifier flags negative (aborts): P(Neg | failure);
- `false_abort_rate`: the share of SUCCESSES it flags negative (wrongly aborts):
  P(Neg | success);
- `undecided_rate`: the share of attempts of either outcome it leaves unclassified
  (`undecided_success_rate` / `undecided_failure_rate` when they differ).

Every rate is a share of all attempts of that outcome, so the rest of each outcome is
classified positive: P(Pos | success) = 1 - false_abort - undecided_success and
P(Pos | failure) = 1 - catch - undecided_failure. Then, with p_F = 1 - p_success,

    P_TP = p_S (1 - false_abort - undecided_S)   P_TN = p_F catch
    P_FN = p_S false_abort                         P_FP = p_F (1 - catch - undecided_F)
    P_NCS = p_S undecided_S                        P_NCF = p_F undecided_F

which is `preempt.makespan.params.PredictorRates.joint`.

Example:
  UserRates(0.6, catch_rate=0.85, false_abort_rate=0.10, undecided_rate=0.05).joint(20, 45, 8)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from preempt.makespan.params import MakespanInputError, PredictorRates, PreemptiveParams

#: The user-facing rate names, in the order the calculator prints them.
RATE_NAMES = ("catch_rate", "false_abort_rate", "undecided_success_rate", "undecided_failure_rate")


def _unit(name: str, value: float) -> float:
    """`value` as a rate in [0, 1], else an error naming it."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise MakespanInputError(f"{name} = {value!r}: must be a rate (a number in [0, 1])")
    v = float(value)
    if not (math.isfinite(v) and 0.0 <= v <= 1.0):
        raise MakespanInputError(f"{name} = {value!r}: must be a rate in [0, 1]")
    return v


@dataclass(frozen=True)
class UserRates:
    """A task's success rate and its classifier's rates per true outcome (module doc)."""

    p_success: float
    catch_rate: float
    false_abort_rate: float
    undecided_success_rate: float = 0.0
    undecided_failure_rate: float = 0.0

    def __post_init__(self) -> None:
        p = _unit("p_success", self.p_success)
        if p <= 0.0:
            raise MakespanInputError("p_success = 0: no attempt ever succeeds, no episode ends")
        for name in RATE_NAMES:
            _unit(name, getattr(self, name))
        for outcome, negative, undecided in (
            ("success", "false_abort_rate", "undecided_success_rate"),
            ("failure", "catch_rate", "undecided_failure_rate"),
        ):
            total = getattr(self, negative) + getattr(self, undecided)
            if total > 1.0 + 1e-12:
                raise MakespanInputError(
                    f"{negative} + {undecided} = {total:g} > 1: both are shares of the "
                    f"attempts that end in {outcome}, so together they are at most 1"
                )

    @classmethod
    def symmetric(
        cls, p_success: float, catch_rate: float, false_abort_rate: float, undecided_rate: float
    ) -> UserRates:
        """The same undecided share for successes and failures."""
        return cls(p_success, catch_rate, false_abort_rate, undecided_rate, undecided_rate)

    def predictor(self) -> PredictorRates:
        """The conditional rates of `PredictorRates` (Pos/Neg given each outcome)."""
        return PredictorRates(
            pos_given_success=max(0.0, 1.0 - self.false_abort_rate - self.undecided_success_rate),
            neg_given_success=self.false_abort_rate,
            neg_given_failure=self.catch_rate,
            pos_given_failure=max(0.0, 1.0 - self.catch_rate - self.undecided_failure_rate),
        )

    def joint(self, mts_s: float, mtf_s: float, mtn_s: float) -> PreemptiveParams:
        """The six joint per-attempt probabilities (module doc) and the three mean times."""
        return self.predictor().joint(self.p_success, mts_s, mtf_s, mtn_s)
