"""Rates that were rounded when written: renormalised within a tolerance, refused beyond.

A classifier's rates of one true outcome (its Neg, Pos and undecided shares of the
successes, or of the failures) sum to 1. Written with 6 significant digits (a JSON file,
a command line), two of them can sum to a little more: 0.991736 + 0.00826446 =
1.00000046. Within `TOLERANCE` of 1 that is rounding: the rates are scaled to sum to 1
and the caller shows the note that says so. Beyond it they are not shares of one
outcome, and the error prints the sum to 12 digits, so a user sees by how much.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from preempt.makespan.params import MakespanInputError

#: how far past 1 rounded rates may sum (6 significant digits each) and still be rescaled
TOLERANCE = 1e-6
#: float arithmetic's own slack: sums this close to 1 are taken as they are, unremarked
EXACT = 1e-12


def shares_of(
    outcome: str, rates: Mapping[str, float], tolerance: float = TOLERANCE
) -> tuple[dict[str, float], str | None]:
    """`rates` (shares of the attempts ending in `outcome`) and a note if they were rescaled."""
    total = math.fsum(rates.values())
    named = " + ".join(rates)
    if total <= 1.0 + EXACT:
        return dict(rates), None
    if total > 1.0 + tolerance:
        raise MakespanInputError(
            f"{named} = {total:.12f} > 1 by more than rounding ({tolerance:g}): they are "
            f"shares of the attempts that end in {outcome}, so together they are at most 1"
        )
    scaled = {name: value / total for name, value in rates.items()}
    return scaled, (
        f"{named} = {total:.12f}: rates rounded when written, rescaled to sum to 1 "
        f"(within {tolerance:g})"
    )


def rest(rates: Mapping[str, float]) -> float:
    """The share of the outcome that `rates` leave (at least 0: float slack is not a rate)."""
    return max(0.0, 1.0 - math.fsum(rates.values()))
