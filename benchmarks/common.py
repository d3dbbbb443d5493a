"""Shared helpers for benchmarks: a timer, the entry format of results.json, the size knob."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")


def best_of(fn: Callable[[], Any], repeat: int = 3) -> float:
    """Best wall time of `repeat` calls, in seconds (the least disturbed measurement)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def entry(
    name: str,
    value: float,
    unit: str,
    baseline: float | None = None,
    ratio: float | None = None,
    note: str | None = None,
) -> dict[str, Any]:
    """One row of benchmarks/results.json: `ratio` is baseline over value for timings;
    `note` says what was measured instead when the usual measurement cannot run here."""
    row = {"name": name, "value": value, "unit": unit, "baseline": baseline, "ratio": ratio}
    return row if note is None else {**row, "note": note}


def sized(tiny: bool, full: T, small: T) -> T:
    """`small` under `--tiny` (the smoke test: every code path once, numbers meaningless),
    else `full`; one call per knob keeps each benchmark's two sizes side by side."""
    return small if tiny else full


def is_entry(row: Any) -> bool:
    """Whether `row` has the shape of a results.json entry with a finite value."""
    required = {"name", "value", "unit", "baseline", "ratio"}
    if not isinstance(row, dict) or not required <= set(row) <= required | {"note", "bench"}:
        return False
    numbers = [row["value"]] + [row[k] for k in ("baseline", "ratio") if row[k] is not None]
    return (
        isinstance(row["name"], str)
        and isinstance(row["unit"], str)
        and all(isinstance(x, int | float) and math.isfinite(x) for x in numbers)
    )
