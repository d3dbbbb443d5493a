"""Argparse types shared by the commands: a number is checked where it is typed.

`real(low, high)` and `integer(low, high)` refuse a value outside their interval with one
line naming it (argparse prefixes the flag and exits 2), instead of a traceback or a
silently wrong answer further down; `integer` also takes exponent notation (`1e6`).
`SEED` is a seed every numpy generator takes and JSON keeps exactly: [0, 2^63 - 1]
(`--seed -1` used to end in numpy's traceback).

Example:
  parser.add_argument("--seed", type=SEED, default=0, help=f"seed, {SEED_RANGE}")
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from preempt.numfmt import sci

#: The largest seed accepted (numpy takes any non-negative integer; JSON keeps int64).
MAX_SEED = 2**63 - 1
#: How a seed's range reads in --help.
SEED_RANGE = "in [0, 2^63 - 1]"


def real(
    low: float, high: float, *, low_open: bool = False, high_open: bool = False
) -> Callable[[str], float]:
    """An argparse type: a finite number in the interval, else a message with the interval."""
    interval = f"{'(' if low_open else '['}{sci(low)}, {sci(high)}{')' if high_open else ']'}"

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not a number; expected one in {interval}"
            ) from None
        above = low < v if low_open else low <= v
        below = v < high if high_open else v <= high
        if not (math.isfinite(v) and above and below):
            raise argparse.ArgumentTypeError(f"{text!r} is not a finite number in {interval}")
        return v

    return parse


def integer(low: int, high: int, *, zero_ok: bool = False) -> Callable[[str], int]:
    """An argparse type: an integer in [low, high] (or 0 with `zero_ok`); `1e6` is accepted."""
    allowed = f"an integer in [{low}, {sci(high)}]" + (" or 0" if zero_ok else "")

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            try:
                f = float(text)
            except ValueError:
                f = math.nan
            if not f.is_integer():
                raise argparse.ArgumentTypeError(f"{text!r} is not {allowed}") from None
            v = int(f)
        if not (low <= v <= high or (zero_ok and v == 0)):
            raise argparse.ArgumentTypeError(f"{text!r} is not {allowed}")
        return v

    return parse


#: A probability: a number in [0, 1].
PROBABILITY = real(0.0, 1.0)
#: A seed: an integer in [0, 2^63 - 1].
SEED = integer(0, MAX_SEED)
